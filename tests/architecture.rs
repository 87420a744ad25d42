//! The crate graph of ARCHITECTURE.md: `cargo metadata` lists each workspace crate's
//! declared dependencies (normal and build; dev-dependencies are tests' business), and
//! no "never" edge may appear.

use serde_json::Value;
use std::collections::BTreeMap;
use std::process::Command;

/// Workspace crate -> its normal and build dependencies, from `cargo metadata`.
fn graph() -> BTreeMap<String, Vec<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"] != "dev")
                .map(|d| d["name"].as_str().expect("name").to_string())
                .collect();
            (p["name"].as_str().expect("name").to_string(), deps)
        })
        .collect()
}

/// What neither the master nor the SSP format (the master's) may depend on, besides the
/// FMU crates: the physics, plotting, the parallel runner, the study, the cross-check and
/// the command line.
const NOT_FOR_THE_MASTER: [&str; 6] = [
    "suspension",
    "plotters",
    "rayon",
    "study",
    "crosscheck",
    "harness",
];

/// Every forbidden edge in `g`, as `"a -> b (why)"`.
fn violations(g: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    let workspace: Vec<&String> = g.keys().collect();
    let is_fmu = |d: &str| d.starts_with("fmu-");
    let mut bad = Vec::new();
    for (krate, deps) in g {
        for d in deps {
            // `d` is one of `crates` or an FMU crate.
            let among_or_fmu = |crates: &[&str]| crates.contains(&d.as_str()) || is_fmu(d);
            let why = match krate.as_str() {
                "cosim" if among_or_fmu(&NOT_FOR_THE_MASTER) => {
                    Some("the master knows no physics, no plotting, no study")
                }
                "crosscheck"
                    if among_or_fmu(&["suspension", "study", "plotters", "rayon", "harness"]) =>
                {
                    Some("the cross-check sees FMUs only through cosim")
                }
                "study" if d == "crosscheck" || d == "harness" || is_fmu(d) => {
                    Some("the study runs FMUs through cosim, never through the cross-check")
                }
                "sweep"
                    if among_or_fmu(&["cosim", "suspension", "study", "crosscheck", "harness"]) =>
                {
                    Some("the sweep engine reaches a master only through its Runner trait")
                }
                // serde_json: the RBF network's file format (rbf.rs) predates this rule.
                "suspension" if !["serde", "serde_json", "nalgebra"].contains(&d.as_str()) => {
                    Some("the physics depends on serde and nalgebra only")
                }
                "ssp" if among_or_fmu(&NOT_FOR_THE_MASTER) => {
                    Some("the SSP format is the master's: no physics, no study, no FMU crate")
                }
                "fmi2-export" if workspace.contains(&d) => {
                    Some("the export layer depends on no workspace crate")
                }
                "transport-delay" if workspace.contains(&d) => {
                    Some("the delay semantics depend on no workspace crate")
                }
                k if is_fmu(k)
                    && workspace.contains(&d)
                    && !["fmi2-export", "suspension", "transport-delay"].contains(&d.as_str()) =>
                {
                    Some("an FMU is a variable table over the export layer and a library")
                }
                _ => None,
            };
            if let Some(why) = why {
                bad.push(format!("{krate} -> {d} ({why})"));
            }
        }
    }
    bad
}

#[test]
fn no_forbidden_edge_in_the_workspace() {
    let g = graph();
    for k in [
        "cosim",
        "crosscheck",
        "study",
        "sweep",
        "harness",
        "suspension",
        "fmi2-export",
        "transport-delay",
        "fmu-delay",
        "fmu-signal",
        "ssp",
    ] {
        assert!(
            g.contains_key(k),
            "cargo metadata lists no crate {k}: {:?}",
            g.keys()
        );
    }
    let bad = violations(&g);
    assert!(
        bad.is_empty(),
        "forbidden edges (see ARCHITECTURE.md):\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_rules_catch_each_kind_of_forbidden_edge() {
    let mut g = graph();
    let add = |g: &mut BTreeMap<String, Vec<String>>, a: &str, b: &str| {
        g.get_mut(a).expect("crate").push(b.to_string());
    };
    add(&mut g, "cosim", "suspension");
    add(&mut g, "cosim", "plotters");
    add(&mut g, "cosim", "rayon");
    add(&mut g, "cosim", "fmu-plant");
    add(&mut g, "study", "crosscheck");
    add(&mut g, "suspension", "rayon");
    add(&mut g, "fmi2-export", "suspension");
    add(&mut g, "sweep", "cosim");
    add(&mut g, "transport-delay", "cosim");
    add(&mut g, "fmu-delay", "cosim");
    add(&mut g, "ssp", "study");
    let bad = violations(&g);
    assert_eq!(bad.len(), 11, "{bad:#?}");
}
