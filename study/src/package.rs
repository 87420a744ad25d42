//! `harness package`: builds the FMUs' release cdylibs and writes
//! `target/fmu/<modelIdentifier>.fmu`.
//!
//! The modelDescription.xml in each archive is printed by the FMU crate's own
//! `<id>-model-description` binary from its variable table, so the XML can never describe
//! another build than the library beside it. The checked-in copy under
//! `modelDescription/` is only rewritten with `--update-model-descriptions`; otherwise a
//! difference is reported (and a test fails on it).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// One FMU of the workspace: its cargo package, model identifier and resources folder.
pub struct FmuCrate {
    pub package: &'static str,
    pub model_identifier: &'static str,
    /// Relative to the workspace root; copied into the archive's `resources/`.
    pub resources: Option<&'static str>,
}

pub const FMUS: &[FmuCrate] = &[
    FmuCrate {
        package: "fmu-plant",
        model_identifier: "mrd_aas_plant",
        resources: None,
    },
    FmuCrate {
        package: "fmu-controller",
        model_identifier: "mrd_aas_controller",
        resources: Some("fmu-controller/resources"),
    },
    FmuCrate {
        package: "fmu-delay",
        model_identifier: "mrd_aas_delay",
        resources: None,
    },
    FmuCrate {
        package: "oscillator",
        model_identifier: "oscillator",
        resources: None,
    },
];

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Only these model identifiers (default: all).
    #[arg(long = "only")]
    pub only: Vec<String>,
    /// Rewrite the checked-in modelDescription/<id>.xml from the code.
    #[arg(long)]
    pub update_model_descriptions: bool,
    /// Use the libraries already built in target/release instead of running cargo.
    #[arg(long)]
    pub no_build: bool,
}

/// The workspace root (where the top-level Cargo.toml lives).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("harness sits in the workspace")
        .to_path_buf()
}

/// The cargo target directory in use (CARGO_TARGET_DIR or `<root>/target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// Where packaged FMUs go: always `<root>/target/fmu`, whatever the cargo target dir,
/// so scenario files can name them relative to the repository.
pub fn fmu_dir() -> PathBuf {
    workspace_root().join("target").join("fmu")
}

pub fn main(args: Args) -> ExitCode {
    match package(&args) {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("harness package: {e}");
            ExitCode::from(1)
        }
    }
}

/// Builds and packages the selected FMUs; returns the written archives.
pub fn package(args: &Args) -> Result<Vec<PathBuf>, String> {
    let selected: Vec<&FmuCrate> = FMUS
        .iter()
        .filter(|f| args.only.is_empty() || args.only.iter().any(|o| o == f.model_identifier))
        .collect();
    if let Some(unknown) = args
        .only
        .iter()
        .find(|o| !FMUS.iter().any(|f| f.model_identifier == o.as_str()))
    {
        let known: Vec<&str> = FMUS.iter().map(|f| f.model_identifier).collect();
        return Err(format!(
            "unknown FMU '{unknown}' (known: {})",
            known.join(", ")
        ));
    }
    let root = workspace_root();
    if !args.no_build {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&root)
            .args(["build", "--release", "--lib", "--bins"]);
        for f in &selected {
            cmd.args(["-p", f.package]);
        }
        let status = cmd.status().map_err(|e| format!("cannot run cargo: {e}"))?;
        if !status.success() {
            return Err(format!("cargo build failed ({status})"));
        }
    }
    let release = target_dir().join("release");
    let out_dir = fmu_dir();
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut written = Vec::new();
    for f in selected {
        let id = f.model_identifier;
        let xml_tool = release.join(format!("{id}-model-description"));
        let output = Command::new(&xml_tool)
            .output()
            .map_err(|e| format!("{}: {e}", xml_tool.display()))?;
        if !output.status.success() {
            return Err(format!(
                "{} failed: {}",
                xml_tool.display(),
                String::from_utf8_lossy(&output.stderr)
            ));
        }
        let xml =
            String::from_utf8(output.stdout).map_err(|e| format!("{id}: XML is not UTF-8: {e}"))?;
        let checked_in = root.join("modelDescription").join(format!("{id}.xml"));
        if args.update_model_descriptions {
            std::fs::create_dir_all(checked_in.parent().unwrap()).map_err(|e| e.to_string())?;
            std::fs::write(&checked_in, &xml)
                .map_err(|e| format!("{}: {e}", checked_in.display()))?;
        } else if std::fs::read_to_string(&checked_in).ok().as_deref() != Some(xml.as_str()) {
            eprintln!(
                "harness package: warning: {} differs from the code's variable table; run `harness package --update-model-descriptions` and commit it",
                checked_in.display()
            );
        }
        let library = release.join(format!("lib{id}.so"));
        let resources = f.resources.map(|r| root.join(r));
        let archive = out_dir.join(format!("{id}.fmu"));
        write_fmu(&archive, id, &xml, &library, resources.as_deref())?;
        written.push(archive);
    }
    Ok(written)
}

/// Writes one FMU archive: deterministic (fixed timestamps, sorted entries, deflate).
pub fn write_fmu(
    archive: &Path,
    model_identifier: &str,
    model_description: &str,
    library: &Path,
    resources: Option<&Path>,
) -> Result<(), String> {
    use zip::write::SimpleFileOptions;
    let so = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let tmp = archive.with_extension("fmu.part");
    let file = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let err = |e: zip::result::ZipError| format!("{}: {e}", archive.display());
    let ioerr = |e: std::io::Error| format!("{}: {e}", archive.display());
    zip.start_file("modelDescription.xml", opts).map_err(err)?;
    zip.write_all(model_description.as_bytes()).map_err(ioerr)?;
    zip.add_directory("binaries/", opts).map_err(err)?;
    zip.add_directory("binaries/linux64/", opts).map_err(err)?;
    zip.start_file(
        format!("binaries/linux64/{model_identifier}.so"),
        opts.unix_permissions(0o755),
    )
    .map_err(err)?;
    zip.write_all(&so).map_err(ioerr)?;
    zip.add_directory("resources/", opts).map_err(err)?;
    if let Some(dir) = resources {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        for p in files {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let data = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            zip.start_file(format!("resources/{name}"), opts)
                .map_err(err)?;
            zip.write_all(&data).map_err(ioerr)?;
        }
    }
    zip.finish().map_err(err)?;
    std::fs::rename(&tmp, archive).map_err(|e| format!("{}: {e}", archive.display()))?;
    Ok(())
}
