//! The BVH of a software precision is built in a hardware float over boxes rounded outward and
//! traversed with the precision's rays rounded to that float ([`RoundedRay`]). These tests check
//! that this never drops a candidate: every box the exact ray (in the precision) meets is
//! visited, any-hit finds an occluder whenever there is one, and closest-hit equals brute force,
//! on rays aimed exactly at corners, edges and faces of boxes whose corners and whose rays carry
//! bits beyond the float, near the origin and far from it. A deliberately naive variant (the ray
//! rounded and traversed as if exact) must be caught dropping boxes.
//!
//! Each test runs once per software precision with the float its scene uses
//! ([`Real::BVH_SCALAR`]): `Mp<24>` in `f32`, `Mp<53>`, `Mp<64>`, `Mp<113>`, `Mp<256>` and
//! double-double in `f64`.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use raycheck::accel::{rounded_outward, BuildOptions, Bvh, BvhFloat, RoundedRay};
use raycheck::real::{BvhScalar, DoubleDouble, Mp};
use raycheck::shapes::Aabb;
use raycheck::testkit::queries::{random_in_ball, random_unit};
use raycheck::{Ray, Real, Vec3};
use rug::Rational;

macro_rules! per_precision {
    ($($name:ident: $r:ty => $t:ty),* $(,)?) => {
        $(mod $name {
            use super::*;
            #[test]
            fn rounded_traversal_visits_every_met_box() {
                super::rounded_traversal_visits_every_met_box::<$r, $t>();
            }
            #[test]
            fn naive_rounding_is_caught_dropping_boxes() {
                super::naive_rounding_is_caught_dropping_boxes::<$r, $t>();
            }
            #[test]
            fn rays_beyond_the_float_visit_everything() {
                super::rays_beyond_the_float_visit_everything::<$r, $t>();
            }
        })*
    };
}

per_precision!(
    mp24: Mp<24> => f32,
    mp53: Mp<53> => f64,
    mp64: Mp<64> => f64,
    mp113: Mp<113> => f64,
    mp256: Mp<256> => f64,
    dd: DoubleDouble => f64,
);

/// Rays per test (each against [`BOXES`] boxes, decided exactly in rationals).
const RAYS: usize = 1500;
const BOXES: usize = 48;

/// `x` with bits below the `f64` grid: `x·(1 + s·2^-k)` for a random `k` in 54..90 and sign
/// `s` (rounded to `R`, so a narrow `R` keeps what it can).
fn fine<R: Real>(x: f64, rng: &mut SmallRng) -> R {
    let k = rng.random_range(54..90);
    let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    R::lit(x) + R::lit(x) * R::lit(s * 2f64.powi(-k))
}

fn fine3<R: Real>(v: [f64; 3], rng: &mut SmallRng) -> Vec3<R> {
    Vec3::new(fine(v[0], rng), fine(v[1], rng), fine(v[2], rng))
}

fn q<R: Real>(x: &R) -> Rational {
    x.to_rational().expect("finite")
}

/// The exact entry distance of `ray` into the closed box `b` over `t ≥ 0`, `None` when the
/// exact ray misses it (rational arithmetic: the ground truth the traversal must cover).
fn exact_entry<R: Real>(b: &Aabb<R>, ray: &Ray<R>) -> Option<Rational> {
    let mut t_near = Rational::from(0);
    let mut t_far: Option<Rational> = None;
    for a in 0..3 {
        let (o, d) = (q(&ray.o[a]), q(&ray.d[a]));
        let (lo, hi) = (q(&b.min[a]), q(&b.max[a]));
        if d == 0 {
            if o < lo || o > hi {
                return None;
            }
            continue;
        }
        let (mut t0, mut t1) = ((lo - &o) / &d, (hi - &o) / &d);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > t_near {
            t_near = t0;
        }
        if t_far.as_ref().is_none_or(|f| t1 < *f) {
            t_far = Some(t1);
        }
    }
    match t_far {
        Some(f) if t_near > f => None,
        _ => Some(t_near),
    }
}

/// A random set of boxes with corners off the `f64` grid around `centre`, and rays from off-grid
/// origins aimed exactly at a box's corner, an edge point or a face point (then nudged by a few
/// units of `R`'s last place, half of them inwards).
struct Case<R> {
    boxes: Vec<Aabb<R>>,
    rays: Vec<Ray<R>>,
}

fn case<R: Real>(rng: &mut SmallRng) -> Case<R> {
    // The scale of the world (log-uniform, far from the origin included) and of the boxes.
    let far = 10f64.powf(rng.random_range(-2.0..6.0));
    let size = far * 10f64.powf(rng.random_range(-7.0..-1.0));
    let centre = random_in_ball(rng).map(|c| c * far);
    let boxes: Vec<Aabb<R>> = (0..BOXES)
        .map(|_| {
            let p = random_in_ball(rng);
            let lo: [f64; 3] = std::array::from_fn(|a| centre[a] + p[a] * size * 4.0);
            let ext: [f64; 3] = std::array::from_fn(|_| {
                // Some flat boxes (a zero extent), as axis-aligned triangles have.
                if rng.random_bool(0.1) {
                    0.0
                } else {
                    size * rng.random_range(0.01..1.0)
                }
            });
            let min = fine3::<R>(lo, rng);
            let max = Vec3::new(
                min.x.clone() + R::lit(ext[0]),
                min.y.clone() + R::lit(ext[1]),
                min.z.clone() + R::lit(ext[2]),
            );
            Aabb { min, max }
        })
        .collect();
    let rays = (0..RAYS / 8)
        .map(|_| {
            let b = &boxes[rng.random_range(0..boxes.len())];
            // A corner, an edge point or a face point of the box, exactly in R.
            let pick = |a: usize, rng: &mut SmallRng| match rng.random_range(0..3) {
                0 => b.min[a].clone(),
                1 => b.max[a].clone(),
                _ => {
                    let f = R::lit(rng.random_range(0.0..1.0));
                    b.min[a].clone() + (b.max[a].clone() - &b.min[a]) * f
                }
            };
            let target = Vec3::new(pick(0, rng), pick(1, rng), pick(2, rng));
            // From anywhere near, or from far away along a near-axis direction (grazing).
            let dist = size * 10f64.powf(rng.random_range(0.0..4.0));
            let mut dir = random_unit(rng);
            if rng.random_bool(0.3) {
                let a = rng.random_range(0..3);
                for (i, c) in dir.iter_mut().enumerate() {
                    if i != a {
                        *c *= 10f64.powf(rng.random_range(-9.0..-3.0));
                    }
                }
            }
            let o_f: [f64; 3] = std::array::from_fn(|a| target[a].to_f64() - dir[a] * dist);
            let o = fine3::<R>(o_f, rng);
            // (A zero component stays zero: stepping it would give MPFR's least positive
            // value, 2^-(2^30), whose rationals take minutes.)
            let nudge = rng.random_range(-3..=3);
            let dx = target.x.clone() - &o.x;
            let d = Vec3::new(
                if dx == R::zero() {
                    dx
                } else {
                    dx.step_ulps(nudge)
                },
                target.y.clone() - &o.y,
                target.z.clone() - &o.z,
            );
            Ray::new(o, d)
        })
        .collect();
    Case { boxes, rays }
}

/// Boxes the exact ray meets that the rounded traversal did not visit, and the number of boxes
/// met, over `cases` random cases; `naive` traverses the rounded ray as if it were exact.
fn dropped<R: Real, T: BvhFloat>(seed: u64, cases: usize, naive: bool) -> (usize, usize) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let (mut missed, mut met) = (0, 0);
    for _ in 0..cases {
        let c = case::<R>(&mut rng);
        let boxes: Vec<Aabb<T>> = c.boxes.iter().map(rounded_outward).collect();
        let bvh = Bvh::build(&boxes, &BuildOptions::default());
        for ray in &c.rays {
            let Some(mut rounded) = RoundedRay::<T>::new(ray) else {
                continue;
            };
            if naive {
                rounded = rounded.as_exact_test_only();
            }
            let truth: Vec<Option<Rational>> =
                c.boxes.iter().map(|b| exact_entry(b, ray)).collect();
            let mut seen = vec![false; boxes.len()];
            bvh.visit_candidates_rounded(&rounded, &T::zero(), &T::infinity(), |i, _| {
                seen[i as usize] = true;
                None
            });
            for (i, t) in truth.iter().enumerate() {
                if t.is_some() {
                    met += 1;
                    missed += usize::from(!seen[i]);
                }
            }
        }
    }
    (missed, met)
}

/// Every box the exact ray meets is visited; any-hit finds one whenever one exists; the closest
/// entry (boxes as primitives, each reporting its exact entry rounded to `R`, the hardest case
/// for the interval margin) equals brute force.
fn rounded_traversal_visits_every_met_box<R: Real, T: BvhFloat>() {
    let expected = if T::MANTISSA_BITS == 24 {
        BvhScalar::F32
    } else {
        BvhScalar::F64
    };
    assert_eq!(R::BVH_SCALAR, expected, "{}", R::NAME);
    let (missed, met) = dropped::<R, T>(11, 8, false);
    assert!(
        met > RAYS / 2,
        "{}: only {met} boxes met: the rays do not aim",
        R::NAME
    );
    assert_eq!(
        missed,
        0,
        "{}: {missed} of {met} met boxes dropped",
        R::NAME
    );

    let mut rng = SmallRng::seed_from_u64(12);
    let (mut any_checked, mut closest_checked) = (0, 0);
    for _ in 0..8 {
        let c = case::<R>(&mut rng);
        let boxes: Vec<Aabb<T>> = c.boxes.iter().map(rounded_outward).collect();
        let bvh = Bvh::build(&boxes, &BuildOptions::default());
        for ray in &c.rays {
            let rounded = RoundedRay::<T>::new(ray).expect("valid ray");
            let truth: Vec<Option<Rational>> =
                c.boxes.iter().map(|b| exact_entry(b, ray)).collect();
            let reported = |i: u32| truth[i as usize].as_ref().map(R::from_rational);
            // Any-hit: found whenever a box is met.
            let found = bvh.any_hit_rounded(&rounded, &T::zero(), &T::infinity(), |i| {
                truth[i as usize].is_some()
            });
            assert_eq!(
                found.is_some(),
                truth.iter().any(Option::is_some),
                "{ray:?}"
            );
            any_checked += 1;
            // Closest: the least reported entry, as the scene keeps it in R.
            let brute = (0..boxes.len() as u32)
                .filter_map(reported)
                .fold(None, |m, t| match m {
                    Some(m) if m <= t => Some(m),
                    _ => Some(t),
                });
            let mut best: Option<R> = None;
            bvh.visit_candidates_rounded(&rounded, &T::zero(), &T::infinity(), |i, _| {
                let t = reported(i)?;
                if best.as_ref().is_some_and(|b| t >= *b) {
                    return None;
                }
                best = Some(t.clone());
                Some(T::above(&t))
            });
            assert_eq!(best, brute, "closest entry differs on {ray:?}");
            closest_checked += usize::from(brute.is_some());
        }
    }
    assert!(
        any_checked > 0 && closest_checked > RAYS / 4,
        "{closest_checked}"
    );
}

/// The naive variant (round the ray, traverse it as if exact) drops boxes the exact ray meets:
/// the check above can fail. For `Mp<24>` and `Mp<53>` every ray is exact (their values are the
/// float's), so the naive variant is the real one and drops nothing.
fn naive_rounding_is_caught_dropping_boxes<R: Real, T: BvhFloat>() {
    let (missed, met) = dropped::<R, T>(11, 8, true);
    eprintln!(
        "{}: naive rounding dropped {missed} of {met} met boxes",
        R::NAME
    );
    if R::MANTISSA_BITS <= T::MANTISSA_BITS {
        assert_eq!(missed, 0, "{}", R::NAME);
    } else {
        assert!(missed > 0, "{}: the naive variant was not caught", R::NAME);
    }
}

/// A ray beyond the float's range (or one whose direction underflows in it) cannot be rounded
/// conservatively: every primitive is a candidate.
fn rays_beyond_the_float_visit_everything<R: Real, T: BvhFloat>() {
    let mut rng = SmallRng::seed_from_u64(13);
    let c = case::<R>(&mut rng);
    let boxes: Vec<Aabb<T>> = c.boxes.iter().map(rounded_outward).collect();
    let bvh = Bvh::build(&boxes, &BuildOptions::default());
    // 2^200 exceeds f32's range; for f64 2^2000 (only the MPFR types hold it: double-double
    // and f64-range types are skipped).
    let big = if T::MANTISSA_BITS == 24 { 200 } else { 2000 };
    let mut huge = R::one();
    for _ in 0..big {
        huge = huge.clone() + &huge;
    }
    if !huge.is_finite() {
        return;
    }
    let ray = Ray::new(
        Vec3::new(huge.clone(), R::zero(), R::zero()),
        Vec3::new(-R::one(), R::zero(), R::zero()),
    );
    let rounded = RoundedRay::<T>::new(&ray).expect("a valid ray in R");
    let mut n = 0;
    bvh.visit_candidates_rounded(&rounded, &T::zero(), &T::infinity(), |_, _| {
        n += 1;
        None
    });
    assert_eq!(n, boxes.len(), "{}", R::NAME);
}

/// Through the scene: `Mp<24>` (an `f32` BVH over its boxes) answers every camera ray and every
/// shadow ray of the example scenes exactly as `f32` (its own BVH), and `Mp<53>` (an `f64` BVH)
/// as `f64`: the same primitive, the same `t` bit for bit, the same occlusion verdict.
fn scene_matches<A: Real, B: Real>(file: &str) {
    use raycheck::scene::{load_scene, IntersectConfig, Scene};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let loaded = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let config = IntersectConfig::default();
    let (a, b) = (
        Scene::<A>::build(&loaded, config),
        Scene::<B>::build(&loaded, config),
    );
    // Every 4th pixel of every 4th row of the scene's own resolution.
    let (w, h) = (a.camera.width, a.camera.height);
    let mut hits = 0;
    let mut rays = 0;
    for y in (0..h).step_by(4) {
        for x in (0..w).step_by(4) {
            rays += 1;
            let (ra, rb) = (
                a.camera.pixel_center_ray(x, y),
                b.camera.pixel_center_ray(x, y),
            );
            let ha = a.closest(&ra, &A::zero(), &A::infinity(), None);
            let hb = b.closest(&rb, &B::zero(), &B::infinity(), None);
            let key_a = ha.as_ref().map(|h| (h.prim, h.hit.t.to_f64().to_bits()));
            let key_b = hb.as_ref().map(|h| (h.prim, h.hit.t.to_f64().to_bits()));
            assert_eq!(
                key_a,
                key_b,
                "{file} pixel ({x}, {y}): {} vs {}",
                A::NAME,
                B::NAME
            );
            // A shadow ray from the hit towards a fixed point above the scene.
            if let (Some(ha), Some(hb)) = (ha, hb) {
                hits += 1;
                let up = [0.3, 5.0, 0.7];
                let to = |p: &Vec3<A>| {
                    Vec3::new(
                        A::lit(up[0]) - &p.x,
                        A::lit(up[1]) - &p.y,
                        A::lit(up[2]) - &p.z,
                    )
                };
                let tob = |p: &Vec3<B>| {
                    Vec3::new(
                        B::lit(up[0]) - &p.x,
                        B::lit(up[1]) - &p.y,
                        B::lit(up[2]) - &p.z,
                    )
                };
                let sa = Ray::new(ha.hit.p.clone(), to(&ha.hit.p));
                let sb = Ray::new(hb.hit.p.clone(), tob(&hb.hit.p));
                let oa = a.occluded(&sa, &A::zero(), &A::one(), Some(ha.prim));
                let ob = b.occluded(&sb, &B::zero(), &B::one(), Some(hb.prim));
                assert_eq!(oa, ob, "{file} shadow ray of pixel ({x}, {y})");
            }
        }
    }
    assert!(hits > rays / 4, "{file}: {hits} hits of {rays} rays");
}

#[test]
fn mp24_scenes_match_f32_and_mp53_match_f64() {
    for file in [
        "scenes/mesh.toml",
        "scenes/cornell.toml",
        "scenes/far_from_origin.toml",
    ] {
        scene_matches::<f32, Mp<24>>(file);
        scene_matches::<f64, Mp<53>>(file);
    }
}
