//! The `raycheck` command line: one module per subcommand, one error type ([`CliError`]), one
//! way to print (stdout through `say!`, which ignores a closed stdout; errors as
//! `raycheck: error: …` on stderr with exit status 2). The work lives in the library; these
//! modules parse flags, call it and print.
//!
//! `src/main.rs` only calls [`main`].

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::image::ImageError;
use crate::regress::RegressError;
use crate::scene::{load_scene, parse_scene, LoadedScene, SceneError};

/// `println!` that ignores a closed stdout (`raycheck … | head -1`) instead of panicking: the
/// one way the command line writes to stdout.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

pub mod advise;
pub mod compare;
pub mod compare_report;
pub mod demo;
pub mod probe;
pub mod regress;
pub mod render;
pub mod report;

/// The scene embedded in the binary: the lecture's slide-19 scene.
const DEFAULT_SCENE: &str = include_str!("../../scenes/slide19.toml");
const DEFAULT_SCENE_NAME: &str = "<embedded default: scenes/slide19.toml>";

/// Every error a subcommand reports: each names the flag, or the file (and, where it applies,
/// the field or channel) it is about. Printed as `raycheck: error: {self}`, exit status 2.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A flag's value is out of range or inconsistent with another flag.
    #[error("{flag}: {message}")]
    Flag {
        /// The flag, as typed (`--spp`).
        flag: String,
        /// What is wrong with its value.
        message: String,
    },
    /// A file that cannot be used: the path and why.
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A scene that does not load (the message names the file and the field).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An image that cannot be read or written (the message names the file).
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A regression run that could not start (bad manifest, unloadable scene).
    #[error(transparent)]
    Regress(#[from] RegressError),
    /// Bad input to `compare` that [`CliError::File`] does not fit: the message names the
    /// files (and channels) involved.
    #[error("{0}")]
    Input(String),
}

impl CliError {
    /// A [`CliError::Flag`].
    pub fn flag(flag: impl Into<String>, message: impl Into<String>) -> CliError {
        CliError::Flag {
            flag: flag.into(),
            message: message.into(),
        }
    }

    /// A [`CliError::File`].
    pub fn file(path: impl Into<PathBuf>, message: impl ToString) -> CliError {
        CliError::File {
            path: path.into(),
            message: message.to_string(),
        }
    }
}

/// A subcommand's outcome: its exit status, or the error that stopped it.
pub type CliResult = Result<ExitCode, CliError>;

/// The command line.
#[derive(Parser)]
#[command(name = "raycheck", version, about = "A ray tracer built to be checked")]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Render a scene (the embedded default when SCENE is omitted).
    Render(render::RenderArgs),
    /// Compare two images (EXR or PNG): pixel metrics, FLIP, Z-test, AOV metrics, idiff-style
    /// thresholds; exit 0 on PASS/WARN, 1 on FAIL, 2 on bad input.
    Compare(compare::CompareArgs),
    /// Precision experiments at a chosen size: leak rate, re-hit rate, ULP error of t, bound
    /// violations and ns per test, per intersector × precision × offset.
    Probe(probe::ProbeArgs),
    /// Run the regression suite of a manifest: render each scene in each listed precision,
    /// compare with each reference, print PASS/WARN/FAIL; exit 1 when anything fails.
    Regress(regress::RegressArgs),
    /// The precision demo: one grazing ray against a far sphere in every precision (t, exact t,
    /// ULP error), then the default scene rendered and checked: f32 against MPFR AOVs and the
    /// self-intersection rate of each offset strategy.
    Demo(demo::DemoArgs),
    /// The accuracy report: the speed–accuracy trade of every formulation × precision, the
    /// peers (Embree, Mitsuba 3), the regression suite's verdicts and the machine, written as
    /// DIR/index.html (self-contained), DIR/ACCURACY.md and DIR/data.json (DIR: `report` in the
    /// current directory unless --out). See docs/report.md.
    Report(report::ReportArgs),
    /// The cheapest precision × formulations × offset that renders SCENE with the ground
    /// truth's geometry (no mismatch, no self-hit, no leak, t within tolerance), measured and
    /// verified; prints the table and the `raycheck render` command. See docs/advise.md.
    Advise(advise::AdviseArgs),
}

/// Runs a parsed command line and returns its exit status (errors printed).
#[must_use]
pub fn run(cli: &Cli) -> ExitCode {
    let result = match &cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Regress(args) => regress::run(args),
        Command::Probe(args) => probe::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Report(args) => report::run(args),
        Command::Advise(args) => advise::run(args),
    };
    exit_code(result)
}

/// The exit status of a subcommand's outcome; an error is printed to stderr as
/// `raycheck: error: …` and gives status 2.
#[must_use]
pub fn exit_code(result: CliResult) -> ExitCode {
    result.unwrap_or_else(|e| {
        report_error(&e);
        ExitCode::from(2)
    })
}

/// Prints an error the one way: `raycheck: error: {e}` on stderr.
pub fn report_error(e: &CliError) {
    eprintln!("raycheck: error: {e}");
}

/// The `raycheck` binary: parse the arguments (clap reports its own usage errors, status 2),
/// run the subcommand.
#[must_use]
pub fn main() -> ExitCode {
    // MPFR values allocate through a per-thread block cache (results do not depend on it).
    crate::real::mp_alloc::install();
    run(&Cli::parse())
}

/// Runs `f` on a rayon pool of `threads` workers (default: all cores).
///
/// # Errors
/// `--threads` 0, or a pool that cannot be built.
pub fn run_with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, CliError> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(CliError::flag("--threads", "must be at least 1")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| CliError::flag("--threads", e.to_string()))?;
            Ok(pool.install(f))
        }
    }
}

/// Loads the scene argument, or the embedded default; prints the loader's warnings.
///
/// # Errors
/// The scene's [`SceneError`] (it names the file and the field).
pub fn load(scene: Option<&Path>) -> Result<LoadedScene, CliError> {
    let loaded = match scene {
        Some(p) => load_scene(p),
        None => parse_scene(DEFAULT_SCENE, Path::new(DEFAULT_SCENE_NAME)),
    }?;
    for w in &loaded.warnings {
        eprintln!("raycheck: warning: {w}");
    }
    Ok(loaded)
}
