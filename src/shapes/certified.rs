//! The certified intersector: every decision exactly the oracle's, `t` correctly rounded, at
//! the cost of a float filter except where the filter cannot decide.
//!
//! One query (a primitive, a ray, an open range `(t_min, t_max)`) is answered in up to three
//! stages, each only when the one before cannot decide (Shewchuk's adaptive scheme; the design's
//! "certified adaptive intersection"):
//!
//! 1. **Filter.** The exact hit equation evaluated in plain floats with a certified *static*
//!    error bound, a few operations more than the plain test: for triangles a forward bound on
//!    the three edge functions (below), in `R::Wide` on the exactly widened query when a `t` is
//!    wanted (there its enclosure of a hit's `t` settles the rounding) and in `R` for a
//!    decision alone ([`hits`]: most shadow rays are settled without widening anything); for
//!    spheres, planes, discs and boxes in
//!    `R::Wide` on the exactly widened query (`f32 → f64`), with the forward bounds of
//!    [`Tracked`] (the sphere's and box's `static_roots`, the plane's `static_plane`, the
//!    disc's `static_plane` then `static_rim`): the bounds are a few units of `f64`'s roundoff,
//!    so this one evaluation decides nearly every query *and* encloses `t` narrowly enough
//!    that both ends round to the same value of `R` — which is then the
//!    correctly rounded exact `t` (rounding is monotone). A sign, a comparison with
//!    `t_min`/`t_max` or a clip test is taken only when the bound puts it beyond doubt;
//!    otherwise the query is *undecided*. (Quadrics, whose polynomial is larger, have the
//!    interval filter of stage 2, evaluated in `R`, as their stage 1.)
//! 2. **Intervals in `R::Wide`**: the outward-rounded [`Interval`] enclosures the hit-point
//!    certificates use (`exact_roots` / `exact_t_enclosure`; Haines' discriminant for
//!    spheres, which does not cancel for a small sphere far away), or, after the triangle's
//!    filter in `R` of an occlusion test, the same filter in `R::Wide`: decides most of what
//!    stage 1 could not, and gives `t` for a hit whose stage-1 enclosure did not settle it.
//! 3. **Exact**, in rationals ([`Shape::exact_hit`], the oracle's own solvers): decides every
//!    remaining query — exact ties (a ray through an edge or a vertex, a tangent ray, a hit exactly
//!    at `t_min`) land here and are decided by the oracle's conventions (closed triangles, discs,
//!    boxes and clip boxes; rays in a triangle's plane or parallel to a plane miss) — and its `t`
//!    is rounded correctly ([`ExactT::round`](crate::exact::ExactT::round)).
//!
//! So hit or miss is the oracle's on every query, and a hit's `t` is the exact `t` correctly
//! rounded to `R` (which may equal `t_min` or `t_max` when the exact value lies within half an ulp
//! of it: the decision is exact, the reported value its rounding). The hit point is `o + t·d` and
//! its `p_error` a box around it that holds the exact hit point `o + t_exact·d`, which lies on
//! the exact surface (a static forward bound, `hit_point_error`); the normal is the primitive's
//! at that point.
//!
//! ## The triangle's filter
//! With `A = v0 − o`, `B = v1 − o`, `C = v2 − o` the exact edge functions are the triple products
//! `E0 = d·(B×C)`, `E1 = d·(C×A)`, `E2 = d·(A×B)` (the exact barycentrics are `Eᵢ/S`, `S = ΣEᵢ =
//! d·n`) and `t = det(A, B, C)/S = n·(v0 − o)/(n·d)`: the algebra of the oracle's Cramer rule,
//! decided on signs. Computed in `R` (the differences rounded, then products and sums), each
//! elementary term `dᵢ·Bⱼ·Cₖ` carries at most seven roundings (two in the differences, five in
//! the cross and dot products), so with `M = Σ|dᵢ|(|bⱼ||cₖ| + |bₖ||cⱼ|)` from the computed
//! differences, `|e − E| ≤ γ(7)·M/((1 − u)²(1 − γ(5))) ≤ γ(15)·M`, raised to `γ(16)·M` for the
//! rounding of the bound itself, plus a term for underflow (η the smallest positive value): a
//! product that underflows errs by up to `η/2` absolutely, so a cross-product component by up
//! to `η`, which its factor `dᵢ` scales to `|dᵢ|·η`, and the outer products add `η/2` each —
//! `(Σ|dᵢ| + 3/2)·η` before the later roundings, covered by `32η` while `Σ|dᵢ| ≤ 30` and by
//! `Σ|dᵢ|·2⁻¹²⁶` beyond (a constant alone would not do: `dᵢ` is a vertex coordinate in `det`,
//! of any size) — Higham's standard model, as pbrt-v4's `gamma` bounds.
//! Two edge functions certainly of opposite signs: a miss; all three certainly of one sign: a
//! hit candidate, whose `t` is enclosed by interval division of the bounded `det` and `S`.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use super::aabb::Reciprocals;
use super::plane::static_plane;
use super::{
    interval_vec, unit_normal, Aabb, Decided, ExactRoots, Hit, Shape, ShapeKind, Triangle, Verdict,
};
use crate::exact::{self, open_range, quadratic, quadric_hit, rational, ExactHit};
use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real, Tracked};

/// The stage that decided a query (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// The float filter in `R`.
    Filter,
    /// The filter again in `R::Wide`.
    Wide,
    /// Exact rational arithmetic.
    Exact,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 3] = [Stage::Filter, Stage::Wide, Stage::Exact];

    /// The name in tables.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Stage::Filter => "filter",
            Stage::Wide => "wide",
            Stage::Exact => "exact",
        }
    }
}

/// Deliberately weakened variants, so the tests can show that the decision checks catch a
/// filter that is not certified. Never used by a render.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weakness {
    /// The certified intersector as documented.
    None,
    /// The triangle filter trusts the signs of its edge functions with no error bound.
    NoBound,
    /// An undecided query is answered by the plain `f32`-style evaluation in `R` (its
    /// formulation's default) instead of going wider.
    NoFallback,
}

const KINDS: usize = ShapeKind::ALL.len();
const STAGES: usize = Stage::ALL.len();

/// Queries decided per primitive kind and stage: which stage decided hit or miss, and, for
/// hits, which stage gave the correctly rounded `t` (a hit decided by the filter usually takes its
/// `t` from the wide stage: the filter's enclosure is rarely a single value).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FallbackCounts {
    /// `decisions[kind][stage]`, indexed as [`ShapeKind::ALL`] and [`Stage::ALL`].
    pub decisions: [[u64; STAGES]; KINDS],
    /// `t_values[kind][stage]`: the hits among them, by the stage their `t` came from.
    pub t_values: [[u64; STAGES]; KINDS],
}

impl FallbackCounts {
    /// Queries of `kind` whose hit/miss `stage` decided.
    #[must_use]
    pub fn get(&self, kind: ShapeKind, stage: Stage) -> u64 {
        self.decisions[kind as usize][stage as usize]
    }

    /// Hits of `kind` whose `t` came from `stage` (a decision-only query, [`hits`], has none).
    #[must_use]
    pub fn t_from(&self, kind: ShapeKind, stage: Stage) -> u64 {
        self.t_values[kind as usize][stage as usize]
    }

    /// Queries of `kind`, all stages.
    #[must_use]
    pub fn total(&self, kind: ShapeKind) -> u64 {
        self.decisions[kind as usize].iter().sum()
    }

    /// Hits of `kind` whose `t` was computed, all stages.
    #[must_use]
    pub fn hits(&self, kind: ShapeKind) -> u64 {
        self.t_values[kind as usize].iter().sum()
    }

    /// The counts gathered since `earlier` (a snapshot taken before).
    #[must_use]
    pub fn since(&self, earlier: &FallbackCounts) -> FallbackCounts {
        let mut out = self.clone();
        let sub = |a: &mut [[u64; STAGES]; KINDS], b: &[[u64; STAGES]; KINDS]| {
            for (row, e) in a.iter_mut().zip(b) {
                for (c, e) in row.iter_mut().zip(e) {
                    *c -= e;
                }
            }
        };
        sub(&mut out.decisions, &earlier.decisions);
        sub(&mut out.t_values, &earlier.t_values);
        out
    }

    /// One line per kind with queries: `triangle: 1234 queries decided by filter 99.1 %, wide
    /// 0.8 %, exact 0.1 %; 456 t values, from filter 0 %, wide 99.8 %, exact 0.2 %` (the `t`
    /// values are those of the hits whose `t` was asked for: not of occlusion tests).
    #[must_use]
    pub fn summary(&self) -> Vec<String> {
        let shares = |row: &[u64; STAGES], n: u64| -> String {
            Stage::ALL
                .iter()
                .map(|&s| {
                    let c = row[s as usize];
                    format!("{} {:.4} %", s.name(), 100.0 * c as f64 / n.max(1) as f64)
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        ShapeKind::ALL
            .iter()
            .filter(|&&k| self.total(k) > 0)
            .map(|&k| {
                let (n, h) = (self.total(k), self.hits(k));
                format!(
                    "{}: {n} queries decided by {}; {h} t values, from {}",
                    format!("{k:?}").to_lowercase(),
                    shares(&self.decisions[k as usize], n),
                    shares(&self.t_values[k as usize], h)
                )
            })
            .collect()
    }
}

/// One thread's counters, decisions then `t` values (registered once in [`REGISTRY`], so a
/// snapshot can sum them all while each thread increments only its own, uncontended).
type Cells = [[[AtomicU64; STAGES]; KINDS]; 2];

static REGISTRY: Mutex<Vec<&'static Cells>> = Mutex::new(Vec::new());

thread_local! {
    // A plain constant-initialised cell (no lazy initialisation to check, no destructor to
    // register): read on every query. Its cells are allocated on the thread's first query and
    // live for the process, as the registry keeps them for the snapshots anyway.
    static LOCAL: Cell<Option<&'static Cells>> = const { Cell::new(None) };
}

/// This thread's cells (read on every query: inline), allocated on its first query.
#[inline]
fn local_cells() -> &'static Cells {
    match LOCAL.with(Cell::get) {
        Some(cells) => cells,
        None => register_cells(),
    }
}

/// Allocates and registers this thread's cells (once per thread).
#[cold]
#[inline(never)]
fn register_cells() -> &'static Cells {
    let cells: &'static Cells = Box::leak(Box::default());
    REGISTRY
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .push(cells);
    LOCAL.with(|c| c.set(Some(cells)));
    cells
}

/// Counts one query of `kind`: the stage that decided it and, for a hit, the stage of its `t`.
#[inline]
fn count(kind: ShapeKind, decided: Stage, t: Option<Stage>) {
    // Only the owning thread writes its cells, so a plain load and store increments them: no
    // locked read-modify-write (which costs more than a whole filter) on every query; readers
    // see some recent value either way.
    let bump = |a: &AtomicU64| a.store(a.load(Ordering::Relaxed) + 1, Ordering::Relaxed);
    let c = local_cells();
    bump(&c[0][kind as usize][decided as usize]);
    if let Some(t) = t {
        bump(&c[1][kind as usize][t as usize]);
    }
}

/// The queries decided so far by every thread, per kind and stage (take one before and one after
/// a piece of work and subtract with [`FallbackCounts::since`]).
#[must_use]
pub fn fallback_counts() -> FallbackCounts {
    let mut out = FallbackCounts::default();
    let registry = REGISTRY
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    for cells in registry.iter() {
        for (table, cells) in [&mut out.decisions, &mut out.t_values]
            .into_iter()
            .zip(cells.iter())
        {
            for (row, cr) in table.iter_mut().zip(cells) {
                for (c, a) in row.iter_mut().zip(cr) {
                    *c += a.load(Ordering::Relaxed);
                }
            }
        }
    }
    out
}

/// The certified nearest hit of `ray` with `shape` in `(t_min, t_max)` (module documentation).
#[must_use]
pub fn intersect<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
    intersect_with(Weakness::None, shape, ray, t_min, t_max)
}

/// [`intersect`] or one of its deliberately weakened variants (tests only).
#[doc(hidden)]
#[must_use]
pub fn intersect_with<R: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Hit<R>> {
    let t = nearest_t_with(weak, shape, ray, t_min, t_max)?;
    make_hit(shape, ray, t)
}

/// The certified `t` of [`intersect`] without the hit record: `Some` exactly when `intersect`
/// is. For the searches that compare many candidates and keep one (the closest hit) or none
/// (an occlusion test): the record ([`hit_at`]) is then built once, for the one kept.
#[must_use]
pub fn nearest_t<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<R> {
    Query::new(ray, t_min).nearest_t(shape, t_max)
}

fn nearest_t_with<R: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<R> {
    Query::new(ray, t_min).nearest_t_with(weak, shape, t_max)
}

/// A ray and the lower end of its range, prepared once for the many candidates of a search
/// ([`Query::nearest_t`] is [`nearest_t`]): the ray's validity checked and the ray and `t_min`
/// exactly widened to `R::Wide` once per ray, not once per candidate (for a small primitive
/// these conversions and checks cost as much as its filter's arithmetic).
pub struct Query<'a, R: Real> {
    ray: &'a Ray<R>,
    t_min: &'a R,
    /// [`Ray::is_valid`]: an invalid ray hits nothing.
    valid: bool,
    wide_ray: Ray<R::Wide>,
    wide_t_min: R::Wide,
    /// The direction's reciprocals in `R`, for the box filter of a decision alone
    /// ([`Query::hits`]); once per ray (when a box first asks), so that the box filter
    /// multiplies instead of dividing six times per box.
    inv_d: Reciprocals<R>,
    /// The widened direction's reciprocals, for the box filter in `R::Wide`.
    wide_inv_d: Reciprocals<R::Wide>,
}

impl<'a, R: Real> Query<'a, R> {
    /// The query of `ray` from `t_min`.
    #[must_use]
    pub fn new(ray: &'a Ray<R>, t_min: &'a R) -> Self {
        let w = |p: &Vec3<R>| p.map(R::to_wide);
        Query {
            ray,
            t_min,
            valid: ray.is_valid(),
            wide_ray: Ray::new(w(&ray.o), w(&ray.d)),
            wide_t_min: t_min.to_wide(),
            inv_d: Reciprocals::new(),
            wide_inv_d: Reciprocals::new(),
        }
    }

    /// [`nearest_t`] of `shape` for this ray in `(t_min, t_max)`.
    #[must_use]
    pub fn nearest_t(&self, shape: &Shape<R>, t_max: &R) -> Option<R> {
        self.nearest_t_with(Weakness::None, shape, t_max)
    }

    fn nearest_t_with(&self, weak: Weakness, shape: &Shape<R>, t_max: &R) -> Option<R> {
        if !self.valid {
            return None;
        }
        let (t, decided) = certified_t(weak, shape, self, t_max);
        count(shape.kind(), decided, t.as_ref().map(|(_, s)| *s));
        // An exact t beyond R's range for the hit point (`make_hit` would give no record).
        t.map(|(t, _)| t).filter(|t| self.ray.at(t).is_finite())
    }

    /// [`hits`] of `shape` for this ray in `(t_min, t_max)`.
    #[must_use]
    pub fn hits(&self, shape: &Shape<R>, t_max: &R) -> bool {
        self.hits_with(Weakness::None, shape, t_max)
    }

    fn hits_with(&self, weak: Weakness, shape: &Shape<R>, t_max: &R) -> bool {
        if !self.valid {
            return false;
        }
        let (hit, decided) = certified_decision(weak, shape, self, t_max);
        count(shape.kind(), decided, None);
        hit
    }

    /// The query with its range's upper end `t_max`, widened.
    fn widened(&self, t_max: &R) -> Widened<'_, R> {
        Widened {
            ray: &self.wide_ray,
            inv_d: &self.wide_inv_d,
            t_min: &self.wide_t_min,
            t_max: t_max.to_wide(),
        }
    }
}

/// The hit record of [`intersect`] at a certified `t` of this shape and ray ([`nearest_t`]).
#[must_use]
pub fn hit_at<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t: R) -> Option<Hit<R>> {
    make_hit(shape, ray, t)
}

/// Whether the exact ray hits the exact shape in `(t_min, t_max)` — the certified decision of
/// [`nearest_t`] without its `t` (an occlusion test): a hit decided by a filter whose `t`
/// enclosure does not settle the rounding is not taken further. (It can differ from
/// `nearest_t(..).is_some()` only for an exact hit whose `t` rounds beyond `R`'s range.)
#[must_use]
pub fn hits<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> bool {
    Query::new(ray, t_min).hits(shape, t_max)
}

/// [`hits`] or one of its deliberately weakened variants (tests only): `NoBound` trusts the
/// filters' signs with no error bound, `NoFallback` answers what the first filter leaves
/// undecided by the plain float evaluation.
#[doc(hidden)]
#[must_use]
pub fn hits_with<R: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> bool {
    Query::new(ray, t_min).hits_with(weak, shape, t_max)
}

/// The stages of [`certified_t`] for the decision alone.
fn certified_decision<R: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    q: &Query<'_, R>,
    t_max: &R,
) -> (bool, Stage) {
    let (ray, t_min) = (q.ray, q.t_min);
    // Stage 1 in R, before anything is widened: no t is needed, so a filter in R that decides
    // is enough — the static one (sound in any correctly rounded R; in f32 it decides every
    // query whose margin exceeds a few f32 roundoffs, nearly all occlusion tests), else the
    // filter in R of triangles and quadrics.
    let inv_d = Some(&q.inv_d);
    if let Some(hit) = static_verdict_as(weak, shape, R::clone, ray, inv_d, t_min, t_max)
        .and_then(|v| v.decision())
    {
        return (hit, Stage::Filter);
    }
    let static_wide = has_static_filter::<R::Wide>(shape);
    if !static_wide {
        if let Some(hit) = verdict(weak, shape, ray, t_min, t_max).decision() {
            return (hit, Stage::Filter);
        }
    }
    if weak == Weakness::NoFallback {
        return (plain_t(shape, ray, t_min, t_max).is_some(), Stage::Filter);
    }
    let w = q.widened(t_max);
    if static_wide {
        if let Some(hit) = w.static_verdict(weak, shape).and_then(|v| v.decision()) {
            return (hit, Stage::Filter);
        }
    }
    match w.verdict(weak, shape).decision() {
        Some(hit) => (hit, Stage::Wide),
        None => (shape.exact_hit(ray, t_min, t_max).is_some(), Stage::Exact),
    }
}

/// A ray and range exactly widened to `R::Wide` ([`Real::to_wide`]): what stage 1 (for the kinds
/// whose static filter runs there, on the primitive's widened parts) and stage 2 (on the
/// widened shape, [`widen_shape`], built only when it runs) evaluate.
struct Widened<'q, R: Real> {
    ray: &'q Ray<R::Wide>,
    inv_d: &'q Reciprocals<R::Wide>,
    t_min: &'q R::Wide,
    t_max: R::Wide,
}

impl<R: Real> Widened<'_, R> {
    /// The static filter in `R::Wide` ([`static_verdict_as`]).
    fn static_verdict(&self, weak: Weakness, shape: &Shape<R>) -> Option<Verdict<R::Wide>> {
        static_verdict_as(
            weak,
            shape,
            R::to_wide,
            self.ray,
            Some(self.inv_d),
            self.t_min,
            &self.t_max,
        )
    }

    /// Stage 2's interval filter in `R::Wide` on the widened shape ([`verdict`]).
    fn verdict(&self, weak: Weakness, shape: &Shape<R>) -> Verdict<R::Wide> {
        verdict(weak, &widen_shape(shape), self.ray, self.t_min, &self.t_max)
    }
}

/// The decision and the correctly rounded `t`: `(Some((t, stage of t)) or None, stage of the
/// decision)`.
fn certified_t<R: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    q: &Query<'_, R>,
    t_max: &R,
) -> (Option<(R, Stage)>, Stage) {
    let (ray, t_min) = (q.ray, q.t_min);
    let exact_t = || {
        shape
            .exact_hit(ray, t_min, t_max)
            .map(|h| (h.t.round::<R>(), Stage::Exact))
    };
    // The NoFallback variant's answer to a query its first filter left undecided: the plain
    // float evaluation, counted as the filter's.
    let no_fallback = || {
        let t = plain_t(shape, ray, t_min, t_max);
        (t.map(|t| (t, Stage::Filter)), Stage::Filter)
    };
    // Rounding is monotone: when both ends of an enclosure in R::Wide round alike, so does the
    // exact t.
    let settle = |t: &Interval<R::Wide>| {
        let (lo, hi) = (R::from_wide(&t.lo), R::from_wide(&t.hi));
        (lo == hi).then_some(lo)
    };
    // Stage 1, the filter: for spheres, planes, discs and boxes the static filter in R::Wide on
    // the exactly widened query (its bounds are a few units of R::Wide's roundoff, so it
    // decides nearly every query and settles t at once); for triangles the edge-function filter
    // in R::Wide (below); for quadrics the interval filter in R.
    let mut decided = None;
    let static_wide = has_static_filter::<R::Wide>(shape);
    let triangle = matches!(shape, Shape::Triangle(_));
    if !static_wide && !triangle {
        match verdict(weak, shape, ray, t_min, t_max) {
            Verdict::Miss => return (None, Stage::Filter),
            // An enclosure that is a single value is the exact t itself.
            Verdict::Hit(t) if t.lo == t.hi => return (Some((t.lo, Stage::Filter)), Stage::Filter),
            Verdict::Hit(_) => decided = Some(Stage::Filter),
            Verdict::Undecided if weak == Weakness::NoFallback => return no_fallback(),
            Verdict::Undecided => {}
        }
    }
    let w = q.widened(t_max);
    if triangle {
        // The triangle's filter in R::Wide on the exactly widened query, its only stage before
        // the exact one. Why not first in R, as for a decision alone: a t is wanted here, and
        // R's enclosure of it never settles the rounding, so every hit would run the filter a
        // second time in R::Wide; in R::Wide the same operations (scalar, as fast as in R)
        // decide the misses as well and settle a hit's t at once.
        return match w.verdict(weak, shape) {
            Verdict::Miss => (None, Stage::Filter),
            Verdict::Hit(t) => {
                let t = settle(&t).map(|t| (t, Stage::Filter)).or_else(exact_t);
                (t, Stage::Filter)
            }
            Verdict::Undecided if weak == Weakness::NoFallback => no_fallback(),
            Verdict::Undecided => (exact_t(), Stage::Exact),
        };
    }
    if static_wide {
        match w.static_verdict(weak, shape) {
            Some(Verdict::Miss) => return (None, Stage::Filter),
            Some(Verdict::Hit(t)) => match settle(&t) {
                Some(t) => return (Some((t, Stage::Filter)), Stage::Filter),
                // The static bound is coarser than the interval one (it counts a rounding
                // for every operation, even the exact ones): the interval filter may still
                // settle t without the exact stage.
                None => decided = Some(Stage::Filter),
            },
            Some(Verdict::Undecided) if weak == Weakness::NoFallback => return no_fallback(),
            _ => {}
        }
    }
    // Stage 2: the interval filter in R::Wide (the triangle's static one), for the decision if
    // stage 1 had none, for the hit's t either way.
    match w.verdict(weak, shape) {
        Verdict::Miss if decided.is_none() => return (None, Stage::Wide),
        Verdict::Hit(t) => {
            let decided = decided.unwrap_or(Stage::Wide);
            let t = settle(&t).map(|t| (t, Stage::Wide)).or_else(exact_t);
            return (t, decided);
        }
        _ => {}
    }
    // Stage 3: exact — the decision where neither filter had one, the t of a hit the wide
    // filter left undecided, and whatever the two filters disagree on (which sound filters
    // never do).
    (exact_t(), decided.unwrap_or(Stage::Exact))
}

/// Whether [`static_verdict_as`] answers for `shape` in `S`: spheres, planes, discs and boxes, when
/// `S` rounds correctly (the one place that says which kinds have a static filter).
fn has_static_filter<S: Real>(shape: &Shape<impl Real>) -> bool {
    Tracked::<S>::applies()
        && matches!(
            shape,
            Shape::Sphere(_) | Shape::Plane(_) | Shape::Disc(_) | Shape::Box(_)
        )
}

/// The static filter ([`crate::real::Tracked`] bounds) of spheres, planes, discs and boxes, in
/// `S` (`R::Wide` on the widened query for a `t`; `R` itself first for a decision alone), for
/// a shape in `R` whose parts `conv` converts exactly to `S` ([`Real::to_wide`] for the widened
/// query, `R::clone` in `R`): only the primitive's own parts are converted, no [`Shape`] in `S`
/// is built (this is on the path of every query). `inv_d`: the ray's reciprocals
/// ([`Reciprocals`]) for the box's slabs, else they divide. `None` for the other kinds and when
/// the bounds do not apply to `S` (arithmetic not correctly rounded).
fn static_verdict_as<R: Real, S: Real>(
    weak: Weakness,
    shape: &Shape<R>,
    conv: impl Fn(&R) -> S,
    ray: &Ray<S>,
    inv_d: Option<&Reciprocals<S>>,
    t_min: &S,
    t_max: &S,
) -> Option<Verdict<S>> {
    if !has_static_filter::<S>(shape) {
        return None;
    }
    let weak = weak == Weakness::NoBound;
    let v = |p: &Vec3<R>| p.map(&conv);
    Some(match shape {
        Shape::Sphere(s) => super::Sphere {
            center: v(&s.center),
            radius: conv(&s.radius),
        }
        .static_roots(ray, weak)
        .verdict(t_min, t_max),
        Shape::Box(b) => Aabb {
            min: v(&b.min),
            max: v(&b.max),
        }
        .static_roots(ray, inv_d.and_then(|r| r.of(&ray.d)), weak)
        .verdict(t_min, t_max),
        Shape::Plane(p) => {
            let h = static_plane(&v(&p.normal), &v(&p.point), ray, weak);
            if h.out_of_range(t_min, t_max) {
                Verdict::Miss
            } else {
                plane_verdict(h.t(), None, t_min, t_max)
            }
        }
        Shape::Disc(d) => {
            let d = super::Disc {
                center: v(&d.center),
                normal: v(&d.normal),
                radius: conv(&d.radius),
            };
            let h = d.static_plane(ray, weak);
            // The rim is tested only for a plane hit that may lie in range: one certainly out
            // of it is a miss whatever the rim says (a shadow ray towards a disc light ends
            // just before the disc, so this is most of a light's occlusion tests), and most of
            // those are decided without dividing (`out_of_range`).
            if h.out_of_range(t_min, t_max) {
                return Some(Verdict::Miss);
            }
            let t = h.t();
            match plane_verdict(t.clone(), None, t_min, t_max) {
                Verdict::Miss => Verdict::Miss,
                _ => {
                    let rim = d.static_rim(&h, ray, weak);
                    plane_verdict(t, Some(rim), t_min, t_max)
                }
            }
        }
        // Excluded by `has_static_filter` above.
        Shape::Triangle(_) | Shape::Quadric(_) => return None,
    })
}

/// What the static filter alone answers for a query in `S` (tests only: it is sound in any
/// correctly rounded `S`, and in `f32`, unlike `f64` on `f32` inputs, a filter without its bound
/// decides wrongly often enough to show that the bound is what makes it sound).
#[doc(hidden)]
#[derive(Clone, Debug, PartialEq)]
pub enum StaticAnswer<S: Real> {
    /// No static filter for this kind (triangles have their own, quadrics none).
    NotApplicable,
    /// Certainly no exact hit in range.
    Miss,
    /// Certainly an exact hit, its `t` in `[lo, hi]`.
    Hit(S, S),
    /// Not decided.
    Undecided,
}

/// [`StaticAnswer`] of the static filter in `S` (`no_bound`: the weakened variant;
/// `reciprocal`: the box's slabs by the ray's reciprocals where [`Query`] has them, else by
/// division).
#[doc(hidden)]
#[must_use]
pub fn static_answer<S: Real>(
    no_bound: bool,
    reciprocal: bool,
    shape: &Shape<S>,
    ray: &Ray<S>,
    t_min: &S,
    t_max: &S,
) -> StaticAnswer<S> {
    let weak = if no_bound {
        Weakness::NoBound
    } else {
        Weakness::None
    };
    let inv_d = reciprocal.then(Reciprocals::new);
    match static_verdict_as(weak, shape, S::clone, ray, inv_d.as_ref(), t_min, t_max) {
        None => StaticAnswer::NotApplicable,
        Some(Verdict::Miss) => StaticAnswer::Miss,
        Some(Verdict::Hit(t)) => StaticAnswer::Hit(t.lo, t.hi),
        Some(Verdict::Undecided) => StaticAnswer::Undecided,
    }
}

/// The shape exactly widened to `R::Wide` ([`Real::to_wide`], no rational round trip: this is
/// on the path of every hit).
fn widen_shape<R: Real>(shape: &Shape<R>) -> Shape<R::Wide> {
    let w = |p: &Vec3<R>| p.map(R::to_wide);
    match shape {
        Shape::Triangle(t) => Shape::Triangle(Triangle::without_precomputed([
            w(&t.v[0]),
            w(&t.v[1]),
            w(&t.v[2]),
        ])),
        Shape::Sphere(s) => Shape::Sphere(super::Sphere {
            center: w(&s.center),
            radius: s.radius.to_wide(),
        }),
        // The certified filters read the point and normal only (the exact plane), not the
        // rounded Hesse distance that `from_parts` recomputes.
        Shape::Plane(p) => Shape::Plane(super::Plane::from_parts(w(&p.point), w(&p.normal))),
        Shape::Disc(d) => Shape::Disc(super::Disc {
            center: w(&d.center),
            normal: w(&d.normal),
            radius: d.radius.to_wide(),
        }),
        Shape::Quadric(q) => Shape::Quadric(Box::new(super::Quadric::from_parts(
            q.coef.clone().map(|c| c.to_wide()),
            w(&q.origin),
            Aabb {
                min: w(&q.bounds.min),
                max: w(&q.bounds.max),
            },
        ))),
        Shape::Box(b) => Shape::Box(Aabb {
            min: w(&b.min),
            max: w(&b.max),
        }),
    }
}

/// The range to test a candidate in when the best certified hit so far has `t_best`: a closer
/// exact hit lies below the best's exact `t`, hence below `next_up(t_best)` (`t_best` is its
/// correct rounding), so `(t_min, min(next_up(t_best), t_max))` still sees a candidate rounding
/// to the same `t`. `t_max` itself before any hit.
#[must_use]
pub fn reach<R: Real>(t_best: Option<&R>, t_max: &R) -> R {
    match t_best {
        Some(t) => t.next_up().min_of(t_max.clone()),
        None => t_max.clone(),
    }
}

/// Whether certified hit `a` (primitive index `ia`, parameter `ta`) is closer than `b` (`ib`,
/// `tb`), exactly: a smaller rounded `t` is a smaller exact `t` (correct rounding is monotone);
/// equal rounded values are compared exactly on `exact(i)`, the oracle's `t` of primitive `i`
/// ([`crate::exact::ExactT::cmp_exact`]); an exact tie goes to the lower index.
#[must_use]
pub fn closer<R: Real>(
    (ia, ta): (u32, &R),
    (ib, tb): (u32, &R),
    exact: impl Fn(u32) -> Option<crate::exact::ExactT>,
) -> bool {
    match ta.partial_cmp(tb) {
        Some(std::cmp::Ordering::Less) => true,
        Some(std::cmp::Ordering::Greater) | None => false,
        Some(std::cmp::Ordering::Equal) => match (exact(ia), exact(ib)) {
            (Some(a), Some(b)) => match a.cmp_exact(&b) {
                std::cmp::Ordering::Less => true,
                std::cmp::Ordering::Greater => false,
                std::cmp::Ordering::Equal => ia < ib,
            },
            // Both are certified hits, so both exact hits exist; kept total all the same.
            (Some(_), None) => true,
            _ => false,
        },
    }
}

/// The weak variant's answer to an undecided query: the plain evaluation of the exact equation
/// in `R`, with no bound (the midpoint of the filter's enclosure for the enclosure-based kinds,
/// the sign test on the computed edge functions for triangles).
fn plain_t<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<R> {
    match verdict(Weakness::NoBound, shape, ray, t_min, t_max) {
        Verdict::Hit(t) => Some(t.midpoint()),
        Verdict::Miss => None,
        Verdict::Undecided => match shape {
            Shape::Sphere(s) => s.exact_t_enclosure(ray, t_min, t_max).map(|t| t.midpoint()),
            Shape::Quadric(q) => q.exact_t_enclosure(ray, t_min, t_max).map(|t| t.midpoint()),
            Shape::Box(b) => b.exact_t_enclosure(ray, t_min, t_max).map(|t| t.midpoint()),
            Shape::Plane(_) | Shape::Disc(_) | Shape::Triangle(_) => None,
        }
        .filter(|t| t > t_min && t < t_max),
    }
}

/// Stage 1 or 2's answer in `S` (module documentation).
fn verdict<S: Real>(
    weak: Weakness,
    shape: &Shape<S>,
    ray: &Ray<S>,
    t_min: &S,
    t_max: &S,
) -> Verdict<S> {
    match shape {
        Shape::Triangle(tri) => triangle_verdict(weak, tri, ray, t_min, t_max),
        Shape::Plane(p) => plane_verdict(p.exact_t_enclosure(ray), None, t_min, t_max),
        Shape::Disc(d) => {
            let t = d.exact_t_enclosure(ray);
            let rim = disc_rim(&d.center, &d.radius, ray, &t);
            plane_verdict(t, rim, t_min, t_max)
        }
        Shape::Sphere(s) => s.exact_roots(ray).verdict(t_min, t_max),
        Shape::Quadric(q) => q.exact_roots(ray).verdict(t_min, t_max),
        Shape::Box(b) => b.exact_roots(ray).verdict(t_min, t_max),
    }
}

/// A plane's verdict from the enclosure of its exact `t` (also a disc's or a triangle's
/// supporting plane's): a finite enclosure means `n·d` is certainly non-zero, so the exact `t`
/// exists; `test` is the disc's rim test (`None` where there is none: `Some(true)`).
fn plane_verdict<S: Real>(
    t: Interval<S>,
    test: Option<Decided>,
    t_min: &S,
    t_max: &S,
) -> Verdict<S> {
    if t.is_nan() || !t.lo.is_finite() || !t.hi.is_finite() {
        return Verdict::Undecided;
    }
    let roots = ExactRoots::Some {
        roots: [Some((t, test.unwrap_or(Some(true)))), None],
        exist: Some(true),
    };
    roots.verdict(t_min, t_max)
}

/// The disc's closed rim test `|o + t·d − c|² ≤ r²` on the enclosure `t` of the plane hit.
fn disc_rim<S: Real>(c: &Vec3<S>, r: &S, ray: &Ray<S>, t: &Interval<S>) -> Option<Decided> {
    if t.is_nan() || !t.lo.is_finite() || !t.hi.is_finite() {
        return Some(None);
    }
    let o = interval_vec(&ray.o);
    let d = interval_vec(&ray.d);
    let ci = interval_vec(c);
    let x: [Interval<S>; 3] = std::array::from_fn(|i| &(&o[i] + &(t * &d[i])) - &ci[i]);
    let dist2 = &(&x[0].sqr() + &x[1].sqr()) + &x[2].sqr();
    let r2 = Interval::point(r.clone()).sqr();
    Some(if dist2.hi <= r2.lo {
        Some(true)
    } else if dist2.lo > r2.hi {
        Some(false)
    } else {
        None
    })
}

/// The triangle's filter in `S` (module documentation, "The triangle's filter").
fn triangle_verdict<S: Real>(
    weak: Weakness,
    tri: &Triangle<S>,
    ray: &Ray<S>,
    t_min: &S,
    t_max: &S,
) -> Verdict<S> {
    // The vertices relative to the ray origin (one rounding per component).
    let a = &tri.v[0] - &ray.o;
    let b = &tri.v[1] - &ray.o;
    let c = &tri.v[2] - &ray.o;
    let d = &ray.d;
    let slack = if weak == Weakness::NoBound {
        S::zero()
    } else {
        S::gamma(16)
    };
    // The underflow term of the bound for the outer factor `d` (module documentation), at least
    // the `(Σ|dᵢ| + 3/2)·η` it must cover after the later roundings: `32η` while `Σ|dᵢ| ≤ 30`
    // (every unit direction), else `Σ|dᵢ|·2⁻¹²⁶` (f32's least normal value, normal in every
    // rung, so at least 2²³·η). Neither is a product with a subnormal result, which the CPU
    // computes in microcode a hundred times slower (a product by 32η on every test cost 40 %).
    let eta32 = S::lit(32.0) * S::zero().next_up();
    let underflow = |ad: &Vec3<S>| {
        let l1 = ad.x.clone() + &ad.y + &ad.z;
        if l1 <= S::lit(30.0) {
            eta32.clone()
        } else {
            l1 * S::lit(2f64.powi(-126))
        }
    };
    // The triple product d·(x × y) (plain products and differences, as the bound assumes) and
    // its certified error bound γ(16)·Σ|dᵢ|(|xⱼ||yₖ| + |xₖ||yⱼ|) plus the underflow term `u_d`.
    let triple = |d: &Vec3<S>, u_d: &S, x: &Vec3<S>, y: &Vec3<S>| -> (S, S) {
        let e = d.dot(&x.cross_naive(y));
        let (ax, ay, ad) = (x.abs(), y.abs(), d.abs());
        let m = ad.x.clone() * (ax.y.clone() * &ay.z + ax.z.clone() * &ay.y)
            + ad.y.clone() * (ax.z.clone() * &ay.x + ax.x.clone() * &ay.z)
            + ad.z.clone() * (ax.x.clone() * &ay.y + ax.y.clone() * &ay.x);
        let bound = if weak == Weakness::NoBound {
            S::zero()
        } else {
            (slack.clone() * m).up_one_rounding() + u_d
        };
        (e, bound)
    };
    // A sign beyond doubt: +1, −1, or 0 (undecided, including a bound that overflowed).
    let sign = |(e, bound): &(S, S)| -> i8 {
        if !e.is_finite() || !bound.is_finite() {
            0
        } else if *e > *bound {
            1
        } else if *e < -bound.clone() {
            -1
        } else {
            0
        }
    };
    let u_d = underflow(&d.abs());
    let e0 = triple(d, &u_d, &b, &c);
    let s0 = sign(&e0);
    let e1 = triple(d, &u_d, &c, &a);
    let s1 = sign(&e1);
    // Two barycentrics certainly of opposite signs: no exact hit.
    if s0 * s1 < 0 {
        return Verdict::Miss;
    }
    let e2 = triple(d, &u_d, &a, &b);
    let s2 = sign(&e2);
    if s0 * s2 < 0 || s1 * s2 < 0 {
        return Verdict::Miss;
    }
    if s0 == 0 || s1 == 0 || s2 == 0 {
        return Verdict::Undecided;
    }
    // All three certainly of one sign: the exact ray crosses the triangle's interior. Its t =
    // det(A, B, C)/S with both enclosed from their bounds (outward), then divided as intervals.
    let det = triple(&a, &underflow(&a.abs()), &b, &c);
    let enclose = |(e, bound): &(S, S)| {
        Interval::new(
            (e.clone() - bound).down_one_rounding(),
            (e.clone() + bound).up_one_rounding(),
        )
    };
    let sum = &(&enclose(&e0) + &enclose(&e1)) + &enclose(&e2);
    let t = if weak == Weakness::NoBound {
        let v = det.0.clone() / (e0.0 + &e1.0 + &e2.0);
        Interval::new(v.clone(), v)
    } else {
        &enclose(&det) / &sum
    };
    plane_verdict(t, None, t_min, t_max)
}

/// The hit record at the certified `t`: `p = o + t·d`, the primitive's normal there, barycentrics
/// for triangles, and a box that holds the exact hit point as `p_error` ([`hit_point_error`]).
/// `None` only when `p` is not finite (an exact `t` beyond `R`'s range).
fn make_hit<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t: R) -> Option<Hit<R>> {
    let p = ray.at(&t);
    if !p.is_finite() {
        return None;
    }
    let mut bary = None;
    let n = match shape {
        Shape::Triangle(tri) => {
            bary = Some(barycentrics(tri, &p));
            tri.unit_normal()
        }
        Shape::Sphere(s) => {
            let local = &p - &s.center;
            if local.is_zero() {
                unit_normal(&-&ray.d)
            } else {
                unit_normal(&local)
            }
        }
        Shape::Plane(pl) => pl.normal.clone(),
        Shape::Disc(d) => d.normal.clone(),
        Shape::Quadric(q) => {
            let g = q.gradient(&p);
            if g.is_zero() || !g.is_finite() {
                unit_normal(&-&ray.d)
            } else {
                unit_normal(&g)
            }
        }
        Shape::Box(b) => box_normal(b, &p),
    };
    let p_error = hit_point_error(ray, &t, &p);
    Some(Hit {
        t,
        p,
        n,
        bary,
        p_error,
    })
}

/// A bound per axis on `|p − x|` for `p = fl(o + q)`, `q = fl(t·d)` (as [`Ray::at`] computes
/// it) and the exact hit point `x = o + T·d`, whose exact `T` lies within half an ulp of its
/// correct rounding `t`, so `|T − t| ≤ δ/2` with `δ = max(t⁺ − t, t − t⁻)` (exact neighbour
/// gaps). Two roundings, each relative to its own result: `|p − (o + q)| ≤ u/(1 − u)·|p|` and
/// `|q − t·d| ≤ u/(1 − u)·|q|` (plus `η/2` should `t·d` underflow); so `|p − x| ≤ u/(1 −
/// u)·(|p| + |q|) + (δ/2)·|d|`, evaluated as `fl(2u·fl(|p| + |q|)) + fl(¾δ·|d|) + η` — `2u(1 −
/// u)² ≥ u/(1 − u)` and `¾(1 − u)² ≥ ½` cover the rounding of the bound's own operations, so no
/// outward step is needed. Relative to `p`, not to `o`: a hit near the origin from a far ray
/// origin gets the small box its rounding earns. (The [`HitBound`](super::HitBound) box of the
/// interval form is about as tight and costs a dozen interval operations per hit.)
fn hit_point_error<R: Real>(ray: &Ray<R>, t: &R, p: &Vec3<R>) -> Vec3<R> {
    let delta = (t.next_up() - t).max_of(t.clone() - t.next_down());
    let two_u = R::lit(2.0) * R::unit_roundoff();
    // ¾δ is exact: δ is a power of two.
    let delta = R::lit(0.75) * delta;
    let eta = R::zero().next_up();
    let axis = |p: &R, d: &R| {
        let q = d.clone() * t;
        two_u.clone() * (p.abs() + q.abs()) + delta.clone() * d.abs() + &eta
    };
    Vec3::new(
        axis(&p.x, &ray.d.x),
        axis(&p.y, &ray.d.y),
        axis(&p.z, &ray.d.z),
    )
}

/// Barycentrics of a point `p` (near the triangle's plane) by areas projected on the plane of
/// the normal's dominant axis: shading data, not a decision.
fn barycentrics<R: Real>(tri: &Triangle<R>, p: &Vec3<R>) -> [R; 3] {
    let n = tri.unnormalised_normal();
    let an = n.abs();
    // Drop the dominant axis: (i, j) span the projection plane.
    let (i, j, k) = if an.x >= an.y && an.x >= an.z {
        (1, 2, 0)
    } else if an.y >= an.z {
        (2, 0, 1)
    } else {
        (0, 1, 2)
    };
    let area = |a: &Vec3<R>, b: &Vec3<R>| {
        let (ai, aj) = (a[i].clone() - &p[i], a[j].clone() - &p[j]);
        let (bi, bj) = (b[i].clone() - &p[i], b[j].clone() - &p[j]);
        ai * bj - aj * bi
    };
    let [v0, v1, v2] = &tri.v;
    let nk = n[k].clone();
    [area(v1, v2) / &nk, area(v2, v0) / &nk, area(v0, v1) / nk]
}

/// The outward normal of the box face nearest `p`.
fn box_normal<R: Real>(b: &Aabb<R>, p: &Vec3<R>) -> Vec3<R> {
    let mut best: Option<(R, usize, bool)> = None;
    for i in 0..3 {
        let to_min = (p[i].clone() - &b.min[i]).abs();
        let to_max = (p[i].clone() - &b.max[i]).abs();
        let (dist, on_max) = if to_max < to_min {
            (to_max, true)
        } else {
            (to_min, false)
        };
        if best.as_ref().is_none_or(|(d, _, _)| dist < *d) {
            best = Some((dist, i, on_max));
        }
    }
    let (_, axis, on_max) = best.unwrap_or((R::zero(), 0, false));
    let mut n = Vec3::zero();
    let s = if on_max { R::one() } else { -R::one() };
    match axis {
        0 => n.x = s,
        1 => n.y = s,
        _ => n.z = s,
    }
    n
}

impl<R: Real> Shape<R> {
    /// The exact nearest hit of `ray` with this shape in the open `(t_min, t_max)`, for the
    /// values as represented in `R`: the oracle's answer ([`crate::oracle::exact_hit`], which
    /// documents it), computed by its rational solvers.
    #[must_use]
    pub fn exact_hit(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<ExactHit> {
        let (o, d) = exact::exact_ray(ray)?;
        let inputs = self.rationals()?;
        let (q_min, q_max) = open_range(&inputs, &o, &d, t_min, t_max);
        match self {
            Shape::Triangle(tri) => {
                let v = [
                    tri.v[0].to_rational()?,
                    tri.v[1].to_rational()?,
                    tri.v[2].to_rational()?,
                ];
                rational::triangle(&v, &o, &d, &q_min, &q_max)
            }
            // The represented plane is n·(x − p₀) = 0: its exact distance is n·p₀ (not the
            // rounded Hesse `dist`, which is one formulation's approximation of it).
            Shape::Plane(p) => rational::plane(
                &p.normal.to_rational()?,
                &rational::dot(&p.normal.to_rational()?, &p.point.to_rational()?),
                &o,
                &d,
                &q_min,
                &q_max,
            ),
            Shape::Disc(s) => rational::disc(
                &s.center.to_rational()?,
                &s.normal.to_rational()?,
                &s.radius.to_rational()?,
                &o,
                &d,
                &q_min,
                &q_max,
            ),
            Shape::Box(b) => rational::aabb(
                &b.min.to_rational()?,
                &b.max.to_rational()?,
                &o,
                &d,
                &q_min,
                &q_max,
            ),
            Shape::Sphere(s) => quadratic::sphere(
                &s.center.to_rational()?,
                &s.radius.to_rational()?,
                &o,
                &d,
                &q_min,
                &q_max,
            ),
            Shape::Quadric(q) => quadric_hit(
                &q.coef,
                &q.origin,
                &q.bounds.min,
                &q.bounds.max,
                ray,
                t_min,
                t_max,
            ),
        }
    }

    /// Every input of the shape, as rationals (`None` when one is not finite).
    fn rationals(&self) -> Option<Vec<rug::Rational>> {
        let v3 = |v: &Vec3<R>| v.to_rational().map(|a| a.to_vec());
        let mut out = Vec::new();
        match self {
            Shape::Triangle(t) => {
                for v in &t.v {
                    out.extend(v3(v)?);
                }
            }
            Shape::Plane(p) => {
                out.extend(v3(&p.normal)?);
                out.extend(v3(&p.point)?);
            }
            Shape::Disc(s) => {
                out.extend(v3(&s.center)?);
                out.extend(v3(&s.normal)?);
                out.push(s.radius.to_rational()?);
            }
            Shape::Box(b) => {
                out.extend(v3(&b.min)?);
                out.extend(v3(&b.max)?);
            }
            Shape::Sphere(s) => {
                out.extend(v3(&s.center)?);
                out.push(s.radius.to_rational()?);
            }
            Shape::Quadric(q) => {
                for c in &q.coef {
                    out.push(c.to_rational()?);
                }
                out.extend(v3(&q.origin)?);
                out.extend(v3(&q.bounds.min)?);
                out.extend(v3(&q.bounds.max)?);
            }
        }
        Some(out)
    }
}
