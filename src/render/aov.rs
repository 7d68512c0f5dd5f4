//! Geometric AOVs at exact pixel centres: what tier 1 of the comparisons checks — of the camera
//! ray's hit, or (`bounces = K`) of the hit reached after exactly `K` specular interactions.
//!
//! A specular chain follows one ray through mirrors and glass: at a mirror it reflects; at glass
//! it refracts, or reflects under total internal reflection (the Fresnel-reflected branch of glass
//! is not followed, so a chain is one path, not a tree). It ends at the `K`-th specular
//! interaction's hit, or earlier when a segment escapes the scene or meets a non-specular
//! (diffuse, Phong) surface. Every step — the intersection, the side test, Snell's law, the
//! total-internal-reflection decision, the normalisation and the spawned origin — is computed in
//! the render's precision `R`, so that the chain's error is the error of an `R` program and can
//! be measured against a wider one.

use crate::geometry::{reflect, refract, Ray, Refraction, Vec3};
use crate::offset::{OffsetStrategy, Spawn};
use crate::real::Real;
use crate::scene::{Material, Scene, SceneHit};

use super::bsdf::relative_eta;
use super::counters::Counters;
use super::pixel::Integrator;
use super::shadow::secondary_origin;
use crate::options::RenderOptions;

/// Snell's law as a chain step uses it: `(d, n, η) ↦` refraction, with `n` facing `d`'s side and
/// `η = η_i/η_t` ([`refract`] is the one the renderer uses; tests substitute deliberately weak
/// variants to show a check can fail).
pub type RefractFn<R> = fn(&Vec3<R>, &Vec3<R>, &R) -> Refraction<R>;

/// How a specular chain ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainEnd {
    /// The requested number of specular interactions was reached; the last hit is the answer.
    Reached,
    /// A segment left the scene.
    Escaped,
    /// A segment met a non-specular surface before the requested count.
    NonSpecular,
}

/// A hit of a chain with the ray that found it.
pub type ChainHit<R> = (Ray<R>, SceneHit<R>);

/// One traced specular chain.
#[derive(Clone, Debug)]
pub struct Chain<R> {
    /// `hits[i]` is the hit after `i` specular interactions (`hits[0]` the camera ray's), with
    /// the ray that found it (its `t` is in units of that ray's unit direction).
    pub hits: Vec<ChainHit<R>>,
    /// Why the chain stopped.
    pub end: ChainEnd,
}

impl<R: Real> Chain<R> {
    /// The hit after exactly `k` specular interactions, if the chain got there.
    #[must_use]
    pub fn hit(&self, k: usize) -> Option<&SceneHit<R>> {
        self.hits.get(k).map(|(_, h)| h)
    }
}

/// The unit direction a specular surface sends `d` (unit) on in, or `None` when the hit's
/// material is not specular. Mirror: reflection (either side). Glass: Snell refraction from the
/// side `d` arrives on (η = 1/ior entering, ior leaving, the ambient index being 1), reflection
/// under total internal reflection.
#[must_use]
pub fn specular_direction<R: Real>(
    material: &Material,
    d: &Vec3<R>,
    n: &Vec3<R>,
    refract_fn: RefractFn<R>,
) -> Option<Vec3<R>> {
    match material {
        Material::Mirror { .. } => Some(reflect(d, n).normalize()),
        Material::Glass { ior } => {
            // Entering when the ray meets the outward normal's front side; then the normal that
            // faces the ray is n itself, else −n.
            let front = n.dot(d) < R::zero();
            let nf = if front { n.clone() } else { -n };
            let eta = relative_eta::<R>(*ior, front);
            match refract_fn(d, &nf, &eta) {
                Refraction::Transmitted { dir, .. } => Some(dir),
                Refraction::TotalInternal { .. } => Some(reflect(d, &nf).normalize()),
            }
        }
        Material::Diffuse { .. } | Material::Phong { .. } | Material::BlinnPhong { .. } => None,
    }
}

/// Traces the specular chain of `ray` to `bounces` specular interactions, spawning each segment
/// with `offset`, with the renderer's Snell step.
#[must_use]
pub fn trace_chain<R: Real>(
    scene: &Scene<R>,
    ray: Ray<R>,
    bounces: u32,
    offset: OffsetStrategy,
) -> Chain<R> {
    trace_chain_with(scene, ray, bounces, offset, refract::<R>, None)
}

/// [`trace_chain`] with a given Snell step, counting rays in `counters` when given.
#[must_use]
pub fn trace_chain_with<R: Real>(
    scene: &Scene<R>,
    ray: Ray<R>,
    bounces: u32,
    offset: OffsetStrategy,
    refract_fn: RefractFn<R>,
    counters: Option<&Counters>,
) -> Chain<R> {
    let mut hits = Vec::new();
    let (end, last) = walk_chain(scene, ray, bounces, offset, refract_fn, counters, |h| {
        hits.push(h);
    });
    hits.extend(last);
    Chain { hits, end }
}

/// The loop of [`trace_chain_with`]: how the chain ended and its last hit (with the ray that
/// found it); every earlier hit is handed to `earlier`, in order, once the next one is found.
/// (The AOV integrator keeps only the last, so a pixel allocates nothing.)
fn walk_chain<R: Real>(
    scene: &Scene<R>,
    ray: Ray<R>,
    bounces: u32,
    offset: OffsetStrategy,
    refract_fn: RefractFn<R>,
    counters: Option<&Counters>,
    mut earlier: impl FnMut(ChainHit<R>),
) -> (ChainEnd, Option<ChainHit<R>>) {
    let mut sp = Spawn {
        ray,
        t_min: R::zero(),
        t_max: R::infinity(),
        skip: None,
    };
    let mut last: Option<ChainHit<R>> = None;
    // The number of hits so far (specular interactions before the current segment).
    let mut count = 0usize;
    // The primitive the current segment must not hit first (None for the camera ray).
    let mut origin: Option<crate::scene::PrimId> = None;
    loop {
        let first = scene.closest(&sp.ray, &sp.t_min, &sp.t_max, sp.skip);
        if let Some(c) = counters {
            c.secondary_first_hit(origin, first.as_ref().map(|h| h.prim));
        }
        let Some(sh) = first else {
            return (ChainEnd::Escaped, last);
        };
        let done = count == bounces as usize;
        let material = scene.material(sh.prim);
        let next = (!done)
            .then(|| specular_direction(material, &sp.ray.d, &sh.hit.n, refract_fn))
            .flatten();
        let spawn = next.map(|w| offset.spawn(&sh.hit, sh.prim, &w));
        if let Some(prev) = last.replace((sp.ray, sh)) {
            earlier(prev);
        }
        count += 1;
        if done {
            return (ChainEnd::Reached, last);
        }
        let Some(next) = spawn else {
            return (ChainEnd::NonSpecular, last);
        };
        if let Some(c) = counters {
            c.secondary();
        }
        let (_, here) = last.as_ref().expect("a hit was just recorded");
        origin = secondary_origin(scene, here, &next);
        sp = next;
    }
}

/// The AOV integrator: `mask t P.X P.Y P.Z N.X N.Y N.Z shape prim`. A miss gives `mask = 0`,
/// `shape = prim = −1` and zeros elsewhere. `t` is the distance along the last segment (unit
/// directions): from the camera for `bounces = 0`, from the spawned origin of the last segment
/// otherwise. With `bounces = K > 0`, the values of the hit after exactly `K` specular
/// interactions, and `mask = 0` (as a miss) where the chain escapes or meets a non-specular
/// surface first.
pub struct Aov {
    bounces: u32,
    offset: OffsetStrategy,
}

impl Aov {
    /// From the render options (`bounces` and the offset of the chain's segments).
    #[must_use]
    pub fn new(o: &RenderOptions) -> Self {
        Aov {
            bounces: o.bounces,
            offset: o.offset,
        }
    }
}

impl<R: Real> Integrator<R> for Aov {
    fn channels(&self) -> Vec<&'static str> {
        vec![
            "mask", "t", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "shape", "prim",
        ]
    }

    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters, out: &mut [f64]) {
        let ray = scene.camera.pixel_center_ray(x, y);
        counters.primary();
        // Only the chain's last hit is an AOV: no list of its hits is kept.
        let (end, last) = walk_chain(
            scene,
            ray,
            self.bounces,
            self.offset,
            refract::<R>,
            Some(counters),
            |_| {},
        );
        let values = match (end, last) {
            (ChainEnd::Reached, Some((_, sh))) => {
                let (shape, prim) = scene.origin_of(sh.prim);
                let h = &sh.hit;
                [
                    1.0,
                    h.t.to_f64(),
                    h.p.x.to_f64(),
                    h.p.y.to_f64(),
                    h.p.z.to_f64(),
                    h.n.x.to_f64(),
                    h.n.y.to_f64(),
                    h.n.z.to_f64(),
                    f64::from(shape),
                    f64::from(prim),
                ]
            }
            _ => [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0],
        };
        out.copy_from_slice(&values);
    }
}

/// How one chain compares with a reference chain (usually the same chain in a much wider
/// precision) after `k` specular interactions.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainDiff<W> {
    /// Neither chain reached `k` interactions.
    NeitherReached,
    /// Both reached `k` through the same primitives: the relative distance
    /// `|p − p_ref| / |p_ref|` of the `k`-th hit points and the relative difference of their `t`,
    /// both computed in the reference's type `W` (no rounding to `f64` on the way).
    Same {
        /// Relative hit-point error.
        p: W,
        /// Relative error of `t` along the last segment.
        t: W,
    },
    /// One reached `k` and the other did not, or they went through different primitives.
    Topology,
}

/// Compares the `k`-th hit of `chain` (in `R`) with that of `reference` (in a type `W` at least as
/// wide: `R`'s values convert to `W` exactly).
#[must_use]
pub fn compare_chains<R: Real, W: Real>(
    chain: &Chain<R>,
    reference: &Chain<W>,
    k: usize,
) -> ChainDiff<W> {
    match (chain.hit(k), reference.hit(k)) {
        (None, None) => ChainDiff::NeitherReached,
        (Some(_), None) | (None, Some(_)) => ChainDiff::Topology,
        (Some(a), Some(b)) => {
            let same_path = chain.hits[..=k]
                .iter()
                .zip(&reference.hits[..=k])
                .all(|((_, x), (_, y))| x.prim == y.prim);
            if !same_path {
                return ChainDiff::Topology;
            }
            let pa: Vec3<W> = a.hit.p.cast();
            // Exact conversion through the rational (t is finite for a hit).
            let ta = a
                .hit
                .t
                .to_rational()
                .map_or_else(|| W::lit(a.hit.t.to_f64()), |q| W::from_rational(&q));
            let p = (&pa - &b.hit.p).length() / b.hit.p.length();
            let t = (ta - &b.hit.t).abs() / &b.hit.t;
            ChainDiff::Same { p, t }
        }
    }
}
