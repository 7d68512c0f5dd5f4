//! The precision experiments, one function per question, shared by `raycheck probe` and the
//! property suites (`tests/watertight.rs`, `tests/acne.rs`, `tests/bounds.rs`):
//!
//! - **leaks** ([`mesh_hit`]): does a ray from strictly inside a closed mesh hit it?
//! - **re-hits** ([`depart`], [`respawn`]): does a ray spawned from a hit into the outgoing
//!   hemisphere hit the same primitive again, where the geometry allows no second hit?
//! - **light leaks through thin gaps** ([`gap_blocked`]): is a shadow ray from one of two
//!   parallel surfaces blocked by the other?
//! - **sound bounds** ([`error_box_meets_surface`]): does a hit's error box
//!   `[p − p_error, p + p_error]` contain a point of the exact surface? And
//!   ([`error_box_contains_exact_hit`]) does it contain the exact hit point `o + t_exact·d`?
//!
//! Every answer that can be decided exactly is decided exactly (rationals); where an experiment
//! needs a judgement (which directions count as "outgoing" for a curved surface) the rule is
//! stated where it is made.

use std::cmp::Ordering;

use rug::Rational;

use crate::geometry::{Ray, Vec3};
use crate::offset::OffsetStrategy;
use crate::oracle::rational::{self, Q3};
use crate::oracle::{exact_hit, ExactT};
use crate::real::Real;
use crate::shapes::{Formulation, Hit, Shape, Triangle, TriangleMethod};

/// True when any of `tris` reports a hit for `ray` in `(0, ∞)` with formulation `m`: the
/// brute-force closest-hit question, reduced to "hit at all".
#[must_use]
pub fn mesh_hit<R: Real>(tris: &[Triangle<R>], m: TriangleMethod, ray: &Ray<R>) -> bool {
    let (t_min, t_max) = (R::zero(), R::infinity());
    tris.iter()
        .any(|t| t.intersect(m, ray, &t_min, &t_max).is_some())
}

/// A hit to spawn secondary rays from, with the side they leave on.
#[derive(Clone, Debug)]
pub struct Departure<R: Real> {
    /// The formulation's hit.
    pub hit: Hit<R>,
    /// The unit normal turned towards the side the first ray came from (the outgoing side),
    /// in `f64`.
    pub n_out: [f64; 3],
    /// Directions `w` count as outgoing only when `w · n_out ≥ min_cos`. 0 for flat primitives
    /// and boxes (where the hit point's normal is exact); for curved ones the cone within which
    /// the computed normal may differ from the true one at the true hit point is excluded (see
    /// [`depart`]).
    pub min_cos: f64,
}

/// Intersects `first` with `shape` using `f` and prepares to spawn from the hit.
///
/// `None` when the ray misses, and for closed convex shapes (spheres, boxes, ellipsoidal
/// quadrics) hit from the inside: leaving such a hit into the ray's hemisphere goes back into the
/// shape, where a second hit is legitimate.
///
/// The "no second hit is possible" argument: a ray that leaves a point of a plane into one open
/// half-space never meets that plane again (planes, discs, triangles); a ray that leaves a point
/// of a convex body's boundary with `w · n > 0` (outward normal at that point) never meets the
/// body. For boxes the computed point lies exactly on a face and the face normal is exact. For
/// spheres and quadrics the computed normal is the normal at the computed point, not at the exact
/// surface point within the error box; the two differ by at most about `|p_error| · κ` radians
/// (`κ` the curvature, `1/r` for a sphere), so directions within 4× that of the tangent plane
/// (plus 16 ulps of `R` for the rounding of the normal itself) are excluded (`min_cos`).
#[must_use]
pub fn depart<R: Real>(shape: &Shape<R>, f: Formulation, first: &Ray<R>) -> Option<Departure<R>> {
    let hit = shape.intersect(f, first, &R::zero(), &R::infinity())?;
    let n = hit.n.to_f64();
    let d = first.d.to_f64();
    let dn = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
    if !(n.iter().all(|c| c.is_finite()) && dn.is_finite()) || dn == 0.0 {
        return None;
    }
    let closed_convex = matches!(shape, Shape::Sphere(_) | Shape::Box(_) | Shape::Quadric(_));
    if closed_convex && dn > 0.0 {
        // Hit from inside (outward normal along the ray).
        return None;
    }
    let n_out = if dn < 0.0 { n } else { n.map(|c| -c) };
    let e = hit.p_error.to_f64();
    let e_len = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    let ulps = 16.0 * R::epsilon().to_f64();
    let min_cos = match shape {
        Shape::Sphere(s) => 4.0 * e_len / s.radius.to_f64() + ulps,
        Shape::Quadric(q) => {
            // Curvature ≤ |Hessian| / |∇Q|, the Hessian's norm bounded by its entries' sum.
            let c: Vec<f64> = q.coef.iter().map(Real::to_f64).collect();
            let hess = 2.0 * (c[0].abs() + c[1].abs() + c[2].abs())
                + 2.0 * (c[3].abs() + c[4].abs() + c[5].abs());
            let g = q.gradient(&hit.p).to_f64();
            let g_len = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            4.0 * e_len * hess / g_len + ulps
        }
        _ => 0.0,
    };
    if min_cos.is_nan() || min_cos >= 1.0 {
        // The error box is as large as the shape: no direction is provably outgoing.
        return None;
    }
    Some(Departure {
        hit,
        n_out,
        min_cos,
    })
}

/// The outcome of one spawned ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Respawn {
    /// The direction was not provably outgoing ([`Departure::min_cos`]); not counted.
    Excluded,
    /// No re-hit.
    Clean,
    /// The formulation hit the primitive again. `confirmed`: the spawned ray (as represented)
    /// truly meets the primitive, so the offset left the origin on the wrong side; otherwise the
    /// formulation's own decision was wrong (a false hit).
    Rehit {
        /// The oracle confirms the spawned ray meets the primitive.
        confirmed: bool,
    },
}

/// Spawns one ray from `dep` with `strategy` and tests it against the primitive it left.
///
/// `w` is a unit direction (turned into the outgoing hemisphere here). With `to_point`, the ray is
/// a shadow ray to `p + w·dist` (`spawn_to`, `t_max = 1 − ShadowEpsilon`), as pbrt-v4's
/// `SpawnRayTo`; otherwise an unbounded ray along `w` (`spawn`). A target too close to the
/// surface to be provably on its outgoing side (within 4× the error box's extent along the
/// normal or 4 ulps of the coordinates) is [`Respawn::Excluded`]: the segment to it may cross the
/// surface legitimately. `skip-self` rays ignore the primitive by construction and are always
/// clean.
#[must_use]
pub fn respawn<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    dep: &Departure<R>,
    w: [f64; 3],
    strategy: OffsetStrategy,
    to_point: Option<f64>,
) -> Respawn {
    let n = dep.n_out;
    let mut w = w;
    let mut c = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
    if c < 0.0 {
        w = w.map(|x| -x);
        c = -c;
    }
    if c == 0.0 || c < dep.min_cos {
        return Respawn::Excluded;
    }
    let wr = Vec3::<R>::from_f64(w);
    let spawn = match to_point {
        Some(dist) => {
            // The target must lie provably on the outgoing side of the exact surface, or the
            // segment to it may cross the surface legitimately: its height above the tangent
            // plane at p, dist·(w·n), must exceed the error box's extent along n plus the
            // rounding of the target itself (4× each).
            let e = dep.hit.p_error.to_f64();
            let extent: f64 = (0..3).map(|i| n[i].abs() * e[i]).sum();
            let p = dep.hit.p.to_f64();
            let mag = p.iter().fold(dist, |m, x| m.max(x.abs()));
            let round = mag * R::epsilon().to_f64();
            let clear = dist * c > 4.0 * (extent + round);
            if !clear {
                return Respawn::Excluded;
            }
            let target = dep.hit.p.add_scaled(&wr, &R::lit(dist));
            strategy.spawn_to(&dep.hit, 0, &target)
        }
        None => strategy.spawn(&dep.hit, 0, &wr),
    };
    if spawn.skip == Some(0) {
        return Respawn::Clean;
    }
    match shape.intersect(f, &spawn.ray, &spawn.t_min, &spawn.t_max) {
        None => Respawn::Clean,
        Some(_) => Respawn::Rehit {
            confirmed: exact_hit(shape, &spawn.ray, &spawn.t_min, &spawn.t_max).is_some(),
        },
    }
}

/// The exact hit point `o + t·d` of an exact rational `t`.
fn exact_point(o: &Q3, d: &Q3, t: &Rational) -> Q3 {
    rational::point_at(o, d, t)
}

/// Light leaking through a thin gap: a primary ray hits surface `a` (formulation `fa`); a shadow
/// ray spawned from that hit towards `light` with `strategy` must be blocked by surface `b`
/// (a triangle, formulation `fb`) whenever the exact geometry says `b` separates the exact hit
/// point from the light.
///
/// `Some(true)`: blocked, as it must be. `Some(false)`: the light leaks (the offset pushed the
/// origin past `b`, or the formulation missed). `None`: not a valid trial — the primary ray
/// missed `a`, the oracle finds no exact hit on `a`, or `b` as represented does not separate
/// the exact hit point from the light (the gap is below what `R` can represent there).
#[must_use]
pub fn gap_blocked<R: Real>(
    a: &Shape<R>,
    fa: Formulation,
    b: &Triangle<R>,
    fb: TriangleMethod,
    primary: &Ray<R>,
    light: &Vec3<R>,
    strategy: OffsetStrategy,
) -> Option<bool> {
    let hit = a.intersect(fa, primary, &R::zero(), &R::infinity())?;
    // The exact hit on a, and whether b exactly separates it from the light.
    let exact = exact_hit(a, primary, &R::zero(), &R::infinity())?;
    let ExactT::Rational(t) = &exact.t else {
        return None;
    };
    let (o, d) = (primary.o.to_rational()?, primary.d.to_rational()?);
    let p = exact_point(&o, &d, t);
    let lq = light.to_rational()?;
    let dir = rational::sub(&lq, &p);
    let vb = [
        b.v[0].to_rational()?,
        b.v[1].to_rational()?,
        b.v[2].to_rational()?,
    ];
    rational::triangle(&vb, &p, &dir, &Rational::new(), &Rational::from(1))?;
    let spawn = strategy.spawn_to(&hit, 0, light);
    Some(
        b.intersect(fb, &spawn.ray, &spawn.t_min, &spawn.t_max)
            .is_some(),
    )
}

/// The exact value of `x` as a rational (finite inputs only).
fn q<R: Real>(x: &R) -> Option<Rational> {
    x.to_rational()
}

/// The eight corners of the box `[p − e, p + e]`, exactly.
fn corners(p: &Q3, e: &Q3) -> Vec<Q3> {
    (0..8)
        .map(|k| {
            std::array::from_fn(|i| {
                if k >> i & 1 == 0 {
                    Rational::from(&p[i] - &e[i])
                } else {
                    Rational::from(&p[i] + &e[i])
                }
            })
        })
        .collect()
}

/// True when the affine function `x ↦ n·x − c` takes both signs (or 0) over the box: an affine
/// function attains its extremes at corners, so this decides exactly whether its zero set (a
/// plane) meets the box.
fn plane_meets_box(n: &Q3, c: &Rational, p: &Q3, e: &Q3) -> bool {
    let mut lo = Ordering::Greater;
    let mut hi = Ordering::Less;
    for k in corners(p, e) {
        let s = (rational::dot(n, &k) - c).cmp0();
        lo = lo.min(s);
        hi = hi.max(s);
    }
    lo != Ordering::Greater && hi != Ordering::Less
}

/// How an error box relates to the exact surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxVerdict {
    /// The box contains a point of the exact surface (decided exactly).
    Meets,
    /// The box contains no point of the exact surface (decided exactly): a bound violation.
    Misses,
    /// Quadrics: `Q` has one strict sign over all eight corners and the centre. The quadric's
    /// certified bound proves a sign change between two of those points, so this is a violation
    /// of that claim (a box could still hold a surface point between them, but the bound never
    /// relies on one).
    NoSignChange,
    /// The bound is not finite (NaN or ∞): no claim to check (NaN counts against the bound in
    /// callers).
    Infinite,
}

/// Decides exactly whether the box `[p − e, p + e]` meets the exact surface of `shape` (as
/// represented in `R`):
///
/// - planes, discs, triangles: the *supporting plane* (what the bound promises and what the
///   offsets rely on), by the signs of the plane function at the eight corners;
/// - spheres: `min |x − c|² ≤ r² ≤ max |x − c|²` over the box (the squared distance from the
///   centre is continuous, so it takes the value `r²` inside the convex box iff its range
///   straddles it; the min is at the clamp of `c` into the box, the max at a corner);
/// - boxes: the query box meets the closed box and is not inside its open interior;
/// - quadrics: a sign change of `Q` over the corners and the centre ([`BoxVerdict::NoSignChange`]
///   otherwise; the quadric's certified bound proves its sign change between such points, so for
///   it this is a violation).
#[must_use]
pub fn error_box_meets_surface<R: Real>(shape: &Shape<R>, p: &Vec3<R>, e: &Vec3<R>) -> BoxVerdict {
    if !e.is_finite() || !p.is_finite() {
        return BoxVerdict::Infinite;
    }
    let (Some(pq), Some(eq)) = (p.to_rational(), e.abs().to_rational()) else {
        return BoxVerdict::Infinite;
    };
    let meets = |b: bool| {
        if b {
            BoxVerdict::Meets
        } else {
            BoxVerdict::Misses
        }
    };
    match shape {
        Shape::Plane(pl) => {
            // The represented plane n·(x − p₀) = 0, as the oracle and the library's bound take
            // it: its exact distance is n·p₀, not the rounded Hesse `dist` (one formulation's
            // approximation of it, which would move the plane by up to an ulp of n·p₀).
            let (Some(n), Some(p0)) = (pl.normal.to_rational(), pl.point.to_rational()) else {
                return BoxVerdict::Infinite;
            };
            let c = rational::dot(&n, &p0);
            meets(plane_meets_box(&n, &c, &pq, &eq))
        }
        Shape::Disc(dc) => {
            let (Some(n), Some(c)) = (dc.normal.to_rational(), dc.center.to_rational()) else {
                return BoxVerdict::Infinite;
            };
            let k = rational::dot(&n, &c);
            meets(plane_meets_box(&n, &k, &pq, &eq))
        }
        Shape::Triangle(t) => {
            let v: Option<Vec<Q3>> = t.v.iter().map(Vec3::to_rational).collect();
            let Some(v) = v else {
                return BoxVerdict::Infinite;
            };
            let n = rational::cross(&rational::sub(&v[1], &v[0]), &rational::sub(&v[2], &v[0]));
            let k = rational::dot(&n, &v[0]);
            meets(plane_meets_box(&n, &k, &pq, &eq))
        }
        Shape::Sphere(s) => {
            let (Some(c), Some(r)) = (s.center.to_rational(), q(&s.radius)) else {
                return BoxVerdict::Infinite;
            };
            let r2 = Rational::from(&r * &r);
            let mut dmin = Rational::new();
            let mut dmax = Rational::new();
            for i in 0..3 {
                let lo = Rational::from(&pq[i] - &eq[i]);
                let hi = Rational::from(&pq[i] + &eq[i]);
                // Nearest coordinate of the box to the centre, and the farthest.
                let near = if c[i] < lo {
                    lo.clone()
                } else if c[i] > hi {
                    hi.clone()
                } else {
                    c[i].clone()
                };
                let dn = Rational::from(&near - &c[i]);
                dmin += Rational::from(&dn * &dn);
                let a = Rational::from(&lo - &c[i]).abs();
                let b = Rational::from(&hi - &c[i]).abs();
                let far = if a > b { a } else { b };
                dmax += Rational::from(&far * &far);
            }
            meets(dmin <= r2 && r2 <= dmax)
        }
        Shape::Box(b) => {
            let (Some(mn), Some(mx)) = (b.min.to_rational(), b.max.to_rational()) else {
                return BoxVerdict::Infinite;
            };
            let mut overlaps = true;
            let mut inside_open = true;
            for i in 0..3 {
                let lo = Rational::from(&pq[i] - &eq[i]);
                let hi = Rational::from(&pq[i] + &eq[i]);
                overlaps &= lo <= mx[i] && hi >= mn[i];
                inside_open &= lo > mn[i] && hi < mx[i];
            }
            meets(overlaps && !inside_open)
        }
        Shape::Quadric(qd) => {
            let k: Option<Vec<Rational>> = qd.coef.iter().map(Real::to_rational).collect();
            let (Some(k), Some(origin)) = (k, qd.origin.to_rational()) else {
                return BoxVerdict::Infinite;
            };
            // Q about the local origin: evaluated at x − origin, exactly.
            let eval = |x: &Q3| {
                let x = &rational::sub(x, &origin);
                let m = |a: &Rational, b: &Rational| Rational::from(a * b);
                m(&k[0], &m(&x[0], &x[0]))
                    + m(&k[1], &m(&x[1], &x[1]))
                    + m(&k[2], &m(&x[2], &x[2]))
                    + m(&k[3], &m(&x[0], &x[1]))
                    + m(&k[4], &m(&x[0], &x[2]))
                    + m(&k[5], &m(&x[1], &x[2]))
                    + m(&k[6], &x[0])
                    + m(&k[7], &x[1])
                    + m(&k[8], &x[2])
                    + &k[9]
            };
            let mut lo = Ordering::Greater;
            let mut hi = Ordering::Less;
            for c in corners(&pq, &eq).iter().chain(std::iter::once(&pq)) {
                let s = eval(c).cmp0();
                lo = lo.min(s);
                hi = hi.max(s);
            }
            if lo != Ordering::Greater && hi != Ordering::Less {
                BoxVerdict::Meets
            } else {
                BoxVerdict::NoSignChange
            }
        }
    }
}

/// How an error box relates to the exact hit point `o + t_exact·d` of the query.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointVerdict {
    /// The box contains the exact hit point (decided exactly).
    Contains,
    /// The box does not contain the exact hit point (decided exactly).
    Excludes,
    /// There is no exact hit point to compare with: the oracle finds no hit in the query's range
    /// (a curved shape or a box the formulation hit by a wrong decision), or the ray lies in a
    /// planar shape's supporting plane. A hit/miss question, not a bound question.
    NoExactHit,
    /// The box or the point is not finite (no claim to check), or an input is not finite.
    Infinite,
}

/// The exact parameter of the hit point a formulation's box must contain, for `ray` against
/// `shape` (as represented in `R`) in `(t_min, t_max)`:
///
/// - planes, discs, triangles: the exact intersection with the supporting plane,
///   `t = n·(q − o) / n·d` for a point `q` of the plane (rational). It equals the oracle's `t`
///   whenever the oracle hits, and it is still defined where a formulation hits just outside an
///   edge or the rim that the oracle misses: the hit point is then still on the ray and the plane;
/// - spheres, quadrics, boxes: the oracle's nearest hit ([`exact_hit`]): rational for boxes, a
///   quadratic irrational for spheres and quadrics (compared exactly, never rounded).
///
/// `None` when there is none (a ray in the plane, or the oracle misses).
#[must_use]
pub fn exact_hit_parameter<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<ExactT> {
    let (o, d) = crate::oracle::exact_ray(ray)?;
    // The supporting plane n·x = k of a planar shape, exactly.
    let plane: Option<(Q3, Rational)> = match shape {
        Shape::Plane(pl) => {
            let n = pl.normal.to_rational()?;
            let k = rational::dot(&n, &pl.point.to_rational()?);
            Some((n, k))
        }
        Shape::Disc(dc) => {
            let n = dc.normal.to_rational()?;
            let k = rational::dot(&n, &dc.center.to_rational()?);
            Some((n, k))
        }
        Shape::Triangle(t) => {
            let v: Option<Vec<Q3>> = t.v.iter().map(Vec3::to_rational).collect();
            let v = v?;
            let n = rational::cross(&rational::sub(&v[1], &v[0]), &rational::sub(&v[2], &v[0]));
            let k = rational::dot(&n, &v[0]);
            Some((n, k))
        }
        _ => None,
    };
    match plane {
        Some((n, k)) => {
            // Solve n·(o + t·d) = k exactly; no isolated point when n·d = 0.
            let nd = rational::dot(&n, &d);
            if nd == 0 {
                return None;
            }
            Some(ExactT::Rational((k - rational::dot(&n, &o)) / nd))
        }
        None => exact_hit(shape, ray, t_min, t_max).map(|h| h.t),
    }
}

/// The exact parameter range `{t : o + t·d ∈ [p − e, p + e]}` (an interval, as the box is
/// convex): per component, `lo_i ≤ o_i + t·d_i ≤ hi_i` is `t` between `(lo_i − o_i)/d_i` and
/// `(hi_i − o_i)/d_i`, or — for `d_i = 0` — all `t` or none. `None` when empty; an end is
/// `None` when unbounded (never, for a valid ray: some `d_i ≠ 0`).
fn box_t_range(o: &Q3, d: &Q3, p: &Q3, e: &Q3) -> Option<(Option<Rational>, Option<Rational>)> {
    let mut lo_t: Option<Rational> = None;
    let mut hi_t: Option<Rational> = None;
    for i in 0..3 {
        let lo = Rational::from(&p[i] - &e[i]);
        let hi = Rational::from(&p[i] + &e[i]);
        if d[i] == 0 {
            // The ray stays at o_i: inside the slab for every t, or for none.
            if o[i] < lo || o[i] > hi {
                return None;
            }
            continue;
        }
        let a = Rational::from(&lo - &o[i]) / &d[i];
        let b = Rational::from(&hi - &o[i]) / &d[i];
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        if lo_t.as_ref().is_none_or(|x| a > *x) {
            lo_t = Some(a);
        }
        if hi_t.as_ref().is_none_or(|x| b < *x) {
            hi_t = Some(b);
        }
    }
    if let (Some(a), Some(b)) = (&lo_t, &hi_t) {
        if a > b {
            return None;
        }
    }
    Some((lo_t, hi_t))
}

/// Decides exactly whether the box `[p − e, p + e]` contains the exact hit point
/// `o + t_exact·d` of `ray` against `shape` in `(t_min, t_max)`, `t_exact` from
/// [`exact_hit_parameter`].
///
/// No rounding anywhere: the box's points on the ray form a parameter interval with rational
/// ends (`box_t_range`), and `t_exact` — rational, or a quadratic irrational for spheres and
/// quadrics — is compared with those ends exactly ([`ExactT::cmp_rational`]: the sign of a
/// quadratic at a rational, with the root's side of the vertex). A point on the ray lies in the
/// box iff its parameter lies in that interval, so this decides containment of the exact point.
///
/// Stronger than [`error_box_meets_surface`]: a box can touch the surface far from where the
/// ray meets it (a hit reported at the wrong place with a correct "distance to the surface").
#[must_use]
pub fn error_box_contains_exact_hit<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    p: &Vec3<R>,
    e: &Vec3<R>,
) -> PointVerdict {
    if !e.is_finite() || !p.is_finite() {
        return PointVerdict::Infinite;
    }
    let (Some(pq), Some(eq)) = (p.to_rational(), e.abs().to_rational()) else {
        return PointVerdict::Infinite;
    };
    let Some((o, d)) = crate::oracle::exact_ray(ray) else {
        return PointVerdict::Infinite;
    };
    let Some(t) = exact_hit_parameter(shape, ray, t_min, t_max) else {
        return PointVerdict::NoExactHit;
    };
    let Some((lo, hi)) = box_t_range(&o, &d, &pq, &eq) else {
        return PointVerdict::Excludes;
    };
    let above_lo = lo.is_none_or(|l| t.cmp_rational(&l) != Ordering::Less);
    let below_hi = hi.is_none_or(|h| t.cmp_rational(&h) != Ordering::Greater);
    if above_lo && below_hi {
        PointVerdict::Contains
    } else {
        PointVerdict::Excludes
    }
}
