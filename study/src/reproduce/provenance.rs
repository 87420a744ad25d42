//! How the report was produced: the commit and what differs from it, the tool versions,
//! the FMU files (size and FNV-1a hash; the archives carry fixed timestamps, so the hash
//! changes only with the content) and the network inside the controller FMU.

use serde_json::{json, Value};
use std::io::Read;
use std::path::Path;
use std::process::Command;

/// 64-bit FNV-1a: a content fingerprint (not a security hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn command_raw(cmd: &str, args: &[&str], dir: &Path) -> Option<String> {
    let out = Command::new(cmd)
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

fn command_line(cmd: &str, args: &[&str], dir: &Path) -> Option<String> {
    command_raw(cmd, args, dir).map(|s| s.trim().to_string())
}

/// Git commit and the tracked files that differ from it. `report/` and `out/` are left
/// out: this command writes them, so a second run would otherwise see its own output.
/// `--no-optional-locks`: a status that never writes the index.
pub fn git(root: &Path) -> Value {
    let commit = command_line("git", &["rev-parse", "HEAD"], root);
    // Porcelain lines are `XY path`; the status columns may start with a space.
    let changed: Option<Vec<String>> = command_raw(
        "git",
        &[
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
            ".",
            ":(exclude)report",
            ":(exclude)out",
        ],
        root,
    )
    .map(|s| {
        s.lines()
            .filter(|l| l.len() > 3)
            .map(|l| l[3..].to_string())
            .collect()
    });
    json!({ "commit": commit, "changed_files": changed })
}

pub fn tools(root: &Path) -> Value {
    json!({
        "harness": env!("CARGO_PKG_VERSION"),
        "rustc": command_line("rustc", &["-V"], root),
        "cargo": command_line("cargo", &["-V"], root),
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
    })
}

fn zip_entry(archive: &[u8], name: &str) -> Result<Vec<u8>, String> {
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(archive)).map_err(|e| e.to_string())?;
    let mut f = z.by_name(name).map_err(|e| format!("{name}: {e}"))?;
    let mut out = Vec::new();
    f.read_to_end(&mut out)
        .map_err(|e| format!("{name}: {e}"))?;
    Ok(out)
}

fn attribute(xml: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let at = xml.find(&key)? + key.len();
    let end = xml[at..].find('"')?;
    Some(xml[at..at + end].to_string())
}

/// An FMU file: size, hash, model name and GUID.
pub fn fmu(path: &Path) -> Result<Value, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let md = zip_entry(&bytes, "modelDescription.xml")
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let md = String::from_utf8_lossy(&md);
    Ok(json!({
        "file": path.file_name().map(|s| s.to_string_lossy().into_owned()),
        "bytes": bytes.len(),
        "fnv1a64": format!("{:016x}", fnv1a64(&bytes)),
        "model_name": attribute(&md, "modelName"),
        "guid": attribute(&md, "guid"),
    }))
}

/// The network file inside the controller FMU (what the runs used).
pub fn fmu_network(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let net = zip_entry(&bytes, "resources/rbf_network.json")
        .map_err(|e| format!("{}: {e}", path.display()))?;
    String::from_utf8(net).map_err(|e| format!("{}: network file: {e}", path.display()))
}

/// CPU seconds (user + system) of this process so far (Linux; clock ticks of 1/100 s).
pub fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name in parentheses: state is field 3, utime 14, stime 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, s): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + s) / 100.0)
}

/// The 1-minute load average (Linux), for the timing line.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_of_known_strings() {
        // Reference values of the FNV-1a 64-bit specification.
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn attribute_reads_the_first_occurrence() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{x}">"#;
        assert_eq!(attribute(xml, "guid").as_deref(), Some("{x}"));
        assert_eq!(attribute(xml, "modelName").as_deref(), Some("M"));
        assert_eq!(attribute(xml, "nope"), None);
    }
}
