//! Fuzz target `sphere`: every sphere formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_sphere` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_sphere, SphereCase};

fuzz_target!(|case: SphereCase| check_sphere(&case));
