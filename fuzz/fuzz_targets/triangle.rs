//! Fuzz target `triangle`: every triangle formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_triangle` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_triangle, TriangleCase};

fuzz_target!(|case: TriangleCase| check_triangle(&case));
