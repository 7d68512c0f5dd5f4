//! Fuzz target `disc`: every disc formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_disc` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_disc, DiscCase};

fuzz_target!(|case: DiscCase| check_disc(&case));
