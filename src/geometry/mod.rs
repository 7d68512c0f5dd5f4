//! Vectors and rays over any [`Real`], with glam conversions at the edges; specular directions
//! ([`optics`]).

pub mod optics;

use std::fmt;
use std::ops::{Add, Index, Mul, Neg, Sub};

use rug::Rational;

use crate::real::{difference_of_products, Real};

pub use optics::{reflect, refract, Refraction};

/// A 3-vector of `R`.
#[derive(Clone, PartialEq, Default)]
pub struct Vec3<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
}

impl<R: fmt::Debug> fmt::Debug for Vec3<R> {
    #[inline]
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({:?}, {:?}, {:?})", self.x, self.y, self.z)
    }
}

// Why the inline attributes: these are generic, so without them each instance is compiled once,
// out of line, and never inlined across codegen units; for double-double, where one `+` or `×`
// is about 30 instructions, each call then moves its operands through memory. `inline(always)`
// on the small componentwise ones (measured faster for `dd`); a hint only on `dot` and the
// cross products, which forced inline made the triangle tests slower (register spills in the
// one large intersector body).
impl<R: Real> Vec3<R> {
    /// `(x, y, z)`.
    #[must_use]
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> Self {
        Vec3 { x, y, z }
    }
    /// Each `f64` component rounded to nearest in `R`.
    #[must_use]
    #[inline]
    pub fn from_f64(v: [f64; 3]) -> Self {
        Vec3::new(R::lit(v[0]), R::lit(v[1]), R::lit(v[2]))
    }
    /// The zero vector.
    #[must_use]
    #[inline]
    pub fn zero() -> Self {
        Vec3::new(R::zero(), R::zero(), R::zero())
    }
    /// From a glam `DVec3`, rounding each component to `R`.
    #[must_use]
    #[inline]
    pub fn from_dvec3(v: glam::DVec3) -> Self {
        Self::from_f64(v.to_array())
    }
    /// From a glam `Vec3` (exact for every `R` with at least 24 bits).
    #[must_use]
    #[inline]
    pub fn from_glam(v: glam::Vec3) -> Self {
        Self::from_f64(v.as_dvec3().to_array())
    }
    /// To a glam `DVec3` (rounded to nearest for types wider than `f64`).
    #[must_use]
    #[inline]
    pub fn to_dvec3(&self) -> glam::DVec3 {
        glam::DVec3::new(self.x.to_f64(), self.y.to_f64(), self.z.to_f64())
    }
    /// To a glam `Vec3` (rounded to nearest).
    #[must_use]
    #[inline]
    pub fn to_glam(&self) -> glam::Vec3 {
        glam::Vec3::new(self.x.to_f32(), self.y.to_f32(), self.z.to_f32())
    }
    /// `[x, y, z]` as `f64`.
    #[must_use]
    #[inline]
    pub fn to_f64(&self) -> [f64; 3] {
        [self.x.to_f64(), self.y.to_f64(), self.z.to_f64()]
    }
    /// Exact rational components, `None` if any is NaN or infinite.
    #[must_use]
    #[inline]
    pub fn to_rational(&self) -> Option<[Rational; 3]> {
        Some([
            self.x.to_rational()?,
            self.y.to_rational()?,
            self.z.to_rational()?,
        ])
    }
    /// Converts to another `Real` type, through the exact rational (correctly rounded).
    /// Non-finite components go through `f64`.
    #[must_use]
    #[inline]
    pub fn cast<S: Real>(&self) -> Vec3<S> {
        let c = |v: &R| match v.to_rational() {
            Some(q) => S::from_rational(&q),
            None => S::lit(v.to_f64()),
        };
        Vec3::new(c(&self.x), c(&self.y), c(&self.z))
    }
    /// Component `i` (0, 1, 2).
    ///
    /// # Panics
    /// When `i > 2`.
    #[must_use]
    #[inline(always)]
    pub fn get(&self, i: usize) -> &R {
        match i {
            0 => &self.x,
            1 => &self.y,
            2 => &self.z,
            _ => panic!("Vec3 index {i} out of range"),
        }
    }
    /// The vector with its components taken in the order `(i, j, k)`.
    #[must_use]
    #[inline]
    pub fn permute(&self, i: usize, j: usize, k: usize) -> Self {
        Vec3::new(
            self.get(i).clone(),
            self.get(j).clone(),
            self.get(k).clone(),
        )
    }
    /// The dot product, [`Real::dot3`]: the plain left-to-right sum `(x·x' + y·y') + z·z'`, or a
    /// type's fused kernel of the same bound (double-double's).
    #[must_use]
    #[inline]
    pub fn dot(&self, o: &Self) -> R {
        R::dot3(&self.x, &o.x, &self.y, &o.y, &self.z, &o.z)
    }
    /// The cross product, each component a [`difference_of_products`] (FMA-accurate, so a
    /// nearly-parallel pair does not lose its sign to cancellation).
    #[must_use]
    #[inline]
    pub fn cross(&self, o: &Self) -> Self {
        Vec3::new(
            difference_of_products(&self.y, &o.z, &self.z, &o.y),
            difference_of_products(&self.z, &o.x, &self.x, &o.z),
            difference_of_products(&self.x, &o.y, &self.y, &o.x),
        )
    }
    /// The cross product evaluated naively, `y·z' − z·y'` with three roundings per component (as
    /// the lecture's formulas and most textbook code do): [`Real::mul_sub_mul`], the plain
    /// expression, or a type's fused kernel of the same bound (double-double's).
    #[must_use]
    #[inline]
    pub fn cross_naive(&self, o: &Self) -> Self {
        Vec3::new(
            R::mul_sub_mul(&self.y, &o.z, &self.z, &o.y),
            R::mul_sub_mul(&self.z, &o.x, &self.x, &o.z),
            R::mul_sub_mul(&self.x, &o.y, &self.y, &o.x),
        )
    }
    /// `|v|²`.
    #[must_use]
    #[inline]
    pub fn length_squared(&self) -> R {
        self.dot(self)
    }
    /// `|v|`.
    #[must_use]
    #[inline]
    pub fn length(&self) -> R {
        self.length_squared().sqrt()
    }
    /// `v / |v|` (NaN components for the zero vector).
    #[must_use]
    #[inline]
    pub fn normalize(&self) -> Self {
        let l = self.length();
        self.div_scalar(&l)
    }
    /// [`Vec3::normalize`] of a vector the caller no longer needs: the same length and the
    /// same three quotients, divided in place (for MPFR no new components).
    #[must_use]
    #[inline]
    pub fn into_normalized(self) -> Self {
        let l = self.length();
        Vec3::new(self.x / &l, self.y / &l, self.z / &l)
    }
    /// Each component divided by `s`.
    #[must_use]
    #[inline(always)]
    pub fn div_scalar(&self, s: &R) -> Self {
        Vec3::new(
            R::div_of(&self.x, s),
            R::div_of(&self.y, s),
            R::div_of(&self.z, s),
        )
    }
    /// Componentwise absolute value.
    #[must_use]
    #[inline(always)]
    pub fn abs(&self) -> Self {
        Vec3::new(self.x.abs(), self.y.abs(), self.z.abs())
    }
    /// Componentwise minimum.
    #[must_use]
    #[inline]
    pub fn min(&self, o: &Self) -> Self {
        Vec3::new(
            self.x.clone().min_of(o.x.clone()),
            self.y.clone().min_of(o.y.clone()),
            self.z.clone().min_of(o.z.clone()),
        )
    }
    /// Componentwise maximum.
    #[must_use]
    #[inline]
    pub fn max(&self, o: &Self) -> Self {
        Vec3::new(
            self.x.clone().max_of(o.x.clone()),
            self.y.clone().max_of(o.y.clone()),
            self.z.clone().max_of(o.z.clone()),
        )
    }
    /// The largest component.
    #[must_use]
    #[inline(always)]
    pub fn max_component(&self) -> R {
        self.x.clone().max_of(self.y.clone()).max_of(self.z.clone())
    }
    /// Index of the component of largest absolute value (the first on ties).
    #[must_use]
    #[inline(always)]
    pub fn max_abs_axis(&self) -> usize {
        // Compared by `Real::abs_ge`: for MPFR no absolute values are made.
        if self.x.abs_ge(&self.y) && self.x.abs_ge(&self.z) {
            0
        } else if self.y.abs_ge(&self.z) {
            1
        } else {
            2
        }
    }
    /// True when every component is finite.
    #[must_use]
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// True when every component is exactly zero.
    #[must_use]
    #[inline(always)]
    pub fn is_zero(&self) -> bool {
        self.x.is_zero() && self.y.is_zero() && self.z.is_zero()
    }
    /// `self · s` componentwise.
    #[must_use]
    #[inline(always)]
    pub fn scale(&self, s: &R) -> Self {
        Vec3::new(
            R::mul_of(&self.x, s),
            R::mul_of(&self.y, s),
            R::mul_of(&self.z, s),
        )
    }
    /// `self + d·t`, each component one multiply and one add (two roundings).
    #[must_use]
    #[inline(always)]
    pub fn add_scaled(&self, d: &Self, t: &R) -> Self {
        Vec3::new(
            R::mul_of(&d.x, t).add_to(&self.x),
            R::mul_of(&d.y, t).add_to(&self.y),
            R::mul_of(&d.z, t).add_to(&self.z),
        )
    }
    /// Applies `f` to each component.
    #[must_use]
    #[inline]
    pub fn map<S>(&self, f: impl Fn(&R) -> S) -> Vec3<S> {
        Vec3 {
            x: f(&self.x),
            y: f(&self.y),
            z: f(&self.z),
        }
    }
}

impl<R: Real> Index<usize> for Vec3<R> {
    type Output = R;
    #[inline(always)]
    fn index(&self, i: usize) -> &R {
        self.get(i)
    }
}

impl<R: Real> Add for &Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn add(self, o: Self) -> Vec3<R> {
        Vec3::new(
            R::add_of(&self.x, &o.x),
            R::add_of(&self.y, &o.y),
            R::add_of(&self.z, &o.z),
        )
    }
}
impl<R: Real> Sub for &Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn sub(self, o: Self) -> Vec3<R> {
        Vec3::new(
            R::sub_of(&self.x, &o.x),
            R::sub_of(&self.y, &o.y),
            R::sub_of(&self.z, &o.z),
        )
    }
}
impl<R: Real> Add for Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn add(self, o: Self) -> Vec3<R> {
        // Into self's components (for MPFR no new values).
        Vec3::new(self.x + &o.x, self.y + &o.y, self.z + &o.z)
    }
}
impl<R: Real> Sub for Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn sub(self, o: Self) -> Vec3<R> {
        // Into self's components (for MPFR no new values).
        Vec3::new(self.x - &o.x, self.y - &o.y, self.z - &o.z)
    }
}
impl<R: Real> Mul<&R> for &Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn mul(self, s: &R) -> Vec3<R> {
        self.scale(s)
    }
}
impl<R: Real> Neg for Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn neg(self) -> Vec3<R> {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}
impl<R: Real> Neg for &Vec3<R> {
    type Output = Vec3<R>;
    #[inline(always)]
    fn neg(self) -> Vec3<R> {
        Vec3::new(-self.x.clone(), -self.y.clone(), -self.z.clone())
    }
}

/// A ray `o + t·d`. The direction need not be normalised; every intersector returns `t` in units
/// of `d`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ray<R> {
    /// Origin.
    pub o: Vec3<R>,
    /// Direction (any length; zero or non-finite directions give no hit, never a panic).
    pub d: Vec3<R>,
}

impl<R: Real> Ray<R> {
    /// The ray from `o` along `d`.
    #[must_use]
    #[inline(always)]
    pub fn new(o: Vec3<R>, d: Vec3<R>) -> Self {
        Ray { o, d }
    }
    /// From `f64` arrays, each component rounded to `R`.
    #[must_use]
    #[inline]
    pub fn from_f64(o: [f64; 3], d: [f64; 3]) -> Self {
        Ray::new(Vec3::from_f64(o), Vec3::from_f64(d))
    }
    /// The point `o + t·d`, rounded componentwise.
    #[must_use]
    #[inline(always)]
    pub fn at(&self, t: &R) -> Vec3<R> {
        self.o.add_scaled(&self.d, t)
    }
    /// True when origin and direction are finite and the direction is not zero: the rays every
    /// intersector promises a meaningful answer for.
    #[must_use]
    #[inline]
    pub fn is_valid(&self) -> bool {
        self.o.is_finite() && self.d.is_finite() && !self.d.is_zero()
    }
    /// Converts to another `Real` type (correctly rounded).
    #[must_use]
    #[inline]
    pub fn cast<S: Real>(&self) -> Ray<S> {
        Ray::new(self.o.cast(), self.d.cast())
    }
}
