//! `Scenario::from_toml_str` (the scenario parser of `subt sim`) on arbitrary text: no panic;
//! an accepted scenario validates again and prints as TOML.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use subt_core::Settings;
use subt_sim::runner::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let base = Settings::default();
    if let Ok(s) = Scenario::from_toml_str(text, "fuzz", "fuzz.toml", Path::new("/nonexistent"), &base) {
        s.validate("fuzz.toml").expect("an accepted scenario validates");
        let _ = s.to_toml_string();
    }
});
