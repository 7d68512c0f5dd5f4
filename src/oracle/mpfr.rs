//! The oracle's second path: every query answered again in MPFR interval arithmetic, by other
//! formulas, with exact ties.
//!
//! Where [`super::rational`] and [`super::quadratic`] compute exactly in `rug::Rational`, this
//! module evaluates each decision as the sign of a polynomial in the inputs, enclosed with MPFR's
//! *directed* rounding ([`Iv`]: lower endpoint rounded down, upper rounded up). An operation whose
//! result is representable at the working precision is therefore exact and its enclosure a single
//! point, so a decision that is an exact tie — a ray through a triangle's edge or vertex, a box
//! corner, a disc's rim, a sphere or quadric tangent, a root on a clipping plane — shows up as the
//! point `[0, 0]` once the precision holds the polynomial exactly, and is decided as "equal". Every
//! other decision is decided once its enclosure excludes zero. What neither happens at the given
//! precision is reported as [`Undecided`], naming the decision, so the caller can retry wider;
//! nothing is ever guessed.
//!
//! The formulas differ from the rational path's on purpose, so the two are independent checks:
//! triangles by signed volumes (Plücker-style triple products) instead of Cramer's rule; spheres
//! with the half-`b` quadratic and the discriminant `|d|²r² − |d × f|²` (Lagrange's identity,
//! Haines et al.) instead of `b² − 4ac`; quadrics through their symmetric matrix instead of the
//! expanded coefficients, and clipping by the hit point's coordinates instead of slab parameters;
//! boxes as the nearest in-range face-plane crossing that lies in the closed box instead of the slab
//! intersection; discs by `|N(p − c)|² ≤ r²N²` without dividing. The test-suite
//! (`tests/oracle.rs`) checks every answer of the two paths against each other.

use std::cmp::Ordering;

use rug::float::Round;
use rug::{Float, Rational};

use super::Feature;
use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::Shape;

/// A closed interval `[lo, hi]` of MPFR floats with directed rounding: a point when exact.
#[derive(Clone, Debug, PartialEq)]
pub struct Iv {
    /// Lower bound (rounded down).
    pub lo: Float,
    /// Upper bound (rounded up).
    pub hi: Float,
}

/// A decision the enclosures at this precision could not make.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Undecided {
    /// Which decision.
    pub what: &'static str,
    /// The working precision in bits.
    pub prec: u32,
}

/// The second path's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// No hit in the open range (also for invalid rays and non-finite shapes, as the rational
    /// path answers).
    Miss,
    /// A hit, its `t` enclosed, and where on the primitive it lies.
    Hit {
        /// Enclosure of the exact `t`.
        t: Iv,
        /// The feature, decided exactly.
        feature: Feature,
    },
}

/// Arithmetic at one working precision (every result rounded outward at `prec` bits).
struct Ctx {
    prec: u32,
}

type V = [Iv; 3];

/// A three-valued condition: decided true, decided false, or undecided (naming the decision).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tri {
    T,
    F,
    U(&'static str),
}

impl Tri {
    fn of(b: bool) -> Tri {
        if b {
            Tri::T
        } else {
            Tri::F
        }
    }
    /// Conjunction: a decided false wins over undecided (the exact answer is false either way).
    fn and(self, o: Tri) -> Tri {
        match (self, o) {
            (Tri::F, _) | (_, Tri::F) => Tri::F,
            (Tri::U(w), _) | (_, Tri::U(w)) => Tri::U(w),
            _ => Tri::T,
        }
    }
}

impl Iv {
    /// `(−∞, +∞)` at `prec` bits: what an operation returns when it cannot bound its result.
    fn entire(prec: u32) -> Iv {
        Iv {
            lo: Float::with_val(prec, rug::float::Special::NegInfinity),
            hi: Float::with_val(prec, rug::float::Special::Infinity),
        }
    }
    /// The sign of the enclosed exact value: `Equal` only for the exact point `[0, 0]`.
    fn sign(&self) -> Option<Ordering> {
        if self.lo.is_nan() || self.hi.is_nan() {
            None
        } else if self.lo.is_zero() && self.hi.is_zero() {
            Some(Ordering::Equal)
        } else if self.lo > 0 {
            Some(Ordering::Greater)
        } else if self.hi < 0 {
            Some(Ordering::Less)
        } else {
            None
        }
    }
    /// True when the exact rational `q` lies in `[lo, hi]`.
    #[must_use]
    pub fn contains_rational(&self, q: &Rational) -> bool {
        self.lo <= *q && *q <= self.hi
    }
}

impl Ctx {
    /// An input value of `R`, exactly (`None` when not finite).
    fn input<R: Real>(&self, x: &R) -> Option<Iv> {
        let q = x.to_rational()?;
        // A value of `R` has at most `R::MANTISSA_BITS` significant bits: exact at that width.
        let (f, dir) = Float::with_val_round(R::MANTISSA_BITS.max(self.prec), &q, Round::Nearest);
        assert!(
            dir == Ordering::Equal,
            "oracle (mpfr): {} input {x:?} is not exact in {} bits",
            R::NAME,
            R::MANTISSA_BITS
        );
        Some(Iv {
            lo: f.clone(),
            hi: f,
        })
    }
    fn input3<R: Real>(&self, v: &Vec3<R>) -> Option<V> {
        Some([self.input(&v.x)?, self.input(&v.y)?, self.input(&v.z)?])
    }
    /// Both endpoints of an operation rounded outward; a NaN anywhere gives the entire line.
    fn outward(&self, lo: Vec<Float>, hi: Vec<Float>) -> Iv {
        if lo.iter().chain(hi.iter()).any(Float::is_nan) {
            return Iv::entire(self.prec);
        }
        let min = lo.into_iter().reduce(|a, b| if b < a { b } else { a });
        let max = hi.into_iter().reduce(|a, b| if b > a { b } else { a });
        Iv {
            lo: min.expect("non-empty"),
            hi: max.expect("non-empty"),
        }
    }
    fn add(&self, a: &Iv, b: &Iv) -> Iv {
        let p = self.prec;
        self.outward(
            vec![Float::with_val_round(p, &a.lo + &b.lo, Round::Down).0],
            vec![Float::with_val_round(p, &a.hi + &b.hi, Round::Up).0],
        )
    }
    fn sub(&self, a: &Iv, b: &Iv) -> Iv {
        let p = self.prec;
        self.outward(
            vec![Float::with_val_round(p, &a.lo - &b.hi, Round::Down).0],
            vec![Float::with_val_round(p, &a.hi - &b.lo, Round::Up).0],
        )
    }
    /// Negation: exact (kept at the operand's own precision).
    fn neg(&self, a: &Iv) -> Iv {
        Iv {
            lo: -a.hi.clone(),
            hi: -a.lo.clone(),
        }
    }
    fn mul(&self, a: &Iv, b: &Iv) -> Iv {
        // The extremes of a product of intervals are among the four endpoint products, each
        // rounded down for the lower bound and up for the upper one.
        let p = self.prec;
        let pairs = [
            (&a.lo, &b.lo),
            (&a.lo, &b.hi),
            (&a.hi, &b.lo),
            (&a.hi, &b.hi),
        ];
        let lo = pairs
            .iter()
            .map(|(x, y)| Float::with_val_round(p, *x * *y, Round::Down).0)
            .collect();
        let hi = pairs
            .iter()
            .map(|(x, y)| Float::with_val_round(p, *x * *y, Round::Up).0)
            .collect();
        self.outward(lo, hi)
    }
    fn div(&self, a: &Iv, b: &Iv) -> Iv {
        // Only by a divisor whose sign is decided (callers decide it first).
        if b.sign().is_none_or(|s| s == Ordering::Equal) {
            return Iv::entire(self.prec);
        }
        let p = self.prec;
        let pairs = [
            (&a.lo, &b.lo),
            (&a.lo, &b.hi),
            (&a.hi, &b.lo),
            (&a.hi, &b.hi),
        ];
        let lo = pairs
            .iter()
            .map(|(x, y)| Float::with_val_round(p, *x / *y, Round::Down).0)
            .collect();
        let hi = pairs
            .iter()
            .map(|(x, y)| Float::with_val_round(p, *x / *y, Round::Up).0)
            .collect();
        self.outward(lo, hi)
    }
    /// Half of `a`: exact (a power-of-two scaling).
    fn half(&self, a: &Iv) -> Iv {
        let mut r = a.clone();
        r.lo >>= 1;
        r.hi >>= 1;
        r
    }
    /// `√a` for an `a` whose sign is decided non-negative: exact for an exact square.
    fn sqrt(&self, a: &Iv) -> Iv {
        let p = self.prec;
        let lo = if a.lo > 0 {
            Float::with_val_round(p, a.lo.sqrt_ref(), Round::Down).0
        } else {
            Float::with_val(p, 0)
        };
        let hi = Float::with_val_round(p, a.hi.sqrt_ref(), Round::Up).0;
        Iv { lo, hi }
    }
    fn sub3(&self, a: &V, b: &V) -> V {
        std::array::from_fn(|i| self.sub(&a[i], &b[i]))
    }
    fn dot(&self, a: &V, b: &V) -> Iv {
        let s = self.add(&self.mul(&a[0], &b[0]), &self.mul(&a[1], &b[1]));
        self.add(&s, &self.mul(&a[2], &b[2]))
    }
    fn cross(&self, a: &V, b: &V) -> V {
        let c = |i: usize, j: usize| self.sub(&self.mul(&a[i], &b[j]), &self.mul(&a[j], &b[i]));
        [c(1, 2), c(2, 0), c(0, 1)]
    }
    /// The sign of `x`, or the named undecided decision.
    fn sign(&self, x: &Iv, what: &'static str) -> Result<Ordering, Undecided> {
        x.sign().ok_or(Undecided {
            what,
            prec: self.prec,
        })
    }
    /// `x ≥ 0` (`Equal` reported through `tie`) as a three-valued condition.
    fn non_negative(&self, x: &Iv, what: &'static str, tie: &mut bool) -> Tri {
        match x.sign() {
            Some(Ordering::Less) => Tri::F,
            Some(Ordering::Equal) => {
                *tie = true;
                Tri::T
            }
            Some(Ordering::Greater) => Tri::T,
            None => Tri::U(what),
        }
    }
}

/// A candidate ray parameter `t = num / den`, the sign of `den` decided (non-zero).
struct Cand {
    num: Iv,
    den: Iv,
    den_sign: Ordering,
}

/// An end of the open range `(t_min, t_max)`.
enum Bound {
    /// A finite value.
    At(Iv),
    /// `±∞` (`true` for `+∞`).
    Inf(bool),
    /// NaN: admits nothing.
    Nan,
}

impl Ctx {
    fn bound<R: Real>(&self, t: &R) -> Bound {
        match self.input(t) {
            Some(x) => Bound::At(x),
            None if t.is_nan() => Bound::Nan,
            None => Bound::Inf(!t.is_sign_negative()),
        }
    }
    fn cand(&self, num: Iv, den: Iv, what: &'static str) -> Result<Cand, Undecided> {
        let den_sign = self.sign(&den, what)?;
        assert!(den_sign != Ordering::Equal, "oracle (mpfr): zero divisor");
        Ok(Cand { num, den, den_sign })
    }
    /// `sign(num·k + m·den) · sign(den)`: the sign of `t·k + m` for the candidate `t`.
    fn affine_sign(&self, c: &Cand, k: &Iv, m: &Iv) -> Option<Ordering> {
        let s = self
            .add(&self.mul(&c.num, k), &self.mul(m, &c.den))
            .sign()?;
        Some(if c.den_sign == Ordering::Less {
            s.reverse()
        } else {
            s
        })
    }
    /// `t` in the open range `(t_min, t_max)`.
    fn in_range(&self, c: &Cand, t_min: &Bound, t_max: &Bound) -> Tri {
        let one = {
            let f = Float::with_val(self.prec, 1);
            Iv {
                lo: f.clone(),
                hi: f,
            }
        };
        // t − t_min > 0 and t_max − t > 0, each as the sign of a polynomial.
        let above = match t_min {
            Bound::At(x) => match self.affine_sign(c, &one, &self.neg(x)) {
                Some(s) => Tri::of(s == Ordering::Greater),
                None => Tri::U("t > t_min"),
            },
            Bound::Inf(pos) => Tri::of(!pos),
            Bound::Nan => Tri::F,
        };
        let below = match t_max {
            Bound::At(x) => match self.affine_sign(c, &one, &self.neg(x)) {
                Some(s) => Tri::of(s == Ordering::Less),
                None => Tri::U("t < t_max"),
            },
            Bound::Inf(pos) => Tri::of(*pos),
            Bound::Nan => Tri::F,
        };
        above.and(below)
    }
    fn t_of(&self, c: &Cand) -> Iv {
        self.div(&c.num, &c.den)
    }
    /// The first candidate (in increasing `t`) whose condition holds; `Ok(None)` when none does.
    /// An undecided condition before the first decided-true one leaves the answer undecided.
    fn first(&self, conds: Vec<(Cand, Tri, Feature)>) -> Result<Answer, Undecided> {
        for (c, cond, feature) in conds {
            match cond {
                Tri::T => {
                    return Ok(Answer::Hit {
                        t: self.t_of(&c),
                        feature,
                    })
                }
                Tri::F => {}
                Tri::U(what) => {
                    return Err(Undecided {
                        what,
                        prec: self.prec,
                    })
                }
            }
        }
        Ok(Answer::Miss)
    }
}

/// Answers the query for `shape` and `ray` (values of `R`, taken exactly) in MPFR intervals at
/// `prec` bits: the nearest hit in the open range `(t_min, t_max)`, with the same conventions as
/// [`super::exact_hit`] (closed primitives; a ray in a triangle's or plane's plane, or on a
/// quadric's line of zeros, has no isolated hit; invalid rays and non-finite shapes miss).
///
/// # Errors
/// [`Undecided`] naming the first decision the enclosures at `prec` bits could not make; a wider
/// `prec` decides it (ties are decided exactly once `prec` holds their polynomials exactly).
pub fn enclose<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    prec: u32,
) -> Result<Answer, Undecided> {
    let cx = Ctx { prec };
    if !ray.is_valid() {
        return Ok(Answer::Miss);
    }
    let (Some(o), Some(d)) = (cx.input3(&ray.o), cx.input3(&ray.d)) else {
        return Ok(Answer::Miss);
    };
    let (t_min, t_max) = (cx.bound(t_min), cx.bound(t_max));
    let answer = match shape {
        Shape::Triangle(tri) => {
            let v: Option<Vec<V>> = tri.v.iter().map(|v| cx.input3(v)).collect();
            let Some(v) = v else { return Ok(Answer::Miss) };
            triangle(&cx, &v, &o, &d, &t_min, &t_max)
        }
        Shape::Plane(pl) => {
            let (Some(n), Some(p0)) = (cx.input3(&pl.normal), cx.input3(&pl.point)) else {
                return Ok(Answer::Miss);
            };
            // The represented plane n·(x − p₀) = 0: t = n·(p₀ − o) / n·d.
            let nd = cx.dot(&n, &d);
            if cx.sign(&nd, "n·d ≠ 0")? == Ordering::Equal {
                return Ok(Answer::Miss);
            }
            let c = cx.cand(cx.dot(&n, &cx.sub3(&p0, &o)), nd, "n·d")?;
            let cond = cx.in_range(&c, &t_min, &t_max);
            cx.first(vec![(c, cond, Feature::Interior)])
        }
        Shape::Disc(dc) => {
            let (Some(n), Some(c), Some(r)) = (
                cx.input3(&dc.normal),
                cx.input3(&dc.center),
                cx.input(&dc.radius),
            ) else {
                return Ok(Answer::Miss);
            };
            disc(&cx, &n, &c, &r, &o, &d, &t_min, &t_max)
        }
        Shape::Sphere(sp) => {
            let (Some(c), Some(r)) = (cx.input3(&sp.center), cx.input(&sp.radius)) else {
                return Ok(Answer::Miss);
            };
            sphere(&cx, &c, &r, &o, &d, &t_min, &t_max)
        }
        Shape::Quadric(q) => {
            let k: Option<Vec<Iv>> = q.coef.iter().map(|c| cx.input(c)).collect();
            let (Some(k), Some(origin), Some(min), Some(max)) = (
                k,
                cx.input3(&q.origin),
                cx.input3(&q.bounds.min),
                cx.input3(&q.bounds.max),
            ) else {
                return Ok(Answer::Miss);
            };
            // Everything in the quadric's local frame (`t` is unchanged by the translation).
            let o = cx.sub3(&o, &origin);
            let min = cx.sub3(&min, &origin);
            let max = cx.sub3(&max, &origin);
            quadric(&cx, &k, &min, &max, &o, &d, &t_min, &t_max)
        }
        Shape::Box(b) => {
            let (Some(min), Some(max)) = (cx.input3(&b.min), cx.input3(&b.max)) else {
                return Ok(Answer::Miss);
            };
            aabb(&cx, &min, &max, &o, &d, &t_min, &t_max)
        }
    }?;
    Ok(answer)
}

/// Triangle by signed volumes: with `aᵢ = vᵢ − o`, the weight of vertex 0 is `w₀ = d·(a₁ × a₂)`
/// (and cyclically), their sum is `W = d·n` with `n = (v₁ − v₀) × (v₂ − v₀)`, the barycentrics
/// are `wᵢ / W` and `t = n·a₀ / W`.
fn triangle(
    cx: &Ctx,
    v: &[V],
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    let n = cx.cross(&cx.sub3(&v[1], &v[0]), &cx.sub3(&v[2], &v[0]));
    let big_w = cx.dot(d, &n);
    let w_sign = cx.sign(&big_w, "d·n ≠ 0")?;
    if w_sign == Ordering::Equal {
        // The ray is parallel to the triangle's plane (in it included): no isolated hit.
        return Ok(Answer::Miss);
    }
    let a: Vec<V> = v.iter().map(|vi| cx.sub3(vi, o)).collect();
    let w = [
        cx.dot(d, &cx.cross(&a[1], &a[2])),
        cx.dot(d, &cx.cross(&a[2], &a[0])),
        cx.dot(d, &cx.cross(&a[0], &a[1])),
    ];
    // bᵢ ≥ 0 ⇔ wᵢ·sign(W) ≥ 0; an exact zero is an edge (one) or a vertex (two).
    let oriented = |x: &Iv| {
        if w_sign == Ordering::Less {
            cx.neg(x)
        } else {
            x.clone()
        }
    };
    let mut zeros = Vec::new();
    let mut inside = Tri::T;
    for (i, wi) in w.iter().enumerate() {
        let mut tie = false;
        inside = inside.and(cx.non_negative(&oriented(wi), "barycentric ≥ 0", &mut tie));
        if tie {
            zeros.push(i as u8);
        }
    }
    let c = cx.cand(cx.dot(&n, &a[0]), big_w, "d·n")?;
    let cond = inside.and(cx.in_range(&c, t_min, t_max));
    let feature = match zeros.as_slice() {
        [] => Feature::Interior,
        [i] => Feature::Edge(*i),
        [i, j] => Feature::Vertex(3 - i - j),
        _ => panic!("oracle (mpfr): three zero barycentrics with d·n ≠ 0"),
    };
    cx.first(vec![(c, cond, feature)])
}

/// Disc: the plane `n·(x − c) = 0` at `t = n·(c − o) / N`, `N = n·d`; the hit point `p` is on the
/// closed disc iff `|N(p − c)|² ≤ r²N²`, with `N(p − c) = N(o − c) + n·(c − o)·d` (no division).
#[allow(clippy::too_many_arguments)]
fn disc(
    cx: &Ctx,
    n: &V,
    c: &V,
    r: &Iv,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    let nn = cx.dot(n, d);
    if cx.sign(&nn, "n·d ≠ 0")? == Ordering::Equal {
        return Ok(Answer::Miss);
    }
    let tnum = cx.dot(n, &cx.sub3(c, o));
    let oc = cx.sub3(o, c);
    let scaled: V = std::array::from_fn(|i| cx.add(&cx.mul(&nn, &oc[i]), &cx.mul(&tnum, &d[i])));
    let r2n2 = cx.mul(&cx.mul(r, r), &cx.mul(&nn, &nn));
    let mut tie = false;
    let inside = cx.non_negative(
        &cx.sub(&r2n2, &cx.dot(&scaled, &scaled)),
        "|p − c| ≤ r",
        &mut tie,
    );
    let cand = cx.cand(tnum, nn, "n·d")?;
    let cond = inside.and(cx.in_range(&cand, t_min, t_max));
    let feature = if tie {
        Feature::Boundary
    } else {
        Feature::Interior
    };
    cx.first(vec![(cand, cond, feature)])
}

/// Sphere: with `f = o − c`, `a = d·d`, `β = d·f` (half of `b`), the quarter discriminant is
/// `Δ' = β² − a(f·f − r²) = a·r² − |d × f|²` (Lagrange's identity; Haines et al.'s form, which
/// keeps the cancellation out of `β²`), the roots `(−β ∓ √Δ')/a`.
fn sphere(
    cx: &Ctx,
    c: &V,
    r: &Iv,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    let f = cx.sub3(o, c);
    let a = cx.dot(d, d);
    let beta = cx.dot(d, &f);
    let dxf = cx.cross(d, &f);
    let disc = cx.sub(&cx.mul(&a, &cx.mul(r, r)), &cx.dot(&dxf, &dxf));
    if cx.sign(&disc, "Δ ≥ 0")? == Ordering::Less {
        return Ok(Answer::Miss);
    }
    let sq = cx.sqrt(&disc);
    let minus_beta = cx.neg(&beta);
    let mut conds = Vec::new();
    // a > 0 (a valid direction), so the minus root is the nearer one.
    for num in [cx.sub(&minus_beta, &sq), cx.add(&minus_beta, &sq)] {
        let c = cx.cand(num, a.clone(), "|d|²")?;
        let cond = cx.in_range(&c, t_min, t_max);
        conds.push((c, cond, Feature::Interior));
    }
    cx.first(conds)
}

/// Clipped quadric through its symmetric matrix: `Q(x) = xᵀMx + 2h·x + J` with `M` holding
/// `A, B, C` on the diagonal and `D/2, E/2, F/2` off it, `h = (G, H, I)/2`. Along the ray
/// `Q(o + t d) = a t² + 2β t + c` with `a = dᵀMd`, `β = dᵀMo + h·d`, `c = oᵀMo + 2h·o + J`; the
/// roots are `(−β ∓ √(β² − ac))/a` (or `−c/2β` when `a = 0`). A root is taken when in range and
/// its point `o + t d` lies in the closed clipping box, each coordinate compared with the box's
/// planes as the sign of `num·dᵢ + (oᵢ − m)·den`.
#[allow(clippy::too_many_arguments)]
fn quadric(
    cx: &Ctx,
    k: &[Iv],
    min: &V,
    max: &V,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    // Halving is exact in binary floating point.
    let (hd, he, hf) = (cx.half(&k[3]), cx.half(&k[4]), cx.half(&k[5]));
    let m = [
        [k[0].clone(), hd.clone(), he.clone()],
        [hd, k[1].clone(), hf.clone()],
        [he, hf, k[2].clone()],
    ];
    let h = [cx.half(&k[6]), cx.half(&k[7]), cx.half(&k[8])];
    let mv = |x: &V| -> V { std::array::from_fn(|i| cx.dot(&m[i], x)) };
    let (md, mo) = (mv(d), mv(o));
    let a = cx.dot(d, &md);
    let beta = cx.add(&cx.dot(d, &mo), &cx.dot(&h, d));
    let two_ho = {
        let x = cx.dot(&h, o);
        cx.add(&x, &x)
    };
    let c = cx.add(&cx.add(&cx.dot(o, &mo), &two_ho), &k[9]);
    let mut cands = Vec::new();
    match cx.sign(&a, "a ≠ 0")? {
        Ordering::Equal => {
            // Linear along the ray: 2β t + c = 0; with β = 0 too there is no isolated root.
            if cx.sign(&beta, "β ≠ 0")? == Ordering::Equal {
                return Ok(Answer::Miss);
            }
            let two_beta = cx.add(&beta, &beta);
            cands.push(cx.cand(cx.neg(&c), two_beta, "2β")?);
        }
        a_sign => {
            let disc = cx.sub(&cx.mul(&beta, &beta), &cx.mul(&a, &c));
            if cx.sign(&disc, "Δ ≥ 0")? == Ordering::Less {
                return Ok(Answer::Miss);
            }
            let sq = cx.sqrt(&disc);
            let minus_beta = cx.neg(&beta);
            let (minus, plus) = (cx.sub(&minus_beta, &sq), cx.add(&minus_beta, &sq));
            // Increasing t: the minus root first when a > 0, the plus root first when a < 0.
            let nums = if a_sign == Ordering::Greater {
                [minus, plus]
            } else {
                [plus, minus]
            };
            for num in nums {
                cands.push(cx.cand(num, a.clone(), "a")?);
            }
        }
    }
    let mut conds = Vec::new();
    for cand in cands {
        let (inside, boundary) = in_box(cx, &cand, min, max, o, d, None);
        let cond = cx.in_range(&cand, t_min, t_max).and(inside);
        let feature = if boundary {
            Feature::Boundary
        } else {
            Feature::Interior
        };
        conds.push((cand, cond, feature));
    }
    cx.first(conds)
}

/// Whether the point of candidate `c` lies in the closed box `[min, max]`, and the number of the
/// box's planes it lies on (`skip`: an axis whose plane the candidate is on by construction).
/// For `dᵢ = 0` the coordinate is `oᵢ`; otherwise `oᵢ + t dᵢ − m` has the sign of
/// `num·dᵢ + (oᵢ − m)·den` times the sign of `den`.
fn in_box_planes(
    cx: &Ctx,
    c: &Cand,
    min: &V,
    max: &V,
    o: &V,
    d: &V,
    skip: Option<usize>,
) -> (Tri, usize) {
    let mut inside = Tri::T;
    let mut planes = usize::from(skip.is_some());
    for i in 0..3 {
        if Some(i) == skip {
            continue;
        }
        // Signs of (p − min) and (max − p) along axis i.
        let side = |m: &Iv, upper: bool| -> Option<Ordering> {
            let s = if d[i].sign() == Some(Ordering::Equal) {
                cx.sub(&o[i], m).sign()
            } else {
                cx.affine_sign(c, &d[i], &cx.sub(&o[i], m))
            }?;
            Some(if upper { s.reverse() } else { s })
        };
        // Counted per axis, as the rational path does (a flat box's two planes are one).
        let mut on_axis = false;
        for (m, upper) in [(&min[i], false), (&max[i], true)] {
            let cond = match side(m, upper) {
                Some(Ordering::Less) => Tri::F,
                Some(Ordering::Equal) => {
                    on_axis = true;
                    Tri::T
                }
                Some(Ordering::Greater) => Tri::T,
                None => Tri::U("point in the box"),
            };
            inside = inside.and(cond);
        }
        planes += usize::from(on_axis);
    }
    (inside, planes)
}

/// [`in_box_planes`] for a quadric's root: inside, and on the box's boundary (any plane).
fn in_box(cx: &Ctx, c: &Cand, min: &V, max: &V, o: &V, d: &V, skip: Option<usize>) -> (Tri, bool) {
    let (inside, planes) = in_box_planes(cx, c, min, max, o, d, skip);
    (inside, planes > 0)
}

/// Box: the candidates are the crossings of the six face planes (`dᵢ ≠ 0`), `t = (m − oᵢ)/dᵢ`;
/// the points where the line is in the closed box are exactly those between its entry and exit, and
/// every face crossing inside the box is the entry or the exit, so the answer is the nearest
/// in-range crossing that lies in the closed box. On an edge or corner when on two or more planes.
fn aabb(
    cx: &Ctx,
    min: &V,
    max: &V,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    let mut best: Option<(Cand, usize)> = None;
    for i in 0..3 {
        if cx.sign(&d[i], "dᵢ")? == Ordering::Equal {
            continue;
        }
        for m in [&min[i], &max[i]] {
            let c = cx.cand(cx.sub(m, &o[i]), d[i].clone(), "dᵢ")?;
            let (inside, planes) = in_box_planes(cx, &c, min, max, o, d, Some(i));
            match inside.and(cx.in_range(&c, t_min, t_max)) {
                Tri::F => continue,
                Tri::U(what) => {
                    return Err(Undecided {
                        what,
                        prec: cx.prec,
                    })
                }
                Tri::T => {}
            }
            // Nearer than the best so far? t_c − t_b has the sign of
            // num_c·den_b − num_b·den_c times sign(den_c)·sign(den_b).
            let nearer = match &best {
                None => true,
                Some((b, _)) => {
                    let s = cx.sign(
                        &cx.sub(&cx.mul(&c.num, &b.den), &cx.mul(&b.num, &c.den)),
                        "box crossings ordered",
                    )?;
                    let s = if (c.den_sign == Ordering::Less) != (b.den_sign == Ordering::Less) {
                        s.reverse()
                    } else {
                        s
                    };
                    s == Ordering::Less
                }
            };
            if nearer {
                best = Some((c, planes));
            }
        }
    }
    Ok(match best {
        None => Answer::Miss,
        Some((c, planes)) => Answer::Hit {
            t: cx.t_of(&c),
            feature: if planes > 1 {
                Feature::Boundary
            } else {
                Feature::Interior
            },
        },
    })
}

/// The exact check the rational path's `t` must pass against an enclosure: `lo ≤ t ≤ hi`.
#[must_use]
pub fn encloses(t: &Iv, exact: &super::ExactT) -> bool {
    let (Some(lo), Some(hi)) = (t.lo.to_rational(), t.hi.to_rational()) else {
        // An infinite endpoint bounds nothing on its side.
        return match (t.lo.to_rational(), t.hi.to_rational()) {
            (Some(lo), None) => exact.cmp_rational(&lo) != Ordering::Less,
            (None, Some(hi)) => exact.cmp_rational(&hi) != Ordering::Greater,
            _ => !t.lo.is_nan() && !t.hi.is_nan(),
        };
    };
    exact.cmp_rational(&lo) != Ordering::Less && exact.cmp_rational(&hi) != Ordering::Greater
}
