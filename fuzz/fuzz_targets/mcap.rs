//! The rosbag2 MCAP reader of `subt replay --mcap` (`subt_ros2::bag::read_scans`) on
//! arbitrary bytes (written to a scratch file: the reader takes a path): no panic; every
//! accepted scan has a finite stamp.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use subt_ros2::bag::{read_scans, ScanTopics};

fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| std::env::temp_dir().join(format!("subt-fuzz-mcap-{}.mcap", std::process::id())))
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    if std::fs::write(path, data).is_err() {
        return;
    }
    for topics in [
        ScanTopics::default(),
        ScanTopics {
            range_up: Some("/range_up".into()),
            ..ScanTopics::default()
        },
    ] {
        if let Ok(bag) = read_scans(path, &topics) {
            for s in &bag.scans {
                assert!(s.time_s.is_some_and(f64::is_finite), "stamp {:?}", s.time_s);
            }
        }
    }
});
