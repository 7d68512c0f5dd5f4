//! The fuzz crate's library: the `arbitrary` glue of the case types, and the scene target's
//! empty folder.
//!
//! The checks and the case types are the main crate's [`raycheck::testkit::fuzz`], which
//! `tests/fuzz_regressions.rs` uses too (so it does not depend on `arbitrary`). Here every case
//! type gets an [`arbitrary::Arbitrary`] impl, through the wrapper [`Case`] (the orphan rule
//! forbids implementing a foreign trait for a foreign type), that hands the whole input to the
//! case's own `decode`: the fuzz targets take typed cases (and `cargo fuzz fmt` prints them),
//! while a corpus file means the same case under libFuzzer and under `cargo test`.

use arbitrary::{Arbitrary, Result, Unstructured};

use raycheck::testkit::fuzz::{
    BoxCase, DiscCase, PlaneCase, QuadricCase, SphereCase, TriangleCase,
};

/// A case of the main crate's fuzz kit, decoded from the whole fuzz input.
#[derive(Clone, Debug, PartialEq)]
pub struct Case<T>(pub T);

/// `Arbitrary` for a case type: the rest of the input, through the type's `decode`.
macro_rules! arbitrary_by_decode {
    ($($t:ty),* $(,)?) => {$(
        impl<'a> Arbitrary<'a> for Case<$t> {
            fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
                let n = u.len();
                Ok(Case(<$t>::decode(u.bytes(n)?)))
            }
        }
    )*};
}

arbitrary_by_decode!(
    SphereCase,
    PlaneCase,
    DiscCase,
    TriangleCase,
    QuadricCase,
    BoxCase
);

/// An empty folder, private to this process, that the `scene` target passes as the scene file's
/// folder: a second guard (after `raycheck::testkit::fuzz::may_name_mesh`) against reading any
/// file.
#[must_use]
pub fn empty_scene_dir() -> &'static std::path::Path {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("raycheck-fuzz-scene-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("create the empty scene folder");
        d
    })
}
