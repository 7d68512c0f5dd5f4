//! Fuzz target `obj`: arbitrary bytes, as (lossy) UTF-8 text, into `parse_obj` (see
//! `common::check_obj`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck_fuzz::common::check_obj;

fuzz_target!(|data: &[u8]| check_obj(&String::from_utf8_lossy(data)));
