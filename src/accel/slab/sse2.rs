//! The pair slab test in SSE2 ([`enter_pair`]): both children of a node at once, for `f32` and
//! `f64` BVHs, bit for bit [`RayCtx::enter_pair_generic`] (the same decisions and entry distances).
//!
//! Only SSE2, the x86_64 baseline: no run-time CPU dispatch, no FMA, so the results never depend
//! on the machine. Every lane does the scalar test's operations in the scalar test's order, with
//! the scalar's rounding (SSE2 arithmetic is IEEE binary32/binary64, round to nearest, as the
//! scalar code compiled for x86_64). The scalar comparisons map onto SSE2's as follows:
//!
//! * `if t0 > t_near { t_near = t0 }` is `MAXPS(t0, t_near)`: MAXPS returns its *second* operand
//!   when the first is not greater (unordered, i.e. NaN from `0·∞`, or equal, e.g. `−0` against
//!   `+0`), exactly the scalar's "keep the old value". Likewise `if t1 < t_far { t_far = t1 }`
//!   is `MINPS(t1, t_far)`. The operand order matters: swapped, a NaN would be taken.
//! * The robust raise picks `s_down` for a negative exit and `s_up` otherwise, then multiplies:
//!   a compare, a select by masks, a multiply.
//! * The final `t_near ≤ t_far && t_near ≤ t_hi` is two ordered `CMPLEPS` (false on NaN).

use std::any::Any;
use std::arch::x86_64::{
    __m128, _mm_add_pd, _mm_and_pd, _mm_and_ps, _mm_andnot_pd, _mm_andnot_ps, _mm_castpd_ps,
    _mm_castps_pd, _mm_cmpgt_ps, _mm_cmple_pd, _mm_cmple_ps, _mm_cmplt_pd, _mm_cvtsd_f64,
    _mm_cvtss_f32, _mm_load_sd, _mm_loadh_pd, _mm_loadu_pd, _mm_max_pd, _mm_max_ps, _mm_min_pd,
    _mm_movehl_ps, _mm_movemask_pd, _mm_movemask_ps, _mm_mul_pd, _mm_mul_ps, _mm_or_pd, _mm_or_ps,
    _mm_set1_pd, _mm_set1_ps, _mm_setr_ps, _mm_setzero_pd, _mm_setzero_ps, _mm_shuffle_ps,
    _mm_sub_pd, _mm_sub_ps, _mm_unpackhi_pd, _mm_xor_ps,
};

use super::{BoxTest, Node, RayCtx};
use crate::real::Real;

/// A ray's slab-test constants in SSE2 lanes (`f64` values are stored bit-cast in `__m128`).
#[derive(Clone, Copy)]
pub(in crate::accel) struct Wide {
    /// Per axis, the origin coordinate in every lane.
    o: [__m128; 3],
    /// Per axis, `1/d`: `f32` as `[1/d, 1/d, −1/d, −1/d]` (the far planes' distances come out
    /// negated, see [`pair_f32`]); `f64` in both lanes.
    inv: [__m128; 3],
    /// Per axis, the rounded ray's slack in every lane (used only by the `SLACK` test).
    slack: [__m128; 3],
    /// Per axis, the column lane of the near planes: 0 (the minima) when `1/d` has its sign bit
    /// clear, 2 (the maxima) when set; the far planes are at `2 − near`.
    near: [usize; 3],
    /// The exit's factor where the exit is negative, in every lane (robust: `s_down`).
    s_neg: __m128,
    /// The exit's factor elsewhere (robust: `s_up`).
    s_pos: __m128,
}

impl Default for Wide {
    fn default() -> Self {
        // SAFETY: SSE2 is in the x86_64 baseline (every x86_64 CPU has it, the build enables it).
        let z = unsafe { _mm_setzero_ps() };
        Wide {
            o: [z; 3],
            inv: [z; 3],
            slack: [z; 3],
            near: [0; 3],
            s_neg: z,
            s_pos: z,
        }
    }
}

/// The factors `(negative exit, other exit)` by which the box test scales the exit distance:
/// [`RayCtx::enter`]'s `match` on the mode, as one multiply whose factor depends on the sign.
/// `Plain` multiplies by exactly 1 (exact: the exit is never NaN, it starts at +∞ and only takes
/// smaller values).
fn exit_factors<R: Real>(c: &RayCtx<R>) -> (R, R) {
    match c.mode {
        // `raise`: the factor below 1 moves a negative value up.
        BoxTest::Robust => (c.s_down.clone(), c.s_up.clone()),
        BoxTest::ExitMarginOnly => (c.s_up.clone(), c.s_up.clone()),
        BoxTest::Plain => (R::one(), R::one()),
        BoxTest::TightenedTestOnly => (c.s_down.clone(), c.s_down.clone()),
    }
}

/// The lane of the near planes of each axis (see [`Wide::near`]).
fn near_lanes<R: Real>(c: &RayCtx<R>) -> [usize; 3] {
    let lane = |neg: bool| if neg { 2 } else { 0 };
    [lane(c.neg[0]), lane(c.neg[1]), lane(c.neg[2])]
}

impl Wide {
    /// The constants of `c` for an `f32` or `f64` context; zeros (never read) for another `R`.
    #[inline]
    pub(super) fn of<R: Real>(c: &RayCtx<R>) -> Self {
        // SAFETY: SSE2 is in the x86_64 baseline (every x86_64 CPU has it, the build enables
        // it); these intrinsics only fill registers.
        unsafe { Wide::of_unchecked(c) }
    }

    /// [`Wide::of`], the intrinsics' calls unchecked.
    ///
    /// # Safety
    /// The CPU has SSE2 (always, on x86_64).
    // Inlined: out of line, the call and the constants' trip through memory were measured at
    // 27 M instructions of an f32 Cornell render (200×150).
    #[inline]
    unsafe fn of_unchecked<R: Real>(c: &RayCtx<R>) -> Self {
        let any = c as &dyn Any;
        if let Some(c) = any.downcast_ref::<RayCtx<f32>>() {
            let (s_neg, s_pos) = exit_factors(c);
            let inv = |a: usize| {
                let i = c.inv_d[a];
                _mm_setr_ps(i, i, -i, -i)
            };
            // Written out per axis: `array::map` was measured not to be inlined (≈100
            // instructions a ray).
            let (o, slack) = (&c.o, &c.slack);
            Wide {
                o: [_mm_set1_ps(o.x), _mm_set1_ps(o.y), _mm_set1_ps(o.z)],
                inv: [inv(0), inv(1), inv(2)],
                slack: [
                    _mm_set1_ps(slack.x),
                    _mm_set1_ps(slack.y),
                    _mm_set1_ps(slack.z),
                ],
                near: near_lanes(c),
                s_neg: _mm_set1_ps(s_neg),
                s_pos: _mm_set1_ps(s_pos),
            }
        } else if let Some(c) = any.downcast_ref::<RayCtx<f64>>() {
            let (s_neg, s_pos) = exit_factors(c);
            let splat = |x: f64| _mm_castpd_ps(_mm_set1_pd(x));
            let (o, inv, slack) = (&c.o, &c.inv_d, &c.slack);
            Wide {
                o: [splat(o.x), splat(o.y), splat(o.z)],
                inv: [splat(inv.x), splat(inv.y), splat(inv.z)],
                slack: [splat(slack.x), splat(slack.y), splat(slack.z)],
                near: near_lanes(c),
                s_neg: splat(s_neg),
                s_pos: splat(s_pos),
            }
        } else {
            Wide::default()
        }
    }
}

/// [`RayCtx::enter_pair`] in SSE2 when `R` is `f32` or `f64` (`None` for another `R`). The type
/// tests are on `TypeId`s known at compile time: each instantiation keeps one branch.
#[inline(always)]
pub(super) fn enter_pair<R: Real, const SLACK: bool>(
    c: &RayCtx<R>,
    n: &Node<R>,
    t_lo: &R,
    t_hi: &R,
) -> Option<[Option<R>; 2]> {
    let (n, t_lo, t_hi) = (n as &dyn Any, t_lo as &dyn Any, t_hi as &dyn Any);
    if let (Some(n), Some(&t_lo), Some(&t_hi)) = (
        n.downcast_ref::<Node<f32>>(),
        t_lo.downcast_ref::<f32>(),
        t_hi.downcast_ref::<f32>(),
    ) {
        let pair = pair_f32::<SLACK>(&c.wide, n, t_lo, t_hi);
        return (&pair as &dyn Any).downcast_ref().cloned();
    }
    if let (Some(n), Some(&t_lo), Some(&t_hi)) = (
        n.downcast_ref::<Node<f64>>(),
        t_lo.downcast_ref::<f64>(),
        t_hi.downcast_ref::<f64>(),
    ) {
        let pair = pair_f64::<SLACK>(&c.wide, n, t_lo, t_hi);
        return (&pair as &dyn Any).downcast_ref().cloned();
    }
    None
}

/// The pair test in `f32`: the four slab distances of an axis (two children × near, far) in one
/// register.
///
/// Lanes `[near₀, near₁, far₀, far₁]`: the near planes' distances accumulate `t_near` by MAXPS,
/// and the far planes' are computed *negated* (multiplied by `−1/d`, which rounds to exactly the
/// negated product, round to nearest being symmetric) so that `−t_far = max(−t1, …)` accumulates
/// by the same MAXPS: `MAXPS(−t1, −t_far)` is `−MINPS(t1, t_far)` including NaN (the second
/// operand kept) and equal values. One subtract, multiply and max per axis instead of two
/// half-empty ones. With `SLACK` the far lanes compute `−t1 − slack`, which is `−(t1 + slack)`
/// except for the sign of an exactly cancelling zero: harmless, since the exit's sign of zero
/// reaches neither the factor choice (`±0` is not negative) nor the comparison (`−0 = +0`), and
/// the exit is not returned.
#[inline(always)]
fn pair_f32<const SLACK: bool>(w: &Wide, n: &Node<f32>, t_lo: f32, t_hi: f32) -> [Option<f32>; 2] {
    // SAFETY: SSE2 is in the x86_64 baseline (every x86_64 CPU has it, the build enables it).
    // The two 8-byte loads per axis lie inside the 16-byte column (`near` is 0 or 2) and are
    // 8-byte aligned (`Node` is `repr(C)` and 64-byte aligned, its columns 16 bytes each, the
    // lane offset 0 or 2 floats); any bits are a valid `f64`.
    unsafe { pair_f32_unchecked::<SLACK>(w, n, t_lo, t_hi) }
}

/// [`pair_f32`], the intrinsics' calls unchecked.
///
/// # Safety
/// The CPU has SSE2 (always, on x86_64).
#[inline(always)]
unsafe fn pair_f32_unchecked<const SLACK: bool>(
    w: &Wide,
    n: &Node<f32>,
    t_lo: f32,
    t_hi: f32,
) -> [Option<f32>; 2] {
    // t_near starts at t_lo, t_far at +∞ (stored negated).
    let mut acc = _mm_setr_ps(t_lo, t_lo, f32::NEG_INFINITY, f32::NEG_INFINITY);
    for a in 0..3 {
        let column = n.slabs[a].as_ptr();
        // The column's near pair, then its far pair: lanes `near, near + 1` and the other two
        // (in bounds and aligned: see `pair_f32`).
        let near = _mm_load_sd(column.add(w.near[a]).cast::<f64>());
        let planes = _mm_castpd_ps(_mm_loadh_pd(near, column.add(2 - w.near[a]).cast::<f64>()));
        // t = (plane − o)·(1/d) (negated in the far lanes), then the slack.
        let mut t = _mm_mul_ps(_mm_sub_ps(planes, w.o[a]), w.inv[a]);
        if SLACK {
            t = _mm_sub_ps(t, w.slack[a]);
        }
        // `if t > acc { acc = t }`: MAXPS keeps the second operand on NaN and on equality.
        acc = _mm_max_ps(t, acc);
    }
    // The exit's factor: s_neg where t_far < 0, i.e. where −t_far > 0 (neither for ±0), then
    // −t_far·s = −(t_far·s) exactly, negated back.
    let negative = _mm_cmpgt_ps(acc, _mm_setzero_ps());
    let s = _mm_or_ps(
        _mm_and_ps(negative, w.s_neg),
        _mm_andnot_ps(negative, w.s_pos),
    );
    let far = _mm_xor_ps(_mm_mul_ps(acc, s), _mm_set1_ps(-0.0));
    // The scaled exits moved to lanes 0, 1, under the entries; t_near ≤ t_far && t_near ≤ t_hi.
    let far = _mm_movehl_ps(far, far);
    let ok = _mm_and_ps(_mm_cmple_ps(acc, far), _mm_cmple_ps(acc, _mm_set1_ps(t_hi)));
    let hit = _mm_movemask_ps(ok);
    let t0 = _mm_cvtss_f32(acc);
    let t1 = _mm_cvtss_f32(_mm_shuffle_ps::<0b01>(acc, acc));
    [(hit & 1 != 0).then_some(t0), (hit & 2 != 0).then_some(t1)]
}

/// The pair test in `f64`: the two children's distances of one kind of plane in one register.
#[inline(always)]
fn pair_f64<const SLACK: bool>(w: &Wide, n: &Node<f64>, t_lo: f64, t_hi: f64) -> [Option<f64>; 2] {
    // SAFETY: SSE2 is in the x86_64 baseline (every x86_64 CPU has it, the build enables it).
    // The two 16-byte (unaligned) loads per axis lie inside the 4-lane column (`near` is 0 or 2).
    unsafe { pair_f64_unchecked::<SLACK>(w, n, t_lo, t_hi) }
}

/// [`pair_f64`], the intrinsics' calls unchecked.
///
/// # Safety
/// The CPU has SSE2 (always, on x86_64).
#[inline(always)]
unsafe fn pair_f64_unchecked<const SLACK: bool>(
    w: &Wide,
    n: &Node<f64>,
    t_lo: f64,
    t_hi: f64,
) -> [Option<f64>; 2] {
    let mut near = _mm_set1_pd(t_lo);
    let mut far = _mm_set1_pd(f64::INFINITY);
    for a in 0..3 {
        let column = n.slabs[a].as_ptr();
        let (o, inv) = (_mm_castps_pd(w.o[a]), _mm_castps_pd(w.inv[a]));
        // The near pair and the far pair (in bounds: see `pair_f64`).
        let p0 = _mm_loadu_pd(column.add(w.near[a]));
        let p1 = _mm_loadu_pd(column.add(2 - w.near[a]));
        // t = (plane − o)·(1/d), then the slack: near planes lowered, far ones raised.
        let mut t0 = _mm_mul_pd(_mm_sub_pd(p0, o), inv);
        let mut t1 = _mm_mul_pd(_mm_sub_pd(p1, o), inv);
        if SLACK {
            let s = _mm_castps_pd(w.slack[a]);
            t0 = _mm_sub_pd(t0, s);
            t1 = _mm_add_pd(t1, s);
        }
        // `if t0 > t_near { t_near = t0 }`, `if t1 < t_far { t_far = t1 }`: the second operand
        // is kept on NaN and on equality.
        near = _mm_max_pd(t0, near);
        far = _mm_min_pd(t1, far);
    }
    // The exit's factor: s_neg where t_far < 0.
    let negative = _mm_cmplt_pd(far, _mm_setzero_pd());
    let s = _mm_or_pd(
        _mm_and_pd(negative, _mm_castps_pd(w.s_neg)),
        _mm_andnot_pd(negative, _mm_castps_pd(w.s_pos)),
    );
    let far = _mm_mul_pd(far, s);
    let ok = _mm_and_pd(
        _mm_cmple_pd(near, far),
        _mm_cmple_pd(near, _mm_set1_pd(t_hi)),
    );
    let hit = _mm_movemask_pd(ok);
    let t0 = _mm_cvtsd_f64(near);
    let t1 = _mm_cvtsd_f64(_mm_unpackhi_pd(near, near));
    [(hit & 1 != 0).then_some(t0), (hit & 2 != 0).then_some(t1)]
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::accel::bvh::Link;
    use crate::geometry::{Ray, Vec3};
    use crate::shapes::Aabb;

    const MODES: [BoxTest; 4] = [
        BoxTest::Robust,
        BoxTest::Plain,
        BoxTest::TightenedTestOnly,
        BoxTest::ExitMarginOnly,
    ];

    /// The bits of a test's answer (`f32` widens to `f64` exactly, so the map is injective on
    /// non-NaN values, and tells `−0` from `+0`).
    fn bits<R: Real>(p: &[Option<R>; 2]) -> [Option<u64>; 2] {
        [0, 1].map(|c| p[c].as_ref().map(|t| t.to_f64().to_bits()))
    }

    /// A value from `shared` (so origins lie on planes, boxes are flat or share planes), a
    /// special value, or a uniform one.
    fn value(rng: &mut SmallRng, shared: &[f64]) -> f64 {
        const SPECIAL: [f64; 12] = [
            0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-30, -1e-30, 1e30, -1e30, 1e-310, 3.0,
        ];
        match rng.random_range(0..4) {
            0 => shared[rng.random_range(0..shared.len())],
            1 => SPECIAL[rng.random_range(0..SPECIAL.len())],
            _ => rng.random_range(-4.0..4.0),
        }
    }

    /// A direction component: often ±0, tiny (its reciprocal overflows in `f32`), or huge.
    fn direction(rng: &mut SmallRng) -> f64 {
        const SPECIAL: [f64; 8] = [0.0, -0.0, 1e-40, -1e-40, 1e-300, 1e35, -1.0, 0.25];
        if rng.random_range(0..3) == 0 {
            SPECIAL[rng.random_range(0..SPECIAL.len())]
        } else {
            rng.random_range(-1.0..1.0)
        }
    }

    /// The SSE2 pair test against the generic one on `cases` random nodes and rays in `R`, every
    /// box test, with and without slack, for several intervals (including ones ending exactly
    /// at an entry distance); returns how many child tests hit and missed.
    fn agree<R: Real + Copy>(seed: u64, cases: usize) -> (usize, usize) {
        let mut rng = SmallRng::seed_from_u64(seed);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..cases {
            let shared: Vec<f64> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
            let mut boxes = Vec::new();
            for _ in 0..2 {
                let mut lo = [0.0; 3];
                let mut hi = [0.0; 3];
                for a in 0..3 {
                    let (x, y) = (value(&mut rng, &shared), value(&mut rng, &shared));
                    // Mostly ordered boxes (some flat); now and then an inverted one.
                    (lo[a], hi[a]) = match rng.random_range(0..8) {
                        0 => (x, x),
                        1 => (x, y),
                        _ => (x.min(y), x.max(y)),
                    };
                }
                boxes.push(Aabb {
                    min: Vec3::<R>::from_f64(lo),
                    max: Vec3::from_f64(hi),
                });
            }
            let node = Node::pair(&boxes[0], &boxes[1], [Link::default(); 2]);
            let o = [0, 1, 2].map(|_| value(&mut rng, &shared));
            let d = [0, 1, 2].map(|_| direction(&mut rng));
            let ray = Ray::new(Vec3::<R>::from_f64(o), Vec3::from_f64(d));
            let slack =
                [0, 1, 2].map(|_| [0.0, 1e-7, 0.5, f64::INFINITY, 1e-300][rng.random_range(0..5)]);
            for mode in MODES {
                let plain = RayCtx::with_margin(&ray, mode, 3);
                let slacked = RayCtx {
                    slack: Vec3::from_f64(slack),
                    ..RayCtx::with_margin(&ray, mode, 8)
                }
                .with_wide();
                for ctx in [&plain, &slacked] {
                    const ENDS: [f64; 10] = [
                        f64::NEG_INFINITY,
                        -1.0,
                        -0.0,
                        0.0,
                        1e-6,
                        1.0,
                        2.5,
                        1e30,
                        f64::INFINITY,
                        f64::NAN,
                    ];
                    let mut lo = R::lit(ENDS[rng.random_range(0..4)]);
                    let mut hi = R::lit(ENDS[rng.random_range(3..ENDS.len())]);
                    for round in 0..4 {
                        let (a, b) = (
                            check::<R, false>(ctx, &node, &lo, &hi),
                            check::<R, true>(ctx, &node, &lo, &hi),
                        );
                        for t in a.iter().chain(&b) {
                            if t.is_some() {
                                hits += 1;
                            } else {
                                misses += 1;
                            }
                        }
                        // Next: an interval ending exactly at (or one ulp below) an entry, or
                        // starting at one.
                        let Some(t) = a.iter().chain(&b).flatten().next().copied() else {
                            break;
                        };
                        match round {
                            0 => hi = t,
                            1 => hi = t.next_down(),
                            _ => (lo, hi) = (t, R::lit(ENDS[rng.random_range(3..ENDS.len())])),
                        }
                    }
                }
            }
        }
        (hits, misses)
    }

    /// One comparison; returns the generic answer.
    fn check<R: Real + Copy, const SLACK: bool>(
        ctx: &RayCtx<R>,
        node: &Node<R>,
        lo: &R,
        hi: &R,
    ) -> [Option<R>; 2] {
        let wide = enter_pair::<R, SLACK>(ctx, node, lo, hi).expect("an SSE2 precision");
        let generic = ctx.enter_pair_generic::<SLACK>(node, lo, hi);
        assert_eq!(
            bits(&wide),
            bits(&generic),
            "SLACK {SLACK} mode {:?}: {node:?} o {:?} 1/d {:?} slack {:?} [{lo:?}, {hi:?}]: \
             SSE2 {wide:?}, generic {generic:?}",
            ctx.mode,
            ctx.o,
            ctx.inv_d,
            ctx.slack
        );
        generic
    }

    /// The SSE2 pair test decides and enters exactly as the generic one, in `f32`.
    #[test]
    fn sse2_pair_test_is_the_generic_one_f32() {
        let (hits, misses) = agree::<f32>(11, 20_000);
        assert!(
            hits > 20_000 && misses > 20_000,
            "{hits} hits, {misses} misses"
        );
    }

    /// The SSE2 pair test decides and enters exactly as the generic one, in `f64`.
    #[test]
    fn sse2_pair_test_is_the_generic_one_f64() {
        let (hits, misses) = agree::<f64>(12, 20_000);
        assert!(
            hits > 20_000 && misses > 20_000,
            "{hits} hits, {misses} misses"
        );
    }

    /// Another precision is left to the generic test.
    #[test]
    fn other_precisions_are_not_sse2() {
        use crate::real::DoubleDouble;
        let b = Aabb {
            min: Vec3::<DoubleDouble>::from_f64([0.0; 3]),
            max: Vec3::from_f64([1.0; 3]),
        };
        let node = Node::pair(&b, &b, [Link::default(); 2]);
        let ray = Ray::<DoubleDouble>::from_f64([-1.0; 3], [1.0; 3]);
        let ctx = RayCtx::new(&ray, BoxTest::Robust);
        let (lo, hi) = (DoubleDouble::zero(), DoubleDouble::infinity());
        assert!(enter_pair::<_, false>(&ctx, &node, &lo, &hi).is_none());
        assert!(ctx.enter_pair::<false>(&node, &lo, &hi)[0].is_some());
    }
}
