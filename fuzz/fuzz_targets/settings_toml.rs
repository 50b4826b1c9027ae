//! `Settings::from_toml_str` on arbitrary text: no panic; accepted settings build a
//! navigator and survive a TOML round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use subt_core::navigator::Navigator;
use subt_core::Settings;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Settings::from_toml_str(text) {
        Navigator::new(&s).expect("validated settings build a navigator");
        let again = Settings::from_toml_str(&s.to_toml_string()).expect("the printed settings parse");
        assert_eq!(again.to_toml_string(), s.to_toml_string());
    }
});
