//! Parsing and validating a scene file: every error names the file, the line of the table and the
//! field.

mod items;

use std::path::Path;

use toml::Spanned;

use super::desc::{CameraDesc, Color, RenderDesc, SceneDesc};
use super::{CameraSpec, LoadedScene, RenderDefaults, SceneError, WhittedDefects};
use crate::offset::OffsetStrategy;
use crate::options::IntegratorKind;
use crate::real::Precision;

/// The largest accepted image width or height.
pub const MAX_RESOLUTION: u32 = 16384;
/// The largest accepted absolute coordinate: beyond it even `f64` squares overflow.
pub const MAX_COORDINATE: f64 = 1e30;

/// Reads and validates a scene file; OBJ paths resolve against the file's folder.
///
/// # Errors
/// [`SceneError`] naming the file, line and field.
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse_scene(&text, path)
}

/// Validates scene text; `file` names it in errors and its folder anchors relative OBJ paths.
///
/// # Errors
/// [`SceneError`] naming the file, line and field.
pub fn parse_scene(text: &str, file: &Path) -> Result<LoadedScene, SceneError> {
    let desc: SceneDesc = toml::from_str(text).map_err(|e| SceneError::Syntax {
        file: file.to_path_buf(),
        line: e.span().map_or(1, |s| line_of(text, s.start)),
        message: e.message().trim().to_string(),
    })?;
    let v = Validator { file, text };
    v.scene(desc)
}

/// 1-based line of byte offset `pos`.
fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

struct Validator<'a> {
    file: &'a Path,
    text: &'a str,
}

/// Where a value sits: the line of its table and its dotted field path.
struct At<'a> {
    line: usize,
    path: &'a str,
}

impl Validator<'_> {
    fn err(&self, at: &At<'_>, field: &str, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_path_buf(),
            line: at.line,
            field: if field.is_empty() {
                at.path.to_string()
            } else {
                format!("{}.{field}", at.path)
            },
            message: message.into(),
        }
    }

    fn line<T>(&self, s: &Spanned<T>) -> usize {
        line_of(self.text, s.span().start)
    }

    fn finite(&self, at: &At<'_>, field: &str, x: f64) -> Result<f64, SceneError> {
        if !x.is_finite() {
            return Err(self.err(at, field, format!("must be finite, got {x}")));
        }
        if x.abs() > MAX_COORDINATE {
            return Err(self.err(
                at,
                field,
                format!("magnitude {x:e} exceeds {MAX_COORDINATE:e}"),
            ));
        }
        Ok(x)
    }

    fn vec3(&self, at: &At<'_>, field: &str, v: [f64; 3]) -> Result<[f64; 3], SceneError> {
        for x in v {
            self.finite(at, field, x)?;
        }
        Ok(v)
    }

    fn nonzero(&self, at: &At<'_>, field: &str, v: [f64; 3]) -> Result<[f64; 3], SceneError> {
        let v = self.vec3(at, field, v)?;
        let l2 = v.iter().map(|x| x * x).sum::<f64>();
        if l2 == 0.0 || !l2.is_finite() {
            return Err(self.err(at, field, "must be a non-zero vector"));
        }
        Ok(v)
    }

    fn positive(&self, at: &At<'_>, field: &str, x: f64) -> Result<f64, SceneError> {
        let x = self.finite(at, field, x)?;
        if x <= 0.0 {
            return Err(self.err(at, field, format!("must be positive, got {x}")));
        }
        Ok(x)
    }

    fn color(
        &self,
        at: &At<'_>,
        field: &str,
        c: Color,
        max: Option<f64>,
    ) -> Result<[f64; 3], SceneError> {
        for x in c.0 {
            self.finite(at, field, x)?;
            if x < 0.0 {
                return Err(self.err(at, field, format!("must be non-negative, got {x}")));
            }
            if let Some(m) = max {
                if x > m {
                    return Err(self.err(at, field, format!("must be at most {m}, got {x}")));
                }
            }
        }
        Ok(c.0)
    }

    fn scene(&self, desc: SceneDesc) -> Result<LoadedScene, SceneError> {
        let mut warnings = Vec::new();
        let camera = self.camera(&desc.camera)?;
        let mut materials = Vec::new();
        for (name, m) in &desc.materials {
            let path = format!("materials.{name}");
            let at = At {
                line: self.line(m),
                path: &path,
            };
            materials.push((name.clone(), self.material(&at, m.get_ref())?));
        }
        let mut shapes = Vec::new();
        for (i, s) in desc.shapes.iter().enumerate() {
            let path = format!("shapes[{i}]");
            let at = At {
                line: self.line(s),
                path: &path,
            };
            shapes.push(self.shape(&at, s.get_ref(), &materials, &mut warnings)?);
        }
        let mut lights = Vec::new();
        for (i, l) in desc.lights.iter().enumerate() {
            let path = format!("lights[{i}]");
            let at = At {
                line: self.line(l),
                path: &path,
            };
            lights.push(self.light(&at, l.get_ref(), &shapes)?);
        }
        let ambient = match desc.ambient {
            Some(c) => Some(self.color(
                &At {
                    line: 1,
                    path: "ambient",
                },
                "",
                c,
                None,
            )?),
            None => None,
        };
        let render = match &desc.render {
            Some(r) => self.render(
                &At {
                    line: self.line(r),
                    path: "render",
                },
                r.get_ref(),
            )?,
            None => RenderDefaults::default(),
        };
        Ok(LoadedScene {
            file: self.file.to_path_buf(),
            camera,
            materials,
            shapes,
            lights,
            ambient,
            render,
            warnings,
        })
    }

    fn camera(&self, c: &Spanned<CameraDesc>) -> Result<CameraSpec, SceneError> {
        let at = At {
            line: self.line(c),
            path: "camera",
        };
        let d = c.get_ref();
        let origin = self.vec3(&at, "origin", d.origin)?;
        let target = self.vec3(&at, "target", d.target)?;
        let up = self.nonzero(&at, "up", d.up)?;
        let view = [
            target[0] - origin[0],
            target[1] - origin[1],
            target[2] - origin[2],
        ];
        let vl = view.iter().map(|x| x * x).sum::<f64>().sqrt();
        if vl == 0.0 {
            return Err(self.err(&at, "target", "must differ from origin"));
        }
        let ul = up.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cross = [
            view[1] * up[2] - view[2] * up[1],
            view[2] * up[0] - view[0] * up[2],
            view[0] * up[1] - view[1] * up[0],
        ];
        let sin = cross.iter().map(|x| x * x).sum::<f64>().sqrt() / (vl * ul);
        if sin < 1e-9 {
            return Err(self.err(&at, "up", "must not be parallel to the view direction"));
        }
        if !(d.fov > 0.0 && d.fov < 180.0) {
            return Err(self.err(
                &at,
                "fov",
                format!("must be in (0, 180) degrees, got {}", d.fov),
            ));
        }
        for (field, v) in [("width", d.width), ("height", d.height)] {
            check_resolution(v).map_err(|m| self.err(&at, field, m))?;
        }
        Ok(CameraSpec {
            origin,
            target,
            up,
            fov: d.fov,
            width: d.width,
            height: d.height,
        })
    }

    fn render(&self, at: &At<'_>, r: &RenderDesc) -> Result<RenderDefaults, SceneError> {
        let integrator = match &r.integrator {
            Some(s) => Some(
                s.parse::<IntegratorKind>()
                    .map_err(|e| self.err(at, "integrator", e))?,
            ),
            None => None,
        };
        let precision = match &r.precision {
            Some(s) => Some(Precision::parse(s).map_err(|e| self.err(at, "precision", e))?),
            None => None,
        };
        let offset = match &r.offset {
            Some(s) => Some(
                s.parse::<OffsetStrategy>()
                    .map_err(|e| self.err(at, "offset", e))?,
            ),
            None => None,
        };
        if let Some(spp) = r.spp {
            if spp == 0 || spp > 1 << 20 {
                return Err(self.err(at, "spp", format!("must be in 1..=1048576, got {spp}")));
            }
        }
        if let Some(d) = r.max_depth {
            if d > 1000 {
                return Err(self.err(at, "max_depth", format!("must be at most 1000, got {d}")));
            }
        }
        let bounces = match &r.bounces {
            None => None,
            Some(v) => {
                let k = match v {
                    toml::Value::Integer(i) => u32::try_from(*i)
                        .map_err(|_| format!("must be an integer in 0..={MAX_BOUNCES}, got {i}"))
                        .and_then(check_bounces),
                    other => Err(format!(
                        "must be an integer in 0..={MAX_BOUNCES}, got {} `{other}`",
                        other.type_str()
                    )),
                }
                .map_err(|m| self.err(at, "bounces", m))?;
                if let Some(i) = integrator.filter(|i| *i != IntegratorKind::Aov) {
                    return Err(self.err(
                        at,
                        "bounces",
                        format!("only the aov integrator follows specular chains, but integrator = \"{i}\""),
                    ));
                }
                Some(k)
            }
        };
        let mut formulations: Vec<crate::shapes::Formulation> = Vec::new();
        for name in r.formulations.iter().flatten() {
            let f = name
                .parse::<crate::shapes::Formulation>()
                .map_err(|e| self.err(at, "formulations", e))?;
            if let Some(prev) = formulations.iter().find(|g| g.kind() == f.kind()) {
                return Err(self.err(
                    at,
                    "formulations",
                    format!(
                        "`{f}` and `{prev}` both choose the {:?} formulation",
                        f.kind()
                    ),
                ));
            }
            formulations.push(f);
        }
        Ok(RenderDefaults {
            integrator,
            precision,
            spp: r.spp,
            max_depth: r.max_depth,
            offset,
            bounces,
            whitted_defects: WhittedDefects::default(),
            formulations,
        })
    }
}

/// The largest `bounces` accepted (as `max_depth`): a chain that long is already far beyond any
/// precision's reach, and the bound keeps a typo from tracing for hours.
pub const MAX_BOUNCES: u32 = 1000;

/// Checks a specular-chain length for the `aov` integrator: `0..=`[`MAX_BOUNCES`].
///
/// # Errors
/// A message saying what is wrong.
pub fn check_bounces(k: u32) -> Result<u32, String> {
    if k > MAX_BOUNCES {
        Err(format!("must be at most {MAX_BOUNCES}, got {k}"))
    } else {
        Ok(k)
    }
}

/// Checks an image dimension: 1..=[`MAX_RESOLUTION`].
///
/// # Errors
/// A message saying what is wrong.
pub fn check_resolution(v: u32) -> Result<u32, String> {
    if v == 0 {
        Err("must be at least 1".into())
    } else if v > MAX_RESOLUTION {
        Err(format!("{v} exceeds the maximum of {MAX_RESOLUTION}"))
    } else {
        Ok(v)
    }
}
