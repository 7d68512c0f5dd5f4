//! Fuzz target `disc`: every disc formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_disc` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_disc, DiscCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<DiscCase>| check_disc(&case.0));
