//! The test kit: the one place where test inputs are made and test verdicts are judged.
//!
//! `raycheck probe`, the integration tests in `tests/`, the fuzz targets in `fuzz/` and the
//! benches all draw their meshes, queries and precision lists from here, so a case means the same
//! thing everywhere. The half that only checking code needs (proptest strategies, the fuzz
//! judges) is behind the cargo feature `testkit`, which the crate's own dev-dependency on itself
//! turns on for tests, examples and benches; the library and the `raycheck` binary build without it.

pub mod queries;
pub mod survey;
