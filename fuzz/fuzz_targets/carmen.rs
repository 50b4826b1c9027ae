//! The CARMEN `FLASER` reader on arbitrary text: no panic; every accepted scan validates.
#![no_main]

use libfuzzer_sys::fuzz_target;
use subt_logs::carmen::{parse_carmen, CarmenOptions};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(log) = parse_carmen(text, &CarmenOptions::default()) {
        for s in &log.log.scans {
            s.scan.validate().expect("an accepted scan is interpretable");
        }
    }
});
