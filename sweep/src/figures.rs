//! PNG figures of a finished sweep.
use crate::study::Study;
use std::path::{Path, PathBuf};

pub fn draw(_study: &Study, _out: &Path) -> Result<Vec<PathBuf>, String> {
    Ok(Vec::new())
}
