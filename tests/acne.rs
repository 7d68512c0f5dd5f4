//! Self-intersection ("acne") and its opposite, light leaking through thin gaps, for every shape ×
//! formulation × precision × offset strategy. Tables print with
//! `cargo test --release --test acne -- --nocapture`.
//!
//! **Re-intersection** follows pbrt-v4's `Triangle.Reintersect` and `TestReintersectConvex`: a
//! random primitive with coordinates `±10^U(−8, 8)` (sizes `10^U(−4, 4)`) is hit from a random
//! origin; from the hit, rays are spawned into the outgoing hemisphere (random unit directions,
//! and shadow rays to random points there, as `SpawnRay` and `SpawnRayTo`). For a plane, a disc or
//! a triangle no second hit is possible, nor for a convex shape (sphere, box, ellipsoid) left from
//! its outside (`probe::experiments::depart` states the argument and the cone of near-tangent
//! directions excluded on curved shapes). Any hit on the same primitive is a *re-hit*; the tables
//! split them into those the oracle confirms (the offset left the origin on the wrong side) and
//! false hits (the formulation's own decision was wrong).
//!
//! Asserted: `error-bound`, `int-offset` and `skip-self` have no re-hits, except the combinations
//! listed in [`KNOWN_REHITS`], each explained there (measured and printed, and each reason pinned
//! by a named regression test with its minimal input that asserts the re-hit, so a fix shows up
//! as a failing test to update); `none` re-hits (the test can fail) on every kind whose hit
//! point is not snapped exactly onto the surface. (The watertight triangle is clean even with
//! `none`: its conservative `t` test alone rejects the self-hits, as pbrt-v4 intends; the other
//! triangle formulations re-hit.)
//!
//! The first rays that do not depart and the spawned rays not provably outgoing (both judged
//! with the library's own error bounds) are out of scope; `REINTERSECTION_MINIMA` sets a minimum
//! in-scope fraction per kind and formulation, half the measured one.
//!
//! **Light leaks**: a shadow ray from one of two parallel triangles a gap `g` apart must be
//! blocked by the other; per strategy, precision and distance from the origin the table gives
//! the smallest gap handled.

#[macro_use]
mod support;

use std::cell::RefCell;
use std::collections::BTreeMap;

use proptest::prelude::*;
use rand::Rng;
use raycheck::geometry::{Ray, Vec3};
use raycheck::mesh;
use raycheck::offset::OffsetStrategy;
use raycheck::probe::experiments::{depart, gap_blocked, respawn, Departure, Respawn};
use raycheck::real::Real;
use raycheck::shapes::{Formulation, Shape, ShapeKind, Triangle, TriangleMethod};
use raycheck::testkit::mesh::random_rotation;
use raycheck::testkit::queries::random_unit;
use raycheck::testkit::strategies::{self as st, extreme_query};
use support::{assert_scope, markdown, percent, ScopeCount, ScopeMin};

/// Spawned rays per hit: this many random directions and as many shadow rays to points.
const DIRECTIONS: usize = 12;

/// Combinations that legitimately re-hit, found by this suite: they are measured and printed,
/// not asserted clean, and each reason has a named regression test with the minimal input.
///
/// - `int-offset` × every formulation whose hit point is `o + t·d` or is interpolated from
///   vertices of mixed magnitude (planes, discs, the algebraic and geometric spheres, quadrics,
///   and the plane-based, edge-based and Möller–Trumbore triangles). Wächter & Binder move each
///   coordinate a fixed 256 representable values along the normal, which assumes the hit point's
///   error is a few ulps *of each coordinate*. A point on the ray from an origin `10⁷` away is
///   off the surface by `|t·d|·δt`, far more than 256 ulps of a small coordinate: the spawned
///   origin stays behind the surface and the oracle confirms the re-hit
///   (`int_offset_leaves_a_far_hit_on_a_plane_behind_it`). On a sliver whose vertices mix
///   magnitudes of 1 and 10⁷ the push lands in the small coordinate while the error along the
///   normal comes from the large ones through the plane's slope: the push is 40× shorter than the
///   error box, and Möller–Trumbore's own rounding at the new origin reports false hits
///   (`int_offset_fails_on_a_sliver_of_mixed_magnitudes`). (The watertight triangle rejects such
///   origins by its conservative `t` test, and Haines' sphere re-projects its point to within a
///   few ulps of each coordinate: both are asserted clean.)
/// - `error-bound` × the plane-based, edge-based and Möller–Trumbore triangles. The origin is
///   pushed correctly out of the error box (the oracle confirms none of these re-hits), but the
///   next intersection's own rounding error — `t` from `n·(v0 − o)` with a far vertex `v0` —
///   exceeds that push, and without a conservative `t` test the formulation reports a false hit
///   at a tiny `t` (`error_bound_needs_a_conservative_t_test`). pbrt-v4 pairs this offset with
///   the watertight test for this reason; so must users.
/// - `int-offset` × the quadric: as for the planes, a fixed number of ulps is not the error box.
///   (Its `error-bound` offset reads a certified bound, `shapes::quadric`, and is asserted clean.)
const KNOWN_REHITS: &[(&str, &str)] = &[
    ("plane/hesse", "int-offset"),
    ("plane/point-normal", "int-offset"),
    ("disc/hesse", "int-offset"),
    ("disc/point-normal", "int-offset"),
    ("sphere/algebraic", "int-offset"),
    ("sphere/geometric", "int-offset"),
    ("quadric/clipped", "int-offset"),
    ("quadric/object", "int-offset"),
    ("triangle/plane-based", "int-offset"),
    ("triangle/edge-based", "int-offset"),
    ("triangle/moller-trumbore", "int-offset"),
    ("triangle/plane-based", "error-bound"),
    ("triangle/edge-based", "error-bound"),
    ("triangle/moller-trumbore", "error-bound"),
];

fn known(f: Formulation, s: OffsetStrategy) -> bool {
    KNOWN_REHITS
        .iter()
        .any(|(ff, ss)| *ff == f.name() && *ss == s.to_string())
}

/// Per (formulation, strategy): spawned rays, re-hits, oracle-confirmed re-hits, and the first
/// re-hitting case.
#[derive(Default)]
struct Cell {
    spawned: u64,
    rehits: u64,
    confirmed: u64,
    first: Option<String>,
}

/// The strategies that must not re-hit (outside [`KNOWN_REHITS`]).
fn must_be_clean(f: Formulation, s: OffsetStrategy) -> bool {
    matches!(
        s,
        OffsetStrategy::ErrorBound | OffsetStrategy::IntOffset | OffsetStrategy::SkipSelf
    ) && !known(f, s)
}

/// The spawned rays of one case: [`DIRECTIONS`] random unit directions, then as many shadow rays
/// to points `10^U(−8, 8)` away along random directions (pbrt-v4's `SpawnRayTo` targets are
/// `pExp` points).
fn directions(seed: u64) -> Vec<([f64; 3], Option<f64>)> {
    let mut rng = st::rng(seed);
    (0..2 * DIRECTIONS)
        .map(|i| {
            let w = random_unit(&mut rng);
            let to = (i >= DIRECTIONS).then(|| 10f64.powf(rng.random_range(-8.0..8.0)));
            (w, to)
        })
        .collect()
}

/// Spawns every direction of `dirs` from `dep` with strategy `s`: (rays spawned, re-hits,
/// re-hits the oracle confirms).
fn count_rehits<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    dep: &raycheck::probe::experiments::Departure<R>,
    dirs: &[([f64; 3], Option<f64>)],
    s: OffsetStrategy,
) -> (u64, u64, u64) {
    let (mut spawned, mut rehits, mut confirmed) = (0, 0, 0);
    for &(w, to) in dirs {
        match respawn(shape, f, dep, w, s, to) {
            Respawn::Excluded => {}
            Respawn::Clean => spawned += 1,
            Respawn::Rehit { confirmed: c } => {
                spawned += 1;
                rehits += 1;
                confirmed += u64::from(c);
            }
        }
    }
    (spawned, rehits, confirmed)
}

/// The re-intersection experiment for one shape kind in `R`: a property over random extreme
/// primitives (no re-hit for the must-be-clean strategies, shrinking to the minimal primitive on
/// failure), whose runs also fill the table printed at the end; then the `none` evidence and the
/// known re-hits are asserted on the totals.
fn reintersection<R: Real>(kind: ShapeKind, cases: u32) {
    let (table, departures) = reintersection_run::<R>(kind, cases, &depart::<R>);
    let (tried, hit) = departures
        .values()
        .fold((0, 0), |(a, b), (t, h)| (a + t, b + h));
    // The table.
    let rows: Vec<Vec<String>> = table
        .iter()
        .map(|((f, s), c)| {
            vec![
                f.name().to_string(),
                s.clone(),
                c.spawned.to_string(),
                format!("{} ({})", percent(c.rehits, c.spawned), c.rehits),
                format!("{} of them confirmed", c.confirmed),
            ]
        })
        .collect();
    println!(
        "re-intersection, {kind:?}, {} ({hit} departing hits of {tried} first rays)\n{}",
        R::NAME,
        markdown(
            &["formulation", "offset", "spawned", "re-hits", "oracle"],
            &rows
        )
    );
    for ((f, s), c) in &table {
        if let Some(first) = &c.first {
            println!("first re-hit, {f} with {s} in {}: {first}", R::NAME);
        }
    }
    // The evidence that the test can fail: without an offset, spawned rays re-hit. A box's hit
    // point is snapped exactly onto the face, so `none` is clean there (and asserted so).
    let none_rehits: u64 = table
        .iter()
        .filter(|((_, s), _)| s == "none")
        .map(|(_, c)| c.rehits)
        .sum();
    if kind == ShapeKind::Box {
        assert_eq!(
            none_rehits, 0,
            "box: none re-hits, though the hit point is on the face"
        );
    } else {
        assert!(
            none_rehits > 0,
            "{kind:?} in {}: no re-hit without an offset: the experiment cannot fail",
            R::NAME
        );
    }
    // Enough first rays depart, and enough spawned rays are provably outgoing.
    assert_scope(
        "re-intersection",
        R::NAME,
        &reintersection_scope(kind, &table, &departures),
        REINTERSECTION_MINIMA,
    );
}

/// How a case departs from its first hit: [`depart`], or a broken variant of it.
type DepartFn<'a, R> = &'a dyn Fn(&Shape<R>, Formulation, &Ray<R>) -> Option<Departure<R>>;

/// The re-hit table of one kind, and per formulation (first rays tried, departing hits).
type Reintersection = (
    BTreeMap<(Formulation, String), Cell>,
    BTreeMap<Formulation, (u64, u64)>,
);

/// The re-intersection property over `cases` random extreme primitives of `kind`, departing with
/// `leave` ([`depart`] in the suite): no re-hit for the must-be-clean strategies (shrinking to
/// the minimal primitive on failure); returns the table and the departures.
fn reintersection_run<R: Real>(
    kind: ShapeKind,
    cases: u32,
    leave: DepartFn<'_, R>,
) -> Reintersection {
    let formulations: Vec<Formulation> = Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == kind)
        .collect();
    let table: RefCell<BTreeMap<(Formulation, String), Cell>> = RefCell::new(BTreeMap::new());
    let departures: RefCell<BTreeMap<Formulation, (u64, u64)>> = RefCell::new(BTreeMap::new());
    // The same cases in every precision (the seed comes from the name), so the tables compare.
    let name = format!("reintersection/{kind:?}");
    let strategy = (extreme_query(kind), any::<u64>());
    st::check(&name, cases, &strategy, |((shape64, ray64), seed)| {
        let shape: Shape<R> = shape64.cast();
        let first: Ray<R> = ray64.cast();
        for &f in &formulations {
            // Step 1: the first hit, and the side secondary rays leave on.
            departures.borrow_mut().entry(f).or_default().0 += 1;
            let Some(dep) = leave(&shape, f, &first) else {
                continue;
            };
            departures.borrow_mut().entry(f).or_default().1 += 1;
            // Step 2: spawn from it with every strategy, the same directions for all.
            let dirs = directions(seed);
            for s in OffsetStrategy::ALL {
                let (spawned, rehits, confirmed) = count_rehits(&shape, f, &dep, &dirs, s);
                let mut t = table.borrow_mut();
                let cell = t.entry((f, s.to_string())).or_default();
                cell.spawned += spawned;
                cell.rehits += rehits;
                cell.confirmed += confirmed;
                if rehits > 0 && cell.first.is_none() {
                    cell.first = Some(format!("{shape64:?}, first ray {ray64:?}, seed {seed}"));
                }
                // Step 3: the property.
                prop_assert!(
                    !must_be_clean(f, s) || rehits == 0,
                    "{f} in {} with {s}: {rehits} re-hits of {spawned} spawned rays\n shape {shape:?}\n first ray {first:?}\n hit {:?}",
                    R::NAME,
                    dep.hit
                );
            }
        }
        Ok(())
    });
    (table.into_inner(), departures.into_inner())
}

/// The in-scope rows of one kind: per formulation, the first rays that depart (the rest miss,
/// hit a convex shape from inside, or have an error box as large as the shape), and the spawned
/// rays that are provably outgoing (`respawn`'s exclusions: within the cone of the normal's
/// uncertainty, or a target too close to the surface) — counted with `none`; the exclusions
/// come before the strategy acts, so they are the same for all.
fn reintersection_scope(
    kind: ShapeKind,
    table: &BTreeMap<(Formulation, String), Cell>,
    departures: &BTreeMap<Formulation, (u64, u64)>,
) -> Vec<ScopeCount> {
    let mut out = Vec::new();
    for (f, &(tried, hit)) in departures {
        out.push(ScopeCount {
            family: format!("{kind:?}"),
            column: format!("{f} departs"),
            total: tried,
            in_scope: hit,
        });
        let spawned = table
            .get(&(*f, "none".to_string()))
            .map_or(0, |c| c.spawned);
        out.push(ScopeCount {
            family: format!("{kind:?}"),
            column: format!("{f} spawns"),
            total: hit * 2 * DIRECTIONS as u64,
            in_scope: spawned,
        });
    }
    out
}

/// Minimum in-scope fractions of the re-intersection experiment, per precision [f32, f64, mp53,
/// mp256]: half the measured fraction, rounded down to 3 decimals (measured with `cargo test
/// --release --test acne -- --nocapture`, beside each row). A `depart` that lets nothing depart,
/// or a cone that excludes every direction, fails them
/// (`reintersection_minima_catch_a_departure_that_drops_everything`).
const REINTERSECTION_MINIMA: &[ScopeMin] = &[
    // measured f32 0.957, f64 0.992, mp53 0.992, mp256 0.992
    ("Box", "box/slabs departs", [0.478, 0.496, 0.496, 0.496]),
    // measured f32 0.792, f64 0.994, mp53 0.994, mp256 1.000
    ("Box", "box/slabs spawns", [0.396, 0.496, 0.496, 0.5]),
    // measured f32 0.992, f64 0.992, mp53 0.992, mp256 0.992
    (
        "Box",
        "box/robust-slabs departs",
        [0.496, 0.496, 0.496, 0.496],
    ),
    // measured f32 0.791, f64 0.994, mp53 0.994, mp256 1.000
    ("Box", "box/robust-slabs spawns", [0.395, 0.496, 0.496, 0.5]),
    // measured f32 0.734, f64 1.000, mp53 1.000, mp256 1.000
    ("Disc", "disc/hesse departs", [0.367, 0.5, 0.5, 0.5]),
    // measured f32 0.767, f64 0.989, mp53 0.989, mp256 1.000
    ("Disc", "disc/hesse spawns", [0.383, 0.494, 0.494, 0.5]),
    // measured f32 0.777, f64 1.000, mp53 1.000, mp256 1.000
    ("Disc", "disc/point-normal departs", [0.388, 0.5, 0.5, 0.5]),
    // measured f32 0.766, f64 0.989, mp53 0.989, mp256 1.000
    (
        "Disc",
        "disc/point-normal spawns",
        [0.383, 0.494, 0.494, 0.5],
    ),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("Plane", "plane/hesse departs", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.764, f64 0.988, mp53 0.988, mp256 1.000
    ("Plane", "plane/hesse spawns", [0.382, 0.494, 0.494, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("Plane", "plane/point-normal departs", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.765, f64 0.988, mp53 0.988, mp256 1.000
    (
        "Plane",
        "plane/point-normal spawns",
        [0.382, 0.494, 0.494, 0.5],
    ),
    // measured f32 0.115, f64 0.602, mp53 0.602, mp256 0.807
    (
        "Quadric",
        "quadric/clipped departs",
        [0.057, 0.3, 0.3, 0.403],
    ),
    // measured f32 0.677, f64 0.857, mp53 0.857, mp256 1.000
    (
        "Quadric",
        "quadric/clipped spawns",
        [0.338, 0.428, 0.428, 0.5],
    ),
    // measured f32 0.115, f64 0.602, mp53 0.602, mp256 0.807
    (
        "Quadric",
        "quadric/object departs",
        [0.057, 0.3, 0.3, 0.403],
    ),
    // measured f32 0.677, f64 0.857, mp53 0.857, mp256 1.000
    (
        "Quadric",
        "quadric/object spawns",
        [0.338, 0.428, 0.428, 0.5],
    ),
    // measured f32 0.146, f64 0.643, mp53 0.643, mp256 0.955
    (
        "Sphere",
        "sphere/algebraic departs",
        [0.073, 0.321, 0.321, 0.477],
    ),
    // measured f32 0.697, f64 0.848, mp53 0.848, mp256 1.000
    (
        "Sphere",
        "sphere/algebraic spawns",
        [0.348, 0.424, 0.424, 0.5],
    ),
    // measured f32 0.232, f64 0.686, mp53 0.686, mp256 0.955
    (
        "Sphere",
        "sphere/geometric departs",
        [0.116, 0.342, 0.342, 0.477],
    ),
    // measured f32 0.619, f64 0.840, mp53 0.840, mp256 1.000
    (
        "Sphere",
        "sphere/geometric spawns",
        [0.309, 0.42, 0.42, 0.5],
    ),
    // measured f32 0.604, f64 0.955, mp53 0.955, mp256 0.955
    (
        "Sphere",
        "sphere/haines departs",
        [0.301, 0.477, 0.477, 0.477],
    ),
    // measured f32 0.769, f64 0.991, mp53 0.991, mp256 1.000
    ("Sphere", "sphere/haines spawns", [0.384, 0.495, 0.495, 0.5]),
    // measured f32 0.967, f64 1.000, mp53 1.000, mp256 1.000
    (
        "Triangle",
        "triangle/plane-based departs",
        [0.483, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.757, f64 0.994, mp53 0.994, mp256 1.000
    (
        "Triangle",
        "triangle/plane-based spawns",
        [0.378, 0.496, 0.496, 0.5],
    ),
    // measured f32 0.982, f64 1.000, mp53 1.000, mp256 1.000
    (
        "Triangle",
        "triangle/edge-based departs",
        [0.491, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.758, f64 0.994, mp53 0.994, mp256 1.000
    (
        "Triangle",
        "triangle/edge-based spawns",
        [0.378, 0.496, 0.496, 0.5],
    ),
    // measured f32 0.988, f64 1.000, mp53 1.000, mp256 1.000
    (
        "Triangle",
        "triangle/moller-trumbore departs",
        [0.494, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.758, f64 0.994, mp53 0.994, mp256 1.000
    (
        "Triangle",
        "triangle/moller-trumbore spawns",
        [0.378, 0.496, 0.496, 0.5],
    ),
    // measured f32 0.986, f64 1.000, mp53 1.000, mp256 1.000
    (
        "Triangle",
        "triangle/watertight departs",
        [0.493, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.758, f64 0.994, mp53 0.994, mp256 1.000
    (
        "Triangle",
        "triangle/watertight spawns",
        [0.378, 0.496, 0.496, 0.5],
    ),
];

/// The broken variants (issue 11, 3c): a departure that drops every first hit, and one whose
/// excluded cone leaves no direction provably outgoing. The property then checks nothing and
/// passes; the minima report every guarded row of the kind (run on a few cases per kind).
fn reintersection_minima_catch_a_departure_that_drops_everything<R: Real>() {
    let nothing = |_: &Shape<R>, _: Formulation, _: &Ray<R>| None;
    let no_cone = |s: &Shape<R>, f: Formulation, r: &Ray<R>| {
        depart(s, f, r).map(|mut d| {
            d.min_cos = 1.0 - 1e-300;
            d
        })
    };
    for kind in ShapeKind::ALL {
        for (what, leave, suffix) in [
            ("nothing departs", &nothing as DepartFn<'_, R>, " departs"),
            (
                "no direction outgoing",
                &no_cone as DepartFn<'_, R>,
                " spawns",
            ),
        ] {
            let (table, departures) = reintersection_run::<R>(kind, 8, leave);
            let rows = reintersection_scope(kind, &table, &departures);
            let short = support::scope_shortfalls(R::NAME, &rows, REINTERSECTION_MINIMA);
            let guarded = REINTERSECTION_MINIMA
                .iter()
                .filter(|m| {
                    m.0 == format!("{kind:?}")
                        && m.1.ends_with(suffix)
                        && support::minimum(m, R::NAME) > 0.0
                })
                .count();
            let caught = short
                .iter()
                .filter(|m| m.contains(suffix) && m.contains("in scope"))
                .count();
            assert!(guarded > 0, "{kind:?}: no guarded{suffix} row");
            assert_eq!(caught, guarded, "{kind:?}, {what}: {short:#?}");
        }
    }
}

fn sphere_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Sphere, 512);
}
fn plane_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Plane, 512);
}
fn disc_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Disc, 512);
}
fn triangle_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Triangle, 512);
}
fn box_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Box, 256);
}
fn quadric_reintersection<R: Real>() {
    reintersection::<R>(ShapeKind::Quadric, 512);
}

/// Re-hits of one minimal case in `f64` with formulation `f` and strategy `s`, with the seed-0
/// directions the property used: (spawned, re-hits, confirmed).
fn minimal_case(
    shape: Shape<f64>,
    ray: Ray<f64>,
    f: Formulation,
    s: OffsetStrategy,
) -> (u64, u64, u64) {
    let dep = depart(&shape, f, &ray).expect("the first ray hits");
    count_rehits(&shape, f, &dep, &directions(0), s)
}

/// Regression (minimal input of `plane_reintersection` in f64): the textbook plane hit from
/// 1.5·10⁷ away. The hit point `o + t·d` is ~2·10⁻⁹ off the plane (its a-posteriori bound says
/// so), while 256 ulps of its coordinates (≈ 1 to 300) are ≈ 10⁻¹¹: `int-offset` leaves every
/// spawned origin behind the plane (the oracle confirms every re-hit); `error-bound`, which
/// reads the bound, clears it.
#[test]
fn int_offset_leaves_a_far_hit_on_a_plane_behind_it() {
    use raycheck::shapes::Plane;
    use raycheck::shapes::PlaneMethod;
    // Found as the Hesse plane n·x = 1.6428960826166112; given here by the point n·dist on it.
    let n = [-0.598314534656354, 0.8012613291673014, 0.0];
    let dist = 1.6428960826166112;
    let plane = Shape::Plane(Plane::from_parts(
        Vec3::from_f64(n.map(|c| c * dist)),
        Vec3::from_f64(n),
    ));
    let ray = Ray::from_f64(
        [1.0, 14966577.039264577, 1.0],
        [0.0, -14966574.24216139, 296.95358721687103],
    );
    let (n, rehits, confirmed) = minimal_case(
        plane.clone(),
        ray.clone(),
        Formulation::Plane(PlaneMethod::Hesse),
        OffsetStrategy::IntOffset,
    );
    assert!(
        rehits > 0 && confirmed == rehits,
        "{rehits}/{n} re-hits, {confirmed} confirmed"
    );
    let (_, rehits, _) = minimal_case(
        plane,
        ray,
        Formulation::Plane(PlaneMethod::Hesse),
        OffsetStrategy::ErrorBound,
    );
    assert_eq!(rehits, 0);
}

/// Regression (minimal input of `triangle_reintersection` in f64): a sliver with vertices at
/// |x| ≈ 1 and |y|, |z| up to 1.3·10⁷, normal ≈ −x, hit by Möller–Trumbore on the wrong side of
/// the plane (`none` re-hits, confirmed). `int-offset` pushes x by 255 ulps of x ≈ 0.12
/// (≈ 3·10⁻¹⁵) while the error box's extent along the normal, from y and z through the plane's
/// slope, is ≈ 1.3·10⁻¹³. From Möller–Trumbore's hit point the push crosses the exact plane (no
/// re-hit is confirmed) but stays within its rounding error at the new origin, which reports
/// false hits. From the watertight test's hit point it does not cross it: the re-hits are real
/// (every one confirmed by the oracle). The watertight test used to hide them by rejecting
/// their `t` as uncertified in f64; its second certification, in `Mp<113>`, proves them positive.
/// `error-bound`'s full push is clean with either.
#[test]
fn int_offset_fails_on_a_sliver_of_mixed_magnitudes() {
    let tri = Shape::Triangle(
        Triangle::new(
            Vec3::from_f64([1.0, -62264.64993597958, -1.0]),
            Vec3::from_f64([4.598695666386963e-6, 13489622.693796132, 7100495.176388804]),
            Vec3::from_f64([1.2599119391504752, 0.00013425725967322965, 1.0]),
        )
        .unwrap(),
    );
    let ray = Ray::from_f64(
        [37667.37861739565, 1.0, 1.0],
        [
            -0.002739209324067577,
            0.8848713984281258,
            0.4658273338653842,
        ],
    );
    let mt = Formulation::Triangle(TriangleMethod::MollerTrumbore);
    let wt = Formulation::Triangle(TriangleMethod::Watertight);
    let (n, rehits, confirmed) = minimal_case(tri.clone(), ray.clone(), mt, OffsetStrategy::None);
    assert!(
        rehits > 0 && confirmed == rehits,
        "none: {rehits}/{n} re-hits, {confirmed} confirmed"
    );
    let (n, rehits, confirmed) =
        minimal_case(tri.clone(), ray.clone(), mt, OffsetStrategy::IntOffset);
    assert!(
        rehits > 0 && confirmed == 0,
        "{rehits}/{n} re-hits, {confirmed} confirmed"
    );
    let (n, rehits, confirmed) =
        minimal_case(tri.clone(), ray.clone(), wt, OffsetStrategy::IntOffset);
    assert!(
        rehits > 0 && confirmed == rehits,
        "watertight: {rehits}/{n} re-hits, {confirmed} confirmed"
    );
    assert_eq!(
        minimal_case(tri.clone(), ray.clone(), mt, OffsetStrategy::ErrorBound).1,
        0
    );
    assert_eq!(minimal_case(tri, ray, wt, OffsetStrategy::ErrorBound).1, 0);
}

/// Regression (minimal input of `triangle_reintersection` in `Mp<53>`, identical in f64): a
/// sliver with a vertex at y ≈ 5.7·10⁵, hit near y ≈ 1.7·10⁴ with normal ≈ −x. `error-bound`
/// pushes the origin out of the error box (no re-hit is confirmed by the oracle), but the
/// plane-based formulation computes the spawned ray's `t` from `n·(v0 − o)` with that far
/// vertex, whose rounding error (≈ 10⁻¹¹) dwarfs the push (≈ 10⁻¹⁵): false hits at tiny `t`.
/// The watertight test's conservative `t` check rejects them.
#[test]
fn error_bound_needs_a_conservative_t_test() {
    let tri = Shape::Triangle(
        Triangle::new(
            Vec3::from_f64([1.0, 574513.0343804618, 105.288159075697]),
            Vec3::from_f64([
                -0.18008962722263275,
                16296.305002964642,
                5.536789411595621e-6,
            ]),
            Vec3::from_f64([1.0, 0.04585029128009747, 2.8839281827953824]),
        )
        .unwrap(),
    );
    let ray = Ray::from_f64(
        [7.182628877063234e-7, 1.0, -1.0],
        [0.3888830274666655, 16500.61448753454, 3.8275669491768616],
    );
    let pb = Formulation::Triangle(TriangleMethod::PlaneBased);
    let wt = Formulation::Triangle(TriangleMethod::Watertight);
    let (n, rehits, confirmed) =
        minimal_case(tri.clone(), ray.clone(), pb, OffsetStrategy::ErrorBound);
    assert!(
        rehits > 0 && confirmed == 0,
        "{rehits}/{n} re-hits, {confirmed} confirmed"
    );
    assert_eq!(minimal_case(tri, ray, wt, OffsetStrategy::ErrorBound).1, 0);
}

per_precision!(
    reintersection_minima_catch_a_departure_that_drops_everything,
    sphere_reintersection,
    plane_reintersection,
    disc_reintersection,
    triangle_reintersection,
    box_reintersection,
    quadric_reintersection,
);

/// Gaps tried, from 10⁻¹⁴ to 1 in half decades.
fn gaps() -> Vec<f64> {
    (0..=28)
        .map(|k| 10f64.powf(-14.0 + 0.5 * f64::from(k)))
        .collect()
}

/// Distances of the two surfaces from the origin.
const MAGNITUDES: [f64; 3] = [1.0, 1e3, 1e6];

/// Trials per (gap, magnitude).
const GAP_TRIALS: u64 = 48;

/// For one precision: per strategy and magnitude, the smallest gap handled — the smallest `g` of
/// the grid such that at `g` and at every larger gap all valid trials were blocked (a gap with no
/// valid trial, because `R` cannot represent two separate parallel triangles there, breaks the
/// run). `None` when not even the largest gap is handled.
fn smallest_gaps<R: Real>() -> GapTable {
    let mut out = BTreeMap::new();
    let gaps = gaps();
    for (mi, &magnitude) in MAGNITUDES.iter().enumerate() {
        // failures[strategy][gap], valid[gap]
        let mut failures = vec![vec![0u64; gaps.len()]; OffsetStrategy::ALL.len()];
        let mut valid = vec![vec![0u64; gaps.len()]; OffsetStrategy::ALL.len()];
        for (gi, &g) in gaps.iter().enumerate() {
            let mut rng = st::rng(st::name_seed("gaps") ^ ((mi as u64) << 32) ^ gi as u64);
            for _ in 0..st::scaled(GAP_TRIALS) {
                // Two parallel unit triangles, `g` apart along their normal, somewhere at
                // `magnitude` from the origin, randomly oriented.
                let rot = random_rotation(&mut rng);
                let c = random_unit(&mut rng).map(|x| x * magnitude);
                let n = mesh::rotate(&rot, [0.0, 0.0, 1.0]);
                let corner = |p: [f64; 3], lift: f64| {
                    let r = mesh::rotate(&rot, p);
                    Vec3::<R>::from_f64(std::array::from_fn(|i| c[i] + r[i] + n[i] * lift))
                };
                let local = [[-1.0, -1.0, 0.0], [2.0, -1.0, 0.0], [-1.0, 2.0, 0.0]];
                let Ok(a) = Triangle::new(
                    corner(local[0], 0.0),
                    corner(local[1], 0.0),
                    corner(local[2], 0.0),
                ) else {
                    continue;
                };
                let Ok(b) = Triangle::new(
                    corner(local[0], g),
                    corner(local[1], g),
                    corner(local[2], g),
                ) else {
                    continue;
                };
                // The viewer below a, the light above b.
                let aim = [
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    0.0,
                ];
                let from = [
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    -3.0,
                ];
                let light = [
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    5.0,
                ];
                let (o, target, l) = (corner(from, 0.0), corner(aim, 0.0), corner(light, 0.0));
                let primary = Ray::new(o.clone(), &target - &o);
                let a = Shape::Triangle(a);
                for (si, s) in OffsetStrategy::ALL.into_iter().enumerate() {
                    let f = Formulation::Triangle(TriangleMethod::Watertight);
                    match gap_blocked(&a, f, &b, TriangleMethod::Watertight, &primary, &l, s) {
                        None => {}
                        Some(blocked) => {
                            valid[si][gi] += 1;
                            failures[si][gi] += u64::from(!blocked);
                        }
                    }
                }
            }
        }
        for (si, s) in OffsetStrategy::ALL.into_iter().enumerate() {
            let mut smallest = None;
            for gi in (0..gaps.len()).rev() {
                if valid[si][gi] == 0 || failures[si][gi] > 0 {
                    break;
                }
                smallest = Some(gaps[gi]);
            }
            out.insert((s.to_string(), mi as u64), smallest);
        }
    }
    out
}

fn fmt_gap(g: Option<f64>) -> String {
    g.map_or("> 1".into(), |g| format!("{g:.0e}"))
}

/// Over-offsetting: the smallest gap between two parallel surfaces each strategy still handles
/// (the shadow ray from one is blocked by the other), per precision and distance from the origin,
/// printed as a table; asserted: the monotonic facts any sound strategy obeys.
#[test]
fn smallest_gap_handled_per_strategy() {
    let t32 = smallest_gaps::<f32>();
    let t64 = smallest_gaps::<f64>();
    let mut rows = Vec::new();
    for s in OffsetStrategy::ALL {
        let mut r = vec![s.to_string()];
        for t in [&t32, &t64] {
            for mi in 0..MAGNITUDES.len() {
                r.push(fmt_gap(t[&(s.to_string(), mi as u64)]));
            }
        }
        rows.push(r);
    }
    println!(
        "smallest gap handled (two parallel watertight triangles; a shadow ray from one must be blocked by the other)\n{}",
        markdown(
            &[
                "offset", "f32 at 1", "f32 at 1e3", "f32 at 1e6", "f64 at 1", "f64 at 1e3",
                "f64 at 1e6"
            ],
            &rows
        )
    );
    let violations = gap_table_violations(&t32, &t64);
    assert!(violations.is_empty(), "{violations:#?}");
}

/// A gap table: per (strategy, magnitude index), the smallest gap handled ([`smallest_gaps`]).
type GapTable = BTreeMap<(String, u64), Option<f64>>;

/// Whether a strategy must handle some gap of the grid (≤ 1) in `precision` at magnitude index
/// `mi`: every strategy whose offset at that distance is below the largest gap. Not expected:
/// `scaled` and `int-offset` in f32 at 1e6, whose offsets there exceed 1 (scaled: 1e-4·|p| ≈
/// 100; int-offset: 256 f32 ulps of a coordinate of 1e6, 256 × 0.0625 = 16).
fn blocking_expected(precision: &str, strategy: &str, mi: u64) -> bool {
    !(precision == "f32" && mi == 2 && ["scaled", "int-offset"].contains(&strategy))
}

/// The facts a sound set of offset strategies obeys, checked on the tables of both precisions;
/// returns every violation. Where blocking is expected ([`blocking_expected`]) the smallest gap
/// handled must be finite — a table in which no gap is ever blocked would otherwise pass every
/// comparison below as `∞ ≤ ∞`.
fn gap_table_violations(t32: &GapTable, t64: &GapTable) -> Vec<String> {
    let mut v = Vec::new();
    for (t, p) in [(t32, "f32"), (t64, "f64")] {
        for s in OffsetStrategy::ALL {
            for mi in 0..MAGNITUDES.len() as u64 {
                if blocking_expected(p, &s.to_string(), mi) && t[&(s.to_string(), mi)].is_none() {
                    v.push(format!(
                        "{p}: {s} blocks no gap up to 1 at magnitude {:e}",
                        MAGNITUDES[mi as usize]
                    ));
                }
            }
        }
    }
    // `None` (no gap handled) is +∞ in the comparisons; the finiteness above makes them bite.
    let get = |t: &GapTable, s: &str, mi: u64| t[&(s.to_string(), mi)].unwrap_or(f64::INFINITY);
    let mut check = |ok: bool, what: String| {
        if !ok {
            v.push(what);
        }
    };
    for (t, p) in [(t32, "f32"), (t64, "f64")] {
        // Epsilon cannot handle gaps much below its own 1e-4, at any scale.
        check(
            get(t, "epsilon", 0) >= 1e-5,
            format!("{p}: epsilon handles {}", get(t, "epsilon", 0)),
        );
        // The error bound, which scales with the coordinates, needs larger gaps farther out, and
        // so does the scaled epsilon.
        for s in ["error-bound", "scaled"] {
            for mi in 1..MAGNITUDES.len() as u64 {
                check(
                    get(t, s, mi) >= get(t, s, mi - 1),
                    format!(
                        "{p}: {s} handles a smaller gap at magnitude index {mi} than at {}",
                        mi - 1
                    ),
                );
            }
        }
        // int-offset too, once past its near-origin rule: within 1/32 of a coordinate plane it
        // adds a constant n/65536 ≈ 1.5e-5 instead, which over-offsets at unit scale (the f64
        // table shows 1e-5 at 1 against 1e-10 at 1e3).
        check(
            get(t, "int-offset", 2) >= get(t, "int-offset", 1),
            format!("{p}: int-offset"),
        );
        check(
            get(t, "int-offset", 0) >= 1e-6,
            format!("{p}: int-offset near the origin"),
        );
        // No offset at all handles at least the gaps the error bound handles.
        for mi in 0..MAGNITUDES.len() as u64 {
            check(
                get(t, "none", mi) <= get(t, "error-bound", mi),
                format!("{p}: none vs error-bound at magnitude index {mi}"),
            );
        }
    }
    // At unit scale the error bound handles gaps far below epsilon's fixed 1e-4: six orders of
    // magnitude in f64, more than one in f32. (In f32 the blocker is then at t ≈ 1e-6, below the
    // watertight test's conservative bound δt in f32; its second certification in f64 accepts
    // it, so the floor is the offset itself — before that certification existed every strategy
    // met the same ≈ 3e-5 floor in f32.)
    check(
        get(t64, "error-bound", 0) <= get(t64, "epsilon", 0) * 1e-6,
        "f64: error-bound vs epsilon at 1".into(),
    );
    check(
        get(t32, "error-bound", 0) <= get(t32, "epsilon", 0) * 0.1,
        "f32: error-bound vs epsilon at 1".into(),
    );
    // More precision, smaller gaps.
    for mi in 0..MAGNITUDES.len() as u64 {
        check(
            get(t64, "error-bound", mi) <= get(t32, "error-bound", mi),
            format!("error-bound f64 vs f32 at magnitude index {mi}"),
        );
    }
    v
}

/// The weak variant: a strategy set under which no shadow ray is ever blocked (every cell
/// `None`, as a spawn that always leaks would give) passed every comparison before the
/// finiteness requirement (`∞ ≤ ∞`); now each expected cell is reported.
#[test]
fn gap_checks_catch_a_table_where_nothing_is_blocked() {
    let mut never = GapTable::new();
    for s in OffsetStrategy::ALL {
        for mi in 0..MAGNITUDES.len() as u64 {
            never.insert((s.to_string(), mi), None);
        }
    }
    let v = gap_table_violations(&never, &never);
    let expected = (0..2)
        .flat_map(|p| {
            OffsetStrategy::ALL.into_iter().flat_map(move |s| {
                (0..MAGNITUDES.len() as u64)
                    .filter(move |&mi| blocking_expected(["f32", "f64"][p], &s.to_string(), mi))
            })
        })
        .count();
    assert_eq!(v.len(), expected, "{v:#?}");
    println!("{} violations, e.g. {}", v.len(), v[0]);
    // One strategy leaking everywhere is caught as well, naming it.
    let mut t64 = smallest_gaps::<f64>();
    for mi in 0..MAGNITUDES.len() as u64 {
        t64.insert(("error-bound".into(), mi), None);
    }
    let t32 = smallest_gaps::<f32>();
    let v = gap_table_violations(&t32, &t64);
    assert!(
        v.iter()
            .any(|m| m.contains("f64: error-bound blocks no gap")),
        "{v:#?}"
    );
}
