//! The second path's primitives: each query as signs of polynomials in the exact inputs, by
//! formulas independent of the rational path's (the module documentation of [`super`] lists them).

use std::cmp::Ordering;

use super::interval::{Bound, Cand, Ctx, Tri, V};
use super::{Answer, Iv, Undecided};
use crate::oracle::Feature;

/// The crossing of the plane `n·(x − q) = 0` (a plane's, or a disc's supporting plane through
/// its centre): the candidate `t = n·(q − o) / n·d`, or `None` when `n·d = 0` (the ray parallel to
/// or in the plane: no isolated hit).
fn plane_crossing(cx: &Ctx, n: &V, q: &V, o: &V, d: &V) -> Result<Option<Cand>, Undecided> {
    let nd = cx.dot(n, d);
    if cx.sign(&nd, "n·d ≠ 0")? == Ordering::Equal {
        return Ok(None);
    }
    Ok(Some(cx.cand(cx.dot(n, &cx.sub3(q, o)), nd, "n·d")?))
}

/// Plane: the represented plane `n·(x − p₀) = 0` at its crossing ([`plane_crossing`]).
pub(super) fn plane(
    cx: &Ctx,
    n: &V,
    p0: &V,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    let Some(c) = plane_crossing(cx, n, p0, o, d)? else {
        return Ok(Answer::Miss);
    };
    let cond = cx.in_range(&c, t_min, t_max);
    cx.first(vec![(c, cond, Feature::Interior)])
}

/// Triangle by signed volumes: with `aᵢ = vᵢ − o`, the weight of vertex 0 is `w₀ = d·(a₁ × a₂)`
/// (and cyclically), their sum is `W = d·n` with `n = (v₁ − v₀) × (v₂ − v₀)`, the barycentrics
/// are `wᵢ / W` and `t = n·a₀ / W`.
pub(super) fn triangle(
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
pub(super) fn disc(
    cx: &Ctx,
    n: &V,
    c: &V,
    r: &Iv,
    o: &V,
    d: &V,
    t_min: &Bound,
    t_max: &Bound,
) -> Result<Answer, Undecided> {
    // The supporting plane's crossing: `num = n·(c − o)`, `den = N` (its sign decided first, so
    // the rim test below cannot be reached for an undecided or zero `N`).
    let Some(cand) = plane_crossing(cx, n, c, o, d)? else {
        return Ok(Answer::Miss);
    };
    let (tnum, nn) = (&cand.num, &cand.den);
    let oc = cx.sub3(o, c);
    let scaled: V = std::array::from_fn(|i| cx.add(&cx.mul(nn, &oc[i]), &cx.mul(tnum, &d[i])));
    let r2n2 = cx.mul(&cx.mul(r, r), &cx.mul(nn, nn));
    let mut tie = false;
    let inside = cx.non_negative(
        &cx.sub(&r2n2, &cx.dot(&scaled, &scaled)),
        "|p − c| ≤ r",
        &mut tie,
    );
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
pub(super) fn sphere(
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
pub(super) fn quadric(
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
pub(super) fn aabb(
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
