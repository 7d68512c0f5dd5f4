//! The manifest: its TOML format and its typed form. Every string is parsed at load (integrator,
//! precisions, offset) and every check is one [`CheckKind`] variant carrying only its own fields,
//! so a field of another kind (an `aov` check with `max_flip`) is a load error naming the file,
//! line, test and field — not a setting silently ignored.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer};

use super::RegressError;
use crate::offset::OffsetStrategy;
use crate::options::{IntegratorKind, RenderOptions, RenderSettings};
use crate::real::Precision;

/// The manifest file.
#[derive(Clone, Debug)]
pub struct Manifest {
    /// The tests, in order.
    pub tests: Vec<TestSpec>,
}

/// One `[[test]]`.
#[derive(Clone, Debug)]
pub struct TestSpec {
    /// Unique name.
    pub name: String,
    /// Scene file, relative to the manifest.
    pub scene: String,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Samples per pixel (the manifest's default is 1, whatever the scene's `[render] spp`:
    /// a test names its sample count).
    pub spp: u32,
    /// Path depth (Mitsuba's `max_depth`; −1 = unlimited). Default: the scene's, else
    /// [`crate::options::RenderOptions::default_max_depth`].
    pub max_depth: Option<i64>,
    /// Seed.
    pub seed: u64,
    /// Offset strategy (default: the scene's, else `error-bound`).
    pub offset: Option<OffsetStrategy>,
    /// Precisions to render in.
    pub precisions: Vec<Precision>,
    /// Comparisons.
    pub checks: Vec<Check>,
    /// Why this test exists.
    pub why: Option<String>,
}

impl TestSpec {
    /// The test's render settings, the front-end layer of
    /// [`crate::options::RenderOptions::resolve`].
    #[must_use]
    pub fn settings(&self) -> RenderSettings {
        RenderSettings {
            integrator: Some(self.integrator),
            spp: Some(self.spp),
            max_depth: self.max_depth,
            offset: self.offset,
            seed: Some(self.seed),
            bounces: None,
        }
    }
}

/// One `[[test.check]]`: the fields every kind has, and the kind with its own.
#[derive(Clone, Debug)]
pub struct Check {
    /// Reference image (relative to the manifest; may contain `{precision}`).
    pub reference: String,
    /// Only these precisions (default: all of the test's).
    pub precisions: Option<Vec<Precision>>,
    /// For a fixed-path baseline shared by several precisions (e.g. an MPFR render other
    /// precisions are compared with): the one precision whose render `--bless` writes it from.
    pub bless_from: Option<Precision>,
    /// Why the thresholds are what they are.
    pub why: Option<String>,
    /// The kind and its thresholds.
    pub kind: CheckKind,
}

impl Check {
    /// The kind's manifest name (`pixels`, `aov`, `ztest`).
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            CheckKind::Pixels(_) => "pixels",
            CheckKind::Aov(_) => "aov",
            CheckKind::Ztest(_) => "ztest",
        }
    }

    /// Whether the reference is raycheck's own (a file under `baselines/`).
    #[must_use]
    pub fn is_baseline(&self) -> bool {
        self.reference.starts_with("baselines/")
    }
}

/// The kinds of check, each with only its own fields.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum CheckKind {
    /// idiff-style thresholds, optional relMSE and FLIP caps.
    Pixels(PixelsCheck),
    /// Geometric AOVs: mask mismatches, `t` ULPs, normal angles, id disagreements.
    Aov(AovCheck),
    /// Mitsuba's per-pixel Z-test or the two-sided one, optional global z and relMSE caps.
    Ztest(ZtestCheck),
}

/// A `pixels` check.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PixelsCheck {
    /// An AOV image whose silhouettes to exclude (pixels whose 4-neighbourhood changes hit/shape).
    #[serde(default)]
    pub silhouettes: Option<String>,
    /// idiff `-fail` (default 1e-6).
    #[serde(default)]
    pub fail: Option<f64>,
    /// idiff `-failpercent` (default 0).
    #[serde(default)]
    pub failpercent: Option<f64>,
    /// idiff `-warn` (default: `fail`).
    #[serde(default)]
    pub warn: Option<f64>,
    /// idiff `-warnpercent` (default: `failpercent`).
    #[serde(default)]
    pub warnpercent: Option<f64>,
    /// Largest accepted relMSE.
    #[serde(default)]
    pub max_relmse: Option<f64>,
    /// Largest accepted mean LDR-FLIP.
    #[serde(default)]
    pub max_flip: Option<f64>,
}

/// An `aov` check.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AovCheck {
    /// An AOV image whose silhouettes to exclude.
    #[serde(default)]
    pub silhouettes: Option<String>,
    /// Largest accepted fraction of mask mismatches.
    #[serde(default)]
    pub max_mask_mismatch: Option<f64>,
    /// Largest accepted p99 of the `t` error in ULPs of the comparison's precision (pixels hit
    /// in both).
    #[serde(default)]
    pub max_t_ulp_p99: Option<f64>,
    /// Largest accepted p99 normal angle error, degrees.
    #[serde(default)]
    pub max_normal_deg_p99: Option<f64>,
    /// Largest accepted `t` error of any single pixel, in ULPs of the comparison's precision
    /// (a p99 cap lets 1 % of the hits be arbitrarily wrong). Forced to 0 for a bit-identical
    /// own baseline.
    #[serde(default)]
    pub max_t_ulp: Option<f64>,
    /// Largest accepted normal angle error of any single pixel, degrees. Forced to 0 for a
    /// bit-identical own baseline.
    #[serde(default)]
    pub max_normal_deg: Option<f64>,
    /// Largest accepted fraction of shape/primitive-id disagreements among common hits.
    #[serde(default)]
    pub max_id_mismatch: Option<f64>,
}

/// A `ztest` check, as written (exactly one of `sample_variance`, `variance`; `max_global_z`
/// only with `variance`): see [`ZtestCheck::variance`].
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ZtestFields {
    #[serde(default)]
    sample_variance: Option<String>,
    #[serde(default)]
    variance: Option<String>,
    #[serde(default)]
    max_global_z: Option<f64>,
    #[serde(default)]
    max_relmse: Option<f64>,
}

/// A `ztest` check.
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "ZtestFields")]
pub struct ZtestCheck {
    /// Which test, with its variance image.
    pub variance: ZtestVariance,
    /// Largest accepted relMSE.
    pub max_relmse: Option<f64>,
}

/// The variance a `ztest` check is given, which decides the test.
#[derive(Clone, Debug, PartialEq)]
pub enum ZtestVariance {
    /// `sample_variance`: the reference's per-sample variance image (Mitsuba's `_var`):
    /// Mitsuba's own test, which takes the render's variance to be the reference's per-sample
    /// variance over the render's spp.
    Sample(String),
    /// `variance`: the variance of the reference's mean: the two-sided test
    /// `z = (a − b)/√(Var a + Var b)`, with `Var a` the render's own variance of its mean (its
    /// `R.var G.var B.var` channels) — robust where per-pixel noise is heavy-tailed (caustics),
    /// where the reference's per-sample variance underestimates the render's spread.
    Mean {
        /// The variance image of the reference's mean.
        variance: String,
        /// The largest accepted |z| of the whole image's mean difference, per channel,
        /// `Σ(a − b) / √Σ(Var a + Var b)` over every pixel. Per-pixel tests at a few hundred
        /// spp cannot see a small uniform bias (a 5 % albedo change); summed over thousands of
        /// pixels it stands out by tens of standard deviations.
        max_global_z: Option<f64>,
    },
}

impl TryFrom<ZtestFields> for ZtestCheck {
    type Error = String;
    fn try_from(f: ZtestFields) -> Result<Self, String> {
        let variance = match (f.sample_variance, f.variance) {
            (Some(s), None) => {
                if f.max_global_z.is_some() {
                    return Err("`max_global_z` needs `variance` (the two-sided test), not \
                                `sample_variance`"
                        .into());
                }
                ZtestVariance::Sample(s)
            }
            (None, Some(v)) => ZtestVariance::Mean {
                variance: v,
                max_global_z: f.max_global_z,
            },
            _ => {
                return Err(
                    "a ztest check needs exactly one of `sample_variance`, `variance`".into(),
                )
            }
        };
        Ok(ZtestCheck {
            variance,
            max_relmse: f.max_relmse,
        })
    }
}

/// A string field parsed at load by its `FromStr`.
fn parsed<'de, D: Deserializer<'de>, T: std::str::FromStr<Err = String>>(
    d: D,
) -> Result<T, D::Error> {
    String::deserialize(d)?
        .parse()
        .map_err(serde::de::Error::custom)
}

fn parsed_opt<'de, D: Deserializer<'de>, T: std::str::FromStr<Err = String>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    Option::<String>::deserialize(d)?
        .map(|s| s.parse().map_err(serde::de::Error::custom))
        .transpose()
}

fn precision_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Precision>, D::Error> {
    Vec::<String>::deserialize(d)?
        .iter()
        .map(|s| Precision::parse(s).map_err(serde::de::Error::custom))
        .collect()
}

fn precision_list_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Precision>>, D::Error> {
    Option::<Vec<String>>::deserialize(d)?
        .map(|v| {
            v.iter()
                .map(|s| Precision::parse(s).map_err(serde::de::Error::custom))
                .collect()
        })
        .transpose()
}

fn one() -> u32 {
    1
}

/// The file as TOML: typed test fields; each check kept as a spanned table, parsed in a second
/// step so its errors can name the test and the check's line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    test: Vec<RawTest>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTest {
    name: String,
    scene: String,
    #[serde(deserialize_with = "parsed")]
    integrator: IntegratorKind,
    #[serde(default = "one")]
    spp: u32,
    #[serde(default)]
    max_depth: Option<i64>,
    #[serde(default)]
    seed: u64,
    #[serde(default, deserialize_with = "parsed_opt")]
    offset: Option<OffsetStrategy>,
    #[serde(deserialize_with = "precision_list")]
    precisions: Vec<Precision>,
    check: Vec<toml::Spanned<toml::Table>>,
    #[serde(default)]
    why: Option<String>,
}

/// The fields every check kind has.
#[derive(Deserialize)]
struct CommonFields {
    reference: String,
    #[serde(default, deserialize_with = "precision_list_opt")]
    precisions: Option<Vec<Precision>>,
    #[serde(default, deserialize_with = "parsed_opt")]
    bless_from: Option<Precision>,
    #[serde(default)]
    why: Option<String>,
}

const COMMON: [&str; 4] = ["reference", "precisions", "bless_from", "why"];

/// Parses one check table: the common fields, then the kind with only its own.
fn parse_check(mut table: toml::Table) -> Result<Check, String> {
    let mut common = toml::Table::new();
    for k in COMMON {
        if let Some(v) = table.remove(k) {
            common.insert(k.to_string(), v);
        }
    }
    let kind_name = table
        .get("kind")
        .and_then(toml::Value::as_str)
        .unwrap_or("?")
        .to_string();
    let c = CommonFields::deserialize(toml::Value::Table(common)).map_err(|e| e.to_string())?;
    let kind = CheckKind::deserialize(toml::Value::Table(table)).map_err(|e| {
        let e = e.to_string();
        let e = e.trim_end();
        if kind_name == "?" {
            e.to_string()
        } else {
            format!("{kind_name} check: {e}")
        }
    })?;
    Ok(Check {
        reference: c.reference,
        precisions: c.precisions,
        bless_from: c.bless_from,
        why: c.why,
        kind,
    })
}

/// Loads and parses a manifest.
///
/// # Errors
/// [`RegressError::Manifest`] naming the file, and for a check the test, the check's line and
/// the field.
pub fn load_manifest(path: &Path) -> Result<Manifest, RegressError> {
    let bad = |message: String| RegressError::Manifest {
        file: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let raw: RawManifest = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let line = |offset: usize| text[..offset.min(text.len())].matches('\n').count() + 1;
    let mut names = std::collections::HashSet::new();
    let mut tests = Vec::with_capacity(raw.test.len());
    for t in raw.test {
        if !names.insert(t.name.clone()) {
            return Err(bad(format!("duplicate test name `{}`", t.name)));
        }
        let mut checks = Vec::with_capacity(t.check.len());
        for (i, c) in t.check.into_iter().enumerate() {
            let at = line(c.span().start);
            let check = parse_check(c.into_inner()).map_err(|m| {
                bad(format!(
                    "line {at}: test `{}`, check {}: {m}",
                    t.name,
                    i + 1
                ))
            })?;
            checks.push(check);
        }
        let test = TestSpec {
            name: t.name,
            scene: t.scene,
            integrator: t.integrator,
            spp: t.spp,
            max_depth: t.max_depth,
            seed: t.seed,
            offset: t.offset,
            precisions: t.precisions,
            checks,
            why: t.why,
        };
        // Step: the test's own settings (spp, max_depth) are checked now, by the one resolution
        // with no scene layer, so a bad value is a load error rather than a failure mid-run.
        RenderOptions::resolve(&test.settings(), &RenderSettings::default(), false)
            .map_err(|e| bad(format!("test `{}`: {e}", test.name)))?;
        tests.push(test);
    }
    Ok(Manifest { tests })
}

/// Where a check's reference (or variance, silhouettes) file is, for one precision.
#[must_use]
pub fn resolve_path(base: &Path, reference: &str, precision: Precision) -> PathBuf {
    base.join(reference.replace("{precision}", &precision.name()))
}
