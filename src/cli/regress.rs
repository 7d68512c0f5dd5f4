//! `raycheck regress`: run a manifest's regression suite, print the table, write `summary.json`;
//! exit 1 when a check fails.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{run_with_threads, CliError, CliResult};
use crate::regress::{RunOptions, Verdict};

/// Arguments of `raycheck regress`.
#[derive(Args, Clone, Debug)]
pub struct RegressArgs {
    /// The manifest.
    #[arg(default_value = "reference/manifest.toml")]
    pub manifest: PathBuf,
    /// Run only partition `i/n` (1-based i), by test index.
    #[arg(long, value_parser = parse_partition)]
    pub partition: Option<(usize, usize)>,
    /// Run only tests whose name contains this.
    #[arg(long)]
    pub filter: Option<String>,
    /// (Re)write raycheck's own baselines (files under `baselines/`) instead of checking them;
    /// Mitsuba and Embree references are never written. Refused — nothing written, the failing
    /// checks named — when a check against an external reference fails in the same run.
    #[arg(long)]
    pub bless: bool,
    /// Where failure images and `summary.json` go.
    #[arg(long, default_value = "reports/regress")]
    pub out_dir: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `--partition i/n` as (i − 1, n). (`String` errors: clap's value-parser contract.)
fn parse_partition(s: &str) -> Result<(usize, usize), String> {
    let err = || format!("--partition: expected i/n with 1 ≤ i ≤ n, got `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| err())?, n.parse().map_err(|_| err())?);
    if i == 0 || n == 0 || i > n {
        return Err(err());
    }
    Ok((i - 1, n))
}

/// `raycheck regress`.
///
/// # Errors
/// A manifest or scene that does not load, an unwritable report, no test matching `--filter`.
pub fn run(args: &RegressArgs) -> CliResult {
    let opts = RunOptions {
        filter: args.filter.clone(),
        partition: args.partition,
        bless: args.bless,
        out_dir: Some(args.out_dir.clone()),
        perturbation: None,
    };
    let start = std::time::Instant::now();
    let results = run_with_threads(args.threads, || crate::regress::run(&args.manifest, &opts))??;
    say!("{}", crate::regress::table(&results).trim_end_matches('\n'));
    let summary = args.out_dir.join("summary.json");
    crate::regress::write_summary(&summary, &results)?;
    say!(
        "wrote {} ({:.1} s)",
        summary.display(),
        start.elapsed().as_secs_f64()
    );
    if results.is_empty() {
        return Err(match &args.filter {
            Some(f) => CliError::flag("--filter", format!("no test matched `{f}`")),
            None => CliError::file(&args.manifest, "no test matched"),
        });
    }
    let failed = results.iter().any(|r| r.verdict == Verdict::Fail);
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
