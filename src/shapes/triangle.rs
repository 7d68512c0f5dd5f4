//! Triangle: plane-based barycentric, 3D edge functions, Möller–Trumbore, and the watertight
//! algorithm of Woop, Benthin & Wald (JCGT 2013).
//!
//! Every formulation reports the same things: `t`, the barycentrics `(b0, b1, b2)` of `v0, v1, v2`,
//! the hit point interpolated from them, `p = b0·v0 + b1·v1 + b2·v2`, and pbrt-v4's bound on that
//! point, `γ(7)·Σ|bᵢ·vᵢ|`: the interpolated point lies within it of the plane point with the same
//! barycentrics. Rays in the triangle's plane have no isolated hit; the formulations and the oracle
//! report a miss for them, except where rounding makes a formulation think otherwise (a measured
//! error, not a defined answer).

use crate::geometry::{Ray, Vec3};
use crate::real::precomputed::Slot;
use crate::real::{PrecomputedSlot, Real};

use super::{in_range, Hit, ShapeError};
use crate::real::{error_free, two_product, two_sum};

/// A triangle with vertices `v[0], v[1], v[2]`.
#[derive(Clone, Debug)]
pub struct Triangle<R: Real> {
    /// The vertices, counter-clockwise seen from the side the normal points to. Read them
    /// freely; to move a triangle, build a new one ([`Triangle::from_vertices`]): the normals
    /// it keeps are derived from them.
    pub v: [Vec3<R>; 3],
    /// The normals every hit needs, made once from `v` when `R` keeps precomputed values
    /// ([`Real::Precomputed`]); otherwise made at each hit by the same code.
    normals: Slot<R, Normals<R>>,
}

/// Equal vertices (the normals are derived from them).
impl<R: Real> PartialEq for Triangle<R> {
    fn eq(&self, other: &Self) -> bool {
        self.v == other.v
    }
}

/// What a hit needs from the vertices alone: the unit normal it reports, and the error-free
/// normal `hi + lo` of [`Triangle::supporting_plane_t`].
#[derive(Clone, Debug)]
struct Normals<R> {
    unit: Vec3<R>,
    hi: Vec3<R>,
    lo: Vec3<R>,
}

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a triangle.
pub enum TriangleMethod {
    /// Slide 51: intersect the supporting plane, project the hit onto the dominant axis plane,
    /// solve for 2D barycentrics.
    PlaneBased,
    /// Slides 52–56: signed volumes of the tetrahedra (o, vᵢ, vⱼ, o + d) decide inside/outside;
    /// normalised, they are the barycentrics.
    EdgeBased,
    /// Möller–Trumbore (1997), as Embree's default: no epsilon, `det == 0` is a miss.
    MollerTrumbore,
    /// Woop, Benthin & Wald (2013): translate to the origin, permute so the dominant direction
    /// axis is z, shear, and test 2D edge functions, recomputed in [`Real::Wide`] when one is
    /// exactly zero; conservative `t` test (pbrt-v4), with a hit it cannot certify certified
    /// again in [`Real::Wide`] so that grazed faces do not leak. The reported `t` of a hit is the
    /// supporting plane's, computed with error-free transformations (a few ulps on large, grazed
    /// and far triangles), raised to an ulp below the triangle's box entry if it lies before
    /// that (a BVH culls on the entry); `T/det` only decides.
    Watertight,
}
}

impl<R: Real> Triangle<R> {
    /// A triangle; vertices must be finite and not collinear (non-zero `(v1−v0)×(v2−v0)` in `R`).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] or [`ShapeError::Degenerate`].
    pub fn new(v0: Vec3<R>, v1: Vec3<R>, v2: Vec3<R>) -> Result<Self, ShapeError> {
        if !(v0.is_finite() && v1.is_finite() && v2.is_finite()) {
            return Err(ShapeError::NotFinite { field: "vertices" });
        }
        let v = [v0, v1, v2];
        let n = cross_of_edges(&v);
        if n.is_zero() || !n.is_finite() {
            return Err(ShapeError::Degenerate);
        }
        Ok(Self::from_vertices(v))
    }

    /// The triangle with vertices `v`, unchecked: a mesh keeps the triangles that rounding made
    /// degenerate, so that it stays closed (intersectors report no hit for them), and a cast
    /// keeps what it casts.
    #[must_use]
    pub fn from_vertices(v: [Vec3<R>; 3]) -> Self {
        let normals = Slot::<R, Normals<R>>::filled(|| Normals::of(&v));
        Triangle { v, normals }
    }

    /// [`Self::from_vertices`] keeping nothing: for a triangle built for one query and dropped
    /// (the certified intersector's widened copy), which would make its normals for nothing,
    /// and for the test that a kept normal changes no bit (`tests/genericity.rs`).
    #[must_use]
    pub fn without_precomputed(v: [Vec3<R>; 3]) -> Self {
        Triangle {
            v,
            normals: Slot::<R, Normals<R>>::empty(),
        }
    }

    /// Whether [`Triangle::new`] in `R` of the vertices `R::lit(v[k])` fails, decided in `f64`
    /// without building the triangle in `R`: `None` when `R` is not
    /// [`EXACT_F64_PRODUCTS`](Real::EXACT_F64_PRODUCTS) or when `f64` cannot decide exactly
    /// (then the caller builds the triangle in `R` and asks it).
    ///
    /// Why it is the same answer. In such an `R` the vertices are the `f64` values themselves;
    /// an edge `vᵢ − v₀` whose `f64` difference is exact (TwoSum's error is zero) is that
    /// difference in `R` too, a value of `f64`; each component of the cross product is
    /// `difference_of_products(a, b, c, d)` of four such values, where `c·d` is exact in `R`
    /// (at most 106 bits), so Kahan's error term is zero and the component is `a·b − c·d`
    /// rounded once: zero exactly when `a·b = c·d` (a correctly rounded non-zero is non-zero;
    /// the range is far wider than the products'). With TwoProduct error-free (no underflow of
    /// its error term: each product is zero with a zero factor, or at least `2^−900` in
    /// magnitude), `a·b = c·d` exactly when their `(p, e)` pairs are equal (`p` is the product
    /// rounded to nearest, a function of the value, and `e` the rest). Nothing overflows (the
    /// scene's coordinates are at most 1e30; non-finite vertices are left to `R`), and every
    /// component is finite in `R`, so the triangle is degenerate exactly when all three
    /// components are zero.
    #[must_use]
    pub fn degenerate_from_f64(v: &[[f64; 3]; 3]) -> Option<bool> {
        if !R::EXACT_F64_PRODUCTS || !v.iter().flatten().all(|x| x.is_finite()) {
            return None;
        }
        // The edge v[k] − v[0] on axis a, when the f64 difference is exact.
        let edge = |k: usize, a: usize| -> Option<f64> {
            let (s, e) = two_sum(&v[k][a], &-v[0][a]);
            (e == 0.0).then_some(s)
        };
        let e1 = [edge(1, 0)?, edge(1, 1)?, edge(1, 2)?];
        let e2 = [edge(2, 0)?, edge(2, 1)?, edge(2, 2)?];
        // a·b as an error-free (p, e) pair, when TwoProduct is error-free for it.
        let product = |a: f64, b: f64| -> Option<(f64, f64)> {
            let (p, e) = two_product(&a, &b);
            let exact = if p == 0.0 {
                a == 0.0 || b == 0.0
            } else {
                p.is_finite() && p.abs() >= 2f64.powi(-900)
            };
            exact.then_some((p, e))
        };
        // Whether a·b − c·d is exactly zero.
        let zero = |a: f64, b: f64, c: f64, d: f64| -> Option<bool> {
            let (ab, cd) = (product(a, b)?, product(c, d)?);
            Some(ab.0 == cd.0 && ab.1 == cd.1)
        };
        // The components of `unnormalised_normal` (`cross`), in its order.
        Some(
            zero(e1[1], e2[2], e1[2], e2[1])?
                && zero(e1[2], e2[0], e1[0], e2[2])?
                && zero(e1[0], e2[1], e1[1], e2[0])?,
        )
    }

    /// `(v1 − v0) × (v2 − v0)` (FMA-accurate cross product).
    #[must_use]
    pub fn unnormalised_normal(&self) -> Vec3<R> {
        cross_of_edges(&self.v)
    }

    /// The unit normal a hit reports: [`Self::unnormalised_normal`] normalised
    /// (the shapes' `unit_normal`), kept or made now.
    #[must_use]
    pub fn unit_normal(&self) -> Vec3<R> {
        match self.normals.get() {
            Some(n) => n.unit.clone(),
            None => super::unit_normal(&self.unnormalised_normal()),
        }
    }

    /// The nearest hit in `(t_min, t_max)` with formulation `m`; `None` for invalid rays.
    #[must_use]
    pub fn intersect(
        &self,
        m: TriangleMethod,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Triangle(self.clone()),
                ray,
                t_min,
                t_max,
            );
        }
        if !ray.is_valid() {
            return None;
        }
        self.intersect_valid_ray(m, ray, t_min, t_max)
    }

    /// [`Self::intersect`] for a ray known to be valid ([`Ray::is_valid`]) and a precision that is
    /// not certified: a BVH traversal's primitive tests, whose ray the traversal has checked once
    /// (`Bvh::traverse_in` returns for any other without calling a test, which
    /// `tests/bvh.rs::invalid_queries_miss` holds it to), so that they do not check it again on
    /// every triangle (about 2 % of an `f32` path render's instructions).
    #[must_use]
    #[inline]
    pub(crate) fn intersect_valid_ray(
        &self,
        m: TriangleMethod,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        debug_assert!(ray.is_valid() && !R::CERTIFIED);
        match m {
            TriangleMethod::PlaneBased => self.intersect_plane_based(ray, t_min, t_max),
            TriangleMethod::EdgeBased => self.intersect_edge_based(ray, t_min, t_max),
            TriangleMethod::MollerTrumbore => self.intersect_moller_trumbore(ray, t_min, t_max),
            TriangleMethod::Watertight => self.intersect_watertight(ray, t_min, t_max),
        }
    }

    /// The hit record from `t` and barycentrics: interpolated point, its bound, unit normal.
    fn make_hit(&self, t: R, b: [R; 3]) -> Hit<R> {
        let [v0, v1, v2] = &self.v;
        // The products bᵢ·vᵢ once, for both the point and its bound (the same values).
        let [s0, s1, s2] = [v0.scale(&b[0]), v1.scale(&b[1]), v2.scale(&b[2])];
        // p = (s0 + s1) + s2, the second sum made in the first's value.
        let p = Vec3::new(
            R::add_of(&s0.x, &s1.x) + &s2.x,
            R::add_of(&s0.y, &s1.y) + &s2.y,
            R::add_of(&s0.z, &s1.z) + &s2.z,
        );
        // pbrt-v4: each component of Σ bᵢ·vᵢ is three products and two sums, γ(7) with slack.
        // The bound γ(7)·((|s0| + |s1|) + |s2|), made in |s0|'s values (`add_abs`: no |sᵢ| made).
        let g7 = R::gamma(7);
        let m = s0.abs();
        let p_error = Vec3::new(
            m.x.add_abs(&s1.x).add_abs(&s2.x) * &g7,
            m.y.add_abs(&s1.y).add_abs(&s2.y) * &g7,
            m.z.add_abs(&s1.z).add_abs(&s2.z) * &g7,
        );
        let n = self.unit_normal();
        Hit {
            t,
            p,
            n,
            bary: Some(b),
            p_error,
        }
    }

    /// Slide 51. Plane: `n = e1 × e2`, `t = n·(v0 − o) / n·d`; the point `p = o + t·d` is
    /// projected onto the coordinate plane that drops the dominant axis of `n`, and the 2D system
    /// `p − v0 = β·e1 + γ·e2` is solved by Cramer's rule.
    fn intersect_plane_based(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let [v0, v1, v2] = &self.v;
        let e1 = v1 - v0;
        let e2 = v2 - v0;
        let n = e1.cross_naive(&e2);
        let nd = n.dot(&ray.d);
        if nd.is_zero() {
            return None;
        }
        let t = n.dot(&(v0 - &ray.o)) / nd;
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        let p = ray.at(&t);
        let k = n.max_abs_axis();
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let w = &p - v0;
        // The 2D determinant is ±n_k, the largest component: the best conditioned projection.
        let den = e1[i].clone() * &e2[j] - e1[j].clone() * &e2[i];
        let beta = (w[i].clone() * &e2[j] - w[j].clone() * &e2[i]) / &den;
        let gamma = (e1[i].clone() * &w[j] - e1[j].clone() * &w[i]) / &den;
        let zero = R::zero();
        if !(beta >= zero && gamma >= zero && beta.clone() + &gamma <= R::one()) {
            return None;
        }
        let b0 = R::one() - &beta - &gamma;
        Some(self.make_hit(t, [b0, beta, gamma]))
    }

    /// Slides 52–56. For each edge `(vᵢ, vⱼ)` the signed volume `V = d · ((vᵢ − o) × (vⱼ − o))`
    /// says on which side of the plane through `o`, `vᵢ`, `vⱼ` the ray passes; the ray is inside
    /// when the three volumes share a sign. Normalised by their sum they are the barycentrics.
    /// `t` comes from the supporting plane, as on the slides.
    fn intersect_edge_based(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let [v0, v1, v2] = &self.v;
        let a = v0 - &ray.o;
        let b = v1 - &ray.o;
        let c = v2 - &ray.o;
        // Volume opposite each vertex: edge (v1, v2) weighs v0, and so on.
        let w0 = ray.d.dot(&b.cross_naive(&c));
        let w1 = ray.d.dot(&c.cross_naive(&a));
        let w2 = ray.d.dot(&a.cross_naive(&b));
        let zero = R::zero();
        let all_nonneg = w0 >= zero && w1 >= zero && w2 >= zero;
        let all_nonpos = w0 <= zero && w1 <= zero && w2 <= zero;
        if !(all_nonneg || all_nonpos) {
            return None;
        }
        let sum = w0.clone() + &w1 + &w2;
        if sum.is_zero() {
            return None;
        }
        let n = (v1 - v0).cross_naive(&(v2 - v0));
        let nd = n.dot(&ray.d);
        if nd.is_zero() {
            return None;
        }
        let t = n.dot(&a) / nd;
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        let b = [w0 / &sum, w1 / &sum, w2 / &sum];
        Some(self.make_hit(t, b))
    }

    /// Möller & Trumbore (1997): `p = d × e2`, `det = e1·p`; `u = s·p / det` with `s = o − v0`;
    /// `q = s × e1`, `v = d·q / det`, `t = e2·q / det`. No epsilon: only `det == 0` is rejected
    /// (Embree's default intersector does the same).
    fn intersect_moller_trumbore(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let [v0, v1, v2] = &self.v;
        let e1 = v1 - v0;
        let e2 = v2 - v0;
        let pv = ray.d.cross_naive(&e2);
        let det = e1.dot(&pv);
        if det.is_zero() {
            return None;
        }
        let inv_det = R::one() / det;
        let s = &ray.o - v0;
        let u = s.dot(&pv) * &inv_det;
        let zero = R::zero();
        if u < zero || u > R::one() {
            return None;
        }
        let qv = s.cross_naive(&e1);
        let v = ray.d.dot(&qv) * &inv_det;
        if v < zero || u.clone() + &v > R::one() {
            return None;
        }
        let t = e2.dot(&qv) * &inv_det;
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        let b0 = R::one() - &u - &v;
        Some(self.make_hit(t, [b0, u, v]))
    }

    /// Woop, Benthin & Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013.
    fn intersect_watertight(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        // A candidate only when the three edge functions share a sign (zero counts as either
        // side, so points exactly on an edge or a vertex are hits).
        let s = Sheared::candidate(&self.v, ray)?;
        if s.det.is_zero() {
            return None;
        }
        // Lower range test on T before dividing, with det's sign folded in (no division needed
        // to reject): t_min·|det| < T·sign(det). The upper end is tested on the reported t (the
        // plane's, below), so that a closest-hit search, which narrows t_max as it goes, sees
        // the same t as a lone query.
        // Without negated copies: for det < 0, −T > fl(t_min·(−det)) = −fl(t_min·det) (rounding
        // to nearest is odd) is T < fl(t_min·det), exactly, and false for NaN alike.
        let bound = R::mul_of(t_min, &s.det);
        let passes = if s.det.lt_zero() {
            s.tt < bound
        } else {
            greater(&s.tt, &bound)
        };
        if !passes {
            return None;
        }
        self.watertight_hit(ray, t_min, t_max, &s)
    }

    /// The rest of [`Self::intersect_watertight`] for a candidate whose `T·sign(det)` passed the
    /// lower range test (out of line: most tests end before it, and the dispatch they pass
    /// through then keeps a small frame).
    #[inline(never)]
    fn watertight_hit(&self, ray: &Ray<R>, t_min: &R, t_max: &R, s: &Sheared<R>) -> Option<Hit<R>> {
        let inv_det = s.det.recip();
        let mut t = R::mul_of(&s.tt, &inv_det);
        if !greater(&t, t_min) {
            return None;
        }
        // The reported t is never (more than an ulp) before the ray enters the triangle's bounding
        // box: it is raised to `floor` at the end. Why: the edge tests accept a ray that passes a
        // rounding error beside the triangle (a silhouette vertex, a grazed edge: the false hits
        // that make the test watertight), and for such a ray the plane's t is where it meets the
        // plane *outside* the triangle — at grazing incidence, many ulps before the triangle's box
        // (the miss distance divided by the sine of the angle). A BVH that has already found a hit
        // at a t between the two then culls this triangle's box although this triangle reports the
        // smaller t, and closest-hit no longer equals brute force (tests/bvh.rs, rays grazing a
        // tessellated sphere at a vertex; the plane t is right, the BVH's contract needs every t at
        // or after its box's entry, up to the traversal's margin). The entry is computed exactly as
        // the traversal computes a box's entry (same slab formula, same reciprocal), so every
        // enclosing node box's entry is ≤ it (the rounding is monotone in the box planes); the
        // robust traversal's interval margin, 2γ(3) relative, covers the one ulp left below it. Why
        // not the entry itself: on a flat box (a floor or a wall) the entry along the flat axis is
        // the plane's t rounded twice, above the accurate t half the time; raising to it cost
        // scenes/grazing_floor.toml 3 % of its median accuracy. For a true hit the exact t is at or
        // after the exact entry, so this moves t at most to within γ(3) of a distance not above the
        // exact t. (T/det, the depth of a convex combination of the vertices, also strayed, by an
        // ulp or two.)
        let entry = box_entry(&self.v, ray, s.kz, &s.sz);
        let floor = if entry.gt_zero() {
            entry.next_down()
        } else {
            entry
        };
        // The reported t is at least `floor` whichever t it is, so a floor at or after t_max
        // rejects here, exactly as the final range test would, before the conservative test and
        // the accurate t are paid for (a closest-hit search meets such triangles in the leaves it
        // opens once it has a hit).
        if !greater(t_max, &floor) {
            return None;
        }
        // Conservative t > 0 test (pbrt-v4, after the Woop paper's error analysis): a hit counts
        // only when its t is provably positive, so that rounding alone never makes a ray hit a
        // triangle behind (or through) its origin — a ray spawned from this triangle included.
        if t <= s.delta_t(&inv_det) {
            // The bound grows like u/θ for a ray at angle θ to the plane, and a grazed face that
            // won an edge tie would then be rejected although the edge logic accepted it: a leak.
            // Certify t again in the wide type (the same vertices and ray, exactly widened; the
            // bound shrinks by the ratio of the unit roundoffs). Only t comes from the wide pass:
            // the hit/miss decision above stays in R, which is what keeps shared edges watertight.
            t = certified_wide_t(&self.v, ray)?;
            if !greater(&t, t_min) {
                return None;
            }
        }
        // The hit is decided. Its distance T/det sums products of the sheared depths of the
        // vertices, which cancel when the triangle is large next to the distance (a floor seen
        // from just above: depths of 1000 for a t of 10), and the conservative test above only
        // bounds that error. Report instead the supporting plane's t computed with error-free
        // transformations (`supporting_plane_t`: a few ulps whatever the triangle's size or the
        // angle), while the decision (edge signs, range, conservative positivity) stays exactly
        // as the watertight test made it. Only a plane t at or below t_min — which the
        // conservative test has just proven the exact t exceeds — keeps the sheared t (for a
        // lone query as for a narrowed one: t_min does not narrow).
        let [u, v, w] = &s.e;
        let b = [
            R::mul_of(u, &inv_det),
            R::mul_of(v, &inv_det),
            R::mul_of(w, &inv_det),
        ];
        if let Some(tp) = self.supporting_plane_t(ray, largest_weight(&b)) {
            if tp > *t_min {
                t = tp;
            }
        }
        if floor > t {
            t = floor;
        }
        if !greater(t_max, &t) {
            return None;
        }
        Some(self.make_hit(t, b))
    }

    /// `t` where the ray meets the triangle's supporting plane, `n·(vₖ − o) / n·d` with
    /// `n = (v1 − v0) × (v2 − v0)` and `vₖ = v[vertex]` (clamped to 0..3), accurate to a few ulps
    /// whatever the triangle's size, distance or angle: `None` when `n·d` rounds to zero or the
    /// quotient is not finite. Used by the watertight test with the vertex of largest barycentric
    /// weight; inside or outside the triangle alike.
    #[must_use]
    pub fn supporting_plane_t(&self, ray: &Ray<R>, vertex: usize) -> Option<R> {
        // Why compensated: the numerator n·(vₖ − o) is the ray origin's height above the plane
        // times |n|, a sum of terms |n|·|vₖ − o| that cancel down to it — by 10⁴ for a ray 1 above
        // a triangle 10⁴ across — and the rounding of the edges tilts n by about an ulp, which
        // shifts that height by an ulp of |vₖ − o|. So the edges, the normal and both dot
        // products are carried as an unevaluated sum hi + lo, each part exact or with a second
        // order error (u²), and only the final sum and quotient round: the error is about
        // three ulps plus u²·(|vₖ − o|/height + 1/cos θ) ulps.
        if !error_free::<R>() {
            let [v0, v1, v2] = &self.v;
            // Double-double: every residual below would be zero (`error_free`), so the
            // compensated form would be plain double-double arithmetic with zeros added; the
            // plain formula, in the type's own cross and dot products, is that arithmetic.
            let n = (v1 - v0).cross_naive(&(v2 - v0));
            let den = n.dot(&ray.d);
            if den.is_zero() {
                return None;
            }
            let t = n.dot(&(&self.v[vertex.min(2)] - &ray.o)) / den;
            return t.is_finite().then_some(t);
        }
        // The normal as the unevaluated sum n_hi + n_lo, kept or made now (`error_free_normal`).
        let made;
        let (n_hi, n_lo) = match self.normals.get() {
            Some(n) => (&n.hi, &n.lo),
            None => {
                made = error_free_normal(&self.v);
                (&made.0, &made.1)
            }
        };
        // vₖ − o as an exact sum too.
        let (w, fw) = sub_exact(&self.v[vertex.min(2)], &ray.o);
        // n·(vₖ − o): the main products and their sum error-free (Ogita–Rump–Oishi Dot2), then
        // the first-order remainders n_hi·fw + n_lo·w, and n_lo·fw (second order, nearly free).
        let (num_hi, num_err) = dot2(n_hi, &w);
        let num = num_hi + (num_err + n_hi.dot(&fw) + n_lo.dot(&w) + n_lo.dot(&fw));
        // n·d likewise (d is exact): its relative error stays about u down to grazing angles.
        let (den_hi, den_err) = dot2(n_hi, &ray.d);
        let den = den_hi + (den_err + n_lo.dot(&ray.d));
        if den.is_zero() {
            return None;
        }
        let t = num / den;
        t.is_finite().then_some(t)
    }

    /// The watertight test's quantities for `ray` as it computes them in `R`: `t`, the
    /// conservative bound `δt` (a hit with `t ≤ δt` is certified again in [`Real::Wide`]) and the
    /// error bound of the barycentrics. `None` when `det` is zero. For the property suites.
    #[must_use]
    pub fn watertight_bounds(&self, ray: &Ray<R>) -> Option<WatertightBounds<R>> {
        Sheared::new(&self.v, ray).bounds()
    }

    /// [`Self::watertight_bounds`] computed in [`Real::Wide`] on the exactly widened triangle and
    /// ray: the bound the second certification of `t` uses.
    #[must_use]
    pub fn watertight_bounds_wide(&self, ray: &Ray<R>) -> Option<WatertightBounds<R::Wide>> {
        let (v, ray) = widen(&self.v, ray);
        Sheared::new(&v, &ray).bounds()
    }
}

/// The error bounds of the watertight test for one ray (pbrt-v4's, after Woop et al.).
#[derive(Clone, Debug)]
pub struct WatertightBounds<R> {
    /// `t = T/det` as the test computes it (the distance to the plane, inside or not).
    pub t: R,
    /// The conservative bound: `|t − t_exact| ≤ δt`.
    pub delta_t: R,
    /// `4·δE/|det|`: a bound on the error of each barycentric weight `eᵢ/det` (each edge
    /// function is off by at most `δE`, their sum `det` by `3δE`, and `bᵢ ≤ 1` inside).
    pub bary_error: R,
    /// `det`, the sum of the edge functions: twice the signed area of the triangle in the ray's
    /// sheared projection, as computed. Two triangles sharing an edge cover both sides of it in
    /// that projection only when their `det`s have the same sign.
    pub det: R,
    /// The edge functions `(u, v, w)` opposite `v0, v1, v2`, as computed (with the wide fallback
    /// at exact zeros): the hit/miss decision is that they share a sign.
    pub edge: [R; 3],
}

/// The triangle in the ray's sheared space: the sheared vertex coordinates, the 2D edge
/// functions, their sum and the scaled hit distance. (The magnitudes the error bounds need are
/// taken only when a bound is asked for: most tests end at the edge functions.)
struct Sheared<R> {
    /// Sheared x, y and scaled z of v0, v1, v2.
    x: [R; 3],
    y: [R; 3],
    z: [R; 3],
    /// Edge functions (u, v, w) opposite v0, v1, v2.
    e: [R; 3],
    det: R,
    /// T = Σ eᵢ·zᵢ; t = T/det.
    tt: R,
    /// The dominant axis of the direction and `sz = 1/d_kz`.
    kz: usize,
    sz: R,
}

/// `(v1 − v0) × (v2 − v0)` (FMA-accurate cross product): [`Triangle::unnormalised_normal`].
fn cross_of_edges<R: Real>([v0, v1, v2]: &[Vec3<R>; 3]) -> Vec3<R> {
    (v1 - v0).cross(&(v2 - v0))
}

impl<R: Real> Normals<R> {
    /// The normals of the triangle `v`, by the code a hit would run without them.
    fn of(v: &[Vec3<R>; 3]) -> Self {
        let (hi, lo) = error_free_normal(v);
        Normals {
            unit: super::unit_normal(&cross_of_edges(v)),
            hi,
            lo,
        }
    }
}

/// `(v1 − v0) × (v2 − v0)` as an unevaluated sum `hi + lo`, exact up to second-order terms
/// (u²·|n|): the normal of [`Triangle::supporting_plane_t`] (whose comment says why).
fn error_free_normal<R: Real>(v: &[Vec3<R>; 3]) -> (Vec3<R>, Vec3<R>) {
    let [v0, v1, v2] = v;
    // Edges as exact sums s + f (TwoSum per component).
    let (s1, f1) = sub_exact(v1, v0);
    let (s2, f2) = sub_exact(v2, v0);
    // n = (s1 + f1) × (s2 + f2). Per component a·b − c·d of the rounded edges: both
    // products exactly as p + r (TwoProduct), p1 − p2 exactly as h + l (TwoSum), so
    // n = h + (l + r1 − r2) exactly; the edges' remainders add the first-order terms
    // a·fb + fa·b − c·fd − fc·d (each about u·|n|; their own rounding is u²·|n|), and the
    // product of two remainders (u²·|n|) is dropped.
    // (The first-order sums a·fb + fa·b and c·fd + fc·d add their second product through
    // one scratch value shared by the three components: `add_product_assign`, the same two
    // roundings as the plain sum.)
    let mut scratch = R::zero();
    let mut component = |a: &R, b: &R, c: &R, d: &R, fa: &R, fb: &R, fc: &R, fd: &R| {
        let (p1, r1) = two_product(a, b);
        let (p2, r2) = two_product(c, d);
        let (h, l) = two_sum(&p1, &-p2);
        let mut first_ab = R::mul_of(a, fb);
        first_ab.add_product_assign(fa, b, &mut scratch);
        let mut first_cd = R::mul_of(c, fd);
        first_cd.add_product_assign(fc, d, &mut scratch);
        (h, l + (r1 - r2) + (first_ab - first_cd))
    };
    let (nx, lx) = component(&s1.y, &s2.z, &s1.z, &s2.y, &f1.y, &f2.z, &f1.z, &f2.y);
    let (ny, ly) = component(&s1.z, &s2.x, &s1.x, &s2.z, &f1.z, &f2.x, &f1.x, &f2.z);
    let (nz, lz) = component(&s1.x, &s2.y, &s1.y, &s2.x, &f1.x, &f2.y, &f1.y, &f2.x);
    (Vec3::new(nx, ny, nz), Vec3::new(lx, ly, lz))
}

/// `a > b`, false when either is NaN.
fn greater<R: Real>(a: &R, b: &R) -> bool {
    a > b
}

/// The one of `a`, `b` that `a.clone().min_of(b.clone())` returns, by reference (the same
/// rule: `b` unless `a < b` or `b` is NaN).
fn min_ref<'a, R: Real>(a: &'a R, b: &'a R) -> &'a R {
    if a < b || b.is_nan() {
        a
    } else {
        b
    }
}

/// The one of `a`, `b` that `a.clone().max_of(b.clone())` returns, by reference.
fn max_ref<'a, R: Real>(a: &'a R, b: &'a R) -> &'a R {
    if a > b || b.is_nan() {
        a
    } else {
        b
    }
}

/// max(|a|, |b|, |c|).
fn max_abs3<R: Real>([a, b, c]: &[R; 3]) -> R {
    // The chain `|a|.max_of(|b|).max_of(|c|)` decided on the values themselves: `max_of` keeps
    // `|x|` when `|x| > |y|` (`Real::abs_gt`) or `|y|` is NaN, so `larger` is its condition,
    // and the absolute value of the one kept is what it returns. For MPFR one value is made
    // instead of three.
    let larger = |x: &'_ R, y: &'_ R| x.abs_gt(y) || y.is_nan();
    let ab = if larger(a, b) { a } else { b };
    if larger(ab, c) {
        ab.abs()
    } else {
        c.abs()
    }
}

/// The index of the largest |weight|: the vertex nearest the hit.
fn largest_weight<R: Real>(b: &[R; 3]) -> usize {
    let mut k = 0;
    for i in 1..3 {
        if b[i].abs_gt(&b[k]) {
            k = i;
        }
    }
    k
}

/// `a − c` as `(s, f)` with `s + f` exact, per component (TwoSum).
fn sub_exact<R: Real>(a: &Vec3<R>, c: &Vec3<R>) -> (Vec3<R>, Vec3<R>) {
    let (x, fx) = two_sum(&a.x, &-c.x.clone());
    let (y, fy) = two_sum(&a.y, &-c.y.clone());
    let (z, fz) = two_sum(&a.z, &-c.z.clone());
    (Vec3::new(x, y, z), Vec3::new(fx, fy, fz))
}

/// `a·c` as `(s, e)`: `s` the rounded sum of the rounded products, `e` the sum of all their
/// rounding errors (each recovered exactly by TwoProduct and TwoSum; `e` itself rounds, a
/// second-order error): Dot2 of Ogita, Rump & Oishi (2005), as accurate as a dot product in
/// twice the precision.
fn dot2<R: Real>(a: &Vec3<R>, c: &Vec3<R>) -> (R, R) {
    let (p, rp) = two_product(&a.x, &c.x);
    let (q, rq) = two_product(&a.y, &c.y);
    let (s, e1) = two_sum(&p, &q);
    let (q2, rq2) = two_product(&a.z, &c.z);
    let (s, e2) = two_sum(&s, &q2);
    (s, ((rp + rq) + (e1 + rq2)) + e2)
}

/// The distance at which the ray enters the triangle's bounding box, computed exactly as the
/// BVH's traversal and [`super::Aabb::slabs`] compute a box's entry: per axis the near plane
/// (by the sign bit of `1/dᵢ`) minus `oᵢ`, times `1/dᵢ`; the largest of the three, NaN ignored
/// (origin on the plane of a zero direction component), `−∞` when all are. `inv_kz` is
/// `1/d_kz` for the axis `kz` (the shear's `sz`: the same division, not done twice).
fn box_entry<R: Real>(vs: &[Vec3<R>; 3], ray: &Ray<R>, kz: usize, inv_kz: &R) -> R {
    let mut t_near = -R::infinity();
    for axis in [0, 1, 2] {
        let other;
        let inv = if axis == kz {
            inv_kz
        } else {
            other = ray.d[axis].recip();
            &other
        };
        // The near plane of the box as the BVH gets it (`accel::triangle_bounds`: exact
        // per-axis min and max), only the one of the two the entry needs; chosen by reference
        // (the value `min_of`/`max_of` would return), so MPFR copies none of the three.
        let [a, b, c] = [&vs[0][axis], &vs[1][axis], &vs[2][axis]];
        let near = if inv.is_sign_negative() {
            max_ref(max_ref(a, b), c)
        } else {
            min_ref(min_ref(a, b), c)
        };
        let t0 = R::sub_of(near, &ray.o[axis]) * inv;
        if t0 > t_near {
            t_near = t0;
        }
    }
    t_near
}

/// The edge functions `(u, v, w)` of the sheared vertices `(xᵢ, yᵢ)` computed in [`Real::Wide`]
/// (each product exact, the difference rounded once, so the sign is exact) and rounded back to
/// `R` (which keeps the sign). Out of line: it runs only when an edge function rounded to zero.
#[cold]
#[inline(never)]
fn wide_edge_functions<R: Real>([ax, bx, cx]: [&R; 3], [ay, by, cy]: [&R; 3]) -> [R; 3] {
    let ew = |x1: &R, y1: &R, x2: &R, y2: &R| {
        let p1 = x1.to_wide() * &y1.to_wide();
        let p2 = x2.to_wide() * &y2.to_wide();
        R::from_wide(&(p1 - p2))
    };
    [ew(cx, by, cy, bx), ew(ax, cy, ay, cx), ew(bx, ay, by, ax)]
}

impl<R: Real> Sheared<R> {
    /// Every quantity, whatever the signs of the edge functions (for the bounds).
    fn new(vs: &[Vec3<R>; 3], ray: &Ray<R>) -> Self {
        match Self::build::<false>(vs, ray) {
            Some(s) => s,
            None => unreachable!("only the early-out build rejects"),
        }
    }

    /// The watertight test's candidate: `None` when the edge functions do not share a sign (a
    /// miss; zero counts as either side, so points exactly on an edge or a vertex are
    /// candidates). The sheared depths and `T` are computed only for a candidate.
    fn candidate(vs: &[Vec3<R>; 3], ray: &Ray<R>) -> Option<Self> {
        Self::build::<true>(vs, ray)
    }

    /// [`Self::new`] (`EARLY` false) or [`Self::candidate`] (`EARLY` true).
    #[inline(always)]
    fn build<const EARLY: bool>(vs: &[Vec3<R>; 3], ray: &Ray<R>) -> Option<Self> {
        // Permute: kz is the dominant axis of d, kx and ky the next two cyclically, swapped when
        // d_kz < 0, which keeps the winding (and so the sign of the edge functions) independent
        // of the ray's direction. One branch picks one of the six permutations, each compiled
        // with its axes known (indexing by a run-time axis costs a branch or a select per
        // component: 12 of them, with the vertices').
        let kz = ray.d.max_abs_axis();
        match (kz, ray.d[kz].lt_zero()) {
            (0, false) => Self::permuted::<1, 2, 0, EARLY>(vs, ray),
            (0, true) => Self::permuted::<2, 1, 0, EARLY>(vs, ray),
            (1, false) => Self::permuted::<2, 0, 1, EARLY>(vs, ray),
            (1, true) => Self::permuted::<0, 2, 1, EARLY>(vs, ray),
            (2, false) => Self::permuted::<0, 1, 2, EARLY>(vs, ray),
            _ => Self::permuted::<1, 0, 2, EARLY>(vs, ray),
        }
    }

    /// [`Self::build`] with the permutation `(KX, KY, KZ)`.
    #[inline(always)]
    fn permuted<const KX: usize, const KY: usize, const KZ: usize, const EARLY: bool>(
        vs: &[Vec3<R>; 3],
        ray: &Ray<R>,
    ) -> Option<Self> {
        let d = &ray.d;
        // Shear constants: the ray becomes the +z axis.
        let sz = d.get(KZ).recip();
        let sx = R::mul_of(d.get(KX), &sz);
        let sy = R::mul_of(d.get(KY), &sz);
        // One scratch value for the products below that are subtracted or added at once
        // (`Real::sub_product_assign`): an MPFR type rounds them into it instead of making a
        // value per product (24 values per test before, 16 now); a float ignores it.
        let mut scratch = R::zero();
        // Translate the vertices to the ray origin: each permuted component p_k − o_k, the
        // rounded differences of `&v − &o`, taken one by one so that the sheared x and y below
        // are made in the translated x and y themselves.
        let o = &ray.o;
        let translate = |p: &Vec3<R>| {
            [
                R::sub_of(p.get(KX), o.get(KX)),
                R::sub_of(p.get(KY), o.get(KY)),
                R::sub_of(p.get(KZ), o.get(KZ)),
            ]
        };
        // Shear x and y: x − sx·z and y − sy·z (the product rounded, then the difference, in
        // place). A vertex shared by two triangles gets exactly the same sheared coordinates in
        // both, which is what makes the test watertight.
        let mut shear = |[mut x, mut y, z]: [R; 3]| {
            x.sub_product_assign(&sx, &z, &mut scratch);
            y.sub_product_assign(&sy, &z, &mut scratch);
            (x, y, z)
        };
        let (ax, ay, a_z) = shear(translate(&vs[0]));
        let (bx, by, b_z) = shear(translate(&vs[1]));
        let (cx, cy, c_z) = shear(translate(&vs[2]));
        // 2D edge functions, Real::mul_sub_mul: plain products, as in the paper, where
        // fl(x·y − z·w) is exactly −fl(z·w − x·y); double-double's fused kernel is odd under
        // swapping its two products too (mul_sub_mul_dw: an error-free TwoSum of the leading
        // products, their error terms subtracted in f64, all of it negated exactly), and both
        // commute within a product. So the two triangles sharing an edge see exactly opposite
        // values. (Kahan's FMA-based difference_of_products rounds asymmetrically, c·d exactly
        // and a·b not, and would lose that property.) `mul_sub_mul_with` is `mul_sub_mul` with
        // the second product in the scratch.
        let mut e = [
            R::mul_sub_mul_with(&cx, &by, &cy, &bx, &mut scratch),
            R::mul_sub_mul_with(&ax, &cy, &ay, &cx, &mut scratch),
            R::mul_sub_mul_with(&bx, &ay, &by, &ax, &mut scratch),
        ];
        // Fallback: an edge function that is exactly 0 may be a rounded non-zero value, so redo all
        // three in the wide type, where each product of two R values is exact and the difference
        // rounds once: the sign is then exact. Rounding back to R keeps the sign.
        if e.iter().any(R::is_zero) {
            e = wide_edge_functions([&ax, &bx, &cx], [&ay, &by, &cy]);
        }
        let [u, v, w] = &e;
        if EARLY
            && (u.lt_zero() || v.lt_zero() || w.lt_zero())
            && (u.gt_zero() || v.gt_zero() || w.gt_zero())
        {
            return None;
        }
        let det = R::add_of(u, v) + w;
        // Scaled hit distance: T = Σ eᵢ·zᵢ with the sheared z = sz·p_z (made in the translated
        // z, which is not needed any more), summed left to right in place.
        let az = a_z.mul_to(&sz);
        let bz = b_z.mul_to(&sz);
        let cz = c_z.mul_to(&sz);
        let mut tt = R::mul_of(u, &az);
        tt.add_product_assign(v, &bz, &mut scratch);
        tt.add_product_assign(w, &cz, &mut scratch);
        Some(Sheared {
            x: [ax, bx, cx],
            y: [ay, by, cy],
            z: [az, bz, cz],
            e,
            det,
            tt,
            kz: KZ,
            sz,
        })
    }

    /// Bound on the error of each edge function.
    fn delta_e(&self) -> R {
        let (max_x, max_y, max_z) = (max_abs3(&self.x), max_abs3(&self.y), max_abs3(&self.z));
        // Error of the sheared x and y coordinates.
        let delta_x = R::gamma(5) * (max_x.clone() + &max_z);
        let delta_y = R::gamma(5) * (max_y.clone() + &max_z);
        R::lit(2.0) * (R::gamma(2) * &max_x * &max_y + delta_y * &max_x + delta_x * &max_y)
    }

    /// Bound on the error of t = T/det (`inv_det` = 1/det as computed).
    fn delta_t(&self, inv_det: &R) -> R {
        let max_z = max_abs3(&self.z);
        // Error of the sheared z.
        let delta_z = R::gamma(3) * &max_z;
        let max_e = max_abs3(&self.e);
        R::lit(3.0)
            * (R::gamma(3) * &max_e * &max_z + self.delta_e() * &max_z + delta_z * &max_e)
            * inv_det.abs()
    }

    fn bounds(&self) -> Option<WatertightBounds<R>> {
        if self.det.is_zero() {
            return None;
        }
        let inv_det = self.det.recip();
        Some(WatertightBounds {
            t: self.tt.clone() * &inv_det,
            delta_t: self.delta_t(&inv_det),
            bary_error: R::lit(4.0) * self.delta_e() * inv_det.abs(),
            det: self.det.clone(),
            edge: self.e.clone(),
        })
    }
}

/// The triangle and ray exactly widened to [`Real::Wide`].
fn widen<R: Real>(vs: &[Vec3<R>; 3], ray: &Ray<R>) -> ([Vec3<R::Wide>; 3], Ray<R::Wide>) {
    let w = |p: &Vec3<R>| p.map(R::to_wide);
    (
        [w(&vs[0]), w(&vs[1]), w(&vs[2])],
        Ray::new(w(&ray.o), w(&ray.d)),
    )
}

/// `t` computed in [`Real::Wide`] and rounded to `R`, when the wide bound proves it positive
/// (`t_wide > δt_wide`); `None` otherwise.
fn certified_wide_t<R: Real>(vs: &[Vec3<R>; 3], ray: &Ray<R>) -> Option<R> {
    let (v, ray) = widen(vs, ray);
    let b = Sheared::new(&v, &ray).bounds()?;
    (b.t > b.delta_t).then(|| R::from_wide(&b.t))
}
