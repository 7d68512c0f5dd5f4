//! Exact answers in rational arithmetic: triangles, planes, discs, boxes.

use std::cmp::Ordering;

use rug::Rational;

use super::{ExactHit, ExactT, Feature};

/// A rational 3-vector.
pub type Q3 = [Rational; 3];

/// `a − b`.
#[must_use]
pub fn sub(a: &Q3, b: &Q3) -> Q3 {
    std::array::from_fn(|i| Rational::from(&a[i] - &b[i]))
}

/// `a·b`.
#[must_use]
pub fn dot(a: &Q3, b: &Q3) -> Rational {
    let mut s = Rational::from(&a[0] * &b[0]);
    s += Rational::from(&a[1] * &b[1]);
    s += Rational::from(&a[2] * &b[2]);
    s
}

/// `a × b`.
#[must_use]
pub fn cross(a: &Q3, b: &Q3) -> Q3 {
    let c = |i: usize, j: usize| Rational::from(&a[i] * &b[j]) - Rational::from(&a[j] * &b[i]);
    [c(1, 2), c(2, 0), c(0, 1)]
}

/// `o + t·d`.
#[must_use]
pub fn point_at(o: &Q3, d: &Q3, t: &Rational) -> Q3 {
    std::array::from_fn(|i| Rational::from(&d[i] * t) + &o[i])
}

fn in_open(t: &Rational, t_min: &Rational, t_max: &Rational) -> bool {
    t > t_min && t < t_max
}

/// The exact ray–triangle hit, by Cramer's rule on `o + t·d = v0 + u·e1 + v·e2` (the algebra of
/// Möller–Trumbore, without rounding). A ray in the triangle's plane (`det = 0`) has no isolated
/// hit and misses. Points exactly on an edge or vertex are hits, classified in the answer.
#[must_use]
pub fn triangle(
    v: &[Q3; 3],
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let e1 = sub(&v[1], &v[0]);
    let e2 = sub(&v[2], &v[0]);
    let p = cross(d, &e2);
    let det = dot(&e1, &p);
    if det == 0 {
        return None;
    }
    let s = sub(o, &v[0]);
    let u = dot(&s, &p) / &det;
    let q = cross(&s, &e1);
    let w = dot(d, &q) / &det;
    let t = dot(&e2, &q) / &det;
    let b0 = Rational::from(1) - &u - &w;
    if u < 0 || w < 0 || b0 < 0 {
        return None;
    }
    if !in_open(&t, t_min, t_max) {
        return None;
    }
    let b = [b0, u, w];
    let zeros: Vec<u8> = (0..3u8).filter(|&i| b[i as usize] == 0).collect();
    let feature = match zeros.as_slice() {
        [] => Feature::Interior,
        [i] => Feature::Edge(*i),
        // Two zero weights: the vertex whose weight is 1.
        [i, j] => Feature::Vertex(3 - i - j),
        _ => unreachable!("barycentrics sum to 1"),
    };
    Some(ExactHit {
        t: ExactT::Rational(t),
        feature,
        bary: Some(b),
    })
}

/// The exact ray–plane hit for the plane `n·x = dist` (as represented: `n` not exactly unit).
/// Parallel rays (`n·d = 0`, in-plane ones included) miss.
#[must_use]
pub fn plane(
    n: &Q3,
    dist: &Rational,
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let nd = dot(n, d);
    if nd == 0 {
        return None;
    }
    let t = (dist - dot(n, o)) / nd;
    in_open(&t, t_min, t_max).then_some(ExactHit {
        t: ExactT::Rational(t),
        feature: Feature::Interior,
        bary: None,
    })
}

/// The exact ray–disc hit: the plane `n·(x − c) = 0`, then `|p − c|² ≤ r²`.
#[must_use]
pub fn disc(
    c: &Q3,
    n: &Q3,
    r: &Rational,
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let nd = dot(n, d);
    if nd == 0 {
        return None;
    }
    let t = dot(n, &sub(c, o)) / nd;
    if !in_open(&t, t_min, t_max) {
        return None;
    }
    let p = point_at(o, d, &t);
    let pc = sub(&p, c);
    let d2 = dot(&pc, &pc);
    let r2 = Rational::from(r * r);
    let feature = match d2.cmp(&r2) {
        Ordering::Greater => return None,
        Ordering::Equal => Feature::Boundary,
        Ordering::Less => Feature::Interior,
    };
    Some(ExactHit {
        t: ExactT::Rational(t),
        feature,
        bary: None,
    })
}

/// The exact ray–box hit (closed box): the entry point if in range, else the exit point. A zero
/// direction component keeps the ray in that slab iff the origin is in it (closed).
#[must_use]
pub fn aabb(
    min: &Q3,
    max: &Q3,
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let mut near: Option<Rational> = None;
    let mut far: Option<Rational> = None;
    for i in 0..3 {
        if d[i] == 0 {
            if o[i] < min[i] || o[i] > max[i] {
                return None;
            }
            continue;
        }
        let mut t0 = Rational::from(&min[i] - &o[i]) / &d[i];
        let mut t1 = Rational::from(&max[i] - &o[i]) / &d[i];
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if near.as_ref().is_none_or(|n| t0 > *n) {
            near = Some(t0);
        }
        if far.as_ref().is_none_or(|f| t1 < *f) {
            far = Some(t1);
        }
    }
    let (near, far) = (near?, far?);
    if near > far {
        return None;
    }
    let t = if in_open(&near, t_min, t_max) {
        near
    } else if in_open(&far, t_min, t_max) {
        far
    } else {
        return None;
    };
    // On a box edge or corner when more than one slab plane passes through the point.
    let p = point_at(o, d, &t);
    let planes = (0..3).filter(|&i| p[i] == min[i] || p[i] == max[i]).count();
    Some(ExactHit {
        t: ExactT::Rational(t),
        feature: if planes > 1 {
            Feature::Boundary
        } else {
            Feature::Interior
        },
        bary: None,
    })
}
