//! Fuzz target `box`: every box formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_box` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_box, BoxCase};

fuzz_target!(|case: BoxCase| check_box(&case));
