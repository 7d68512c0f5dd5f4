//! Fuzz target `scene`: arbitrary UTF-8 into `parse_scene` (see `raycheck::testkit::fuzz::check_scene`; inputs that
//! are not UTF-8 are skipped, as `check_bytes` does for corpus files). Inputs that could
//! name a mesh are skipped and the scene's folder is an empty temporary one, so no input can make
//! the parser read a file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use raycheck::testkit::fuzz::check_scene;
use raycheck_fuzz::empty_scene_dir;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        check_scene(text, empty_scene_dir());
    }
});
