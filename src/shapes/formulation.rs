//! The formulations of every primitive, declared once: the [`formulations!`] list makes
//! [`Formulation`], its `ALL` and names, and [`ShapeKind`] with its `ALL` (so the kinds are not a
//! second hand-kept list); [`method_enum!`] declares each primitive's method enum in its file.

use std::fmt;
use std::str::FromStr;

use super::{BoxMethod, DiscMethod, PlaneMethod, QuadricMethod, SphereMethod, TriangleMethod};

/// Declares a formulation enum of one primitive (in that primitive's file): the enum with the
/// usual derives plus clap's `ValueEnum`, whose names (kebab case, or `#[value(name = "…")]`)
/// are the only spelling of each method, and `ALL`, every variant in declaration order.
macro_rules! method_enum {
    (
        $(#[$meta:meta])*
        pub enum $E:ident { $( $(#[$vmeta:meta])* $V:ident, )+ }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, clap::ValueEnum)]
        pub enum $E { $( $(#[$vmeta])* $V, )+ }

        impl $E {
            /// Every variant, in declaration order.
            pub const ALL: [$E; [$(stringify!($V)),+].len()] = [$($E::$V),+];

            /// The method's name without the primitive (`watertight`), as clap parses it.
            #[must_use]
            pub fn method_name(self) -> String {
                clap::ValueEnum::to_possible_value(&self)
                    .map(|v| v.get_name().to_owned())
                    .unwrap_or_default()
            }
        }
    };
}
pub(crate) use method_enum;

/// The formulations of every primitive: one line per primitive,
/// `Variant(MethodEnum) = "name" / "kind doc"`. From it come [`Formulation`],
/// [`Formulation::ALL`] (each method enum's `ALL` in turn), the names `primitive/method` used by
/// tables, parsing and error messages, and [`ShapeKind`] with [`ShapeKind::ALL`] (adding a
/// primitive is one line here).
macro_rules! formulations {
    (
        $( $(#[$meta:meta])* $K:ident($M:ident) = $kind:literal / $kdoc:literal, )+
    ) => {
        /// The kinds of primitive.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum ShapeKind {
            $( #[doc = $kdoc] $K, )+
        }

        impl ShapeKind {
            /// Every kind, in declaration (table) order.
            pub const ALL: [ShapeKind; [$(stringify!($K)),+].len()] = [$(ShapeKind::$K),+];
        }

        /// One intersection formulation of one primitive: the unit the harness measures.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Formulation {
            $( $(#[$meta])* $K($M), )+
        }

        impl Formulation {
            /// How many formulations there are.
            const COUNT: usize = 0 $( + $M::ALL.len() )+;

            /// Every formulation, in table order (primitive by primitive, each in the order of
            /// its method enum).
            pub const ALL: [Formulation; Self::COUNT] = {
                // A placeholder fill, overwritten entry by entry below (a const array needs an
                // initial value; `COUNT` guarantees every slot is written).
                let mut all = [Formulation::Sphere(SphereMethod::Algebraic); Self::COUNT];
                let mut i = 0;
                $(
                    let mut j = 0;
                    while j < $M::ALL.len() {
                        all[i] = Formulation::$K($M::ALL[j]);
                        i += 1;
                        j += 1;
                    }
                )+
                all
            };

            /// The kind of primitive this formulation intersects.
            #[must_use]
            pub fn kind(self) -> ShapeKind {
                match self {
                    $( Formulation::$K(_) => ShapeKind::$K, )+
                }
            }

            /// The primitive's part of the name (`triangle`).
            fn kind_name(self) -> &'static str {
                match self {
                    $( Formulation::$K(_) => $kind, )+
                }
            }

            /// The method's part of the name (`watertight`), from its clap `ValueEnum`.
            fn method_name(self) -> String {
                match self {
                    $( Formulation::$K(m) => m.method_name(), )+
                }
            }
        }
    };
}

formulations! {
    /// A sphere formulation.
    Sphere(SphereMethod) = "sphere" / "Sphere.",
    /// A plane formulation.
    Plane(PlaneMethod) = "plane" / "Plane.",
    /// A disc formulation: plane, then distance to the centre.
    Disc(DiscMethod) = "disc" / "Disc.",
    /// A triangle formulation.
    Triangle(TriangleMethod) = "triangle" / "Triangle.",
    /// A formulation of the quadric clipped to its box.
    Quadric(QuadricMethod) = "quadric" / "Clipped quadric.",
    /// A box formulation.
    Box(BoxMethod) = "box" / "Axis-aligned box.",
}

impl Formulation {
    /// The name used in tables and on the command line, e.g. `triangle/watertight`.
    #[must_use]
    pub fn name(self) -> &'static str {
        // Built once from the kind names and the method enums' clap names, so that a name is
        // spelled in one place; indexed by the position in `ALL`.
        static NAMES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
        let names = NAMES.get_or_init(|| {
            Formulation::ALL
                .iter()
                .map(|f| format!("{}/{}", f.kind_name(), f.method_name()))
                .collect()
        });
        let i = Formulation::ALL
            .iter()
            .position(|f| *f == self)
            .expect("ALL holds every formulation");
        &names[i]
    }

    /// The names of every formulation of primitive `kind` without the primitive
    /// (`hesse, point-normal`), for help and error texts.
    #[must_use]
    pub fn method_names(kind: ShapeKind) -> Vec<String> {
        Formulation::ALL
            .iter()
            .filter(|f| f.kind() == kind)
            .map(|f| f.method_name())
            .collect()
    }
}

impl fmt::Display for Formulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Formulation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Formulation::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Formulation::ALL.iter().map(|f| f.name()).collect();
                format!(
                    "unknown formulation `{s}`; expected one of: {}",
                    names.join(", ")
                )
            })
    }
}
