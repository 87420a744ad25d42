//! The delay FMU (`mrd_aas_delay.fmu`) against the master's own delay lines: a scenario
//! with the delay on the controller-to-plant connections and the same scenario with the
//! delay FMU inserted (Gauss-Seidel controller, delay, plant) give bit-identical plant
//! and controller results, on `fig6a_tau3_flat` and on a delay that jumps 10 -> 40 ->
//! 10 ms, in both delay modes.

mod common;
use common::{packaged_fmu, scratch, shipped_scenario, HARNESS};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    scratch("harness-delay-fmu", name)
}

/// The plant's delayed inputs: recorded too, so the comparison sees what was applied.
const DELAYED: [&str; 3] = ["duty_inflate", "duty_deflate", "damper_current"];

/// `fig6a_tau3_flat.json` (FMU paths absolute) with every delayed connection's delay set
/// to `delay` (`None`: as shipped), recording every output and the delayed inputs.
fn with_line(delay: Option<Value>) -> Value {
    let text = shipped_scenario("fig6a_tau3_flat", "mrd_aas_delay");
    let mut s: Value = serde_json::from_str(&text).unwrap();
    let mut delayed = 0;
    for c in s["connections"].as_array_mut().unwrap() {
        if c.get("delay").is_some() {
            delayed += 1;
            if let Some(d) = &delay {
                c["delay"] = d.clone();
            }
        }
    }
    assert_eq!(
        delayed,
        DELAYED.len(),
        "the shipped scenario delays three connections"
    );
    let mut record = vec![json!("plant.*"), json!("controller.*")];
    record.extend(DELAYED.iter().map(|v| json!(format!("plant.{v}"))));
    s["record"] = Value::Array(record);
    s
}

/// The same run with the delay FMU in the delayed connections: `controller.x -> delay.u_i`,
/// `delay.y_i -> plant.x`, stepped controller, delay, plant.
fn with_fmu(line: &Value, tau_expr: &str, mode: &str) -> Value {
    let mut s = line.clone();
    let fmu = packaged_fmu("mrd_aas_delay");
    s["fmus"].as_array_mut().unwrap().push(json!({
        "name": "delay",
        "path": fmu.to_str().unwrap(),
        "parameters": { "tau_expr": tau_expr, "max_delay": 0.05, "mode": mode }
    }));
    s["coupling"]["order"] = json!(["controller", "delay", "plant"]);
    let mut conns = Vec::new();
    let mut channel = 0;
    for c in s["connections"].as_array().unwrap() {
        if c.get("delay").is_none() {
            conns.push(c.clone());
            continue;
        }
        channel += 1;
        conns.push(json!({ "from": c["from"], "to": format!("delay.u{channel}") }));
        conns.push(json!({ "from": format!("delay.y{channel}"), "to": c["to"] }));
    }
    s["connections"] = Value::Array(conns);
    s
}

/// Runs `scenario` with `harness run`; returns the result folder.
fn run(scenario: &Value, dir: &Path, name: &str) -> PathBuf {
    let file = dir.join(format!("{name}.json"));
    std::fs::write(&file, serde_json::to_string_pretty(scenario).unwrap()).unwrap();
    let out_dir = dir.join(name);
    let out = Command::new(HARNESS)
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out_dir
}

fn csv(dir: &Path, fmu: &str) -> String {
    std::fs::read_to_string(dir.join(format!("{fmu}.csv"))).unwrap()
}

/// The plant and controller CSVs of the two runs are the same bytes (every value written
/// in its shortest round-trip form, so equal text is equal bits); returns the plant's.
fn assert_identical(a: &Path, b: &Path, what: &str) -> String {
    for fmu in ["plant", "controller"] {
        let (x, y) = (csv(a, fmu), csv(b, fmu));
        assert_eq!(x.lines().count(), 20_002, "{what}: {fmu}.csv rows");
        if x != y {
            let (i, (l, r)) = x
                .lines()
                .zip(y.lines())
                .enumerate()
                .find(|(_, (l, r))| l != r)
                .unwrap();
            panic!(
                "{what}: {fmu}.csv differs first at line {}:\n  line: {l}\n  fmu:  {r}",
                i + 1
            );
        }
    }
    csv(a, "plant")
}

#[test]
fn the_delay_fmu_equals_the_delay_lines_on_fig6a_tau3_flat() {
    let dir = tmp("tau3");
    let line = with_line(None);
    let a = run(&line, &dir, "line");
    let b = run(&with_fmu(&line, "tau3", "exact"), &dir, "fmu");
    let plant = assert_identical(&a, &b, "tau3");
    // The delayed inputs are among the compared columns, and they move.
    let header = plant.lines().next().unwrap();
    for v in DELAYED {
        assert!(header.contains(&format!("\"{v}\"")), "{header}");
    }
    // tau3 never grows faster than time (|tau3'| < 0.03), so causal is the same run.
    let c = run(&with_fmu(&line, "tau3", "causal"), &dir, "fmu_causal");
    assert_identical(&a, &c, "tau3 causal");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_delay_fmu_equals_the_delay_lines_on_a_delay_that_jumps() {
    // 10 ms, 40 ms from 2 s, 10 ms again from 3 s: t - tau(t) goes back 30 ms at 2 s and
    // forward 30 ms at 3 s; the instants fall between communication points.
    let jump = "if(t < 2.0005, 0.010, if(t < 3.0005, 0.040, 0.010))";
    let dir = tmp("jump");
    let mut plants = Vec::new();
    for mode in ["exact", "causal"] {
        let line = with_line(Some(json!({ "expr": jump, "mode": mode })));
        let a = run(&line, &dir, &format!("line_{mode}"));
        let b = run(&with_fmu(&line, jump, mode), &dir, &format!("fmu_{mode}"));
        plants.push(assert_identical(&a, &b, mode));
    }
    // The modes differ on this delay: the comparison is not between two identical runs.
    assert_ne!(
        plants[0], plants[1],
        "exact and causal give the same plant run"
    );
    let _ = std::fs::remove_dir_all(dir);
}
