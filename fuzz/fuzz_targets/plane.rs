//! Fuzz target `plane`: every plane formulation in f64, f32 and Mp<64> on an arbitrary case
//! (see `common::check_plane` and `common::check_hit` for the checks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::{check_plane, PlaneCase};

fuzz_target!(|case: PlaneCase| check_plane(&case));
