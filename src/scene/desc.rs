//! The TOML scene format (design.md §5), as plain `f64` data: what the file says, before any
//! precision is chosen. Unknown fields are errors (`deny_unknown_fields` everywhere).

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// An RGB triple; a single number `x` means `[x, x, x]`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(from = "ColorRepr")]
pub struct Color(pub [f64; 3]);

#[derive(Deserialize)]
#[serde(untagged)]
enum ColorRepr {
    Gray(f64),
    Rgb([f64; 3]),
}

impl From<ColorRepr> for Color {
    fn from(c: ColorRepr) -> Self {
        match c {
            ColorRepr::Gray(x) => Color([x; 3]),
            ColorRepr::Rgb(c) => Color(c),
        }
    }
}

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// The pinhole camera.
    pub camera: Spanned<CameraDesc>,
    /// Named materials.
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDesc>>,
    /// Shapes, in order (their index is the `shape` AOV and what area lights refer to).
    #[serde(default)]
    pub shapes: Vec<Spanned<ShapeDesc>>,
    /// Lights.
    #[serde(default)]
    pub lights: Vec<Spanned<LightDesc>>,
    /// Constant ambient light for `whitted` renders (the seed's ambient term); none by default.
    #[serde(default)]
    pub ambient: Option<Color>,
    /// Render defaults that the command line overrides.
    #[serde(default)]
    pub render: Option<Spanned<RenderDesc>>,
}

/// `[camera]`: the seed's pinhole (slide 41).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position.
    pub origin: [f64; 3],
    /// Point looked at.
    pub target: [f64; 3],
    /// Up vector (need not be orthogonal to the view direction).
    pub up: [f64; 3],
    /// Field of view in degrees across the image width.
    pub fov: f64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// A `[materials.NAME]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum MaterialDesc {
    /// Lambertian: BRDF = albedo/π.
    Diffuse {
        /// Reflectance.
        albedo: Color,
    },
    /// Perfect mirror (Mitsuba `conductor` with `material = "none"`).
    Mirror {
        /// Specular reflectance.
        reflectance: Color,
    },
    /// Smooth dielectric (Mitsuba `dielectric`, exterior IOR 1).
    Glass {
        /// Interior index of refraction.
        ior: f64,
    },
    /// Diffuse plus a normalised Phong lobe (Whitted only).
    Phong {
        /// Diffuse reflectance.
        albedo: Color,
        /// Specular reflectance.
        specular: Color,
        /// Phong exponent.
        exponent: f64,
    },
    /// Diffuse plus a normalised Blinn–Phong lobe (Whitted only).
    #[serde(rename = "blinn_phong")]
    BlinnPhong {
        /// Diffuse reflectance.
        albedo: Color,
        /// Specular reflectance.
        specular: Color,
        /// Blinn–Phong exponent.
        exponent: f64,
    },
}

/// Axis-aligned bounds `{ min = [..], max = [..] }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsDesc {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// A `[[shapes]]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeDesc {
    /// Sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
        /// Material name.
        material: String,
    },
    /// Infinite plane.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Normal (any length > 0).
        normal: [f64; 3],
        /// Material name.
        material: String,
    },
    /// Disc.
    Disc {
        /// Centre.
        center: [f64; 3],
        /// Normal.
        normal: [f64; 3],
        /// Radius.
        radius: f64,
        /// Material name.
        material: String,
    },
    /// One triangle.
    Triangle {
        /// `[[x,y,z], [x,y,z], [x,y,z]]`.
        vertices: [[f64; 3]; 3],
        /// Material name.
        material: String,
    },
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
        /// Material name.
        material: String,
    },
    /// Quadric `Ax²+By²+Cz²+Dxy+Exz+Fyz+Gx+Hy+Iz+J = 0` clipped to `bounds`.
    Quadric {
        /// `[A, B, C, D, E, F, G, H, I, J]`, about `origin`.
        coefficients: [f64; 10],
        /// The local origin the coefficients are written about: the surface is
        /// `Q(x − origin) = 0` (default `[0, 0, 0]`, world-space coefficients).
        #[serde(default)]
        origin: Option<[f64; 3]>,
        /// Clipping box.
        bounds: BoundsDesc,
        /// Material name.
        material: String,
    },
    /// A triangle mesh from an OBJ file.
    Mesh {
        /// Path, relative to the scene file's folder.
        file: String,
        /// Uniform scale applied first (default 1).
        #[serde(default)]
        scale: Option<f64>,
        /// Translation applied after scaling (default 0).
        #[serde(default)]
        translate: Option<[f64; 3]>,
        /// Material name.
        material: String,
    },
}

impl ShapeDesc {
    /// The `type` name as written in the file.
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match self {
            ShapeDesc::Sphere { .. } => "sphere",
            ShapeDesc::Plane { .. } => "plane",
            ShapeDesc::Disc { .. } => "disc",
            ShapeDesc::Triangle { .. } => "triangle",
            ShapeDesc::Box { .. } => "box",
            ShapeDesc::Quadric { .. } => "quadric",
            ShapeDesc::Mesh { .. } => "mesh",
        }
    }

    /// The material name.
    #[must_use]
    pub fn material(&self) -> &str {
        match self {
            ShapeDesc::Sphere { material, .. }
            | ShapeDesc::Plane { material, .. }
            | ShapeDesc::Disc { material, .. }
            | ShapeDesc::Triangle { material, .. }
            | ShapeDesc::Box { material, .. }
            | ShapeDesc::Quadric { material, .. }
            | ShapeDesc::Mesh { material, .. } => material,
        }
    }
}

/// A `[[lights]]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightDesc {
    /// Point light (Mitsuba `point`): radiant intensity in W/sr.
    Point {
        /// Position.
        position: [f64; 3],
        /// Intensity.
        intensity: Color,
    },
    /// Directional light (Mitsuba `directional`): irradiance on a surface facing it.
    Directional {
        /// Direction the light travels.
        direction: [f64; 3],
        /// Irradiance.
        irradiance: Color,
    },
    /// Area light on a shape (Mitsuba `area` emitter): emits `radiance` from the side its normal
    /// points to.
    Area {
        /// Index into `shapes`.
        shape: usize,
        /// Emitted radiance.
        radiance: Color,
        /// Shadow rays per shading point in `whitted` renders (default 16).
        #[serde(default)]
        samples: Option<u32>,
    },
}

/// `[render]`: defaults the command line overrides.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    /// `whitted`, `aov`, `direct` or `path`.
    #[serde(default)]
    pub integrator: Option<String>,
    /// `f32`, `f64` or `mp:BITS`.
    #[serde(default)]
    pub precision: Option<String>,
    /// Samples per pixel.
    #[serde(default)]
    pub spp: Option<u32>,
    /// Maximum path depth.
    #[serde(default)]
    pub max_depth: Option<u32>,
    /// Offset strategy name.
    #[serde(default)]
    pub offset: Option<String>,
    /// `aov`: specular interactions before the reported hit. Any TOML value, so that a wrong
    /// type or a negative number is reported by the loader naming the field (serde's own message
    /// would not name it).
    #[serde(default)]
    pub bounces: Option<toml::Value>,
    /// Intersection formulations, by name (`plane/point-normal`, `quadric/clipped`, …; at most
    /// one per primitive kind).
    #[serde(default)]
    pub formulations: Option<Vec<String>>,
}
