//! Shared by the `harness` command-line tests: the workspace, scratch folders, the
//! packaged FMUs and running the binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub const HARNESS: &str = env!("CARGO_BIN_EXE_harness");

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A fresh, empty scratch folder `<suite>-<pid>-<name>` in the temporary directory.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `target/fmu/<id>.fmu`, or a failure that says how to make it.
pub fn packaged_fmu(id: &str) -> PathBuf {
    let p = root().join(format!("target/fmu/{id}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run scripts/package first",
        p.display()
    );
    p
}

/// The text of `scenarios/<name>.json` with its FMU paths made absolute, after checking
/// that `fmu` (one FMU it uses) is packaged.
pub fn shipped_scenario(name: &str, fmu: &str) -> String {
    packaged_fmu(fmu);
    std::fs::read_to_string(root().join(format!("scenarios/{name}.json")))
        .unwrap()
        .replace("../target/fmu", root().join("target/fmu").to_str().unwrap())
}

/// `harness <subcommand> <args>`: the exit code (-1 if killed) and stdout then stderr.
pub fn harness(subcommand: &str, args: &[&str]) -> (i32, String) {
    let out = Command::new(HARNESS)
        .arg(subcommand)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}
