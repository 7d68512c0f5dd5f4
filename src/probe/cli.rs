//! `raycheck probe`'s front end moved to [`crate::cli::probe`] (issue 12: one module per
//! subcommand); these names stay here for the callers that use them by this path.

pub use crate::cli::probe::{run_probe, ProbeArgs};
