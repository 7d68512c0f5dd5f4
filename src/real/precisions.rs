//! The precision ladder, declared once: [`precision_list!`](crate::precision_list).
//!
//! Everything that enumerates precisions is generated from that one list: the [`Precision`]
//! enum (its variants, names, parser, [`Precision::ALL`], [`Precision::CHOICES`] for help and
//! error texts), [`with_real!`](crate::with_real) (run-time precision → compile-time type), the
//! compile-time check of the [`Real::Wide`] rule for every rung, the per-precision test
//! instantiation ([`per_precision_tests!`](crate::per_precision_tests), behind the test suites'
//! `per_precision!`) and the fuzz targets' loop
//! ([`each_precision_call!`](crate::each_precision_call)).
//!
//! ## Adding a rung
//! One line in [`precision_list!`](crate::precision_list):
//! - another MPFR width: `mp128 = 128, light;` under `mp` ([`Mp<BITS>`](super::Mp) implements
//!   [`Real`] for every width);
//! - a new type (`dd`, `adaptive`): `Dd dd: $crate::real::DoubleDouble = "dd", light;` under
//!   `scalars`, once the type implements [`Real`].
//!
//! ## Tiers
//! Each rung is `full` or `light`. A test instantiated with `per_precision!(a, b)` (the heavy
//! property suites) runs in the `full` rungs; one listed after `light:`
//! (`per_precision!(a; light: b)`) runs in every rung. The `full` rungs are `f32`, `f64`,
//! `mp53` and `mp256`: the two hardware types, one MPFR width equal to a hardware one and one
//! far wider. The `light` ones (`mp24`, `mp64`, `mp113`, `mp1024`) cost as much per operation as
//! `mp53` or more (`mp256` already makes the acne suite 3.6× slower than `mp53`), so the heavy
//! suites skip them to keep `cargo test` within its budget; the contract and smoke tests
//! (`tests/real.rs`, `tests/genericity.rs`) cover every rung, and `Mp<24>` is also checked
//! against `f32` bit for bit. The fuzz targets' [`each_precision_call!`](crate::each_precision_call)
//! runs the `full` rungs.

use rug::Rational;

use super::Real;

/// The one list of precisions: calls `$($cb)*! { args { ... } scalars { ... } mp { ... } }`.
///
/// Each `scalars` line is `Variant module_ident: Type = "name", tier;` and each `mp` line is
/// `module_ident = BITS, tier;` (`tier` is `full` or `light`, see the [module docs](crate::real::precisions)).
/// Not for direct use: [`with_real!`](crate::with_real), [`per_precision_tests!`](crate::per_precision_tests)
/// and [`each_precision_call!`](crate::each_precision_call) are the entry points.
#[doc(hidden)]
#[macro_export]
macro_rules! precision_list {
    ([$($cb:tt)*] $($args:tt)*) => {
        $($cb)*! {
            args { $($args)* }
            scalars {
                /// IEEE 754 single (24-bit significand), in hardware.
                F32 f32: f32 = "f32", full;
                /// IEEE 754 double (53-bit significand), in hardware.
                F64 f64: f64 = "f64", full;
            }
            mp {
                mp24 = 24, light;
                mp53 = 53, full;
                mp64 = 64, light;
                mp113 = 113, light;
                mp128 = 128, light;
                mp256 = 256, full;
                mp1024 = 1024, light;
            }
        }
    };
}

/// The items generated from the list: the `Precision` enum and its tables.
#[doc(hidden)]
#[macro_export]
macro_rules! __precision_items {
    (
        args {}
        scalars { $( $(#[$doc:meta])* $V:ident $m:ident : $T:ty = $name:literal, $tier:ident; )+ }
        mp { $first_mod:ident = $first:literal, $first_tier:ident;
             $( $mod:ident = $w:literal, $mtier:ident; )* }
    ) => {
        /// A precision the harness can run in: the value form of a [`Real`] type, for the command
        /// line and for tables. Generated from [`precision_list!`](crate::precision_list); MPFR
        /// widths are limited to [`Precision::MP_WIDTHS`], so every value maps to a compiled
        /// instantiation (see [`with_real!`](crate::with_real)).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Precision {
            $( $(#[$doc])* $V, )+
            /// MPFR with this many bits (one of [`Precision::MP_WIDTHS`]).
            Mp(u32),
        }

        impl Precision {
            /// Every precision of the list, in its order.
            pub const ALL: &'static [Precision] = &[
                $( Precision::$V, )+
                Precision::Mp($first), $( Precision::Mp($w), )*
            ];

            /// The MPFR widths offered by the harness and by `--precision mp:BITS`.
            pub const MP_WIDTHS: &'static [u32] = &[$first $(, $w)*];

            /// The accepted values, for help and error texts:
            /// `f32, f64 or mp:BITS (BITS one of 24, 53, …)`.
            pub const CHOICES: &'static str = $crate::__join_names!(
                [$($name),+] concat!(
                    "mp:BITS (BITS one of ",
                    stringify!($first) $(, ", ", stringify!($w))*,
                    ")"
                )
            );

            /// The name of a non-MPFR precision, or `None` for [`Precision::Mp`].
            fn scalar_name(self) -> Option<&'static str> {
                match self {
                    $( Precision::$V => Some($name), )+
                    Precision::Mp(_) => None,
                }
            }

            /// The non-MPFR precision called `s`.
            fn scalar_named(s: &str) -> Option<Precision> {
                match s {
                    $( $name => Some(Precision::$V), )+
                    _ => None,
                }
            }

            /// Significand bits.
            #[must_use]
            pub fn bits(self) -> u32 {
                $crate::with_real!(self, R => <R as $crate::real::Real>::MANTISSA_BITS)
            }
        }

        // The Wide rule, checked at compile time for every rung, for its `Wide` and for the
        // `Wide` of its `Wide` (the depth the watertight fallback reaches: its certification
        // in `Wide` may itself fall back).
        $( const _: () = $crate::real::precisions::check_wide_chain::<$T>(); )+
        $( const _: () = $crate::real::precisions::check_wide_chain::<$crate::real::Mp<$w>>(); )*
        const _: () = $crate::real::precisions::check_wide_chain::<$crate::real::Mp<$first>>();
    };
}

/// `concat!` of the names `a, b or c` (no comma before "or", as the help texts always read).
#[doc(hidden)]
#[macro_export]
macro_rules! __join_names {
    ([$first:literal $(, $rest:literal)*] $last:expr) => {
        concat!($first $(, ", ", $rest)*, " or ", $last)
    };
}

/// Runs `$body` with the type alias `$R` bound to the [`Real`] type of the [`Precision`] `$p`:
/// the one place where a run-time precision becomes a compile-time type.
///
/// ```
/// use raycheck::{real::Precision, with_real, Real};
/// let p = Precision::parse("mp:113").unwrap();
/// let bits = with_real!(p, R => R::MANTISSA_BITS);
/// assert_eq!(bits, 113);
/// ```
#[macro_export]
macro_rules! with_real {
    ($p:expr, $R:ident => $body:expr) => {
        $crate::precision_list!([$crate::__with_real_arms] ($p) $R ($body))
    };
}

/// The `match` behind [`with_real!`](crate::with_real).
#[doc(hidden)]
#[macro_export]
macro_rules! __with_real_arms {
    (
        args { ($p:expr) $R:ident ($body:expr) }
        scalars { $( $(#[$doc:meta])* $V:ident $m:ident : $T:ty = $name:literal, $tier:ident; )+ }
        mp { $( $mod:ident = $w:literal, $mtier:ident; )+ }
    ) => {
        match $p {
            $( $crate::real::Precision::$V => {
                type $R = $T;
                $body
            } )+
            $( $crate::real::Precision::Mp($w) => {
                type $R = $crate::real::Mp<$w>;
                $body
            } )+
            $crate::real::Precision::Mp(other) => {
                unreachable!("Precision::Mp({other}) is not a listed width")
            }
        }
    };
}

/// Instantiates generic test functions `fn t<R: Real>()`: one module per precision (named as
/// the precision: `f32`, `mp53`), one `#[test]` per function. Tests before `light:` run in the
/// `full` rungs, tests after it in every rung (see [the tiers](crate::real::precisions)).
///
/// ```ignore
/// raycheck::per_precision_tests!(expensive_sweep, other_sweep; light: constants);
/// ```
#[macro_export]
macro_rules! per_precision_tests {
    ($($test:ident),* $(,)? $(; light: $($light:ident),* $(,)?)?) => {
        $crate::precision_list!([$crate::__per_precision_tests] [$($test),*] [$($($light),*)?]);
    };
}

/// The modules behind [`per_precision_tests!`](crate::per_precision_tests).
#[doc(hidden)]
#[macro_export]
macro_rules! __per_precision_tests {
    (
        args { $full:tt $light:tt }
        scalars { $( $(#[$doc:meta])* $V:ident $m:ident : $T:ty = $name:literal, $tier:ident; )+ }
        mp { $( $mod:ident = $w:literal, $mtier:ident; )+ }
    ) => {
        $( mod $m {
            $crate::__tests_for!($T; $light);
            $crate::__tests_for!($tier $T; $full);
        } )+
        $( mod $mod {
            $crate::__tests_for!($crate::real::Mp<$w>; $light);
            $crate::__tests_for!($mtier $crate::real::Mp<$w>; $full);
        } )+
    };
}

/// One `#[test]` per name, calling `super::name::<T>()`; with a tier first, only in `full` rungs.
#[doc(hidden)]
#[macro_export]
macro_rules! __tests_for {
    (full $T:ty; $tests:tt) => {
        $crate::__tests_for!($T; $tests);
    };
    (light $T:ty; $tests:tt) => {};
    ($T:ty; [$($test:ident),*]) => {
        $( #[test] fn $test() { super::$test::<$T>() } )*
    };
}

/// Calls `$f::<R>(args)` once for every `full` precision of the list (the fuzz targets' loop).
///
/// ```
/// fn show<R: raycheck::Real>(out: &mut Vec<&'static str>) { out.push(R::NAME); }
/// let mut names = Vec::new();
/// raycheck::each_precision_call!(show(&mut names));
/// assert_eq!(names[..2], ["f32", "f64"]);
/// ```
#[macro_export]
macro_rules! each_precision_call {
    ($f:ident $args:tt) => {
        $crate::precision_list!([$crate::__each_precision_call] $f $args)
    };
}

/// The calls behind [`each_precision_call!`](crate::each_precision_call).
#[doc(hidden)]
#[macro_export]
macro_rules! __each_precision_call {
    (
        args { $f:ident $args:tt }
        scalars { $( $(#[$doc:meta])* $V:ident $m:ident : $T:ty = $name:literal, $tier:ident; )+ }
        mp { $( $mod:ident = $w:literal, $mtier:ident; )+ }
    ) => {{
        $( $crate::__call_if_full!($tier $f::<$T> $args); )+
        $( $crate::__call_if_full!($mtier $f::<$crate::real::Mp<$w>> $args); )+
    }};
}

/// `$call;` in a `full` rung, nothing in a `light` one.
#[doc(hidden)]
#[macro_export]
macro_rules! __call_if_full {
    (full $($call:tt)*) => {
        $($call)*;
    };
    (light $($call:tt)*) => {};
}

crate::precision_list!([crate::__precision_items]);

/// The Wide rule: a type of `wide` significand bits holds every product of two values of `bits`
/// bits exactly (`wide ≥ 2·bits`).
#[must_use]
pub const fn wide_rule_holds(bits: u32, wide: u32) -> bool {
    wide >= 2 * bits
}

/// Compile-time check of the Wide rule for `R`, for `R::Wide` and for `R::Wide::Wide`.
///
/// # Panics
/// (At compile time, in a `const` item.) When one of the three breaks the rule.
pub const fn check_wide_chain<R: Real>() {
    let b0 = R::MANTISSA_BITS;
    let b1 = <R::Wide as Real>::MANTISSA_BITS;
    let b2 = <<R::Wide as Real>::Wide as Real>::MANTISSA_BITS;
    let b3 = <<<R::Wide as Real>::Wide as Real>::Wide as Real>::MANTISSA_BITS;
    assert!(
        wide_rule_holds(b0, b1) && wide_rule_holds(b1, b2) && wide_rule_holds(b2, b3),
        "Real::Wide must have at least twice the significand bits"
    );
}

impl Precision {
    /// Parses a name of the list (`f32`, `f64`) or `mp:BITS` (also `mpBITS`) with `BITS` one of
    /// [`Precision::MP_WIDTHS`].
    ///
    /// # Errors
    /// A message naming the accepted values ([`Precision::CHOICES`]).
    pub fn parse(s: &str) -> Result<Self, String> {
        if let Some(p) = Precision::scalar_named(s) {
            return Ok(p);
        }
        let bits = s
            .strip_prefix("mp:")
            .or_else(|| s.strip_prefix("mp"))
            .and_then(|b| b.parse::<u32>().ok());
        match bits {
            Some(b) if Precision::MP_WIDTHS.contains(&b) => Ok(Precision::Mp(b)),
            _ => Err(format!(
                "unknown precision `{s}`; expected {}",
                Precision::CHOICES
            )),
        }
    }

    /// The name of the corresponding [`Real::NAME`] (`f32`, `f64`, `mp256`).
    #[must_use]
    pub fn name(self) -> String {
        match (self.scalar_name(), self) {
            (Some(n), _) => n.into(),
            (None, Precision::Mp(b)) => format!("mp{b}"),
            (None, _) => unreachable!("every non-MPFR precision has a name"),
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Precision::parse(s)
    }
}

/// Checks the floating-point contract of [`Real`] for `R` (binary, `MANTISSA_BITS` bits,
/// round to nearest with ties to even, `epsilon`/`unit_roundoff`/`ulp` as documented, an exact
/// `Wide`) on values chosen so that a violation of each clause changes an answer.
///
/// # Errors
/// The first clause that fails, with the values involved.
pub fn check_contract<R: Real>() -> Result<(), String> {
    check_contract_as::<R>(R::MANTISSA_BITS)
}

/// [`check_contract`] against a claimed precision of `bits` bits instead of
/// `R::MANTISSA_BITS`: the tests call it with a wrong claim to show that the check fails then.
///
/// # Errors
/// The first clause that fails.
pub fn check_contract_as<R: Real>(bits: u32) -> Result<(), String> {
    let name = R::NAME;
    let fail = |what: &str| Err(format!("{name} (claimed {bits} bits): {what}"));
    // 2^k as an exact rational (k may be negative).
    let pow2 = |k: i64| {
        if k >= 0 {
            Rational::from(1) << (k as u32)
        } else {
            Rational::from(1) >> (k.unsigned_abs() as u32)
        }
    };
    let p = i64::from(bits);
    let q = |x: &R| x.to_rational().unwrap_or_default();
    let one = R::one();
    // Machine epsilon and unit roundoff: 2^(1−p) and 2^(−p).
    if q(&R::epsilon()) != pow2(1 - p) {
        return fail(&format!("epsilon is {}, not 2^(1−p)", R::epsilon()));
    }
    if q(&R::unit_roundoff()) != pow2(-p) {
        return fail("unit_roundoff is not 2^(−p)");
    }
    // The gap above 1 is epsilon: p bits of significand, binary.
    if q(&(one.next_up() - &one)) != pow2(1 - p) {
        return fail("next_up(1) − 1 is not 2^(1−p)");
    }
    // ulp in a few binades, both signs, and just below a power of two (where it halves).
    for k in [-40i64, -3, 0, 1, 7, 60] {
        let x = R::from_rational(&pow2(k));
        if q(&x.ulp()) != pow2(k + 1 - p) || q(&(-x.clone()).ulp()) != pow2(k + 1 - p) {
            return fail(&format!("ulp(±2^{k}) is not 2^({k}+1−p)"));
        }
        if q(&x.next_down().ulp()) != pow2(k - p) {
            return fail(&format!("ulp(next_down(2^{k})) is not 2^({k}−p)"));
        }
    }
    // Rounding to nearest, ties to even, in conversion: 1 + 2^−p is halfway between 1 and
    // 1 + 2^(1−p) and goes to the even 1; 1 + 3·2^−p is halfway between 1 + 2^(1−p) and
    // 1 + 2^(2−p) and goes to the even 1 + 2^(2−p); 1 + 2^−p + 2^(−2p) is above the tie.
    let tie_down = Rational::from(1) + pow2(-p);
    let tie_up = Rational::from(1) + pow2(-p) * 3u32;
    if q(&R::from_rational(&tie_down)) != 1 {
        return fail("from_rational(1 + 2^−p) is not 1 (ties to even)");
    }
    if q(&R::from_rational(&tie_up)) != Rational::from(1) + pow2(2 - p) {
        return fail("from_rational(1 + 3·2^−p) is not 1 + 2^(2−p) (ties to even)");
    }
    if q(&R::from_rational(&(tie_down.clone() + pow2(-2 * p)))) != Rational::from(1) + pow2(1 - p) {
        return fail("from_rational(1 + 2^−p + 2^−2p) is not 1 + 2^(1−p) (to nearest)");
    }
    // The same ties in arithmetic: 1 + u and (1 + ε) + u.
    let u = R::from_rational(&pow2(-p));
    let eps = R::from_rational(&pow2(1 - p));
    if one.clone() + &u != one {
        return fail("1 + u is not 1 (ties to even)");
    }
    if q(&(one.clone() + &eps + &u)) != Rational::from(1) + pow2(2 - p) {
        return fail("(1 + ε) + u is not 1 + 2ε (ties to even)");
    }
    // Division and square root correctly rounded: within half an ulp, checked exactly.
    let third = q(&(one.clone() / R::lit(3.0)));
    if (third.clone() - Rational::from((1, 3))).abs() * 2u32 > pow2(-1 - p) {
        return fail("1/3 is not correctly rounded");
    }
    let s = R::lit(2.0).sqrt();
    let (sq, half) = (q(&s), q(&s.ulp()) / 2u32);
    let (lo, hi) = (sq.clone() - &half, sq + &half);
    if !(lo.clone() * &lo <= 2 && hi.clone() * &hi >= 2) {
        return fail("sqrt(2) is not correctly rounded");
    }
    // mul_add rounds once: (1 + ε)(1 − ε) − 1 = −ε², exact.
    let fma = (one.clone() + &eps).mul_add(&(one.clone() - &eps), &-one.clone());
    if q(&fma) != -(pow2(1 - p) * pow2(1 - p)) {
        return fail("mul_add((1 + ε), (1 − ε), −1) is not −ε² (one rounding)");
    }
    // Wide: at least 2p bits, widening exact, a product of two values exact in it.
    let wide_bits = <R::Wide as Real>::MANTISSA_BITS;
    if !wide_rule_holds(bits, wide_bits) {
        return fail(&format!("Wide has {wide_bits} bits, fewer than 2p"));
    }
    let a = one.clone() + &eps;
    let wa = a.to_wide();
    if wa.to_rational() != a.to_rational() || R::from_wide(&wa) != a {
        return fail("widening is not exact");
    }
    if (wa.clone() * &wa).to_rational() != Some(q(&a) * q(&a)) {
        return fail("(1 + ε)² is not exact in Wide");
    }
    Ok(())
}
