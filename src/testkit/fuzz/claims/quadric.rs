//! The clipped-quadric claim: the substituted quadratic's roots with bounds relative to the
//! magnitudes of its coefficients, clipped by the bounding box.

use rug::{Float, Rational};

use super::super::bounds::{
    abs3, add, diff_prec, est_ok, est_window, eta, f3, in_est_window, max_abs, min_normal,
    overflow_limit, pow2, scale, t_ok, unit, within, SLACK,
};
use super::{high, on_ray_hit, range_claim, Claim, NormalClaim};
use crate::geometry::Ray;
use crate::oracle::rational::sub as qsub;
use crate::real::Real;
use crate::shapes::{Quadric, QuadricMethod};

/// `Σ|kⱼ|·monomialⱼ(x)` over the ten terms of `Q`, for non-negative `x`: the magnitude every
/// rounding in an evaluation of `Q` near `x` is relative to.
pub(crate) fn abs_poly(k: &[f64; 10], x: [f64; 3]) -> f64 {
    let [a, b, c, d, e, f, g, h, i, j] = k.map(f64::abs);
    a * x[0] * x[0]
        + b * x[1] * x[1]
        + c * x[2] * x[2]
        + d * x[0] * x[1]
        + e * x[0] * x[2]
        + f * x[1] * x[2]
        + g * x[0]
        + h * x[1]
        + i * x[2]
        + j
}

/// The claim for a quadric formulation.
///
/// Substituting the ray gives `g(t) = a t² + b t + c`. Every rounding of the formulation's
/// `a, b, c` (and, for the world formulation, of the expanded coefficients: their terms are
/// bounded by the local polynomial at `|x| + |origin|`) is relative to the magnitudes
/// `M_a = Σ|k||d|²`, `M_b`, `M_c = Σ|k|·|P|` (`P = |o − origin|`, or `|o| + |origin|` for the
/// world formulation), so `disc = b² − 4ac` is off by less than `16u(M_b² + 4M_aM_c)`; the
/// decision is claimed beyond four times that (`64u`). A root moves by
/// `|δg(t)| / |g′(t)|` with `|g′| = √disc` at either root and `|δg(t)| ≤ 16u·Σ|k|·X(t)`
/// (`X = P + |t||d|`): the claim allows four times that, only when it is below a quarter of the
/// roots' distance `√disc/|a|`, and clear of the range ends and of every clip face (by twice the
/// point's bound). No claim when `|a|` is within its own error of 0 (nearly linear along the ray)
/// or a magnitude leaves `R`'s range, nor when a root in range is clipped away (see the body).
/// No normal is claimed.
pub(crate) fn quadric_claim<R: Real>(
    q: &Quadric<R>,
    m: QuadricMethod,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    use crate::oracle::quadratic::{quadric_coefficients, roots};
    let (o, d) = crate::oracle::exact_ray(ray)?;
    let k: Vec<Rational> = q
        .coef
        .iter()
        .map(Real::to_rational)
        .collect::<Option<_>>()?;
    let k: [Rational; 10] = k.try_into().ok()?;
    let c = q.origin.to_rational()?;
    let ol = qsub(&o, &c);
    let (a, b, cc) = quadric_coefficients(&k, &ol, &d);
    let (u, eta) = (unit::<R>(), eta::<R>());
    let kf: [f64; 10] = std::array::from_fn(|i| k[i].to_f64());
    let df = abs3(f3(&d));
    let (of, cf) = (abs3(ray.o.to_f64()), abs3(q.origin.to_f64()));
    let pos = match m {
        QuadricMethod::Object => abs3(f3(&ol)),
        QuadricMethod::World => add(of, cf),
    };
    let [ka, kb, kc, kd, ke, kff, kg, kh, ki, _] = kf.map(f64::abs);
    let ma = abs_poly(&[ka, kb, kc, kd, ke, kff, 0.0, 0.0, 0.0, 0.0], df);
    let mb = 2.0 * (ka * pos[0] * df[0] + kb * pos[1] * df[1] + kc * pos[2] * df[2])
        + kd * (pos[0] * df[1] + pos[1] * df[0])
        + ke * (pos[0] * df[2] + pos[2] * df[0])
        + kff * (pos[1] * df[2] + pos[2] * df[1])
        + kg * df[0]
        + kh * df[1]
        + ki * df[2];
    let mc = abs_poly(&kf, pos);
    let (_, hi) = est_window::<R>();
    let limit = overflow_limit::<R>();
    let windows = in_est_window::<R>(max_abs(df))
        && max_abs(pos) <= hi
        && max_abs(of) <= hi
        && kf.iter().all(|x| x.abs() <= hi)
        && mb * mb <= limit / 1024.0
        && ma * mc <= limit / 1024.0;
    // The discriminant's scale far above underflow, as for spheres, and each of the scales of
    // a, b and c on its own (an f32 point-quadric x² + y² + z² = 0 with c ≈ 5·10⁻⁴⁶ computes
    // c = 0 and a double root: `exact_quadric_claim_needs_each_coefficient_above_underflow`).
    let floor = pow2(20) * min_normal::<R>();
    // No product of the substitution may underflow either: a coefficient times one or two
    // coordinates (of `o − origin` or `d`), or two coordinates. An underflowed partial product
    // is then multiplied by a large coordinate, and its error of η grows with it (an f32 term
    // E·oₓ·o_z = (1.6·10⁻²³·1.6·10⁻²³)·8·10¹⁸ moved a root by 10³ ulp:
    // `exact_quadric_claim_needs_products_above_underflow`).
    let kmin = kf
        .iter()
        .map(|k| k.abs())
        .filter(|k| *k != 0.0)
        .fold(f64::INFINITY, f64::min);
    let xmin = pos
        .iter()
        .chain(df.iter())
        .filter(|x| **x != 0.0)
        .fold(f64::INFINITY, |a, x| a.min(*x));
    let products_ok = [kmin, kmin * xmin, kmin * xmin * xmin, xmin * xmin]
        .iter()
        .all(|m| *m >= floor);
    if !windows
        || !products_ok
        || u * (mb * mb + 4.0 * ma * mc) < floor
        || [ma, mb, mc].iter().any(|m| *m != 0.0 && u * m < floor)
    {
        return None;
    }
    if a.to_f64().abs() <= 64.0 * u * ma + 64.0 * eta {
        return None;
    }
    let e_disc = 64.0 * u * (mb * mb + 4.0 * ma * mc) + 64.0 * eta;
    let disc = Rational::from(&b * &b) - Rational::from(4) * &a * &cc;
    let discf = disc.to_f64();
    if discf < -2.0 * e_disc {
        return Some(Claim::Miss);
    }
    if discf <= 2.0 * e_disc {
        return None;
    }
    let sqd = discf.sqrt();
    if !(est_ok(sqd) && est_ok(a.to_f64())) {
        return None;
    }
    let sep = sqd / a.to_f64().abs();
    let lo_b = q.bounds.min.to_rational()?;
    let hi_b = q.bounds.max.to_rational()?;
    let bf = add(abs3(q.bounds.min.to_f64()), abs3(q.bounds.max.to_f64()));
    let prec = diff_prec::<R>();
    for t in roots(&a, &b, &cc)? {
        let t_f = high::<R>(&t);
        let tf = t_f.to_f64().abs();
        if !t_ok::<R>(tf) {
            return None;
        }
        let x = add(pos, scale(df, tf));
        let tol = ((64.0 * u * abs_poly(&kf, x) + 64.0 * eta) / sqd + 8.0 * u * tf) * SLACK;
        if !within(4.0 * tol, sep) || !within(abs_poly(&kf, x), limit / 1024.0) {
            return None;
        }
        if !range_claim(&t, &t_f, t_min, t_max, tol)? {
            continue;
        }
        // The exact point against each clip face (world coordinates).
        let hit = on_ray_hit(ray, t, t_f, tol, tol, NormalClaim::Free);
        let (p_tol, tq) = (hit.p_tol, &hit.t_f);
        let mut inside = true;
        for i in 0..3 {
            let p = Float::with_val(prec, Float::with_val(prec, tq * &d[i]) + &o[i]);
            let margin = 2.0 * (p_tol[i] + 4.0 * u * (cf[i] + bf[i])) * SLACK;
            let below = Float::with_val(prec, &p - &lo_b[i]).to_f64();
            let above = Float::with_val(prec, &hi_b[i] - &p).to_f64();
            if below < -margin || above < -margin {
                inside = false;
                break;
            }
            if below <= margin || above <= margin {
                return None;
            }
        }
        if !inside {
            // A root in range whose exact point is clearly clipped away. The certified path
            // rejects it too, but the uncertified one (roots it cannot bracket) keeps a root
            // whose *error box* meets the clip box, and that box can be large (an f64 world
            // quadric at 10¹⁹: `quadric_uncertified_root_outside_the_clip_box_is_no_claim`): no
            // claim, neither a miss nor a later root.
            return None;
        }
        return Some(Claim::Hit(hit));
    }
    Some(Claim::Miss)
}
