//! The oracle's second path: the same algebra evaluated in MPFR interval arithmetic.
//!
//! Where [`super::rational`] and [`super::quadratic`] compute exactly, this module evaluates the
//! same formulas in [`Interval<W>`] for a wide MPFR type `W` (`Mp<1024>` by default): each
//! decision is *decided* when its interval excludes zero and *undecided* otherwise, and `t` comes
//! with an enclosure. The test-suite checks the two paths against each other: every decided
//! decision agrees with the exact one and every enclosure contains the exact `t`.

use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};
use crate::shapes::Shape;

/// A three-valued decision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Proven true.
    True,
    /// Proven false.
    False,
    /// The enclosure straddles the threshold.
    Undecided,
}

impl Decision {
    /// Decides `x > 0` (`strict`) or `x ≥ 0` for the exact value enclosed by `x`.
    fn positive<W: Real>(x: &Interval<W>, strict: bool) -> Self {
        let zero = W::zero();
        let (yes, no) = if strict {
            (x.lo > zero, x.hi <= zero)
        } else {
            (x.lo >= zero, x.hi < zero)
        };
        if yes {
            Decision::True
        } else if no {
            Decision::False
        } else {
            Decision::Undecided
        }
    }

    fn and(self, o: Decision) -> Decision {
        match (self, o) {
            (Decision::False, _) | (_, Decision::False) => Decision::False,
            (Decision::True, Decision::True) => Decision::True,
            _ => Decision::Undecided,
        }
    }
}

/// The second path's answer: whether there is a hit, and an enclosure of `t` when the formulas
/// produce one (for the root the rational path would choose when the decision is decided).
#[derive(Clone, Debug)]
pub struct Enclosed<W: Real> {
    /// Hit or not.
    pub hit: Decision,
    /// Enclosure of the exact `t` of the hit (meaningful when `hit` is not `False`).
    pub t: Interval<W>,
}

type IV<W> = [Interval<W>; 3];

fn iv<R: Real, W: Real>(v: &Vec3<R>) -> IV<W> {
    let c = v.cast::<W>();
    [
        Interval::point(c.x),
        Interval::point(c.y),
        Interval::point(c.z),
    ]
}
fn isub<W: Real>(a: &IV<W>, b: &IV<W>) -> IV<W> {
    [&a[0] - &b[0], &a[1] - &b[1], &a[2] - &b[2]]
}
fn idot<W: Real>(a: &IV<W>, b: &IV<W>) -> Interval<W> {
    &(&(&a[0] * &b[0]) + &(&a[1] * &b[1])) + &(&a[2] * &b[2])
}
fn icross<W: Real>(a: &IV<W>, b: &IV<W>) -> IV<W> {
    [
        &(&a[1] * &b[2]) - &(&a[2] * &b[1]),
        &(&a[2] * &b[0]) - &(&a[0] * &b[2]),
        &(&a[0] * &b[1]) - &(&a[1] * &b[0]),
    ]
}
fn ipoint<W: Real>(x: &W) -> Interval<W> {
    Interval::point(x.clone())
}

/// `t` in the open range `(t_min, t_max)`.
fn range<W: Real>(t: &Interval<W>, t_min: &W, t_max: &W) -> Decision {
    let above = Decision::positive(&(t - &ipoint(t_min)), true);
    let below = Decision::positive(&(&ipoint(t_max) - t), true);
    above.and(below)
}

/// Evaluates the query for `shape` and `ray` (values of `R`, converted exactly to `W`) in
/// `Interval<W>`. Boxes and quadrics are not covered: their answers combine several roots or
/// slabs whose selection this path does not replicate. Returns `None` for them and for invalid
/// rays.
#[must_use]
pub fn enclose<R: Real, W: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Enclosed<W>> {
    if !ray.is_valid() {
        return None;
    }
    let o = iv::<R, W>(&ray.o);
    let d = iv::<R, W>(&ray.d);
    let t_min: W = crate::shapes::cast_real(t_min);
    let t_max: W = crate::shapes::cast_real(t_max);
    match shape {
        Shape::Triangle(tri) => {
            let v0 = iv::<R, W>(&tri.v[0]);
            let e1 = isub(&iv::<R, W>(&tri.v[1]), &v0);
            let e2 = isub(&iv::<R, W>(&tri.v[2]), &v0);
            let p = icross(&d, &e2);
            let det = idot(&e1, &p);
            let s = isub(&o, &v0);
            let q = icross(&s, &e1);
            let u = &idot(&s, &p) / &det;
            let v = &idot(&d, &q) / &det;
            let t = &idot(&e2, &q) / &det;
            let b0 = &(&Interval::point(W::one()) - &u) - &v;
            let inside = Decision::positive(&u, false)
                .and(Decision::positive(&v, false))
                .and(Decision::positive(&b0, false));
            let nonzero_det = if det.contains_zero() {
                if det.lo.is_zero() && det.hi.is_zero() {
                    Decision::False
                } else {
                    Decision::Undecided
                }
            } else {
                Decision::True
            };
            let hit = nonzero_det.and(inside).and(range(&t, &t_min, &t_max));
            Some(Enclosed { hit, t })
        }
        Shape::Plane(pl) => {
            let n = iv::<R, W>(&pl.normal);
            let nd = idot(&n, &d);
            // The represented plane n·(x − p₀) = 0.
            let p0 = iv::<R, W>(&pl.point);
            let t = &idot(&n, &isub(&p0, &o)) / &nd;
            let hit = if nd.lo.is_zero() && nd.hi.is_zero() {
                Decision::False
            } else {
                range(&t, &t_min, &t_max)
            };
            Some(Enclosed { hit, t })
        }
        Shape::Disc(dc) => {
            let n = iv::<R, W>(&dc.normal);
            let c = iv::<R, W>(&dc.center);
            let nd = idot(&n, &d);
            let t = &idot(&n, &isub(&c, &o)) / &nd;
            let p = [
                &o[0] + &(&d[0] * &t),
                &o[1] + &(&d[1] * &t),
                &o[2] + &(&d[2] * &t),
            ];
            let pc = isub(&p, &c);
            let r = ipoint(&crate::shapes::cast_real::<R, W>(&dc.radius));
            let inside = Decision::positive(&(&r.sqr() - &idot(&pc, &pc)), false);
            let hit = if nd.lo.is_zero() && nd.hi.is_zero() {
                Decision::False
            } else {
                range(&t, &t_min, &t_max).and(inside)
            };
            Some(Enclosed { hit, t })
        }
        Shape::Sphere(sp) => {
            let c = iv::<R, W>(&sp.center);
            let r = ipoint(&crate::shapes::cast_real::<R, W>(&sp.radius));
            let f = isub(&o, &c);
            let a = idot(&d, &d);
            let b = &ipoint(&W::lit(2.0)) * &idot(&d, &f);
            let cc = &idot(&f, &f) - &r.sqr();
            let disc = &b.sqr() - &(&(&ipoint(&W::lit(4.0)) * &a) * &cc);
            if Decision::positive(&disc, false) == Decision::False {
                return Some(Enclosed {
                    hit: Decision::False,
                    t: Interval::entire(),
                });
            }
            let sq = disc.sqrt();
            let two_a = &ipoint(&W::lit(2.0)) * &a;
            let t0 = &(&(-b.clone()) - &sq) / &two_a;
            let t1 = &(&(-b) + &sq) / &two_a;
            let real_roots = Decision::positive(&disc, false);
            let r0 = range(&t0, &t_min, &t_max);
            let r1 = range(&t1, &t_min, &t_max);
            let (hit, t) = match (r0, r1) {
                (Decision::True, _) => (Decision::True, t0),
                (Decision::False, x) => (x, t1),
                (Decision::Undecided, _) => (Decision::Undecided, t0),
            };
            Some(Enclosed {
                hit: real_roots.and(hit),
                t,
            })
        }
        Shape::Box(_) | Shape::Quadric(_) => None,
    }
}
