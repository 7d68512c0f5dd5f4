//! Specular chains (`aov --bounces K`) and the precision of secondary-ray geometry.
//!
//! Every secondary direction is computed in the render's precision, so an `Mp<256>` chain must
//! agree with an `Mp<1024>` chain to about `2⁻²⁴⁰` relative — compared in MPFR, since a comparison
//! after rounding to `f64` could not see an `f64` leak — and a deliberately weak Snell step that
//! computes `cos_t` in `f64` must fail that very check (shown here). Also: the `f64` rounding of an
//! `Mp<256>` chain is within one `f64` ulp of the reference's (and an `f64` chain is not, so that
//! check can fail too); the `aov` integrator reports the `K`-th hit with the documented mask
//! semantics and `K = 0` is the camera-ray AOV bit for bit; hand-computed chains (a flat mirror,
//! total internal reflection in a glass box) come out where geometry puts them; bad `bounces`
//! values are errors naming the field.

use std::path::Path;
use std::process::Command;

use raycheck::geometry::{Ray, Refraction, Vec3};
use raycheck::offset::OffsetStrategy;
use raycheck::real::{Mp, Real};
use raycheck::render::aov::{
    compare_chains, trace_chain, trace_chain_with, Chain, ChainDiff, ChainEnd, RefractFn,
};
use raycheck::render::{render, IntegratorKind, RenderOptions};
use raycheck::scene::{load_scene, parse_scene, IntersectConfig, LoadedScene, Scene};

/// The reference precision.
type Ref = Mp<1024>;

/// The chain lengths the precision checks cover.
const KS: [usize; 3] = [1, 2, 3];

/// Bits a chain of up to three interactions may lose against the reference: `Mp<256>` must agree
/// to `2^(16−256) = 2⁻²⁴⁰`. Measured on this scene: at most 2⁻²⁴⁹·⁹ (`Mp<256>`, K = 3), 2⁻⁴⁷·²
/// (`f64`); the budget is the "about 2⁻²⁴⁰", which leaves room for other scenes' larger
/// amplification while staying ~2¹⁸⁰ below what an `f64` leak costs.
const BITS_LOST: u32 = 16;

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// `scenes/specular_chains.toml` (a glass and two mirror spheres inside a mirror sphere, ~4000
/// units from the origin) at `size × size` pixels.
fn chain_scene(size: u32) -> LoadedScene {
    let mut s = load_scene(&repo("scenes/specular_chains.toml")).expect("example scene");
    s.camera.width = size;
    s.camera.height = size;
    s
}

/// The chains of every pixel centre of `loaded`, in `R`, with the given Snell step.
fn chains<R: Real>(loaded: &LoadedScene, k: u32, refract_fn: RefractFn<R>) -> Vec<Chain<R>> {
    let scene = Scene::<R>::build(loaded, IntersectConfig::default());
    let (w, h) = (scene.camera.width, scene.camera.height);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let ray = scene.camera.pixel_center_ray(x, y);
            trace_chain_with(&scene, ray, k, OffsetStrategy::ErrorBound, refract_fn, None)
        })
        .collect()
}

/// The renderer's Snell step.
fn exact_step<R: Real>(d: &Vec3<R>, n: &Vec3<R>, eta: &R) -> Refraction<R> {
    raycheck::geometry::refract(d, n, eta)
}

/// The deliberately weak Snell step: the renderer's, except that `cos_t = √(1 − sin²θt)` is taken
/// in `f64` and rounded back to `R` — what Whitted did before this check existed.
fn weak_step<R: Real>(d: &Vec3<R>, n: &Vec3<R>, eta: &R) -> Refraction<R> {
    raycheck::geometry::optics::refract_cos_t_f64(d, n, eta)
}

/// The comparison of all chains of a scene with the reference chains at one `k`.
#[derive(Debug)]
struct KStats {
    k: usize,
    /// Chains that reached `k` in both, through the same primitives.
    compared: usize,
    /// Chains whose topology differs.
    topology: usize,
    /// The largest relative hit-point error, in the reference type.
    max_p: Ref,
    /// The largest relative `t` error.
    max_t: Ref,
}

fn compare_all<R: Real>(a: &[Chain<R>], b: &[Chain<Ref>], k: usize) -> KStats {
    let mut s = KStats {
        k,
        compared: 0,
        topology: 0,
        max_p: Ref::zero(),
        max_t: Ref::zero(),
    };
    for (x, y) in a.iter().zip(b) {
        match compare_chains(x, y, k) {
            ChainDiff::NeitherReached => {}
            ChainDiff::Topology => s.topology += 1,
            ChainDiff::Same { p, t } => {
                s.compared += 1;
                s.max_p = s.max_p.clone().max_of(p);
                s.max_t = s.max_t.clone().max_of(t);
            }
        }
    }
    s
}

/// `2^e` in the reference type (exact).
fn pow2(e: i32) -> Ref {
    Ref::lit(2f64.powi(e))
}

/// The chains of `scene` in `R` (with `step`) against `Mp<1024>` chains, for K = 1, 2, 3: `Ok`
/// when every chain keeps the reference's topology and its hit point is within
/// `2^(BITS_LOST − BITS)` relative, compared in `Mp<1024>`; otherwise the first violation.
/// Returns the statistics either way (with the relative `t` error, which is not bounded here: a
/// short last segment's `t` carries the absolute error of its origin, which is relative to the
/// coordinates' magnitude, not to `t`).
fn check_against_reference<R: Real>(
    scene: &LoadedScene,
    step: RefractFn<R>,
) -> (Result<(), String>, Vec<KStats>) {
    let reference = chains::<Ref>(scene, 3, exact_step::<Ref>);
    let ours = chains::<R>(scene, 3, step);
    let bound = pow2(BITS_LOST as i32 - R::MANTISSA_BITS as i32);
    let stats: Vec<KStats> = KS
        .iter()
        .map(|&k| compare_all(&ours, &reference, k))
        .collect();
    let mut verdict = Ok(());
    for s in &stats {
        let msg = if s.topology > 0 {
            Some(format!("{} chains differ in topology", s.topology))
        } else if s.max_p > bound {
            Some(format!(
                "max relative hit-point error 2^{:.1} > 2^{}",
                s.max_p.to_f64().log2(),
                BITS_LOST as i32 - R::MANTISSA_BITS as i32
            ))
        } else {
            None
        };
        if let (Some(m), Ok(())) = (msg, &verdict) {
            verdict = Err(format!("{} K = {}: {m}", R::NAME, s.k));
        }
    }
    (verdict, stats)
}

/// The check of the issue, written once for any precision: the chain of every pixel of the
/// glass-and-mirror scene agrees with the `Mp<1024>` chain to within `BITS_LOST` bits of the
/// precision, for K = 1, 2, 3, with every chain reaching K (the scene is closed) and some of them
/// through glass (so refraction is exercised, not only reflection).
fn chain_agrees_with_mp1024<R: Real>() {
    let scene = chain_scene(16);
    let (verdict, stats) = check_against_reference::<R>(&scene, exact_step::<R>);
    for s in &stats {
        assert_eq!(s.compared, 256, "{}: every chain reaches K: {s:?}", R::NAME);
    }
    verdict.unwrap();
    let through_glass = chains::<R>(&scene, 3, exact_step::<R>)
        .iter()
        .filter(|c| c.hits.iter().any(|(_, h)| h.prim == 1))
        .count();
    assert!(
        through_glass >= 64,
        "only {through_glass} of 256 chains meet the glass sphere by K = 3"
    );
}

mod agrees_with_mp1024 {
    #[test]
    fn mp256() {
        super::chain_agrees_with_mp1024::<raycheck::real::Mp<256>>();
    }
    #[test]
    fn mp113() {
        super::chain_agrees_with_mp1024::<raycheck::real::Mp<113>>();
    }
    #[test]
    fn f64() {
        super::chain_agrees_with_mp1024::<f64>();
    }
}

/// The same check with `cos_t` computed in `f64` (everything else in `Mp<256>`) must fail, and by
/// far: the leak costs ~200 bits, not a marginal excess over the bound.
#[test]
fn weak_cos_t_in_f64_fails_the_mp256_check() {
    let scene = chain_scene(16);
    let (verdict, stats) = check_against_reference::<Mp<256>>(&scene, weak_step::<Mp<256>>);
    let err = verdict.expect_err("an f64 cos_t must not pass the Mp<256> chain check");
    assert!(err.contains("hit-point error"), "{err}");
    // K = 1 is the refraction into the glass for the chains that start on it; by K = 3 most
    // chains have met the glass.
    let worst = stats
        .iter()
        .map(|s| s.max_p.to_f64().log2())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst > -120.0,
        "the weak step's error 2^{worst:.1} should be f64-sized, far above 2^-240"
    );
    // And the exact step on the same scene passes (the failure is the step, not the scene).
    check_against_reference::<Mp<256>>(&scene, exact_step::<Mp<256>>)
        .0
        .unwrap();
}

/// How far apart two `f64` values are in units in the last place (0 when equal; counts the
/// representable values between them for the same sign).
fn ulps_apart(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    if a.is_sign_negative() != b.is_sign_negative() {
        return u64::MAX;
    }
    a.to_bits().abs_diff(b.to_bits())
}

/// The largest `f64` ulp distance between the correctly rounded `f64` values of `R`'s chain and
/// of the `Mp<1024>` chain (hit point coordinates and `t`), over K = 1, 2, 3; what an output that
/// keeps `f64` (`.npz`) would show.
fn max_f64_ulps<R: Real>(scene: &LoadedScene) -> u64 {
    let reference = chains::<Ref>(scene, 3, exact_step::<Ref>);
    let ours = chains::<R>(scene, 3, exact_step::<R>);
    let mut worst = 0;
    for (a, b) in ours.iter().zip(&reference) {
        for k in KS {
            let (Some(x), Some(y)) = (a.hit(k), b.hit(k)) else {
                panic!("{}: chain did not reach K = {k}", R::NAME);
            };
            let pairs = [
                (x.hit.p.x.to_f64(), y.hit.p.x.to_f64()),
                (x.hit.p.y.to_f64(), y.hit.p.y.to_f64()),
                (x.hit.p.z.to_f64(), y.hit.p.z.to_f64()),
                (x.hit.t.to_f64(), y.hit.t.to_f64()),
            ];
            for (u, v) in pairs {
                worst = worst.max(ulps_apart(u, v));
            }
        }
    }
    worst
}

/// `Mp<256>` chains rounded to `f64` are within one `f64` ulp of `Mp<1024>` chains rounded to
/// `f64` (each a correct rounding of values 2⁻²⁴⁰ apart); an `f64` chain is not, which shows the
/// check can fail.
#[test]
fn mp256_chain_rounds_to_within_one_f64_ulp() {
    let scene = chain_scene(16);
    let mp = max_f64_ulps::<Mp<256>>(&scene);
    assert!(mp <= 1, "Mp<256> chain is {mp} f64 ulps from Mp<1024>");
    let f = max_f64_ulps::<f64>(&scene);
    assert!(f > 1, "an f64 chain should be more than 1 ulp off, got {f}");
}

// ------------------------------------------------------------------ known answers

/// The point `o + t·d` where the ray meets the plane `x[axis] = c` (`f64`).
fn meet(o: [f64; 3], d: [f64; 3], axis: usize, c: f64) -> ([f64; 3], f64) {
    let t = (c - o[axis]) / d[axis];
    ([o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]], t)
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

fn close(a: &Vec3<f64>, b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

/// A flat mirror (the plane y = Y0) under a camera, a diffuse wall at x = X0: the K = 1 hit is
/// the wall point of the reflected ray (d with its y negated), computed here by hand; K = 2 meets
/// the diffuse wall first (mask 0); rays that miss the wall escape.
#[test]
fn flat_mirror_known_answer() {
    let (x0, y0) = (993.0, -2000.0);
    let text = format!(
        "[camera]\norigin = [990.0, -1996.0, 3000.0]\ntarget = [990.5, -2000.0, 2996.0]\nup = [0.0, 1.0, 0.0]\n\
         fov = 50\nwidth = 12\nheight = 12\n\
         [materials.chrome]\ntype = \"mirror\"\nreflectance = [1.0, 1.0, 1.0]\n\
         [materials.white]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[shapes]]\ntype = \"plane\"\npoint = [0.0, {y0:?}, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"chrome\"\n\
         [[shapes]]\ntype = \"plane\"\npoint = [{x0:?}, 0.0, 0.0]\nnormal = [-1.0, 0.0, 0.0]\nmaterial = \"white\"\n"
    );
    let loaded = parse_scene(&text, Path::new("flat.toml")).unwrap();
    let scene = Scene::<f64>::build(&loaded, IntersectConfig::default());
    let (mut on_wall, mut escaped, mut wall_first) = (0, 0, 0);
    let ahead = |o: [f64; 3], d: [f64; 3], axis: usize, c: f64| {
        let t = (c - o[axis]) / d[axis];
        (t > 0.0).then_some(t)
    };
    for y in 0..12 {
        for x in 0..12 {
            let ray = scene.camera.pixel_center_ray(x, y);
            let (o, d) = (ray.o.to_f64(), ray.d.to_f64());
            let chain = trace_chain(&scene, ray.clone(), 1, OffsetStrategy::ErrorBound);
            let two = trace_chain(&scene, ray, 2, OffsetStrategy::ErrorBound);
            match (ahead(o, d, 1, y0), ahead(o, d, 0, x0)) {
                // The mirror first: reflect (negate d.y) and meet the wall or escape.
                (Some(tm), tw) if tw.is_none_or(|tw| tm < tw) => {
                    let (p1, _) = meet(o, d, 1, y0);
                    assert!(
                        close(&chain.hits[0].1.hit.p, p1, 1e-9),
                        "K = 0 at ({x}, {y})"
                    );
                    let r = [d[0], -d[1], d[2]];
                    if r[0] > 0.0 {
                        let (p2, t2) = meet(p1, r, 0, x0);
                        assert_eq!(chain.end, ChainEnd::Reached, "({x}, {y})");
                        let h = &chain.hits[1].1.hit;
                        assert!(
                            close(&h.p, p2, 1e-9),
                            "K = 1 at ({x}, {y}): {:?} vs {p2:?}",
                            h.p
                        );
                        assert!((h.t - t2).abs() <= 1e-9, "t along the last segment");
                        assert_eq!(chain.hits[1].1.prim, 1);
                        assert_eq!(two.end, ChainEnd::NonSpecular, "the wall is diffuse");
                        on_wall += 1;
                    } else {
                        assert_eq!(chain.end, ChainEnd::Escaped, "({x}, {y})");
                        escaped += 1;
                    }
                }
                // The diffuse wall first: no specular interaction at all.
                (_, Some(_)) => {
                    assert_eq!(chain.end, ChainEnd::NonSpecular, "({x}, {y})");
                    wall_first += 1;
                }
                (_, None) => assert_eq!(chain.end, ChainEnd::Escaped, "({x}, {y})"),
            }
        }
    }
    assert!(
        on_wall > 20 && escaped > 0 && wall_first > 0,
        "{on_wall} via the mirror, {escaped} escaped, {wall_first} on the wall first"
    );
}

/// A TOML array of three floats.
fn vec3(v: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// Snell's law by hand (`f64`): refraction of the unit `d` at the unit normal `n` facing it.
fn snell(d: [f64; 3], n: [f64; 3], eta: f64) -> Option<[f64; 3]> {
    let ci = -(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]);
    let s2 = eta * eta * (1.0 - ci * ci);
    (s2 < 1.0).then(|| {
        let ct = (1.0 - s2).sqrt();
        let k = eta * ci - ct;
        unit([
            eta * d[0] + k * n[0],
            eta * d[1] + k * n[1],
            eta * d[2] + k * n[2],
        ])
    })
}

/// A ray enters a glass cube through its top face, meets a side face beyond the critical angle
/// (sin θ = cos θt ≥ √(1 − (1/1.5)²) > 1/1.5: total internal reflection), reflects, leaves through
/// the bottom face and escapes: the K = 1, 2 hits and the end, against the same geometry by hand.
#[test]
fn total_internal_reflection_in_a_glass_box() {
    let c = [1024.5, -2048.25, 3072.125];
    let text = format!(
        "[camera]\norigin = [0.0, 0.0, 10.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40\nwidth = 4\nheight = 4\n\
         [materials.glass]\ntype = \"glass\"\nior = 1.5\n\
         [[shapes]]\ntype = \"box\"\nmin = {lo}\nmax = {hi}\nmaterial = \"glass\"\n",
        lo = vec3([c[0] - 1.0, c[1] - 1.0, c[2] - 1.0]),
        hi = vec3([c[0] + 1.0, c[1] + 1.0, c[2] + 1.0]),
    );
    let loaded = parse_scene(&text, Path::new("box.toml")).unwrap();
    let scene = Scene::<f64>::build(&loaded, IntersectConfig::default());
    // From above the top face, towards (c.x − 0.2, top, c.z + 0.1), at a slant.
    let d0 = unit([0.8, -0.3, 0.05]);
    let entry = [c[0] - 0.2, c[1] + 1.0, c[2] + 0.1];
    let o = [
        entry[0] - 3.0 * d0[0],
        entry[1] - 3.0 * d0[1],
        entry[2] - 3.0 * d0[2],
    ];
    let chain = trace_chain(&scene, Ray::from_f64(o, d0), 8, OffsetStrategy::ErrorBound);
    // By hand: refract in at the top (normal +y, η = 1/1.5), meet x = c.x + 1, totally reflect
    // (normal −x inside; Snell must refuse), meet y = c.y − 1, refract out (η = 1.5), escape.
    let d1 = snell(d0, [0.0, 1.0, 0.0], 1.0 / 1.5).unwrap();
    let (p1, _) = meet(entry, d1, 0, c[0] + 1.0);
    assert!(snell(d1, [-1.0, 0.0, 0.0], 1.5).is_none(), "TIR by hand");
    let d2 = [-d1[0], d1[1], d1[2]];
    let (p2, _) = meet(p1, d2, 1, c[1] - 1.0);
    assert!(snell(d2, [0.0, 1.0, 0.0], 1.5).is_some(), "leaves by hand");
    assert_eq!(chain.hits.len(), 3, "{:?}", chain.end);
    assert!(close(&chain.hits[0].1.hit.p, entry, 1e-9));
    assert!(
        close(&chain.hits[1].1.hit.p, p1, 1e-9),
        "{:?} vs {p1:?}",
        chain.hits[1].1.hit.p
    );
    assert!(
        close(&chain.hits[2].1.hit.p, p2, 1e-9),
        "{:?} vs {p2:?}",
        chain.hits[2].1.hit.p
    );
    assert_eq!(chain.end, ChainEnd::Escaped);
}

// ------------------------------------------------------------------ the aov integrator

/// `bounces = 0` gives exactly what the camera-ray AOV gave before chains existed: a test-local
/// copy of that integrator's pixel, compared value for value with the render (f32 and f64, on
/// the default scene with its mirror and glass and on the chain scene).
fn zero_bounces_is_the_camera_ray_aov<R: Real>() {
    for mut loaded in [
        load_scene(&repo("scenes/slide19.toml")).unwrap(),
        chain_scene(24),
    ] {
        loaded.camera.width = 40;
        loaded.camera.height = 30;
        let scene = Scene::<R>::build(&loaded, IntersectConfig::default());
        let options = RenderOptions {
            integrator: IntegratorKind::Aov,
            ..RenderOptions::default()
        };
        let img = render(&scene, &options).image;
        let names = [
            "mask", "t", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "shape", "prim",
        ];
        for y in 0..30 {
            for x in 0..40 {
                let ray = scene.camera.pixel_center_ray(x, y);
                let want = match scene.closest(&ray, &R::zero(), &R::infinity(), None) {
                    None => vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0],
                    Some(sh) => {
                        let (shape, prim) = scene.origin_of(sh.prim);
                        let h = &sh.hit;
                        vec![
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
                };
                let i = (y * 40 + x) as usize;
                for (c, v) in names.iter().zip(want) {
                    // The image keeps each value in f64, as `run` does (bit for bit).
                    let got = img.channel(c).unwrap()[i];
                    assert_eq!(got.to_bits(), v.to_bits(), "{} {c} at ({x}, {y})", R::NAME);
                }
            }
        }
    }
}

#[test]
fn zero_bounces_is_the_camera_ray_aov_f32() {
    zero_bounces_is_the_camera_ray_aov::<f32>();
}

#[test]
fn zero_bounces_is_the_camera_ray_aov_f64() {
    zero_bounces_is_the_camera_ray_aov::<f64>();
}

/// `render` with `bounces = K` reports the K-th hit of each pixel's chain, mask 0 elsewhere; on
/// the default scene (mirror, glass, diffuse floor), where all three endings occur.
#[test]
fn aov_bounces_reports_the_kth_hit() {
    let mut loaded = load_scene(&repo("scenes/slide19.toml")).unwrap();
    loaded.camera.width = 48;
    loaded.camera.height = 36;
    let scene = Scene::<f64>::build(&loaded, IntersectConfig::default());
    let mut ends = [0usize; 3];
    for k in [1u32, 2, 3] {
        let options = RenderOptions {
            integrator: IntegratorKind::Aov,
            bounces: k,
            ..RenderOptions::default()
        };
        let img = render(&scene, &options).image;
        for y in 0..36 {
            for x in 0..48 {
                let i = (y * 48 + x) as usize;
                let chain = trace_chain(
                    &scene,
                    scene.camera.pixel_center_ray(x, y),
                    k,
                    OffsetStrategy::ErrorBound,
                );
                let mask = img.channel("mask").unwrap()[i];
                let shape = img.channel("shape").unwrap()[i];
                match chain.end {
                    ChainEnd::Reached => {
                        let sh = &chain.hits[k as usize].1;
                        assert_eq!(mask, 1.0);
                        assert_eq!(shape, f64::from(scene.origin_of(sh.prim).0));
                        let t = img.channel("t").unwrap()[i];
                        assert!(
                            (t - sh.hit.t).abs() <= 1e-6 * sh.hit.t,
                            "t of the last segment"
                        );
                        ends[0] += 1;
                    }
                    ChainEnd::Escaped | ChainEnd::NonSpecular => {
                        assert_eq!((mask, shape), (0.0, -1.0), "({x}, {y}) K = {k}");
                        ends[if chain.end == ChainEnd::Escaped { 1 } else { 2 }] += 1;
                    }
                }
            }
        }
    }
    assert!(
        ends.iter().all(|&n| n > 10),
        "reached/escaped/non-specular: {ends:?}"
    );
}

// ------------------------------------------------------------------ bad input

fn scene_with_render(render: &str) -> String {
    format!(
        "[camera]\norigin = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40\nwidth = 8\nheight = 8\n\n\
         [render]\n{render}\n\n[materials.white]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
         [[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"white\"\n"
    )
}

#[test]
fn bad_bounces_in_the_scene_name_the_field() {
    let ok = parse_scene(
        &scene_with_render("integrator = \"aov\"\nbounces = 4"),
        Path::new("s.toml"),
    )
    .unwrap();
    assert_eq!(ok.render.bounces, Some(4));
    for render in [
        "bounces = 1001",
        "bounces = -1",
        "bounces = 2.5",
        "bounces = \"three\"",
        "integrator = \"path\"\nbounces = 2",
        "bounce = 2",
    ] {
        let e = parse_scene(&scene_with_render(render), Path::new("s.toml"))
            .expect_err(render)
            .to_string();
        // The `[render]` table starts on line 9 (an unknown key is reported on its own line).
        assert!(
            e.starts_with("s.toml:9:") || e.starts_with("s.toml:10:"),
            "{e}"
        );
        assert!(e.contains("bounce"), "`{e}` does not name the field");
    }
}

#[test]
fn bad_bounces_on_the_command_line_are_errors() {
    let scene = repo("scenes/specular_chains.toml");
    for (args, needle) in [
        (vec!["--bounces", "1001"], "--bounces"),
        (vec!["--bounces=-2"], "--bounces"),
        (vec!["--bounces", "two"], "--bounces"),
        (
            vec!["--bounces", "2", "--integrator", "whitted"],
            "--bounces",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_raycheck"))
            .arg("render")
            .arg(&scene)
            .args(&args)
            .args(["--width", "4", "--height", "4", "-o"])
            .arg(std::env::temp_dir().join("raycheck-chain-bad.exr"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{err}`");
    }
}

// ------------------------------------------- the path tracer's directions and emitter samples

/// `|a − b| / |b|` of two vectors, in the reference type (`a` converted exactly).
fn rel_err<R: Real>(a: &Vec3<R>, b: &Vec3<Ref>) -> Ref {
    (&a.cast::<Ref>() - b).length() / b.length()
}

/// The directions `bsdf::sample` returns (diffuse lobe, mirror, glass refraction and reflection)
/// and the points `sample_emitter` returns (sphere, disc, triangle emitters) are computed in the
/// render's precision: from the same `f64` random numbers, `Mp<256>` and `Mp<1024>` agree to
/// `2⁻²⁴⁰` relative. An `f64` detour (a direction or point rounded through `f64`, as
/// `Vec3::from_f64(bs.wi)` did) fails the same bound, checked here too.
#[test]
fn sampled_directions_and_emitter_points_are_computed_in_r() {
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};
    use raycheck::render::bsdf::sample;
    use raycheck::render::lights::sample_emitter;
    use raycheck::scene::Material;

    let bound = pow2(-240);
    let detour = |v: &Vec3<Mp<256>>| Vec3::<Mp<256>>::from_f64(v.to_f64());
    let mut worst_detour = Ref::zero();
    let materials = [
        Material::Diffuse {
            albedo: [0.5, 0.5, 0.5],
        },
        Material::Mirror {
            reflectance: [0.9, 0.9, 0.9],
        },
        Material::Glass { ior: 1.5 },
    ];
    let mut rng = SmallRng::seed_from_u64(7);
    let (mut refracted, mut reflected) = (0, 0);
    for i in 0..600 {
        // A random unit normal and a random unit wo, on either side (glass) or the front side.
        let mut unit = || {
            let v = [
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            ];
            Vec3::<Ref>::from_f64(v).normalize()
        };
        let n_ref = unit();
        let mut wo_ref = unit();
        let m = &materials[i % 3];
        if !matches!(m, Material::Glass { .. }) && n_ref.dot(&wo_ref) < Ref::zero() {
            wo_ref = -wo_ref;
        }
        // The same inputs in both precisions: the Mp<256> rounding of the reference's vectors,
        // widened back exactly.
        let n: Vec3<Mp<256>> = n_ref.cast();
        let wo: Vec3<Mp<256>> = wo_ref.cast();
        let (n_ref, wo_ref) = (n.cast::<Ref>(), wo.cast::<Ref>());
        let seed = 1000 + i as u64;
        let a = sample(m, &n, &wo, &mut SmallRng::seed_from_u64(seed));
        let b = sample(m, &n_ref, &wo_ref, &mut SmallRng::seed_from_u64(seed));
        let (Some(a), Some(b)) = (a, b) else {
            panic!("sample {i} ({m:?}): both or neither must scatter");
        };
        assert_eq!(a.delta, b.delta);
        // The same lobe chosen (the f64 Fresnel weights may differ in their last bit).
        assert!(
            (a.pdf - b.pdf).abs() <= 1e-15 * b.pdf,
            "{} vs {}",
            a.pdf,
            b.pdf
        );
        let e = rel_err(&a.wi, &b.wi);
        assert!(e <= bound, "{m:?} sample {i}: 2^{:.1}", e.to_f64().log2());
        worst_detour = worst_detour.max_of(rel_err(&detour(&a.wi), &b.wi));
        if let Material::Glass { .. } = m {
            if a.wi.dot(&n) * wo.dot(&n) < Mp::<256>::zero() {
                refracted += 1;
            } else {
                reflected += 1;
            }
        }
    }
    assert!(
        refracted > 50 && reflected > 5,
        "{refracted} refracted, {reflected} reflected"
    );
    // Emitter points: a sphere, a disc and a triangle light far from the origin.
    let text = format!(
        "{}\n[materials.white]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[shapes]]\ntype = \"sphere\"\ncenter = {}\nradius = 0.7\nmaterial = \"white\"\n\
         [[shapes]]\ntype = \"disc\"\ncenter = {}\nnormal = [0.3, -1.0, 0.2]\nradius = 0.9\nmaterial = \"white\"\n\
         [[shapes]]\ntype = \"triangle\"\nvertices = [{}, {}, {}]\nmaterial = \"white\"\n\
         [[lights]]\ntype = \"area\"\nshape = 0\nradiance = [1.0, 1.0, 1.0]\n\
         [[lights]]\ntype = \"area\"\nshape = 1\nradiance = [1.0, 1.0, 1.0]\n\
         [[lights]]\ntype = \"area\"\nshape = 2\nradiance = [1.0, 1.0, 1.0]\n",
        "[camera]\norigin = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40\nwidth = 4\nheight = 4\n",
        vec3([1024.3, -2047.9, 3071.1]),
        vec3([1020.1, -2040.7, 3070.3]),
        vec3([1010.2, -2050.1, 3060.7]),
        vec3([1011.9, -2049.3, 3061.1]),
        vec3([1010.7, -2048.2, 3062.9]),
    );
    let loaded = parse_scene(&text, Path::new("emitters.toml")).unwrap();
    let s256 = Scene::<Mp<256>>::build(&loaded, IntersectConfig::default());
    let s1024 = Scene::<Ref>::build(&loaded, IntersectConfig::default());
    for shape in 0..3 {
        for i in 0..100u64 {
            let a = sample_emitter(&s256, shape, &mut SmallRng::seed_from_u64(i));
            let b = sample_emitter(&s1024, shape, &mut SmallRng::seed_from_u64(i));
            let e = rel_err(&a.p, &b.p);
            assert!(
                e <= bound,
                "emitter {shape} sample {i}: 2^{:.1}",
                e.to_f64().log2()
            );
            assert!(rel_err(&a.n, &b.n) <= bound);
            worst_detour = worst_detour.max_of(rel_err(&detour(&a.p), &b.p));
        }
    }
    assert!(
        worst_detour > pow2(-60),
        "an f64 round trip must fail the bound: 2^{:.1}",
        worst_detour.to_f64().log2()
    );
}
