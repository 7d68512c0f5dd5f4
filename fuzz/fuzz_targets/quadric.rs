//! Fuzz target `quadric`: every clipped-quadric formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_quadric` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_quadric, QuadricCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<QuadricCase>| check_quadric(&case.0));
