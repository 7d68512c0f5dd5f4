//! The scene's lights in precision `R`: positions, directions and emitter geometry rounded to `R`
//! once, when the scene is built, and the emitters' areas computed once (in `f64`, radiometry).
//!
//! Only data lives here; evaluating a delta light and sampling an emitter are the integrators'
//! shared steps in `render::lights`.

use glam::DVec3;

use crate::geometry::Vec3;
use crate::real::Real;

use super::{Geometry, LightSpec, LoadedScene};

/// A light of the scene, in precision `R`.
#[derive(Clone, Debug)]
pub enum Light<R> {
    /// Point light.
    Point {
        /// Position, rounded to `R`.
        position: Vec3<R>,
        /// Intensity in W/sr.
        intensity: DVec3,
    },
    /// Directional light.
    Directional {
        /// Unit direction towards the light (against its direction of travel), normalised in `R`.
        to_light: Vec3<R>,
        /// Irradiance.
        irradiance: DVec3,
    },
    /// Area light on a shape.
    Area(AreaLight<R>),
}

/// An area light: the emitting shape, its radiance and its sampling geometry.
#[derive(Clone, Debug)]
pub struct AreaLight<R> {
    /// Index of the `[[shapes]]` entry that emits.
    pub shape: usize,
    /// Radiance.
    pub radiance: DVec3,
    /// Whitted shadow rays per shading point.
    pub samples: u32,
    /// The emitter's geometry in `R`, with its area.
    pub emitter: Emitter<R>,
}

/// The geometry of an emitter in `R`, rounded from the file's `f64` values exactly as
/// [`super::Scene::build`] rounds the primitive, so points sampled on it lie on what the render
/// intersects (to `R`'s rounding).
#[derive(Clone, Debug)]
pub enum Emitter<R> {
    /// Sphere.
    Sphere {
        /// Centre in `R`.
        center: Vec3<R>,
        /// Radius in `R`.
        radius: R,
        /// Total area `4πr²` (`f64`, from the file's radius).
        area: f64,
    },
    /// Disc.
    Disc {
        /// Centre in `R`.
        center: Vec3<R>,
        /// Unit normal, normalised in `R` (the emitting side).
        normal: Vec3<R>,
        /// Radius in `R`.
        radius: R,
        /// Total area `πr²` (`f64`, from the file's radius).
        area: f64,
    },
    /// Triangles (a triangle or a mesh).
    Triangles {
        /// Vertices in `R`.
        vertices: Vec<[Vec3<R>; 3]>,
        /// Each triangle's unit normal, `(v1 − v0) × (v2 − v0)` normalised in `R`: what every
        /// sample on it reports, made once here.
        normals: Vec<Vec3<R>>,
        /// Each triangle's area (`f64`, from the file's vertices): the pick weights.
        areas: Vec<f64>,
        /// Their sum, in order.
        area: f64,
    },
}

impl<R: Real> Emitter<R> {
    /// The emitter of a validated shape (spheres, discs and triangles; `None` otherwise).
    #[must_use]
    pub fn new(g: &Geometry) -> Option<Self> {
        let pi = std::f64::consts::PI;
        Some(match g {
            Geometry::Sphere { center, radius } => Emitter::Sphere {
                center: Vec3::from_f64(*center),
                radius: R::lit(*radius),
                // The area as f64 radiometry; written as 4·π·r·r (the order kept from the
                // integrators' former per-call formula, so densities round the same).
                area: 4.0 * pi * radius * radius,
            },
            Geometry::Disc {
                center,
                normal,
                radius,
            } => Emitter::Disc {
                center: Vec3::from_f64(*center),
                normal: Vec3::<R>::from_f64(*normal).normalize(),
                radius: R::lit(*radius),
                area: pi * radius * radius,
            },
            Geometry::Triangles(tris) => {
                // Each triangle's area from the f64 cross product, summed in file order.
                let areas: Vec<f64> = tris
                    .iter()
                    .map(|t| {
                        let [a, b, c] = t.map(DVec3::from_array);
                        (b - a).cross(c - a).length() * 0.5
                    })
                    .collect();
                let area = areas.iter().sum();
                let vertices: Vec<[Vec3<R>; 3]> =
                    tris.iter().map(|t| t.map(Vec3::from_f64)).collect();
                let normals = vertices
                    .iter()
                    .map(|[a, b, c]| (b - a).cross(&(c - a)).normalize())
                    .collect();
                Emitter::Triangles {
                    vertices,
                    normals,
                    areas,
                    area,
                }
            }
            Geometry::Plane { .. } | Geometry::Box { .. } | Geometry::Quadric { .. } => {
                return None
            }
        })
    }

    /// Total area (`f64`).
    #[must_use]
    pub fn area(&self) -> f64 {
        match self {
            Emitter::Sphere { area, .. }
            | Emitter::Disc { area, .. }
            | Emitter::Triangles { area, .. } => *area,
        }
    }
}

/// The lights of a validated scene in `R`, in file order.
///
/// # Panics
/// When an area light's shape cannot emit (prevented by validation).
#[must_use]
pub(super) fn build_lights<R: Real>(spec: &LoadedScene) -> Vec<Light<R>> {
    spec.lights
        .iter()
        .map(|l| match l {
            LightSpec::Point {
                position,
                intensity,
            } => Light::Point {
                position: Vec3::from_f64(*position),
                intensity: DVec3::from_array(*intensity),
            },
            LightSpec::Directional {
                direction,
                irradiance,
            } => Light::Directional {
                to_light: (-Vec3::<R>::from_f64(*direction)).normalize(),
                irradiance: DVec3::from_array(*irradiance),
            },
            LightSpec::Area {
                shape,
                radiance,
                samples,
            } => Light::Area(AreaLight {
                shape: *shape,
                radiance: DVec3::from_array(*radiance),
                samples: *samples,
                emitter: Emitter::new(&spec.shapes[*shape].geometry)
                    .expect("validated: area lights are on spheres, discs or triangles"),
            }),
        })
        .collect()
}
