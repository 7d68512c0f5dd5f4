//! The scene's items — materials, shapes (OBJ meshes included) and lights — validated field by
//! field, each error naming the file, the line of the table and the field.

use std::path::Path;

use super::{At, Validator};
use crate::scene::desc::{LightDesc, MaterialDesc, ShapeDesc};
use crate::scene::obj::load_obj;
use crate::scene::{Geometry, LightSpec, Material, SceneError, ShapeSpec};

impl Validator<'_> {
    pub(super) fn material(&self, at: &At<'_>, m: &MaterialDesc) -> Result<Material, SceneError> {
        Ok(match m {
            MaterialDesc::Diffuse { albedo } => Material::Diffuse {
                albedo: self.color(at, "albedo", *albedo, Some(1.0))?,
            },
            MaterialDesc::Mirror { reflectance } => Material::Mirror {
                reflectance: self.color(at, "reflectance", *reflectance, Some(1.0))?,
            },
            MaterialDesc::Glass { ior } => {
                let ior = self.positive(at, "ior", *ior)?;
                if ior > 10.0 {
                    return Err(self.err(at, "ior", format!("must be at most 10, got {ior}")));
                }
                Material::Glass { ior }
            }
            MaterialDesc::Phong {
                albedo,
                specular,
                exponent,
            }
            | MaterialDesc::BlinnPhong {
                albedo,
                specular,
                exponent,
            } => {
                let albedo = self.color(at, "albedo", *albedo, Some(1.0))?;
                let specular = self.color(at, "specular", *specular, Some(1.0))?;
                let exponent = self.finite(at, "exponent", *exponent)?;
                if exponent < 0.0 {
                    return Err(self.err(at, "exponent", "must be non-negative"));
                }
                if matches!(m, MaterialDesc::Phong { .. }) {
                    Material::Phong {
                        albedo,
                        specular,
                        exponent,
                    }
                } else {
                    Material::BlinnPhong {
                        albedo,
                        specular,
                        exponent,
                    }
                }
            }
        })
    }

    pub(super) fn shape(
        &self,
        at: &At<'_>,
        s: &ShapeDesc,
        materials: &[(String, Material)],
        warnings: &mut Vec<String>,
    ) -> Result<ShapeSpec, SceneError> {
        let name = s.material();
        let material = materials
            .iter()
            .position(|(n, _)| n == name)
            .ok_or_else(|| {
                let known: Vec<&str> = materials.iter().map(|(n, _)| n.as_str()).collect();
                self.err(
                    at,
                    "material",
                    format!("unknown material `{name}` (defined: {})", known.join(", ")),
                )
            })?;
        let geometry = match s {
            ShapeDesc::Sphere { center, radius, .. } => Geometry::Sphere {
                center: self.vec3(at, "center", *center)?,
                radius: self.positive(at, "radius", *radius)?,
            },
            ShapeDesc::Plane { point, normal, .. } => Geometry::Plane {
                point: self.vec3(at, "point", *point)?,
                normal: self.nonzero(at, "normal", *normal)?,
            },
            ShapeDesc::Disc {
                center,
                normal,
                radius,
                ..
            } => Geometry::Disc {
                center: self.vec3(at, "center", *center)?,
                normal: self.nonzero(at, "normal", *normal)?,
                radius: self.positive(at, "radius", *radius)?,
            },
            ShapeDesc::Triangle { vertices, .. } => {
                for v in vertices {
                    self.vec3(at, "vertices", *v)?;
                }
                let tris = keep_nondegenerate(
                    vec![*vertices],
                    &format!("{}: {}", self.file.display(), at.path),
                    warnings,
                );
                Geometry::Triangles(tris)
            }
            ShapeDesc::Box { min, max, .. } => {
                let (min, max) = (self.vec3(at, "min", *min)?, self.vec3(at, "max", *max)?);
                if let Some(axis) = (0..3).find(|&i| min[i] > max[i]) {
                    return Err(self.err(at, "min", format!("exceeds max on axis {axis}")));
                }
                Geometry::Box { min, max }
            }
            ShapeDesc::Quadric {
                coefficients,
                origin,
                bounds,
                ..
            } => {
                for c in coefficients {
                    self.finite(at, "coefficients", *c)?;
                }
                if coefficients[..9].iter().all(|c| *c == 0.0) {
                    return Err(self.err(at, "coefficients", "A..I are all zero: no surface"));
                }
                let min = self.vec3(at, "bounds.min", bounds.min)?;
                let max = self.vec3(at, "bounds.max", bounds.max)?;
                if let Some(axis) = (0..3).find(|&i| min[i] > max[i]) {
                    return Err(self.err(at, "bounds.min", format!("exceeds max on axis {axis}")));
                }
                let origin = self.vec3(at, "origin", origin.unwrap_or([0.0; 3]))?;
                Geometry::Quadric {
                    coefficients: *coefficients,
                    origin,
                    min,
                    max,
                }
            }
            ShapeDesc::Mesh {
                file,
                scale,
                translate,
                ..
            } => {
                let scale = match scale {
                    Some(s) => self.positive(at, "scale", *s)?,
                    None => 1.0,
                };
                let translate = match translate {
                    Some(t) => self.vec3(at, "translate", *t)?,
                    None => [0.0; 3],
                };
                let base = self.file.parent().unwrap_or(Path::new("."));
                let obj_path = base.join(file);
                let mesh = load_obj(&obj_path).map_err(|e| SceneError::Obj {
                    file: self.file.to_path_buf(),
                    line: at.line,
                    field: format!("{}.file", at.path),
                    source: e,
                })?;
                let mut tris = Vec::with_capacity(mesh.triangles.len());
                for t in mesh.triangles {
                    let moved = t.map(|v| {
                        [
                            v[0] * scale + translate[0],
                            v[1] * scale + translate[1],
                            v[2] * scale + translate[2],
                        ]
                    });
                    for v in moved {
                        self.vec3(at, "file (vertex after scale/translate)", v)?;
                    }
                    tris.push(moved);
                }
                let what = format!(
                    "{}: {} ({})",
                    self.file.display(),
                    at.path,
                    obj_path.display()
                );
                Geometry::Triangles(keep_nondegenerate(tris, &what, warnings))
            }
        };
        Ok(ShapeSpec {
            type_name: s.type_name(),
            material,
            geometry,
        })
    }

    pub(super) fn light(
        &self,
        at: &At<'_>,
        l: &LightDesc,
        shapes: &[ShapeSpec],
    ) -> Result<LightSpec, SceneError> {
        Ok(match l {
            LightDesc::Point {
                position,
                intensity,
            } => LightSpec::Point {
                position: self.vec3(at, "position", *position)?,
                intensity: self.color(at, "intensity", *intensity, None)?,
            },
            LightDesc::Directional {
                direction,
                irradiance,
            } => {
                let d = self.nonzero(at, "direction", *direction)?;
                let l = d.iter().map(|x| x * x).sum::<f64>().sqrt();
                LightSpec::Directional {
                    direction: [d[0] / l, d[1] / l, d[2] / l],
                    irradiance: self.color(at, "irradiance", *irradiance, None)?,
                }
            }
            LightDesc::Area {
                shape,
                radiance,
                samples,
            } => {
                let Some(s) = shapes.get(*shape) else {
                    return Err(self.err(
                        at,
                        "shape",
                        format!("index {shape} out of range ({} shapes)", shapes.len()),
                    ));
                };
                match &s.geometry {
                    Geometry::Sphere { .. } | Geometry::Disc { .. } | Geometry::Triangles(_) => {}
                    _ => {
                        return Err(self.err(
                            at,
                            "shape",
                            format!(
                                "a {} cannot be an area light (sphere, disc, triangle or mesh)",
                                s.type_name
                            ),
                        ))
                    }
                }
                if let Geometry::Triangles(t) = &s.geometry {
                    if t.is_empty() {
                        return Err(self.err(
                            at,
                            "shape",
                            "the emitter has no non-degenerate triangles",
                        ));
                    }
                }
                let samples = samples.unwrap_or(16);
                if samples == 0 || samples > 1 << 20 {
                    return Err(self.err(
                        at,
                        "samples",
                        format!("must be in 1..=1048576, got {samples}"),
                    ));
                }
                LightSpec::Area {
                    shape: *shape,
                    radiance: self.color(at, "radiance", *radiance, None)?,
                    samples,
                }
            }
        })
    }
}

/// Drops triangles of zero area (in `f64`), with one warning saying how many.
pub(super) fn keep_nondegenerate(
    tris: Vec<[[f64; 3]; 3]>,
    what: &str,
    warnings: &mut Vec<String>,
) -> Vec<[[f64; 3]; 3]> {
    let before = tris.len();
    let kept: Vec<_> = tris
        .into_iter()
        .filter(|[a, b, c]| {
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            n.iter().any(|x| *x != 0.0)
        })
        .collect();
    if kept.len() < before {
        warnings.push(format!(
            "{what}: skipped {} degenerate triangle(s) of {before}",
            before - kept.len()
        ));
    }
    kept
}
