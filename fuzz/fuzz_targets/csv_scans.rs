//! The CSV scan reader (subt CSV scans, v1) on arbitrary text: no panic; every accepted
//! scan validates and has a finite stamp.
#![no_main]

use libfuzzer_sys::fuzz_target;
use subt_logs::csv_scans::parse_csv_scans;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(log) = parse_csv_scans(text) {
        for s in &log.scans {
            s.scan.validate().expect("an accepted scan is interpretable");
            assert!(s.time_s.is_none_or(f64::is_finite));
        }
    }
});
