//! Fuzz target `box`: every box formulation, in each precision of the fuzz kit's loop, on an
//! arbitrary case (see `raycheck::testkit::fuzz::check_box` and `check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::{check_box, BoxCase};
use raycheck_fuzz::Case;

fuzz_target!(|case: Case<BoxCase>| check_box(&case.0));
