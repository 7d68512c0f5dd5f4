//! `raycheck probe`: the precision experiments of the property suites at a user-chosen size.
//!
//! ```text
//! raycheck probe --rays 20000 --magnitude 1e6 --precisions f32,f64 --filter triangle --json probe.json
//! ```
//!
//! Prints one table — intersector × precision × offset strategy: leak rate, re-hit rate,
//! median/p99/max ULP error of `t`, bound violations, ns per test (see [`crate::probe::table`] for what
//! each column measures) — and with `--json FILE` writes the rows for the report (through a
//! temporary file and a rename, so a reader never sees half a file).
//!
//! Exit status: 0; 1 when a documented guarantee is broken (a hit-point bound violation on a
//! formulation other than the quadric, whose bound is first-order only); 2 for invalid arguments
//! or an unwritable `--json` file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{exit_code, CliError, CliResult};
use crate::probe::table::{markdown_table, probe, selected, ProbeConfig, ProbeRow};
use crate::real::Precision;

/// Arguments of `raycheck probe`.
#[derive(clap::Args, Clone, Debug)]
pub struct ProbeArgs {
    /// Random queries per intersector and precision (and rays from inside meshes per triangle
    /// formulation).
    #[arg(long, default_value_t = 2000)]
    pub rays: u64,
    /// Seed of every random choice (the table is the same for a seed, whatever the thread count).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Distance of the primitives from the origin (they are unit-sized).
    #[arg(long, default_value_t = 1.0)]
    pub magnitude: f64,
    /// Only rows whose `formulation/precision/offset` contains this substring, e.g.
    /// `triangle/watertight/f32` or `error-bound`.
    #[arg(long)]
    pub filter: Option<String>,
    // Help generated from the precision list: "Precisions: f32, f64 or mp:BITS (…), comma-separated."
    #[arg(long, value_delimiter = ',', default_value = "f32,f64",
          help = format!("Precisions: {}, comma-separated", Precision::CHOICES))]
    pub precisions: Vec<Precision>,
    /// Also write the rows as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The JSON document `--json` writes.
#[derive(serde::Serialize)]
struct Report<'a> {
    rays: u64,
    seed: u64,
    magnitude: f64,
    filter: Option<&'a str>,
    precisions: Vec<String>,
    rows: &'a [ProbeRow],
}

/// Writes `text` to `path` through `path.tmp` and a rename.
fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Checks the arguments: a positive ray count, a finite magnitude of at most 10³⁰ (beyond it every
/// unit primitive collapses in every IEEE precision), at least one precision, a filter that keeps
/// a row.
fn validate(args: &ProbeArgs) -> Result<ProbeConfig, CliError> {
    if args.rays == 0 {
        return Err(CliError::flag("--rays", "must be at least 1"));
    }
    if !(args.magnitude.is_finite() && args.magnitude >= 0.0 && args.magnitude <= 1e30) {
        return Err(CliError::flag(
            "--magnitude",
            format!(
                "must be finite, ≥ 0 and at most 1e30, got {}",
                args.magnitude
            ),
        ));
    }
    if args.precisions.is_empty() {
        return Err(CliError::flag(
            "--precisions",
            format!("give at least one of {}", Precision::CHOICES),
        ));
    }
    let cfg = ProbeConfig {
        rays: args.rays,
        seed: args.seed,
        magnitude: args.magnitude,
        filter: args.filter.clone(),
        precisions: args.precisions.clone(),
    };
    if selected(&cfg).is_empty() {
        return Err(CliError::flag(
            format!("--filter {:?}", args.filter.as_deref().unwrap_or("")),
            "matches no `formulation/precision/offset` row (e.g. `triangle/watertight/f32/error-bound`)",
        ));
    }
    Ok(cfg)
}

/// Runs `raycheck probe`: prints the table, writes `--json`, returns the exit status (errors
/// printed as every subcommand's, status 2).
#[must_use]
pub fn run_probe(args: &ProbeArgs) -> ExitCode {
    exit_code(run(args))
}

/// `raycheck probe`.
///
/// # Errors
/// Invalid arguments, an unwritable `--json` file.
pub fn run(args: &ProbeArgs) -> CliResult {
    let cfg = validate(args)?;
    // A progress bar on long runs, on a terminal only.
    let total = cfg.rays * selected(&cfg).len() as u64;
    let bar = if total >= 20_000 && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(total);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} queries {elapsed}<{eta}")
        {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let rows = probe(&cfg, &|n| bar.inc(n));
    bar.finish_and_clear();
    say!(
        "raycheck probe: {} queries per intersector and precision at magnitude {:e}, seed {}",
        cfg.rays,
        cfg.magnitude,
        cfg.seed
    );
    say!("{}", markdown_table(&rows));
    if let Some(path) = &args.json {
        let report = Report {
            rays: cfg.rays,
            seed: cfg.seed,
            magnitude: cfg.magnitude,
            filter: cfg.filter.as_deref(),
            precisions: cfg.precisions.iter().map(|p| p.name()).collect(),
            rows: &rows,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::file(path, format!("JSON: {e}")))?;
        write_atomically(path, &text).map_err(|e| CliError::file(path, e))?;
        say!("wrote {}", path.display());
    }
    let broken: Vec<&str> = rows
        .iter()
        .filter(|r| r.broken())
        .map(|r| r.key.as_str())
        .collect();
    if broken.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "raycheck probe: hit-point bound violated in: {}",
            broken.join(", ")
        );
        Ok(ExitCode::from(1))
    }
}
