//! Fuzz target `obj`: arbitrary bytes, as (lossy) UTF-8 text, into `parse_obj` (see
//! `raycheck::testkit::fuzz::check_obj`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::check_obj;

fuzz_target!(|data: &[u8]| check_obj(&String::from_utf8_lossy(data)));
