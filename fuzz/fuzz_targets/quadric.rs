//! Fuzz target `quadric`: every quadric formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_quadric` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_quadric, QuadricCase};

fuzz_target!(|case: QuadricCase| check_quadric(&case));
