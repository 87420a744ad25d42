//! Shared by the study crate's integration tests that run the packaged FMUs.

/// Fails with the command to run when the FMUs have not been packaged.
pub fn require_fmus() {
    for name in ["mrd_aas_plant", "mrd_aas_controller"] {
        let p = study::package::fmu_dir().join(format!("{name}.fmu"));
        assert!(
            p.is_file(),
            "{} is missing: build the FMUs first with `cargo run -p harness -- package`",
            p.display()
        );
    }
}
