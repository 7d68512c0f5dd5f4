//! Fuzz target `plane`: every plane formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_plane` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_plane, PlaneCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<PlaneCase>| check_plane(&case.0));
