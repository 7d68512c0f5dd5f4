//! The **offsets** section: what each spawn-ray offset strategy costs and buys, in three parts.
//!
//! 1. `rehits`: the re-hit rate of every strategy per precision, over all formulations and per
//!    primitive kind, read from the probe's rows ([`crate::probe::table::probe`]).
//! 2. `leaks`: the smallest gap between two parallel surfaces each strategy handles (the light
//!    does not leak through), from the one gap engine ([`crate::probe::gaps`]).
//! 3. `gallery`: the far-from-origin scene rendered with the Whitted integrator per strategy ×
//!    precision, with each render's shadow self-hit rate.
//!
//! Sizes: [`Sizes::quick`] (the whole section in well under 30 s on 2 cores) or [`Sizes::full`];
//! the section's text states the sizes used and the seed.

mod gallery;
mod leaks;
mod rehits;

pub use gallery::{acne_ordering, renders, Gallery, GalleryEntry};

use crate::real::Precision;

use super::{Context, ReportError};
use crate::report::model::Section;

/// The section's anchor id.
pub const ID: &str = "offsets";

/// How much each part measures.
#[derive(Clone, Debug)]
pub struct Sizes {
    /// Probe queries per formulation × precision × magnitude (part 1).
    pub probe_rays: u64,
    /// Distances from the origin of the probe's primitives and of the gap surfaces.
    pub magnitudes: Vec<f64>,
    /// Precisions of parts 1 and 2.
    pub precisions: Vec<Precision>,
    /// Trials per gap, magnitude and precision (part 2).
    pub gap_trials: u64,
    /// The gallery's render size; `None`: the scene's own.
    pub gallery_size: Option<(u32, u32)>,
    /// Precisions of the gallery.
    pub gallery_precisions: Vec<Precision>,
}

impl Sizes {
    /// `--quick`: `f32` and `f64` only, small samples, an 80×60 gallery.
    #[must_use]
    pub fn quick() -> Self {
        Sizes {
            probe_rays: 400,
            magnitudes: vec![1.0, 1e4],
            precisions: vec![Precision::F32, Precision::F64],
            gap_trials: 200,
            gallery_size: Some((80, 60)),
            gallery_precisions: vec![Precision::F32, Precision::F64],
        }
    }

    /// The full report: every precision of the list, the scene's own 160×120 gallery with one
    /// MPFR width (`mp53`) beside the hardware types.
    #[must_use]
    pub fn full() -> Self {
        Sizes {
            probe_rays: 1000,
            magnitudes: vec![1.0, 1e4],
            precisions: Precision::ALL.to_vec(),
            gap_trials: 500,
            gallery_size: None,
            gallery_precisions: vec![Precision::F32, Precision::F64, Precision::Mp(53)],
        }
    }

    /// The sizes of `ctx` (quick or full).
    #[must_use]
    pub fn of(ctx: &Context) -> Self {
        if ctx.quick {
            Self::quick()
        } else {
            Self::full()
        }
    }
}

/// Builds the section with the sizes [`Sizes::of`] `ctx`.
///
/// # Errors
/// [`ReportError::Input`] when the gallery's scene does not load; [`ReportError::Measure`] when
/// a render or a PNG encoding fails.
pub fn build(ctx: &Context) -> Result<Section, ReportError> {
    build_with(ctx, &Sizes::of(ctx))
}

/// Builds the section with explicit sizes (the seed is `ctx.seed`).
///
/// # Errors
/// As [`build`].
pub fn build_with(ctx: &Context, sizes: &Sizes) -> Result<Section, ReportError> {
    let mut s = Section {
        id: ID.into(),
        title: "Offsets: re-hits, light leaks and acne".into(),
        ..Section::default()
    };
    s.text.push(format!(
        "Every secondary ray leaves a surface through one of the offset strategies ({}). Too \
         little offset and the ray hits the surface it leaves (a re-hit: shadow acne, speckled \
         mirrors); too much and it starts past a nearby surface that should block it (a light \
         leak). Three measurements, {} mode, seed {}: the re-hit rate from the probe, the \
         smallest gap each strategy handles, and renders of a scene far from the origin.",
        strategy_list(),
        if ctx.quick { "quick" } else { "full" },
        ctx.seed
    ));
    let r = rehits::part(ctx.seed, sizes);
    let l = leaks::part(ctx.seed, ctx.quick, sizes);
    let g = gallery::part(ctx.seed, sizes)?;
    let mut data = serde_json::Map::new();
    for part in [r, l, g] {
        s.text.extend(part.text);
        s.charts.extend(part.charts);
        s.images.extend(part.images);
        s.tables.extend(part.tables);
        s.commands.extend(part.commands);
        data.insert(part.key.into(), part.data);
    }
    data.insert(
        "sizes".into(),
        serde_json::json!({
            "quick": ctx.quick,
            "seed": ctx.seed,
            "probe_rays": sizes.probe_rays,
            "magnitudes": sizes.magnitudes,
            "precisions": names(&sizes.precisions),
            "gap_trials": sizes.gap_trials,
            "gallery_size": sizes.gallery_size,
            "gallery_precisions": names(&sizes.gallery_precisions),
        }),
    );
    s.data = serde_json::Value::Object(data);
    Ok(s)
}

/// What one part contributes (merged into the section in order).
struct Part {
    /// Key of its `data` entry.
    key: &'static str,
    text: Vec<String>,
    charts: Vec<crate::report::model::Chart>,
    images: Vec<crate::report::model::Image>,
    tables: Vec<crate::report::model::Table>,
    commands: Vec<String>,
    data: serde_json::Value,
}

/// The strategy names, comma-separated, in table order.
fn strategy_list() -> String {
    crate::offset::OffsetStrategy::ALL
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Precision names.
fn names(ps: &[Precision]) -> Vec<String> {
    ps.iter().map(|p| p.name()).collect()
}

/// `1`, `1e4`: a magnitude as the tables and the command lines write it.
fn fmt_mag(m: f64) -> String {
    if m == 1.0 {
        "1".into()
    } else {
        format!("{m:e}")
    }
}

/// `0.679 % (38/5598)`, `0 (0/5598)` (an explicit zero), `—` without trials.
fn fmt_rate(part: u64, whole: u64) -> String {
    if whole == 0 {
        "—".into()
    } else if part == 0 {
        format!("0 (0/{whole})")
    } else {
        format!(
            "{:.3} % ({part}/{whole})",
            100.0 * part as f64 / whole as f64
        )
    }
}

/// The value a zero rate is drawn at on a log axis: a power of ten at least ten times below the
/// smallest non-zero rate `n` trials can show (`1/n`), so a zero sits visibly below every
/// measured rate.
fn zero_floor(n: u64) -> f64 {
    let smallest = 1.0 / n.max(1) as f64;
    libm::pow(10.0, libm::log10(smallest).floor() - 1.0)
}

#[cfg(test)]
mod tests;
