//! The OCP instance reader (`subt_core::instances::{parse, parse_planes}`) on arbitrary
//! text: no panic; accepted parameters are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use subt_core::instances::{parse, parse_planes};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(list) = parse(text) {
        for i in &list {
            assert!(i.params.first_non_finite().is_none(), "{}: {:?}", i.id, i.params);
        }
    }
    let _ = parse_planes(text);
});
