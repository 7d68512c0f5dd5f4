//! Fuzz target `triangle`: every triangle formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_triangle` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_triangle, TriangleCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<TriangleCase>| check_triangle(&case.0));
