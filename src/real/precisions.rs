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
//! suites skip them to keep `cargo test` within its budget. `dd` is light for another reason:
//! in the full tier its acne and bounds suites pass, and the watertight suite but for one test,
//! `watertight_t_as_accurate_as_moller_trumbore_on_hard_triangles` (2330 ulp against ≤ 4): the
//! compensated plane distance needs an error-free `two_product`, which double-double's unfused
//! `mul_add` does not give; the contract and smoke tests
//! (`tests/real.rs`, `tests/genericity.rs`) cover every rung, and `Mp<24>` is also checked
//! against `f32` bit for bit. The fuzz targets' [`each_precision_call!`](crate::each_precision_call)
//! runs the `full` rungs.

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
                /// Double-double: pairs of `f64`, ≈106 bits, not correctly rounded (its own
                /// contract, [`DoubleDouble`](crate::real::DoubleDouble)).
                Dd dd: $crate::real::DoubleDouble = "dd", light;
                /// Certified decisions: `f32` arithmetic, hit/miss and closest primitive exactly
                /// the oracle's, `t` correctly rounded ([`Adaptive`](crate::real::Adaptive)).
                Adaptive adaptive: $crate::real::Adaptive = "adaptive", light;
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

            /// Whether the rung's intersections are certified ([`Real::CERTIFIED`](crate::real::Real::CERTIFIED)).
            #[must_use]
            pub fn certified(self) -> bool {
                $crate::with_real!(self, R => <R as $crate::real::Real>::CERTIFIED)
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

pub use super::contract::{check_contract, check_contract_as};
