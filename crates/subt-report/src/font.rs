//! The embedded font. plotters is built without system font libraries (`ab_glyph` feature),
//! so every text needs a registered font; DejaVu Sans is compiled in (licence in
//! `assets/fonts/LICENSE-DejaVu.txt`).

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::error::ReportError;

/// The family name every figure uses.
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans, Bitstream Vera licence (embedding allowed).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font once per process; later calls return the first outcome.
pub fn ensure_font() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err(ReportError::Font("DejaVuSans.ttf"))
    }
}
