//! The test kit: the one place where test inputs are made and test verdicts are judged.
//!
//! `raycheck probe`, the integration tests in `tests/`, the fuzz targets in `fuzz/` and the
//! benches all draw their meshes, queries and precision lists from here, so a case means the same
//! thing everywhere. The half that only checking code needs (proptest strategies, the fuzz
//! judges) is behind the cargo feature `testkit`, which the crate's own dev-dependency on itself
//! turns on for tests, examples and benches; the library and the `raycheck` binary build without it.
//!
//! - [`mesh`]: closed test meshes with a known inside (jittered spheres, the cube, random
//!   tetrahedra and convex polyhedra) and exact insideness tests.
//! - [`aims`]: rays from inside a mesh aimed exactly at its vertices and edges, or grazing it.
//! - `strategies` (feature `testkit`): the proptest strategies and the seeded runner of the
//!   property suites.
//! - [`queries`]: the one seeded query generator (random primitives at a magnitude, hard
//!   triangle cases); [`survey`]: the one ULP-survey engine over formulations × precisions.
//! - `fuzz` (feature `testkit`): the fuzz targets' decoders and exact judges, split by concern.

pub mod aims;
#[cfg(feature = "testkit")]
pub mod fuzz;
pub mod mesh;
pub mod queries;
#[cfg(feature = "testkit")]
pub mod strategies;
pub mod survey;
