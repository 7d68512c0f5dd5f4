//! The `.npz` output against the exact oracle: an AOV render of every example scene
//! (`scenes/*.toml`, at a reduced resolution), written as `.npz` and read back, agrees with the
//! exact depth of each pixel's camera ray. One body, instantiated per precision: `f64` must agree
//! to a median relative error ≤ 1e-12 (issue 9; before the `.npz` output the f32 rounding of the
//! EXR capped it at ≈ 2·10⁻⁸), and an `Mp` render must come out *correctly rounded*: its f64
//! depth is the exact depth rounded to nearest. Also: `Mp::to_f64` rounds to nearest-even,
//! checked against exact rationals (subnormals, ties, overflow).
//!
//! The exact depth of a pixel: the camera ray in `R` — the very ray the render traced
//! (`Camera::pixel_center_ray`) — answered by the oracle (`oracle::exact_hit`, exact rationals,
//! quadratic roots in MPFR) for every primitive that can be hit, the closest exact hit winning.
//! "Can be hit": a primitive whose bounding box, widened by a relative 1e-9 of the box's
//! magnitude, the ray's f64 rounding meets (slab test). The widening is 10⁷ times the slab test's
//! own rounding, so no hit is culled; planes have no box and are always tested. Every pixel is
//! checked (no subsample).

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use rug::{Float, Rational};

use raycheck::image::{read_npz, write_npz, Image};
use raycheck::oracle::{exact_hit, ExactT};
use raycheck::real::{Mp, Real};
use raycheck::render::{render, IntegratorKind, RenderOptions};
use raycheck::scene::{load_scene, IntersectConfig, Scene};
use raycheck::shapes::Shape;
use raycheck::Ray;

/// The example scenes.
const SCENES: [&str; 4] = ["cornell", "far_from_origin", "mesh", "slide19"];

/// Width of the reduced renders (height keeps the scene's aspect ratio); the environment
/// variable `RAYCHECK_ORACLE_WIDTH` overrides it (`0`: the scene's own resolution), for runs
/// by hand at full size.
fn width() -> u32 {
    std::env::var("RAYCHECK_ORACLE_WIDTH")
        .ok()
        .and_then(|w| w.parse().ok())
        .unwrap_or(40)
}

/// Where scratch files go.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::var_os("CARGO_TARGET_TMPDIR")
        .map_or_else(std::env::temp_dir, PathBuf::from)
        .join("npz_oracle");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A primitive's box in f64, or `None` for an unbounded one (a plane).
fn bounds_f64<R: Real>(s: &Shape<R>) -> Option<([f64; 3], [f64; 3])> {
    let v = |p: &raycheck::Vec3<R>| [p.x.to_f64(), p.y.to_f64(), p.z.to_f64()];
    let around = |c: [f64; 3], r: f64| (c.map(|x| x - r), c.map(|x| x + r));
    match s {
        Shape::Triangle(t) => {
            let p = t.v.each_ref().map(v);
            let lo = [0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k]));
            let hi = [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k]));
            Some((lo, hi))
        }
        Shape::Sphere(sp) => Some(around(v(&sp.center), sp.radius.to_f64())),
        // A disc lies in the sphere of its radius around its centre.
        Shape::Disc(d) => Some(around(v(&d.center), d.radius.to_f64())),
        Shape::Box(b) => Some((v(&b.min), v(&b.max))),
        Shape::Quadric(q) => Some((v(&q.bounds.min), v(&q.bounds.max))),
        Shape::Plane(_) => None,
    }
}

/// Whether the ray `o + t·d`, `t > 0`, can meet the box widened by a relative 1e-9 (see the
/// module docs: a cull that never drops a hit, not an intersection test).
fn may_hit(o: [f64; 3], d: [f64; 3], (lo, hi): ([f64; 3], [f64; 3])) -> bool {
    let scale = lo
        .iter()
        .chain(&hi)
        .chain(&o)
        .fold(1.0f64, |m, x| m.max(x.abs()));
    let pad = 1e-9 * scale;
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let (a, b) = (lo[k] - pad, hi[k] + pad);
        if d[k] == 0.0 {
            if o[k] < a || o[k] > b {
                return false;
            }
            continue;
        }
        let (ta, tb) = ((a - o[k]) / d[k], (b - o[k]) / d[k]);
        let (ta, tb) = (ta.min(tb), ta.max(tb));
        // Widen the slab's t range too: its end points are rounded quotients.
        t0 = t0.max(ta - 1e-9 * ta.abs());
        t1 = t1.min(tb + 1e-9 * tb.abs());
    }
    t0 <= t1
}

/// `a < b` for two exact ray parameters, decided exactly for rationals and by refining MPFR
/// enclosures for two quadratic roots (equal roots are reported as not less).
fn exact_less(a: &ExactT, b: &ExactT) -> bool {
    match (a, b) {
        (_, ExactT::Rational(q)) => a.cmp_rational(q) == Ordering::Less,
        (ExactT::Rational(q), _) => b.cmp_rational(q) == Ordering::Greater,
        _ => {
            let mut prec = 128;
            while prec <= 1 << 14 {
                let ((alo, ahi), (blo, bhi)) = (a.enclose(prec), b.enclose(prec));
                if ahi < blo {
                    return true;
                }
                if bhi < alo {
                    return false;
                }
                prec *= 2;
            }
            false
        }
    }
}

/// The exact closest hit of `ray` in the scene: its `t` and every `(shape, primitive)` that
/// reaches it at exactly that `t` (walls that touch, a mesh edge: ties are real).
#[derive(Debug)]
struct Closest {
    t: ExactT,
    ids: Vec<(u32, u32)>,
}

fn exact_closest<R: Real>(scene: &Scene<R>, ray: &Ray<R>) -> Option<Closest> {
    let o = [ray.o.x.to_f64(), ray.o.y.to_f64(), ray.o.z.to_f64()];
    let d = [ray.d.x.to_f64(), ray.d.y.to_f64(), ray.d.z.to_f64()];
    let mut best: Option<Closest> = None;
    for p in &scene.prims {
        if let Some(b) = bounds_f64(&p.shape) {
            if !may_hit(o, d, b) {
                continue;
            }
        }
        // The render's camera rays span (0, ∞): the same open interval here.
        let Some(h) = exact_hit(&p.shape, ray, &R::zero(), &R::infinity()) else {
            continue;
        };
        let id = (p.shape_index, p.prim_index);
        match &mut best {
            Some(b) if exact_less(&b.t, &h.t) => {}
            Some(b) if !exact_less(&h.t, &b.t) => b.ids.push(id),
            _ => {
                best = Some(Closest {
                    t: h.t,
                    ids: vec![id],
                })
            }
        }
    }
    best
}

/// How one AOV image agrees with the exact depths.
#[derive(Debug)]
struct Agreement {
    pixels: usize,
    /// Pixels hit in the image and exactly.
    both: usize,
    /// Hit in one, missed in the other.
    mask_mismatches: usize,
    /// Hit in both, on a (shape, primitive) that is not (one of) the exact closest.
    id_mismatches: usize,
    /// `|t − t_exact| / t_exact` over the pixels hit in both, sorted.
    rel: Vec<f64>,
    /// Pixels hit in both whose `t` is not the exact depth correctly rounded to f64.
    not_correctly_rounded: usize,
    /// Where the largest relative error is: `(x, y, shape index)`.
    worst: (usize, usize, f64),
}

impl Agreement {
    fn median(&self) -> f64 {
        self.rel[self.rel.len() / 2]
    }
    fn max(&self) -> f64 {
        *self.rel.last().unwrap()
    }
}

/// The exact depth of every pixel of `scene` (row-major, row 0 at the top).
fn exact_depths<R: Real>(scene: &Scene<R>) -> Vec<Option<Closest>> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| exact_closest(scene, &scene.camera.pixel_center_ray(x, y)))
        .collect()
}

/// Compares the `mask`, `t`, `shape`, `prim` channels of `img` with the exact depths.
fn agreement(img: &Image, exact: &[Option<Closest>]) -> Agreement {
    let ch = |n: &str| img.channel(n).unwrap_or_else(|| panic!("no channel {n}"));
    let (mask, t, shape, prim) = (ch("mask"), ch("t"), ch("shape"), ch("prim"));
    let mut a = Agreement {
        pixels: exact.len(),
        both: 0,
        mask_mismatches: 0,
        id_mismatches: 0,
        rel: Vec::new(),
        not_correctly_rounded: 0,
        worst: (0, 0, -1.0),
    };
    let mut worst_rel = -1.0f64;
    for (i, e) in exact.iter().enumerate() {
        match (mask[i] > 0.5, e) {
            (false, None) => {}
            (true, Some(Closest { t: te, ids })) => {
                a.both += 1;
                if !ids
                    .iter()
                    .any(|&(s, p)| (shape[i], prim[i]) == (f64::from(s), f64::from(p)))
                {
                    a.id_mismatches += 1;
                }
                // The relative error, taken in 256-bit MPFR from the exact value.
                let x = te.to_float(256);
                let err = Float::with_val(256, Float::with_val(256, t[i]) - &x) / &x;
                let rel = err.to_f64().abs();
                if rel > worst_rel {
                    worst_rel = rel;
                    a.worst = (i % img.width, i / img.width, shape[i]);
                }
                a.rel.push(rel);
                if t[i].to_bits() != te.round::<f64>().to_bits() {
                    a.not_correctly_rounded += 1;
                }
            }
            _ => a.mask_mismatches += 1,
        }
    }
    a.rel.sort_by(f64::total_cmp);
    a
}

/// Renders the AOVs of scene `name` in `R` at the reduced size, writes them as `.npz`, reads
/// them back, and returns the read image with the exact depths.
fn render_npz<R: Real>(name: &str) -> (Image, Vec<Option<Closest>>) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut loaded = load_scene(&file).unwrap();
    let c = &mut loaded.camera;
    let w = width();
    if w > 0 {
        c.height = (c.height * w).div_ceil(c.width).max(1);
        c.width = w;
    }
    let scene = Scene::<R>::build(&loaded, IntersectConfig::default());
    let options = RenderOptions {
        integrator: IntegratorKind::Aov,
        ..RenderOptions::default()
    };
    let out = render(&scene, &options);
    let path = scratch(&format!("{name}_{}.npz", R::NAME));
    write_npz(&path, &out.image).unwrap();
    let back = read_npz(&path).unwrap();
    assert_eq!(back, out.image, "{}: the .npz round trip", path.display());
    (back, exact_depths(&scene))
}

/// What a precision must achieve: an f64 render's depths agree with the exact ones to a
/// median relative error ≤ 1e-12; a render with at least 64 more bits than f64 comes out
/// correctly rounded (every error ≤ 2^-53, the half-ulp of f64). Both: at most 1 % of the
/// pixels may disagree on hit/miss or primitive (pixel centres within rounding of an edge).
fn verdict<R: Real>(name: &str, a: &Agreement) -> Result<(), String> {
    let tag = format!("{name} {} ({} px, {} hit)", R::NAME, a.pixels, a.both);
    if a.both <= a.pixels / 10 {
        return Err(format!("{tag}: too few hits to measure"));
    }
    if 100 * (a.mask_mismatches + a.id_mismatches) > a.pixels {
        return Err(format!("{tag}: {a:?}"));
    }
    if R::MANTISSA_BITS >= 53 + 64 {
        if a.not_correctly_rounded > 0 || a.max() > f64::EPSILON / 2.0 {
            return Err(format!(
                "{tag}: {} not correctly rounded, max {:e}",
                a.not_correctly_rounded,
                a.max()
            ));
        }
    } else if a.median() > 1e-12 {
        return Err(format!("{tag}: median {:e} > 1e-12", a.median()));
    }
    Ok(())
}

/// Prints the measurements of one scene (`--nocapture` shows them).
fn report<R: Real>(name: &str, a: &Agreement) {
    println!(
        "{name} {} ({} px, {} hit): t relative error median {:.3e}, max {:.3e} (pixel ({}, {}), \
         shape {}); {} not correctly rounded; {} mask and {} id mismatches",
        R::NAME,
        a.pixels,
        a.both,
        a.median(),
        a.max(),
        a.worst.0,
        a.worst.1,
        a.worst.2,
        a.not_correctly_rounded,
        a.mask_mismatches,
        a.id_mismatches
    );
}

macro_rules! oracle_agreement {
    ($($test:ident: $R:ty),* $(,)?) => {$(
        #[test]
        fn $test() {
            for name in SCENES {
                let (img, exact) = render_npz::<$R>(name);
                let a = agreement(&img, &exact);
                report::<$R>(name, &a);
                verdict::<$R>(name, &a).unwrap();
            }
        }
    )*};
}

oracle_agreement!(
    f64_npz_depths_agree_with_the_exact_oracle: f64,
    mp256_npz_depths_are_the_exact_depths_correctly_rounded: Mp<256>,
);

/// The check can fail: the same f64 render passed through f32 (what the EXR output did) is
/// caught on every scene — its median relative error is the f32 rounding, about 1e-8.
#[test]
fn the_oracle_check_catches_an_f32_rounded_output() {
    for name in SCENES {
        let (img, exact) = render_npz::<f64>(name);
        let rounded = img.rounded_to(raycheck::image::Storage::F32);
        let a = agreement(&rounded, &exact);
        println!("{name} f64 via f32: median {:.3e}", a.median());
        assert!(
            verdict::<f64>(name, &a).is_err(),
            "{name}: an f32-rounded output passed"
        );
        assert!(a.median() > 1e-9, "{name}: median {:e}", a.median());
    }
}

/// The cull drops no hit: on a sample of pixels of the two mesh scenes, the closest exact hit
/// over every primitive (brute force) is the one found through the cull.
#[test]
fn the_cull_drops_no_hit() {
    for name in ["mesh", "far_from_origin"] {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(format!("{name}.toml"));
        let mut loaded = load_scene(&file).unwrap();
        loaded.camera.width = 16;
        loaded.camera.height = 12;
        let scene = Scene::<f64>::build(&loaded, IntersectConfig::default());
        for (x, y) in [(8, 6), (4, 9), (11, 3), (7, 7), (2, 2), (13, 10)] {
            let ray = scene.camera.pixel_center_ray(x, y);
            let culled = exact_closest(&scene, &ray);
            let mut brute: Option<ExactT> = None;
            for p in &scene.prims {
                if let Some(h) = exact_hit(&p.shape, &ray, &0.0, &f64::INFINITY) {
                    if brute.as_ref().is_none_or(|t| exact_less(&h.t, t)) {
                        brute = Some(h.t);
                    }
                }
            }
            assert_eq!(
                culled.map(|c| c.t.round::<f64>()),
                brute.map(|t| t.round::<f64>()),
                "{name} pixel ({x}, {y})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// MPFR → f64: correctly rounded

/// Whether `c` is `x` rounded to the nearest f64, ties to even (overflow to ±∞ as IEEE: from
/// `2^1024 − 2^970` on); the sign of a zero result must be the sign of `x`.
fn is_nearest_even(x: &Rational, c: f64) -> bool {
    let exact = |v: f64| Rational::from_f64(v).expect("finite");
    let max_plus_half = exact(f64::MAX) + exact(2.0f64.powi(970));
    if c.is_infinite() {
        return (c > 0.0 && *x >= max_plus_half) || (c < 0.0 && *x <= -max_plus_half.clone());
    }
    if x.clone().abs() >= max_plus_half {
        return false;
    }
    if c == 0.0 && *x != 0 && (c.is_sign_negative() != (*x < 0)) {
        return false;
    }
    let dist = |y: f64| -> Rational {
        if y.is_infinite() {
            // The virtual neighbour beyond f64::MAX: 2^1024 with the sign of y.
            let big = Rational::from(rug::Integer::from(1) << 1024u32);
            (x.clone() - if y > 0.0 { big } else { -big }).abs()
        } else {
            (x.clone() - exact(y)).abs()
        }
    };
    let (d, dn, du) = (dist(c), dist(c.next_down()), dist(c.next_up()));
    if d > dn || d > du {
        return false;
    }
    // A tie goes to the even significand.
    (d != dn && d != du) || c.to_bits() & 1 == 0
}

/// The test values: ties and near-ties between f64 neighbours in the normal and subnormal
/// ranges, both signs, around the overflow threshold, and below half the least subnormal.
fn rounding_cases() -> Vec<Rational> {
    let q = |v: f64| Rational::from_f64(v).expect("finite");
    let pow2 = |e: i32| -> Rational {
        if e >= 0 {
            Rational::from(rug::Integer::from(1) << e as u32)
        } else {
            Rational::from((rug::Integer::from(1), rug::Integer::from(1) << (-e) as u32))
        }
    };
    let mut out = Vec::new();
    let bases = [
        1.0,
        1.0 + f64::EPSILON,
        0.1,
        1e300,
        f64::MAX,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0,
        f64::from_bits(1),
        f64::from_bits(2),
    ];
    for b in bases {
        // Beyond f64::MAX the next value would be 2^1024: the overflow threshold is half-way.
        let up = if b == f64::MAX {
            pow2(1024)
        } else {
            q(b.next_up())
        };
        let bq = q(b);
        let half: Rational = (up - &bq) / 2u32;
        for k in [-300, -120, -60, -20] {
            let tiny = half.clone() * pow2(k);
            for v in [
                bq.clone() + half.clone(),
                bq.clone() + half.clone() + tiny.clone(),
                bq.clone() + half.clone() - tiny.clone(),
                bq.clone() + tiny.clone(),
            ] {
                out.push(-v.clone());
                out.push(v);
            }
        }
    }
    // Beyond the range: half the least subnormal (a tie with 0: rounds to ±0), a bit more
    // (rounds to the least subnormal), and far below.
    for v in [pow2(-1075), pow2(-1075) + pow2(-1200), pow2(-1100)] {
        out.push(-v.clone());
        out.push(v);
    }
    out
}

macro_rules! mp_to_f64_rounding {
    ($($test:ident: $R:ty),* $(,)?) => {$(
        /// `to_f64` of an `Mp` value is its nearest f64, ties to even: the value as held (the
        /// case rounded to the type's width first) is compared exactly with the result's
        /// neighbours.
        #[test]
        fn $test() {
            for case in rounding_cases() {
                let r = <$R>::from_rational(&case);
                let held = r.to_rational().expect("finite");
                let c = r.to_f64();
                assert!(
                    is_nearest_even(&held, c),
                    "{}: {held} became {c:e} ({:#x})",
                    <$R>::NAME,
                    c.to_bits()
                );
            }
        }
    )*};
}

mp_to_f64_rounding!(
    mp64_to_f64_rounds_to_nearest_even: Mp<64>,
    mp113_to_f64_rounds_to_nearest_even: Mp<113>,
    mp256_to_f64_rounds_to_nearest_even: Mp<256>,
    mp1024_to_f64_rounds_to_nearest_even: Mp<1024>,
);

/// The rounding check can fail: truncation (rounding toward zero) is caught on these cases.
#[test]
fn the_rounding_check_catches_truncation() {
    let caught = rounding_cases().iter().any(|case| {
        let r = Mp::<256>::from_rational(case);
        let truncated = r.0.to_f64_round(rug::float::Round::Zero);
        !is_nearest_even(&r.to_rational().unwrap(), truncated)
    });
    assert!(caught);
}
