//! The onboard loop (`subt_onboard::Onboard` around `Navigator::step`) fed an arbitrary
//! stream of sensor samples (NaN, inf, huge, negative, short scans, out-of-order stamps),
//! mission events and steps: no panic, every command finite and inside the OCP's box.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use subt_core::Settings;
use subt_onboard::Onboard;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok((settings, onboard)) = subt_fuzz::settings(&mut u) else {
        return;
    };
    let mut core = Onboard::new(&settings, &onboard).expect("default settings are valid");
    let _ = subt_fuzz::drive(&mut u, &mut core, &settings, 64);
    let _: &Settings = &settings;
});
