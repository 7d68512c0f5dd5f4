//! The BVH's types and its conservative traversal (the build is in `build.rs`).

use std::mem::MaybeUninit;

use super::rounded::{BvhFloat, RoundedKind, RoundedRay};
use super::slab::RayCtx;
use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::Aabb;

/// The deepest leaf the build produces (root at depth 0), and so the traversal stack's size.
pub const MAX_DEPTH: usize = 64;

/// Parameters of the binned SAH build.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildOptions {
    /// The most primitives a leaf may hold (default 4; values below 1 count as 1, above
    /// `u16::MAX` as `u16::MAX`). A node with more is always split; one with fewer becomes a leaf
    /// when SAH says splitting does not pay.
    pub max_leaf_size: usize,
    /// Number of centroid bins per axis (default 16; clamped to `2..=256`).
    pub bins: usize,
    /// SAH cost of visiting an interior node (two box tests), relative to `intersection_cost`.
    pub traversal_cost: f64,
    /// SAH cost of one primitive test.
    pub intersection_cost: f64,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            max_leaf_size: 4,
            bins: 16,
            traversal_cost: 1.0,
            intersection_cost: 1.0,
        }
    }
}

/// Shape and quality figures of a built BVH (build time is measured by the caller).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// Number of primitives.
    pub primitives: usize,
    /// Number of nodes, interior and leaves.
    pub nodes: usize,
    /// Number of leaves.
    pub leaves: usize,
    /// Depth of the deepest leaf (the root alone has depth 0).
    pub depth: usize,
    /// The largest number of primitives in one leaf.
    pub max_leaf_primitives: usize,
    /// SAH cost of the tree: `Σ_interior A/A_root·C_trav + Σ_leaves A/A_root·C_isect·N`, from the
    /// `f64` approximations of the node boxes (0 for an empty BVH).
    pub sah_cost: f64,
}

/// How traversal tests a node box against the ray.
///
/// Only [`BoxTest::Robust`] is conservative; the others exist so the tests and the harness can
/// *measure* what conservativeness buys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BoxTest {
    /// Ize's robust slab test: the box's exit distance is widened by `1 + 2γ(3)` (as
    /// [`crate::shapes::BoxMethod::RobustSlabs`]), and so is the ray's interval: `t_min` is
    /// lowered and the current closest distance raised by the same factor, so neither the box's
    /// rounded entry distance nor a primitive's rounded `t` can cull a hit.
    #[default]
    Robust,
    /// The textbook slab test ([`crate::shapes::BoxMethod::Slabs`]), compared exactly against
    /// `(t_min, t_closest]`: not conservative, but usually loses nothing.
    Plain,
    /// **Deliberately non-conservative, for tests only**: the exit distance is *shrunk* by
    /// `1 − 2γ(3)`. It loses hits on rays that graze a box (shared edges, vertices, flat boxes),
    /// which is how the tests prove that the conservativeness tests can fail. Never render with it.
    TightenedTestOnly,
    /// Ize's widened exit alone, as published (pbrt-v4's `Bounds3::IntersectP` with the ray's
    /// `tMax` shrunk to the closest hit): the box test is conservative, but the interval is
    /// compared exactly, so a primitive whose rounded `t` is a few ulps below the closest hit so
    /// far can sit in a box whose rounded entry is just above it. Measured to lose hits at shared
    /// vertices when the triangle test reported its sheared `T/det` (neighbouring triangles
    /// reported `t` values ulps apart, some before their own box: see the
    /// `exit_margin_alone_misses_a_closer_neighbour` test); kept to measure what the interval
    /// margin buys.
    ExitMarginOnly,
}

/// Work done by one or more queries: for checking and for scaling plots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalCounters {
    /// Ray–box tests performed.
    pub box_tests: u64,
    /// Primitive tests (`test` calls).
    pub primitive_tests: u64,
}

/// A reference to a child: a leaf's primitive range, or an interior node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Link {
    /// Leaf: first index into `Bvh::prims`; interior: index of the node in `Bvh::nodes`.
    pub(crate) offset: u32,
    /// Number of primitives of a leaf; 0 for an interior node.
    pub(crate) count: u32,
}

/// An interior node of the flat, depth-first (pre-order) tree: both children's boxes, and where
/// the children are.
///
/// The boxes are stored by column: per axis `[min₀, min₁, max₀, max₁]` (child 0, child 1). One
/// node fetch brings both children's tests (for `f32`, 48 bytes of boxes and 16 of links: one
/// 64-byte cache line, hence the alignment), and the SSE2 pair test
/// (`slab::RayCtx::enter_pair`) reads a column's near or far planes as one 8-byte load. A node's
/// own box is stored in its parent (the root's in [`Bvh`]), so there are as many boxes as in a
/// tree of one box per node: an `f32` interior node takes the 64 bytes of the two one-box nodes it
/// replaces; an `f64` one 128 (112 padded to two cache lines, where two one-box nodes took 112).
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node<R> {
    /// Per axis `[min₀, min₁, max₀, max₁]`: each child's box is the exact union (in `R`) of the
    /// boxes below it.
    pub(crate) slabs: [[R; 4]; 3],
    /// Child 0 (visited first on equal entries) and child 1.
    pub(crate) links: [Link; 2],
}

impl<R: Real> Node<R> {
    /// The node holding the boxes `b0`, `b1` of the children `links`.
    pub(crate) fn pair(b0: &Aabb<R>, b1: &Aabb<R>, links: [Link; 2]) -> Self {
        let column = |a: usize| {
            [
                b0.min[a].clone(),
                b1.min[a].clone(),
                b0.max[a].clone(),
                b1.max[a].clone(),
            ]
        };
        Node {
            slabs: [column(0), column(1), column(2)],
            links,
        }
    }

    /// The box of child `c` (0 or 1).
    pub(crate) fn child_box(&self, c: usize) -> Aabb<R> {
        let s = &self.slabs;
        Aabb {
            min: Vec3::new(s[0][c].clone(), s[1][c].clone(), s[2][c].clone()),
            max: Vec3::new(
                s[0][2 + c].clone(),
                s[1][2 + c].clone(),
                s[2][2 + c].clone(),
            ),
        }
    }
}

/// The root of a non-empty tree: its box and where it is (a leaf when the tree is one leaf).
#[derive(Clone, Debug)]
pub(crate) struct Root<R> {
    /// Exact union (in `R`) of all input boxes.
    pub(crate) bounds: Aabb<R>,
    pub(crate) link: Link,
}

/// A bounding volume hierarchy over primitive boxes in `R`: flat nodes and a primitive order.
#[derive(Clone, Debug)]
pub struct Bvh<R> {
    /// Interior nodes, depth-first (pre-order): the root's first when the root is interior.
    pub(crate) nodes: Vec<Node<R>>,
    /// `None` for zero primitives.
    pub(crate) root: Option<Root<R>>,
    /// Primitive ids in leaf order; leaves refer to ranges of it.
    pub(crate) prims: Vec<u32>,
    pub(crate) stats: BvhStats,
}

/// The box tests in the order of `Bvh::traverse_in`'s const parameter.
const MODES: [BoxTest; 4] = [
    BoxTest::Robust,
    BoxTest::Plain,
    BoxTest::TightenedTestOnly,
    BoxTest::ExitMarginOnly,
];

/// The traversal's stack of pending nodes: at most one sibling per level and the depth is at
/// most [`MAX_DEPTH`], so a fixed array, each entry a node and the distance at which the ray
/// enters its box (a pending node is skipped once a closer hit is known).
///
/// The entries are left uninitialised when a ray starts: only a push writes one. Why: setting
/// the 64 distances to `None` per ray (as the stack did, with `Option<R>` entries) was 512 bytes
/// of stores for every `f32` ray before its first node load, and a store per pop; without them
/// `examples/peer_rays.rs` (10k triangles, 256² rays, one pass, build included) runs 2.1 % fewer
/// instructions (cachegrind: 357.7 → 350.1 M). An MPFR distance left on the stack when a query
/// stops early is dropped with the stack.
struct Pending<R> {
    link: [MaybeUninit<Link>; MAX_DEPTH],
    t: [MaybeUninit<R>; MAX_DEPTH],
    /// Entries `0..len` are written and not yet popped.
    len: usize,
}

impl<R> Pending<R> {
    /// The empty stack (nothing written).
    #[inline(always)]
    fn new() -> Self {
        Pending {
            link: [MaybeUninit::uninit(); MAX_DEPTH],
            t: [const { MaybeUninit::uninit() }; MAX_DEPTH],
            len: 0,
        }
    }

    /// Pushes `link`, entered at `t`.
    ///
    /// # Panics
    /// Beyond [`MAX_DEPTH`] entries (the build never nests deeper).
    #[inline(always)]
    fn push(&mut self, link: Link, t: R) {
        self.link[self.len] = MaybeUninit::new(link);
        self.t[self.len].write(t);
        self.len += 1;
    }

    /// The top entry, removed; `None` when empty.
    #[inline(always)]
    fn pop(&mut self) -> Option<(Link, R)> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: entry `len` (below the old length) was written by the push that raised the
        // length past it, and is read once: the length now excludes it.
        unsafe {
            Some((
                self.link[self.len].assume_init(),
                self.t[self.len].assume_init_read(),
            ))
        }
    }
}

impl<R> Drop for Pending<R> {
    /// Drops the distances still on the stack (an MPFR value owns memory; a float needs nothing).
    fn drop(&mut self) {
        if std::mem::needs_drop::<R>() {
            for t in &mut self.t[..self.len] {
                // SAFETY: entries `0..len` are written and not popped; each is dropped once.
                unsafe { t.assume_init_drop() };
            }
        }
    }
}

/// The closest-hit rule of every non-certified closest-hit query ([`Bvh::closest_hit`] and the
/// scene's query over a rounded BVH): the least `t` wins, and of equal ones the lowest primitive
/// index, whatever the visiting order. A primitive below the best so far is asked for hits up to
/// and including `t_cur` (the open interval up to the next value above it), one above only for
/// hits before `t_cur`.
#[derive(Default)]
pub(crate) struct LowerIndexTies {
    /// The best hit's index; 0 while there is none (no index is below it, so nothing is asked to
    /// tie with the query's own end).
    best: u32,
}

impl LowerIndexTies {
    /// The far end of the interval to ask primitive `prim` for hits in.
    #[inline(always)]
    pub(crate) fn far<R: Real>(&self, prim: u32, t_cur: &R) -> R {
        if prim < self.best {
            t_cur.next_up()
        } else {
            t_cur.clone()
        }
    }

    /// Whether `prim`'s hit at `t` (asked for with [`LowerIndexTies::far`]) becomes the best:
    /// `t` strictly inside `(t_min, t_cur)`, or equal to `t_cur` for a lower index (the BVH
    /// contract's guard: a sloppy test cannot make the answer depend on the visiting order).
    /// Records `prim` when it does.
    #[inline(always)]
    pub(crate) fn take<R: Real>(&mut self, prim: u32, t: &R, t_min: &R, t_cur: &R) -> bool {
        let lower = prim < self.best;
        let taken = t > t_min && (t < t_cur || (lower && t == t_cur));
        if taken {
            self.best = prim;
        }
        taken
    }
}

/// What the leaf visitor tells the traversal after one primitive test.
enum Step<R> {
    /// No (closer) hit.
    Miss,
    /// A closer hit at this `t`: shrink the interval.
    Closer(R),
    /// Done (any-hit found an occluder).
    Stop,
}

impl<R: Real> Bvh<R> {
    /// Number of primitives the BVH was built over.
    #[must_use]
    pub fn len(&self) -> usize {
        self.prims.len()
    }

    /// True when built over zero primitives (every query misses).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    /// The root box (the exact union of all input boxes), `None` when empty.
    #[must_use]
    pub fn bounds(&self) -> Option<&Aabb<R>> {
        self.root.as_ref().map(|r| &r.bounds)
    }

    /// Shape and quality figures of the tree.
    #[must_use]
    pub fn stats(&self) -> BvhStats {
        self.stats.clone()
    }

    /// The primitive ids in leaf order (a permutation of `0..len`).
    #[must_use]
    pub fn primitive_order(&self) -> &[u32] {
        &self.prims
    }

    /// Renumbers the primitives by their position in leaf order and returns the permutation
    /// `new id → old id`: a caller that reorders its primitive storage by it gets the tests'
    /// memory accesses in traversal order (better locality for large meshes).
    pub fn renumber_in_leaf_order(&mut self) -> Vec<u32> {
        let old = std::mem::take(&mut self.prims);
        self.prims = (0..old.len() as u32).collect();
        old
    }

    /// Checks the invariants the traversal relies on against the boxes the BVH was built from:
    /// every primitive appears once; every leaf box contains its primitives' boxes; every interior
    /// box is exactly the union of its children's boxes; depth ≤ [`MAX_DEPTH`].
    ///
    /// # Errors
    /// A description of the first violated invariant.
    pub fn validate(&self, bounds: &[Aabb<R>]) -> Result<(), String> {
        if bounds.len() != self.prims.len() {
            return Err(format!(
                "built over {} primitives, validated against {}",
                self.prims.len(),
                bounds.len()
            ));
        }
        let mut seen = vec![false; bounds.len()];
        for &p in &self.prims {
            let p = p as usize;
            if p >= seen.len() || std::mem::replace(&mut seen[p], true) {
                return Err(format!("primitive {p} missing or repeated"));
            }
        }
        let Some(root) = &self.root else {
            return if bounds.is_empty() {
                Ok(())
            } else {
                Err("no nodes".into())
            };
        };
        let contains = |outer: &Aabb<R>, inner: &Aabb<R>| {
            (0..3).all(|a| outer.min[a] <= inner.min[a] && inner.max[a] <= outer.max[a])
        };
        // Depth-first walk over (box, link, depth, parent node): a link's box is held by its
        // parent (the root's by the BVH).
        let mut stack = vec![(root.bounds.clone(), root.link, 0usize, None::<usize>)];
        let mut leaf_prims = 0usize;
        while let Some((b, link, depth, parent)) = stack.pop() {
            if depth > MAX_DEPTH {
                return Err(format!("{link:?} at depth {depth} > {MAX_DEPTH}"));
            }
            let i = link.offset as usize;
            if link.count > 0 {
                let range = i..i + link.count as usize;
                if range.end > self.prims.len() {
                    return Err(format!(
                        "leaf {link:?} beyond {} primitives",
                        self.prims.len()
                    ));
                }
                for &p in &self.prims[range] {
                    if !contains(&b, &bounds[p as usize]) {
                        return Err(format!("leaf {link:?} does not contain primitive {p}"));
                    }
                }
                leaf_prims += link.count as usize;
            } else {
                // Pre-order: a child follows its parent, so the walk cannot cycle.
                if i >= self.nodes.len() || parent.is_some_and(|p| i <= p) {
                    return Err(format!("node {parent:?} has bad child {i}"));
                }
                let n = &self.nodes[i];
                let (b0, b1) = (n.child_box(0), n.child_box(1));
                let union = Aabb {
                    min: b0.min.min(&b1.min),
                    max: b0.max.max(&b1.max),
                };
                if union != b {
                    return Err(format!(
                        "node {i}'s box is not the exact union of its children's"
                    ));
                }
                stack.push((b0, n.links[0], depth + 1, Some(i)));
                stack.push((b1, n.links[1], depth + 1, Some(i)));
            }
        }
        if leaf_prims != self.prims.len() {
            return Err(format!(
                "leaves hold {leaf_prims} primitives, expected {}",
                self.prims.len()
            ));
        }
        Ok(())
    }

    /// The nearest hit in `(t_min, t_max)`: `test(prim, t_cur)` returns the primitive's nearest
    /// hit in `(t_min, t_cur)` with its `t`; the answer is `(prim, hit)` of the least `t` (see
    /// the module docs for the full contract).
    pub fn closest_hit<H>(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        test: impl FnMut(u32, &R) -> Option<(R, H)>,
    ) -> Option<(u32, H)> {
        let mut counters = TraversalCounters::default();
        self.closest_hit_with(BoxTest::Robust, &mut counters, ray, t_min, t_max, test)
    }

    /// [`Bvh::closest_hit`] with a chosen box test, adding the work done to `counters`.
    pub fn closest_hit_with<H>(
        &self,
        boxes: BoxTest,
        counters: &mut TraversalCounters,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        mut test: impl FnMut(u32, &R) -> Option<(R, H)>,
    ) -> Option<(u32, H)> {
        let mut best: Option<(u32, H)> = None;
        let mut ties = LowerIndexTies::default();
        self.traverse(boxes, counters, ray, t_min, t_max, |prim, t_cur| {
            let found = test(prim, &ties.far(prim, t_cur));
            match found {
                Some((t, hit)) if ties.take(prim, &t, t_min, t_cur) => {
                    best = Some((prim, hit));
                    Step::Closer(t)
                }
                _ => Step::Miss,
            }
        });
        best
    }

    /// Calls `visit(prim, t_cur)` for every primitive whose box the ray may meet in
    /// `(t_min, t_cur)` (the same conservative traversal as [`Bvh::closest_hit`]); `visit`
    /// returns `Some(t)` to shrink `t_cur` to `t`, `None` to leave it. For callers that keep
    /// their own best hit and decide "closer" themselves (the certified scene query, whose ties
    /// are decided exactly).
    pub fn visit_candidates(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        mut visit: impl FnMut(u32, &R) -> Option<R>,
    ) {
        let mut counters = TraversalCounters::default();
        self.traverse(
            BoxTest::Robust,
            &mut counters,
            ray,
            t_min,
            t_max,
            |prim, t_cur| match visit(prim, t_cur) {
                Some(t) => Step::Closer(t),
                None => Step::Miss,
            },
        );
    }

    /// Any hit in `(t_min, t_max)`: the first primitive for which `test(prim, t_max)` returns
    /// true (shadow rays), `None` when there is none.
    pub fn any_hit(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        test: impl FnMut(u32, &R) -> bool,
    ) -> Option<u32> {
        let mut counters = TraversalCounters::default();
        self.any_hit_with(BoxTest::Robust, &mut counters, ray, t_min, t_max, test)
    }

    /// [`Bvh::any_hit`] with a chosen box test, adding the work done to `counters`.
    pub fn any_hit_with(
        &self,
        boxes: BoxTest,
        counters: &mut TraversalCounters,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        mut test: impl FnMut(u32, &R) -> bool,
    ) -> Option<u32> {
        let mut found = None;
        self.traverse(boxes, counters, ray, t_min, t_max, |prim, t_cur| {
            if test(prim, t_cur) {
                found = Some(prim);
                Step::Stop
            } else {
                Step::Miss
            }
        });
        found
    }

    /// The traversal loop shared by both queries: `visit(prim, t_cur)` is called for each
    /// candidate primitive and may shrink the interval or stop.
    fn traverse(
        &self,
        boxes: BoxTest,
        counters: &mut TraversalCounters,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        visit: impl FnMut(u32, &R) -> Step<R>,
    ) {
        // One instantiation per box test, so the per-node code has no mode dispatch.
        match boxes {
            BoxTest::Robust => self.traverse_in::<0>(counters, ray, t_min, t_max, visit),
            BoxTest::Plain => self.traverse_in::<1>(counters, ray, t_min, t_max, visit),
            BoxTest::TightenedTestOnly => self.traverse_in::<2>(counters, ray, t_min, t_max, visit),
            BoxTest::ExitMarginOnly => self.traverse_in::<3>(counters, ray, t_min, t_max, visit),
        }
    }

    /// [`Bvh::traverse`] for the box test `MODES[M]`.
    fn traverse_in<const M: usize>(
        &self,
        counters: &mut TraversalCounters,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        visit: impl FnMut(u32, &R) -> Step<R>,
    ) {
        // Invalid queries miss without calling the test (NaN in the ray would otherwise make
        // every slab comparison fail, i.e. visit every node).
        let ordered = matches!(t_min.partial_cmp(t_max), Some(std::cmp::Ordering::Less));
        if self.root.is_none() || !ray.is_valid() || !ordered {
            return;
        }
        let ctx = RayCtx::new(ray, MODES[M]);
        self.walk::<false>(counters, ctx, t_min, t_max, visit);
    }

    /// The traversal loop proper, for a prepared ray (`SLACK`: a rounded ray's widened slabs,
    /// [`RayCtx::for_rounded`]). The query is valid and `t_min < t_max`.
    // Inlined into each caller, and the context taken by value: as a call with the context
    // behind a reference, the primitive test was no longer inlined into the loop (measured +5 %
    // instructions on an f32 Cornell render).
    #[inline(always)]
    fn walk<const SLACK: bool>(
        &self,
        counters: &mut TraversalCounters,
        ctx: RayCtx<R>,
        t_min: &R,
        t_max: &R,
        mut visit: impl FnMut(u32, &R) -> Step<R>,
    ) {
        // The interval a box must meet: [lower(t_min), raise(t_cur)], widened by the same
        // relative 2γ(3) as the box's exit. Why: the box's entry distance and a primitive's t
        // estimate nearby quantities with independent roundings. At a shared vertex the incident
        // triangles report t values a few ulps apart; once the farther one has set t_cur, the
        // box of a nearer one (whose exact entry is ≤ its exact hit) can have an entry rounded
        // up to just above t_cur and be culled, although its primitive would report t < t_cur.
        // Raising t_cur by the margin keeps every box whose entry is within rounding of it (the
        // primitive's own range test still decides what is closer); lowering t_min does the same
        // at the near end. `BoxTest::ExitMarginOnly` omits this and is measured to lose such hits.
        let t_lo = ctx.lower(t_min);
        let mut t_cur = t_max.clone();
        let mut t_hi = ctx.raise(&t_cur);

        let Some(root) = &self.root else {
            return;
        };
        counters.box_tests += 1;
        if ctx.enter::<SLACK>(&root.bounds, &t_lo, &t_hi).is_none() {
            return;
        }
        // The pending siblings, nearest on top ([`Pending`]).
        let mut stack = Pending::<R>::new();
        // The node being visited, whose box the ray has met.
        let mut link = root.link;
        loop {
            if link.count > 0 {
                // Leaf: test its primitives.
                let range = link.offset as usize..(link.offset + link.count) as usize;
                for &prim in &self.prims[range] {
                    counters.primitive_tests += 1;
                    match visit(prim, &t_cur) {
                        Step::Miss => {}
                        Step::Closer(t) => {
                            t_cur = t;
                            t_hi = ctx.raise(&t_cur);
                        }
                        Step::Stop => return,
                    }
                }
            } else {
                // Interior: test both children (one node holds both boxes), go to the nearer
                // (child 0 on equal entries), push the farther.
                let n = &self.nodes[link.offset as usize];
                counters.box_tests += 2;
                let [ta, tb] = ctx.enter_pair::<SLACK>(n, &t_lo, &t_hi);
                match (ta, tb) {
                    (Some(ta), Some(tb)) => {
                        let (near, far, t_far_child) = if tb < ta {
                            (n.links[1], n.links[0], ta)
                        } else {
                            (n.links[0], n.links[1], tb)
                        };
                        stack.push(far, t_far_child);
                        link = near;
                        continue;
                    }
                    (Some(_), None) => {
                        link = n.links[0];
                        continue;
                    }
                    (None, Some(_)) => {
                        link = n.links[1];
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the nearest pending node that still starts before the closest hit.
            loop {
                let Some((pending, t_enter)) = stack.pop() else {
                    return;
                };
                if t_enter <= t_hi {
                    link = pending;
                    break;
                }
            }
        }
    }
}

impl<T: BvhFloat> Bvh<T> {
    /// [`Bvh::visit_candidates`] for a ray of a wider precision rounded to the BVH's float
    /// ([`RoundedRay`]), over boxes rounded outward from that precision's: every primitive
    /// whose (unrounded) box the exact ray meets within `[t_min, t_cur]` is visited. `t_min` and
    /// `t_max` are the query's bounds rounded down and up to `T`; `visit` returns the new
    /// `t_cur` rounded up.
    ///
    /// An exactly representable ray is traversed as by [`Bvh::visit_candidates`] (same nodes,
    /// same order); a rounded one with its slack; one that does not fit `T` visits every
    /// primitive.
    pub fn visit_candidates_rounded(
        &self,
        ray: &RoundedRay<T>,
        t_min: &T,
        t_max: &T,
        mut visit: impl FnMut(u32, &T) -> Option<T>,
    ) {
        let mut counters = TraversalCounters::default();
        self.traverse_rounded(&mut counters, ray, t_min, t_max, |prim, t_cur| match visit(
            prim, t_cur,
        ) {
            Some(t) => Step::Closer(t),
            None => Step::Miss,
        });
    }

    /// [`Bvh::any_hit`] for a rounded ray, as [`Bvh::visit_candidates_rounded`].
    pub fn any_hit_rounded(
        &self,
        ray: &RoundedRay<T>,
        t_min: &T,
        t_max: &T,
        mut test: impl FnMut(u32) -> bool,
    ) -> Option<u32> {
        let mut counters = TraversalCounters::default();
        let mut found = None;
        self.traverse_rounded(&mut counters, ray, t_min, t_max, |prim, _| {
            if test(prim) {
                found = Some(prim);
                Step::Stop
            } else {
                Step::Miss
            }
        });
        found
    }

    /// The traversal of a rounded ray, by its kind.
    fn traverse_rounded(
        &self,
        counters: &mut TraversalCounters,
        ray: &RoundedRay<T>,
        t_min: &T,
        t_max: &T,
        mut visit: impl FnMut(u32, &T) -> Step<T>,
    ) {
        match ray.kind {
            RoundedKind::Exact => self.traverse_in::<0>(counters, &ray.ray, t_min, t_max, visit),
            RoundedKind::Widened => {
                if self.root.is_none() || t_min.partial_cmp(t_max) != Some(std::cmp::Ordering::Less)
                {
                    return;
                }
                let ctx = RayCtx::for_rounded(ray);
                self.walk::<true>(counters, ctx, t_min, t_max, visit);
            }
            RoundedKind::Everything => {
                let mut t_cur = *t_max;
                for &prim in &self.prims {
                    counters.primitive_tests += 1;
                    match visit(prim, &t_cur) {
                        Step::Miss => {}
                        Step::Closer(t) => t_cur = t,
                        Step::Stop => return,
                    }
                }
            }
        }
    }
}
