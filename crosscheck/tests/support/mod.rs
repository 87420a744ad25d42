//! Paths shared by the crosscheck crate's integration tests.

use std::path::{Path, PathBuf};

/// The packaged plant FMU (`scripts/package` writes it).
pub fn plant_fmu() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/mrd_aas_plant.fmu");
    assert!(
        p.is_file(),
        "{} is missing: build the FMUs first with `cargo run -p harness -- package`",
        p.display()
    );
    p
}

/// The shipped reference cases (`crosscheck/cases/`).
pub fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cases")
}
