//! Scenes: the TOML format ([`desc`]), validation and loading ([`load_scene`]), OBJ meshes
//! ([`obj`]), the pinhole camera ([`camera`]), and the scene in a precision `R` with its BVH, its
//! materials and its lights ([`Scene`], [`Light`]).

mod accel;
pub mod camera;
pub mod desc;
mod light;
mod load;
pub mod obj;
mod runtime;

use std::path::PathBuf;

pub use camera::Camera;
pub use light::{AreaLight, Emitter, Light};
pub use load::{
    check_bounces, check_resolution, load_scene, parse_scene, MAX_BOUNCES, MAX_COORDINATE,
    MAX_RESOLUTION,
};
pub use runtime::{IntersectConfig, Prim, PrimId, Scene, SceneHit};

use crate::offset::OffsetStrategy;
use crate::options::IntegratorKind;
pub use crate::options::WhittedDefects;
use crate::real::Precision;

/// A material, validated.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// Lambertian, BRDF = albedo/π.
    Diffuse {
        /// Reflectance in [0, 1].
        albedo: [f64; 3],
    },
    /// Perfect mirror.
    Mirror {
        /// Specular reflectance.
        reflectance: [f64; 3],
    },
    /// Smooth dielectric with exterior IOR 1.
    Glass {
        /// Interior IOR.
        ior: f64,
    },
    /// Diffuse plus normalised Phong (Whitted only): lobe `specular·(n+2)/(2π)·cosⁿα`, α between
    /// the mirror direction of the light direction and the view direction.
    Phong {
        /// Diffuse reflectance.
        albedo: [f64; 3],
        /// Specular reflectance.
        specular: [f64; 3],
        /// Exponent.
        exponent: f64,
    },
    /// Diffuse plus normalised Blinn–Phong (Whitted only): lobe
    /// `specular·(n+2)(n+4)/(8π(2^(−n/2)+n))·(n̂·ĥ)ⁿ`, ĥ the half vector; normalised like Phong
    /// (the lobe's cosine-weighted integral is 1 when the view is along the normal).
    BlinnPhong {
        /// Diffuse reflectance.
        albedo: [f64; 3],
        /// Specular reflectance.
        specular: [f64; 3],
        /// Exponent.
        exponent: f64,
    },
}

/// The geometry of one scene shape, in `f64`, validated.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// Sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Infinite plane.
    Plane {
        /// Point on it.
        point: [f64; 3],
        /// Normal (non-zero).
        normal: [f64; 3],
    },
    /// Disc.
    Disc {
        /// Centre.
        center: [f64; 3],
        /// Normal.
        normal: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Triangles (a `triangle` shape has one, a `mesh` many), after scale and translate.
    Triangles(Vec<[[f64; 3]; 3]>),
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
    },
    /// Clipped quadric.
    Quadric {
        /// `[A..J]`, about `origin`.
        coefficients: [f64; 10],
        /// The local origin the coefficients are written about (`[0, 0, 0]` when not given).
        origin: [f64; 3],
        /// Clip box lower corner.
        min: [f64; 3],
        /// Clip box upper corner.
        max: [f64; 3],
    },
}

/// One `[[shapes]]` entry, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeSpec {
    /// The `type` as written.
    pub type_name: &'static str,
    /// Index into [`LoadedScene::materials`].
    pub material: usize,
    /// Geometry.
    pub geometry: Geometry,
}

/// A light, validated.
#[derive(Clone, Debug, PartialEq)]
pub enum LightSpec {
    /// Point light, intensity in W/sr.
    Point {
        /// Position.
        position: [f64; 3],
        /// Intensity.
        intensity: [f64; 3],
    },
    /// Directional light.
    Directional {
        /// Unit direction of travel.
        direction: [f64; 3],
        /// Irradiance.
        irradiance: [f64; 3],
    },
    /// Area light on shape `shape`.
    Area {
        /// Index into the shapes.
        shape: usize,
        /// Radiance.
        radiance: [f64; 3],
        /// Whitted shadow rays per shading point.
        samples: u32,
    },
}

/// The camera as the file gives it, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    /// Eye.
    pub origin: [f64; 3],
    /// Look-at point.
    pub target: [f64; 3],
    /// Up.
    pub up: [f64; 3],
    /// Horizontal field of view, degrees, in (0, 180).
    pub fov: f64,
    /// Width in pixels, 1..=16384.
    pub width: u32,
    /// Height in pixels, 1..=16384.
    pub height: u32,
}

/// `[render]` defaults, validated.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderDefaults {
    /// Integrator.
    pub integrator: Option<IntegratorKind>,
    /// Precision.
    pub precision: Option<Precision>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Maximum depth.
    pub max_depth: Option<u32>,
    /// Offset strategy.
    pub offset: Option<OffsetStrategy>,
    /// Specular interactions before the hit the `aov` integrator reports.
    pub bounces: Option<u32>,
    /// Deliberate defects of the Whitted integrator (tests only; never read from a file).
    #[doc(hidden)]
    pub whitted_defects: WhittedDefects,
    /// Intersection formulations chosen by the scene (at most one per primitive kind), e.g.
    /// `plane/hesse`; kinds not listed keep the default.
    pub formulations: Vec<crate::shapes::Formulation>,
}

impl RenderDefaults {
    /// The scene's settings as one layer of [`crate::options::RenderOptions::resolve`].
    #[must_use]
    pub fn settings(&self) -> crate::options::RenderSettings {
        crate::options::RenderSettings {
            integrator: self.integrator,
            spp: self.spp,
            max_depth: self.max_depth.map(i64::from),
            offset: self.offset,
            seed: None,
            bounces: self.bounces,
        }
    }
}

/// A scene file, parsed and validated, independent of precision.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedScene {
    /// The file it came from.
    pub file: PathBuf,
    /// Camera.
    pub camera: CameraSpec,
    /// Materials, with their names.
    pub materials: Vec<(String, Material)>,
    /// Shapes in file order.
    pub shapes: Vec<ShapeSpec>,
    /// Lights.
    pub lights: Vec<LightSpec>,
    /// Ambient light for Whitted renders.
    pub ambient: Option<[f64; 3]>,
    /// Render defaults.
    pub render: RenderDefaults,
    /// Non-fatal problems (degenerate triangles skipped, …), each naming the file and shape.
    pub warnings: Vec<String>,
}

/// Everything that can be wrong with a scene file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Read {
        /// The scene file.
        file: PathBuf,
        /// The OS error.
        message: String,
    },
    /// TOML syntax, a missing or unknown field, a wrong type.
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// The scene file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The parser's message.
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{file}:{line}: {field}: {message}")]
    Invalid {
        /// The scene file.
        file: PathBuf,
        /// 1-based line of the table holding the field.
        line: usize,
        /// Dotted path of the field, e.g. `shapes[2].radius`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh's OBJ file is missing or invalid.
    #[error("{file}:{line}: {field}: {source}")]
    Obj {
        /// The scene file.
        file: PathBuf,
        /// Line of the mesh table.
        line: usize,
        /// e.g. `shapes[3].file`.
        field: String,
        /// The OBJ error (names the OBJ file and line).
        source: obj::ObjError,
    },
}
