//! SSP 1.0 (System Structure and Parameterization) packages of co-simulations.
//!
//! - [`export`]: a scenario file becomes a `.ssp`: `SystemStructure.ssd`, the FMUs under
//!   `resources/`, one SSV parameter set per component (`resources/<component>.ssv`,
//!   every set named [`PARAMETER_SET`]), the default experiment with the OSP fixed-step
//!   annotation libcosim reads, and this project's annotation (coupling, step, recorded
//!   variables, metrics) so `harness run` reproduces the scenario run. What SSP has no
//!   element for is carried by FMUs: each delayed connection goes through the delay FMU
//!   (`mrd_aas_delay`), each master-fed signal comes from the signal FMU (`mrd_aas_signal`).
//! - [`import`]: a `.ssp` becomes a [`cosim::LoadedScenario`] on the unpacked FMUs, every
//!   element checked against the FMUs' model descriptions first; errors name the file
//!   inside the package, the element and the value ([`SspError`], exit code 2).
//!
//! The format as written and read, and its limits: `docs/ssp.md`.

pub mod export;
pub mod import;
mod model;
mod xml;

use std::fmt;
use std::path::PathBuf;

pub use export::{export, ExportOptions, ExportReport};
pub use import::{SspPackage, SSD_NAME};

/// The name of every SSV parameter set written (ecos applies a set by name).
pub const PARAMETER_SET: &str = "scenario";

/// The type of this project's annotation (in `ssd:DefaultExperiment`).
pub const ANNOTATION_TYPE: &str = "org.mrd-aas.harness";

/// The namespace of the elements inside this project's annotation.
pub const ANNOTATION_NS: &str = "https://github.com/mrd-aas/ssp";

/// A problem with a package (bad input) or with writing one: which file, where in it, what.
#[derive(Debug, Clone, PartialEq)]
pub struct SspError {
    /// The `.ssp` (or, for export, the scenario file or the output).
    pub file: PathBuf,
    /// Where inside: `SystemStructure.ssd: <ssd:Connection ...>`, an SSV file, a zip entry.
    pub element: String,
    pub message: String,
}

impl SspError {
    pub fn new(
        file: impl Into<PathBuf>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        SspError {
            file: file.into(),
            element: element.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SspError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.element.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.message)
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.element,
                self.message
            )
        }
    }
}

impl std::error::Error for SspError {}

/// Bad input for `harness run` (exit code 2).
impl From<SspError> for cosim::RunError {
    fn from(e: SspError) -> Self {
        cosim::RunError::Load(e.to_string())
    }
}
