//! The result folder of a run (`--out DIR`): which existing folders a run may replace,
//! and the replacement itself.
//!
//! A run writes its files into a staging folder beside `DIR` and then puts that folder in
//! place of `DIR` as a whole, so an existing `DIR` is deleted. That is only allowed for a
//! folder that holds nothing but results of the harness:
//!
//! - a missing or empty folder;
//! - a folder carrying the marker [`MARKER`] (every result folder written since the marker
//!   exists) whose other entries are all listed in the marker;
//! - a result folder written before the marker: a `summary.json` with a `"files"` map,
//!   and nothing but `summary.json`, `scenario.json` and the files that map names.
//!
//! Anything else (a user's own files, a subfolder, a file the user added to a result
//! folder) is refused before any FMU call, and checked again just before the move:
//! nothing is deleted.

use crate::error::RunError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The file every result folder carries: a JSON object naming the files of the result set
/// (`"files"`), so the next run may replace the folder, and only then.
pub const MARKER: &str = ".mrd-aas-run";

/// The files besides the CSVs that a result folder written before [`MARKER`] may hold.
const LEGACY_FILES: [&str; 2] = ["summary.json", "scenario.json"];

/// At most this many foreign entries are named in the refusal.
const NAMED: usize = 5;

/// Whether a run may replace `out` with its results (see the module doc); the refusal
/// names the folder, the entries no run wrote, and what to do.
pub fn check_replaceable(out: &Path) -> Result<(), RunError> {
    let meta = match std::fs::symlink_metadata(out) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(RunError::OutDir(format!(
                "--out {}: cannot be read: {e}",
                out.display()
            )))
        }
    };
    if !meta.is_dir() {
        return Err(RunError::OutDir(format!(
            "--out {} is {}, not a folder; nothing was changed",
            out.display(),
            if meta.file_type().is_symlink() {
                "a symbolic link (give the folder it points to)"
            } else {
                "a file"
            }
        )));
    }
    let entries = entries(out)
        .map_err(|e| RunError::OutDir(format!("--out {}: cannot be read: {e}", out.display())))?;
    if entries.is_empty() {
        return Ok(());
    }
    let owned = owned_files(out);
    let foreign: Vec<&Entry> = entries
        .iter()
        .filter(|e| e.is_dir || !owned.as_ref().is_some_and(|o| o.contains(&e.name)))
        .collect();
    if foreign.is_empty() {
        return Ok(());
    }
    let mut names: Vec<String> = foreign
        .iter()
        .take(NAMED)
        .map(|e| format!("{}{}", e.name, if e.is_dir { "/" } else { "" }))
        .collect();
    if foreign.len() > NAMED {
        names.push(format!("and {} more", foreign.len() - NAMED));
    }
    let why = if owned.is_some() {
        "a result folder of an earlier run that now also holds"
    } else {
        "a folder that is not a result folder of the harness (no `.mrd-aas-run` marker) holding"
    };
    Err(RunError::OutDir(format!(
        "--out {} is {why} {}; a run replaces its --out folder as a whole, so nothing was \
         run or changed: give a new or empty folder, or move those files away",
        out.display(),
        names.join(", ")
    )))
}

struct Entry {
    name: String,
    is_dir: bool,
}

fn entries(dir: &Path) -> std::io::Result<Vec<Entry>> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let t = e.file_type()?;
        v.push(Entry {
            name: e.file_name().to_string_lossy().into_owned(),
            // A symbolic link may point anywhere: never one of ours.
            is_dir: !t.is_file(),
        });
    }
    v.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(v)
}

/// The names a run wrote into `dir` (marker included), or None if `dir` is no result
/// folder: from the marker, else from an older run's `summary.json`.
fn owned_files(dir: &Path) -> Option<BTreeSet<String>> {
    let names = |v: &serde_json::Value| -> Option<BTreeSet<String>> {
        let files = v.get("files")?;
        let listed: Vec<&serde_json::Value> = match files {
            serde_json::Value::Array(a) => a.iter().collect(),
            serde_json::Value::Object(m) => m.values().collect(),
            _ => return None,
        };
        listed
            .into_iter()
            .map(|f| f.as_str().map(str::to_string))
            .collect()
    };
    let read = |name: &str| -> Option<serde_json::Value> {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).ok()?).ok()
    };
    if dir.join(MARKER).is_file() {
        let mut set = names(&read(MARKER)?)?;
        set.insert(MARKER.to_string());
        return Some(set);
    }
    let mut set = names(&read("summary.json")?)?;
    set.retain(|f| f.ends_with(".csv"));
    set.extend(LEGACY_FILES.iter().map(|s| s.to_string()));
    Some(set)
}

/// Write the marker into a finished staging folder, listing every file in it.
pub fn write_marker(staged: &Path) -> Result<(), String> {
    let err = |e: std::io::Error| format!("cannot write {}: {e}", staged.display());
    let files: Vec<String> = entries(staged)
        .map_err(err)?
        .into_iter()
        .filter(|e| !e.is_dir && e.name != MARKER)
        .map(|e| e.name)
        .collect();
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "written_by": "harness run (cosim::run)",
        "note": "A result folder of the harness: the next run with --out here replaces it \
                 as a whole, if it holds nothing but these files.",
        "files": files,
    }))
    .expect("marker serializes");
    std::fs::write(staged.join(MARKER), text + "\n").map_err(err)
}

/// `<parent>/.<name>.<what>-<pid>`: beside `out`, so the final rename stays on one file
/// system.
pub fn staging_dir(out: &Path, what: &str) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parent.join(format!(".{name}.{what}-{}", std::process::id()))
}

/// Put `staged` in place of `out` as a whole (the old folder, if any, is checked again,
/// moved aside and removed once the new one is in place; restored if that fails).
pub fn replace_dir(staged: &Path, out: &Path) -> Result<(), RunError> {
    check_replaceable(out)?;
    let old = staging_dir(out, "old");
    let _ = std::fs::remove_dir_all(&old);
    let had_old = out.exists();
    if had_old {
        std::fs::rename(out, &old).map_err(|e| {
            RunError::Output(format!(
                "cannot move the earlier results {} aside: {e}",
                out.display()
            ))
        })?;
    }
    if let Err(e) = std::fs::rename(staged, out) {
        if had_old {
            let _ = std::fs::rename(&old, out);
        }
        return Err(RunError::Output(format!(
            "cannot move the results from {} to {}: {e}",
            staged.display(),
            out.display()
        )));
    }
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}
