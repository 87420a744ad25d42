//! The model description inside an FMU archive, read through cosim's reader.

use cosim::fmi2::model_description::{self, ModelXml};
use std::io::Read;
use std::path::Path;

/// Parse `modelDescription.xml` of the FMU at `path`.
pub fn read_model(path: &Path) -> Result<ModelXml, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("cannot open the FMU: {e}"))?;
    let mut zip = zip::ZipArchive::new(f).map_err(|e| format!("not an FMU (zip archive): {e}"))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| format!("no modelDescription.xml in the FMU: {e}"))?
        .read_to_string(&mut xml)
        .map_err(|e| format!("cannot read modelDescription.xml: {e}"))?;
    model_description::parse(&xml).map_err(|e| format!("modelDescription.xml: {e}"))
}
