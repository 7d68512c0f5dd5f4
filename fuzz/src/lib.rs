//! The fuzz crate's library: the shared checks and the `arbitrary` glue.
//!
//! [`common`] is the file `fuzz_targets/common.rs`, which `tests/fuzz_regressions.rs` in the
//! main crate includes too (so it cannot depend on `arbitrary` itself). Here every case type gets
//! an [`arbitrary::Arbitrary`] impl that hands the whole input to the case's own `decode`: the
//! fuzz targets take typed cases (and `cargo fuzz fmt` prints them), while a corpus file means the
//! same case under libFuzzer and under `cargo test`.

#[path = "../fuzz_targets/common.rs"]
pub mod common;

use arbitrary::{Arbitrary, Result, Unstructured};

use common::{BoxCase, DiscCase, PlaneCase, QuadricCase, SphereCase, TriangleCase};

/// `Arbitrary` for a case type: the rest of the input, through the type's `decode`.
macro_rules! arbitrary_by_decode {
    ($($t:ty),* $(,)?) => {$(
        impl<'a> Arbitrary<'a> for $t {
            fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
                let n = u.len();
                Ok(<$t>::decode(u.bytes(n)?))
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
/// folder: a second guard (after `common::may_name_mesh`) against reading any file.
#[must_use]
pub fn empty_scene_dir() -> &'static std::path::Path {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("raycheck-fuzz-scene-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("create the empty scene folder");
        d
    })
}
