//! Fuzz target `sphere`: every sphere formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_sphere` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_sphere, SphereCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<SphereCase>| check_sphere(&case.0));
