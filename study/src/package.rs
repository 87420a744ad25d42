//! `harness package`: builds the FMUs' release cdylibs and writes
//! `target/fmu/<modelIdentifier>.fmu`.
//!
//! The libraries are linked against glibc [`GLIBC`] (the oldest Rust's std supports) with
//! `cargo zigbuild`, so they load on older distributions than the build machine's: zig
//! ships the symbol tables of every glibc and links the versioned symbols of that one.
//! The code generation is rustc's either way (same target, same profile); only the linker
//! and the symbol versions it records differ. `cargo-zigbuild` and `ziglang` are pinned
//! in `python/toolchain.lock` and installed into `.venv` by `scripts/setup`; without them
//! packaging stops with an error saying so. `--host-glibc` builds with plain cargo
//! against this machine's glibc instead: a development fallback that is never taken
//! silently, and whose libraries `tests/packaging.rs` rejects as not portable.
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
        package: "fmu-signal",
        model_identifier: "mrd_aas_signal",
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
    /// Use the libraries already built (by an earlier `harness package` with the same
    /// `--host-glibc` choice) instead of running cargo.
    #[arg(long)]
    pub no_build: bool,
    /// Link against this machine's glibc with plain `cargo build` instead of glibc
    /// 2.17 through `cargo zigbuild`: for machines without the zig toolchain. The FMUs
    /// then load only where the glibc is at least as new as here.
    #[arg(long)]
    pub host_glibc: bool,
}

/// The glibc version the packaged libraries are linked against.
pub const GLIBC: &str = "2.17";

/// The Rust target the FMU libraries are built for (FMI's `binaries/linux64`).
pub const TARGET: &str = "x86_64-unknown-linux-gnu";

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
        build_command(&root, &selected, args.host_glibc)?
            .status()
            .map_err(|e| format!("cannot run cargo: {e}"))
            .and_then(|status| match status.success() {
                true => Ok(()),
                false => Err(format!("cargo build failed ({status})")),
            })?;
    }
    let release = library_dir(args.host_glibc);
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

/// Where the build puts the libraries and the model-description tools.
pub fn library_dir(host_glibc: bool) -> PathBuf {
    match host_glibc {
        true => target_dir().join("release"),
        false => target_dir().join(TARGET).join("release"),
    }
}

/// The pinned packaging toolchain in the project's virtual environment:
/// `(cargo-zigbuild, the Python whose `ziglang` module is the zig to use)`.
fn zig_toolchain(root: &Path) -> Result<(PathBuf, PathBuf), String> {
    let bin = root.join(".venv").join("bin");
    let (zigbuild, python) = (bin.join("cargo-zigbuild"), bin.join("python"));
    if !zigbuild.is_file() || !python.is_file() {
        return Err(format!(
            "{} is missing: the FMU libraries are linked against glibc {GLIBC} with cargo-zigbuild \
             and ziglang (pinned in python/toolchain.lock); run scripts/setup to install them, \
             or pass --host-glibc to link against this machine's glibc (not portable)",
            zigbuild.display()
        ));
    }
    Ok((zigbuild, python))
}

/// The cargo invocation that builds the selected FMUs' libraries and model-description
/// tools: `cargo zigbuild` for glibc [`GLIBC`], or plain cargo with `host_glibc`.
fn build_command(root: &Path, selected: &[&FmuCrate], host_glibc: bool) -> Result<Command, String> {
    let mut cmd = if host_glibc {
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.arg("build");
        cmd
    } else {
        let (zigbuild, python) = zig_toolchain(root)?;
        let mut cmd = Command::new(zigbuild);
        // The pinned zig (python -m ziglang), never whichever `zig` is on PATH; its caches
        // under target/ so that a fresh clone builds from scratch and `cargo clean` resets.
        let cache = target_dir().join("zig-cache");
        cmd.arg("build")
            .args(["--target", &format!("{TARGET}.{GLIBC}")])
            .env("CARGO_ZIGBUILD_PYTHON_PATH", python)
            .env("CARGO_ZIGBUILD_CACHE_DIR", cache.join("cargo-zigbuild"))
            .env("ZIG_GLOBAL_CACHE_DIR", cache.join("global"))
            .env("ZIG_LOCAL_CACHE_DIR", cache.join("local"));
        cmd
    };
    cmd.current_dir(root).args(["--release", "--lib", "--bins"]);
    for f in selected {
        cmd.args(["-p", f.package]);
    }
    Ok(cmd)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_zig_toolchain_is_an_error_saying_how_to_get_it_or_opt_out() {
        let root = std::env::temp_dir().join(format!("no-zig-{}", std::process::id()));
        std::fs::create_dir_all(root.join(".venv/bin")).unwrap();
        std::fs::write(root.join(".venv/bin/python"), "").unwrap();
        let e = build_command(&root, &[&FMUS[0]], false).unwrap_err();
        assert!(
            e.contains(".venv/bin/cargo-zigbuild")
                && e.contains("scripts/setup")
                && e.contains("--host-glibc"),
            "{e}"
        );
        // The opt-out needs no zig, and the portable build targets glibc 2.17.
        let host = build_command(&root, &[&FMUS[0]], true).unwrap();
        assert!(!host.get_args().any(|a| a == "--target"));
        std::fs::write(root.join(".venv/bin/cargo-zigbuild"), "").unwrap();
        let zig = build_command(&root, &[&FMUS[0]], false).unwrap();
        let args: Vec<_> = zig
            .get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert!(
            args.windows(2)
                .any(|w| w == ["--target", "x86_64-unknown-linux-gnu.2.17"]),
            "{args:?}"
        );
        let _ = std::fs::remove_dir_all(root);
    }
}
