//! The heading filter's accessors and reset (crates/subt-core/src/heading.rs), which the
//! navigator's loop does not exercise: survivors of `tools/mutants.sh heading`
//! (docs/mutation-testing.md).

use subt_core::heading::{HeadingFilter, HeadingSettings};

#[test]
fn reset_returns_the_heading_to_zero_and_settings_are_the_given_ones() {
    let settings = HeadingSettings {
        beta: 0.9,
        ..HeadingSettings::default()
    };
    let mut filter = HeadingFilter::new(&settings).unwrap();
    assert_eq!(filter.settings(), &settings);
    filter.update_with_rate(0.5, 0.1, Some(0.3));
    assert!(
        filter.heading_rad().abs() > 1e-3,
        "the update moved h: {}",
        filter.heading_rad()
    );
    filter.reset();
    assert_eq!(filter.heading_rad(), 0.0);
}
