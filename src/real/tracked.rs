//! [`Tracked<S>`]: a float computed in round-to-nearest arithmetic together with a certified
//! bound on its forward error — the *static* filters of the certified intersector
//! ([`crate::shapes::certified`]), far cheaper than [`Interval`] arithmetic (one extra operation
//! per operation instead of four products and two outward steps).
//!
//! # The bound (Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1, the form of
//! pbrt-v4's `gamma` bounds)
//! Every node `x̂` of an expression tree of `+ − ×` over exact inputs carries a magnitude `m̂`
//! and a depth `k` with the invariant: with `X` the exact value of the node and `X̃` the exact
//! value of its *absolute evaluation* (inputs replaced by their magnitudes, `−` by `+`, plus the
//! underflow term below),
//! - `|x̂ − X| ≤ γ(k)·X̃`, and
//! - `m̂` is `X̃` computed with relative error at most `γ(k)` (every term of it is positive).
//!
//! It holds for an exact input (`k = 0`, `m̂ = |x|`) and for the difference of two exact inputs
//! (`fl(a − b) = (a − b)(1 + δ)`: `k = 1`, `m̂ = |x̂|` — the magnitude of the *difference*, not
//! `|a| + |b|`, which is what keeps the bound tight for a ray origin far from the primitive). It
//! is kept by a sum (`k = max(ka, kb) + 1`, `m̂ = fl(m̂a + m̂b)`) and by a product (`k = ka + kb
//! + 2`, `m̂ = fl(fl(m̂a·m̂b) + λ)`): one factor `(1 + δ)` for the rounding, one for the
//! underflow, which the standard model adds as an absolute error `≤ η/2` (`η` the smallest
//! positive value) to a product only; `λ = η/u` is added to the product's absolute evaluation
//! so that `η/2 ≤ u·λ` falls under the relative bound. At the end `X̃ ≤ m̂/(1 − γ(k))`, so
//! `|x̂ − X| ≤ γ(k)/(1 − γ(k))·m̂ ≤ γ(2k)·m̂`; [`Tracked::bound`] returns `(2k + 2)·u·m̂ + η`,
//! which is at least that after its own rounding (no outward step, no division for `γ`).
//!
//! The argument needs correctly rounded `+ − ×` ([`Rounding::Correct`](super::Rounding)); the
//! callers check [`Tracked::applies`]. An overflow shows as a non-finite value or bound, which
//! decides nothing.

use super::{Interval, Real, Rounding};

/// A computed value with a certified forward error bound (module documentation).
#[derive(Clone, Debug)]
pub struct Tracked<S: Real> {
    /// The value computed in `S`, rounded to nearest.
    pub v: S,
    /// The absolute evaluation, computed in `S`.
    pub m: S,
    /// The depth of the bound.
    pub k: u32,
}

/// The underflow term `λ = η/u` of a product (module documentation).
#[must_use]
pub fn underflow_term<S: Real>() -> S {
    S::zero().next_up() / S::unit_roundoff()
}

impl<S: Real> Tracked<S> {
    /// Whether the bound holds for `S` (correctly rounded arithmetic).
    #[must_use]
    pub fn applies() -> bool {
        S::ROUNDING == Rounding::Correct
    }

    /// An exact input.
    #[must_use]
    pub fn exact(x: &S) -> Self {
        Tracked {
            v: x.clone(),
            m: x.abs(),
            k: 0,
        }
    }

    /// `a − b` of two exact inputs: one rounding, relative to the difference itself.
    #[must_use]
    pub fn diff(a: &S, b: &S) -> Self {
        let v = a.clone() - b;
        Tracked {
            m: v.abs(),
            v,
            k: 1,
        }
    }

    /// `self + o`.
    #[must_use]
    pub fn add(&self, o: &Self) -> Self {
        Tracked {
            v: self.v.clone() + &o.v,
            m: self.m.clone() + &o.m,
            k: self.k.max(o.k) + 1,
        }
    }

    /// `self − o`.
    #[must_use]
    pub fn sub(&self, o: &Self) -> Self {
        Tracked {
            v: self.v.clone() - &o.v,
            m: self.m.clone() + &o.m,
            k: self.k.max(o.k) + 1,
        }
    }

    /// `self · o`; `lambda` is [`underflow_term`] (passed in, computed once per query).
    #[must_use]
    pub fn mul(&self, o: &Self, lambda: &S) -> Self {
        Tracked {
            v: self.v.clone() * &o.v,
            m: self.m.clone() * &o.m + lambda,
            k: self.k + o.k + 2,
        }
    }

    /// `−self` (exact).
    #[must_use]
    pub fn neg(&self) -> Self {
        Tracked {
            v: -self.v.clone(),
            m: self.m.clone(),
            k: self.k,
        }
    }

    /// The dot product `a·b` of two 3-vectors of nodes.
    #[must_use]
    pub fn dot(a: &[Self; 3], b: &[Self; 3], lambda: &S) -> Self {
        a[0].mul(&b[0], lambda)
            .add(&a[1].mul(&b[1], lambda))
            .add(&a[2].mul(&b[2], lambda))
    }

    /// The certified bound `e ≥ |v − X|` (module documentation); zero for `weak` (the test-only
    /// variant without a bound).
    #[must_use]
    pub fn bound(&self, weak: bool) -> S {
        if weak {
            return S::zero();
        }
        self.scaled_m(2 * self.k + 2)
    }

    /// `fl(n·u·m̂) + η`, with no outward step: `n·u` is exact (a small integer times a power of
    /// two), and for `n = 2k + 2`, `fl(n·u·m̂) ≥ (2k + 2)·u·(1 − u)·m̂ ≥ γ(2k)·m̂` (as long as
    /// `k²·u ≪ 1`, which holds for the depths here, `k ≤ 40`, in every precision with `p ≥ 24`);
    /// `+ η` covers a product that underflows (and rounds to at least the sum's first term).
    fn scaled_m(&self, n: u32) -> S {
        debug_assert!(self.k <= 40, "depth {} beyond the argument's range", self.k);
        S::lit(f64::from(n)) * S::unit_roundoff() * &self.m + S::zero().next_up()
    }

    /// The sign of the exact value when the bound decides it: `1`, `−1`, or `0` for undecided
    /// (the value within its bound of zero, or not finite).
    #[must_use]
    pub fn sign(&self, weak: bool) -> i8 {
        let e = self.bound(weak);
        if !self.v.is_finite() || !e.is_finite() {
            0
        } else if self.v > e {
            1
        } else if self.v < -e {
            -1
        } else {
            0
        }
    }

    /// An enclosure `[fl(v − E), fl(v + E)]` of the exact value (entire when not finite), with
    /// `E = fl((2k + 4)·u·m̂) + η`: two units of `u·m̂` more than [`Self::bound`], which cover
    /// the rounding of the two endpoints themselves (`fl(v − E) ≤ v − E + u·(|v| + E)` and `|v|
    /// ≲ m̂`), so no outward step is needed.
    #[must_use]
    pub fn interval(&self, weak: bool) -> Interval<S> {
        if weak {
            return Interval::point(self.v.clone());
        }
        let e = self.scaled_m(2 * self.k + 4);
        if !self.v.is_finite() || !e.is_finite() {
            return Interval::entire();
        }
        Interval {
            lo: self.v.clone() - &e,
            hi: self.v.clone() + e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rug::Rational;

    /// A small xorshift generator (deterministic, no dependency).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        /// A float of random sign, mantissa and exponent in `2^[-e, e]`.
        fn float(&mut self, e: i32) -> f64 {
            let m = (self.next() >> 11) as f64 / (1u64 << 53) as f64 + 0.5;
            let x = (self.next() % (2 * e as u64 + 1)) as i32 - e;
            let s = if self.next() & 1 == 0 { 1.0 } else { -1.0 };
            s * m * 2f64.powi(x)
        }
    }

    /// `(Δ computed, exact)` for the sphere's discriminant `(d·f)² − (d·d)(f·f − r²)`, `f = o − c`,
    /// over inputs rounded to `S` (the expression of the sphere's static filter).
    fn discriminant<S: Real>(rng: &mut Rng, e: i32, weak: bool) -> Option<(bool, bool)> {
        let lam = underflow_term::<S>();
        let mut inp = || S::lit(rng.float(e));
        let (o, c, d, r): ([S; 3], [S; 3], [S; 3], S) = (
            std::array::from_fn(|_| inp()),
            std::array::from_fn(|_| inp()),
            std::array::from_fn(|_| inp()),
            inp(),
        );
        let f: [Tracked<S>; 3] = std::array::from_fn(|i| Tracked::diff(&o[i], &c[i]));
        let db: [Tracked<S>; 3] = std::array::from_fn(|i| Tracked::exact(&d[i]));
        let b = Tracked::dot(&db, &f, &lam);
        let a = Tracked::dot(&db, &db, &lam);
        let rb = Tracked::exact(&r);
        let cc = Tracked::dot(&f, &f, &lam).sub(&rb.mul(&rb, &lam));
        let disc = b.mul(&b, &lam).sub(&a.mul(&cc, &lam));
        // Overflow decides nothing (the callers treat it as undecided): not a sample.
        if !disc.v.is_finite() || !disc.bound(false).is_finite() {
            return None;
        }
        // The exact value, in rationals.
        let q = |x: &S| x.to_rational().unwrap();
        let fx: Vec<Rational> = (0..3).map(|i| q(&o[i]) - q(&c[i])).collect();
        let dx: Vec<Rational> = d.iter().map(q).collect();
        let dot = |a: &[Rational], b: &[Rational]| -> Rational {
            a.iter().zip(b).map(|(x, y)| Rational::from(x * y)).sum()
        };
        let exact = dot(&dx, &fx).square() - dot(&dx, &dx) * (dot(&fx, &fx) - q(&r).square());
        let err = (disc.v.to_rational().unwrap() - &exact).abs();
        let inside = err <= disc.bound(weak).to_rational().unwrap();
        let enclosed = disc.interval(weak).contains_rational(&exact);
        Some((inside, enclosed))
    }

    /// The bound holds on every sample, and the same check catches the variant without a bound.
    /// Exponents up to `2^±e`, so that with `e` past a quarter of the exponent range the degree-4
    /// terms underflow (and overflow, which is skipped) on some samples.
    fn bound_is_sound<S: Real>(e: i32) {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let n = 20_000;
        let (mut checked, mut weak_caught, mut weak_checked) = (0, 0, 0);
        for _ in 0..n {
            if let Some((inside, enclosed)) = discriminant::<S>(&mut rng, e, false) {
                assert!(inside && enclosed, "{}: bound violated", S::NAME);
                checked += 1;
            }
            if let Some((inside, _)) = discriminant::<S>(&mut rng, e, true) {
                weak_caught += u32::from(!inside);
                weak_checked += 1;
            }
        }
        assert!(
            checked > n / 2,
            "{}: only {checked} finite samples",
            S::NAME
        );
        assert!(
            weak_caught > weak_checked / 2,
            "{}: no-bound variant caught {weak_caught} of {weak_checked}",
            S::NAME
        );
    }

    #[test]
    fn bound_is_sound_f32() {
        bound_is_sound::<f32>(34);
    }

    #[test]
    fn bound_is_sound_f64() {
        bound_is_sound::<f64>(262);
    }
}
