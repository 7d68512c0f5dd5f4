//! Bounding volume hierarchy: binned SAH build, conservative front-to-back traversal.
//!
//! [`Bvh<R>`] is built over one axis-aligned box per primitive ([`Bvh::build`]) and knows nothing
//! else about the primitives: the scene stores spheres, triangles, quadrics… however it likes and
//! hands the traversal a *primitive test* closure, run in the render's precision `R`. A mesh
//! contributes one primitive per triangle.
//!
//! # The build
//! Binned SAH after Wald (2007): at each node the primitive centroids are binned on all three
//! axes ([`BuildOptions::bins`] bins) and the plane of least surface-area cost is taken. The
//! *decisions* (centroids, bins, areas, costs) use `f64` approximations of the boxes
//! ([`Real::to_f64`]), but the node boxes are exact unions, in `R`, of the input boxes (min/max
//! selections, no arithmetic, no rounding): every node box contains every box below it exactly, so
//! it contains its primitives as represented in `R` whenever the input boxes do. Degenerate input
//! is handled: no primitives (an empty BVH: every query misses, the test is never called), one
//! primitive, all centroids equal (the list is split in the middle), zero-thickness boxes. The
//! tree depth is bounded by [`MAX_DEPTH`] (below a depth where SAH splits could exceed it the build
//! falls back to median splits), so traversal needs only a fixed stack.
//!
//! Preconditions: the boxes are finite, with `min ≤ max` (as [`Aabb::new`] checks; the scene
//! loader rejects non-finite input). The build does not check for NaN: a NaN corner makes the
//! decisions arbitrary (still terminating, never panicking) and the node boxes meaningless.
//! Coordinates beyond the `f64` range (possible for wide `Mp`) degrade the decisions only.
//!
//! # The traversal
//! Iterative, with a fixed stack of [`MAX_DEPTH`] entries (no allocation per ray, no clone cost
//! for `f32`/`f64`: their clones are copies). At each interior node both children's boxes are
//! tested and the one with the smaller entry distance is visited first (front to back); the other
//! is pushed with its entry distance and skipped on pop if a closer hit was found meanwhile (on
//! equal entries the first child is visited first). The visiting order is not part of the
//! results: a tie between equal `t` goes to the lower primitive index (the callback contract).
//!
//! An interior node holds both children's boxes, by column (per axis `[min₀, min₁, max₀, max₁]`;
//! an `f32` node is one 64-byte cache line), so one node fetch serves both tests. For `f32` and
//! `f64` on x86_64 the two tests run together in SSE2 (baseline instructions only: no run-time CPU
//! dispatch, no FMA, so results never depend on the machine), bit for bit the generic test's
//! decisions and entry distances (the unit tests of `slab::sse2` compare them on random and
//! degenerate input); other precisions and other architectures run the generic test, which stays
//! the definition.
//!
//! Box test ([`BoxTest::Robust`], the default): the slab test with the reciprocal direction
//! computed once per ray and the exit distance widened by `1 + 2γ(3)` (Ize, JCGT 2013; pbrt-v4's
//! `Bounds3::IntersectP`; [`crate::shapes::aabb::robust_far_scale`]), so rounding of the slab
//! distances cannot make a ray that meets a box in exact arithmetic miss it. The ray's interval is
//! widened by the same factor on both ends (see [`BoxTest`]) so that rounding of the *primitive's*
//! `t` cannot cull a primitive whose hit lies at the current closest distance either (at a shared
//! vertex, neighbouring triangles report `t` values ulps apart; without that margin the nearer one
//! can be culled — see [`BoxTest::ExitMarginOnly`]). Zero direction components are handled by the
//! slab test's IEEE rules ([`crate::shapes::aabb`]). The other [`BoxTest`]s exist to measure what
//! each margin buys; the tests show the textbook slab test leaving holes in a closed mesh.
//!
//! # Software precisions: one hardware-float BVH, rounded rays
//! A scene in a software precision (`Mp<BITS>`, double-double; [`crate::real::BvhScalar`])
//! does not build a `Bvh<R>`: it builds a `Bvh<f64>` (`Bvh<f32>` for `Mp<24>`) over its
//! primitive boxes rounded *outward*, and traverses it with [`RoundedRay`]: the ray's origin and
//! direction rounded to the float, each slab distance widened by what the origin's rounding can
//! move it (a per-axis slack), and the relative margins `2γ(8)` instead of `2γ(3)` for the
//! direction's rounding (the bound is derived on [`RoundedRay`]). The query interval is rounded
//! outward and every new closest distance rounded up. So every primitive whose box the exact ray
//! meets is still visited, and only the primitive tests run in MPFR; the nodes are hardware
//! floats. A ray that is exactly representable in the float (every `Mp<53>` ray of an `f64`
//! scene) is traversed by the native test unchanged, so `Mp<53>` visits what `f64` visits, in
//! the same order (and `Mp<24>` what `f32` visits); a ray beyond the float's range visits every
//! primitive. `tests/bvh_rounded.rs` checks it against exact (rational) box tests and shows the
//! naive port (the rounded ray traversed as if exact) dropping boxes.
//!
//! [`scaling`] has the scaling measurement (mesh, camera, timing) shared by `benches/bvh.rs` and
//! `examples/bvh_scaling.rs`; [`bounds`] has the primitive boxes. The meshes are
//! [`crate::mesh::IndexedMesh`] (re-exported here for the BVH's users).
//!
//! # The callback contract
//! * [`Bvh::closest_hit`]`(ray, t_min, t_max, test)` calls `test(prim, t_cur)` for candidate
//!   primitives, where `prim` is the primitive's index in the `bounds` slice given to
//!   [`Bvh::build`] (or its renumbered id after [`Bvh::renumber_in_leaf_order`]) and `t_cur` is the
//!   closest hit distance found so far (initially `t_max`). `test` returns the primitive's nearest
//!   hit in the open interval `(t_min, t_cur)` as `Some((t, hit))`, or `None`. A returned `t` not
//!   strictly inside `(t_min, t_cur)` is ignored (so a sloppy test cannot make the answer depend on
//!   the visiting order). The answer is the primitive with the least `t` and its `hit`; among
//!   primitives reporting exactly the same least `t`, the one of the lowest index wins, whatever
//!   the order in which they were tested: a primitive of a lower index than the best so far is
//!   called with the next value above `t_cur` instead (its hits up to and including `t_cur`),
//!   and a `t` equal to `t_cur` is taken from it. So the answer does not depend on the tree's
//!   shape, and the same scene gives the same bits from any BVH (the renderer's non-certified
//!   MPFR query, `Scene::closest`, applies the same rule).
//! * [`Bvh::any_hit`]`(ray, t_min, t_max, test)` calls `test(prim, t_max)`, which returns whether
//!   the primitive has a hit in `(t_min, t_max)`; the traversal stops at the first `true` and
//!   returns that primitive (shadow rays: any occluder will do). Candidates are still visited
//!   front to back, which tends to find an occluder early.
//! * A primitive is tested at most once per query. Every primitive whose box the ray meets (in
//!   the conservative sense above) within the current interval is tested, so with boxes that
//!   contain their primitives the answer equals a brute-force loop over all primitives (up to the
//!   tie rule).
//! * The interval margin reaches every primitive whose computed `t` lies within a relative
//!   `2γ(3)` of its exact distance, and every primitive whose reported `t` is at most one ulp
//!   below its own box's entry as the traversal computes it (`(b − o)·(1/d)` per slab; an
//!   enclosing node's entry is never larger, rounding being monotone). The watertight triangle
//!   test guarantees the latter for every hit, false hits included (a rounding-accepted ray that
//!   passes beside a grazed triangle meets its plane before its box). A test that may report `t > t_min` for a hit whose exact
//!   distance is below `t_min` (a rounding self-hit at a spawned ray's origin, with `t_min = 0`)
//!   can then differ from brute force; the watertight triangle test cannot, since its
//!   conservative `t > 0` check only accepts provably positive distances.
//! * Invalid queries are a miss without calling `test`: a ray with a NaN/∞ component or a zero
//!   direction ([`Ray::is_valid`](crate::geometry::Ray::is_valid)), or `!(t_min < t_max)`.
//!
//! [`Aabb::new`]: crate::shapes::Aabb::new
//! [`Real::to_f64`]: crate::real::Real::to_f64

pub mod bounds;
mod build;
mod bvh;
mod rounded;
pub mod scaling;
mod slab;

pub use crate::mesh::IndexedMesh;
pub use bounds::{sphere_bounds, triangle_bounds};
pub(crate) use bvh::LowerIndexTies;
pub use bvh::{BoxTest, BuildOptions, Bvh, BvhStats, TraversalCounters, MAX_DEPTH};
pub use rounded::{rounded_outward, BvhFloat, RoundedRay};
