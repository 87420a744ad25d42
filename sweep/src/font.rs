//! The TrueType font of every figure the workspace draws (the sweep's and the study's):
//! `plotters` is built with `ab_glyph`, which loads no system fonts by itself, so this
//! reads the file named by `HARNESS_FONT`, else the first of a few common system paths
//! (DejaVu Sans, Liberation Sans, Arial), and registers it as "sans-serif".

use plotters::style::FontStyle;
use std::path::PathBuf;
use std::sync::OnceLock;

/// Font files tried after `HARNESS_FONT`.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Registers a font for "sans-serif" once per process; the error lists what was tried.
pub fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let mut tried = Vec::new();
        let from_env = std::env::var_os("HARNESS_FONT").map(PathBuf::from);
        let candidates = from_env
            .into_iter()
            .chain(FONT_CANDIDATES.iter().map(PathBuf::from));
        for path in candidates {
            match std::fs::read(&path) {
                Ok(bytes) => {
                    // The font table wants 'static data: one leak per process.
                    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                    if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                        .is_ok()
                    {
                        return Ok(());
                    }
                    tried.push(format!("{} (not a usable TrueType font)", path.display()));
                }
                Err(_) => tried.push(path.display().to_string()),
            }
        }
        Err(format!(
            "no TrueType font found for the labels; set HARNESS_FONT to a .ttf file (tried: {})",
            tried.join(", ")
        ))
    })
    .clone()
}
