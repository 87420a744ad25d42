//! `harness bench`: performance figures of the master (run it in release:
//! `cargo run --release -p harness -- bench`).
//!
//! 1. Master overhead per FMU-step: a Gauss-Seidel chain of the test oscillator FMU
//!    (`osc_i.x -> osc_{i+1}.F`), stepped by the master without recording, against the same
//!    chain stepped by a bare loop over the `fmi` crate (one `fmi2SetReal`, `fmi2DoStep`,
//!    `fmi2GetReal` per FMU and step, exactly the calls the master makes). The difference per
//!    FMU-step is the master's own cost (target <= 50 ns). The same chain of mock slaves
//!    gives the master's cost without any FFI. Peers installed in the venv step the same
//!    chain in the same run (`python/bench_peers.py`: an fmpy hand loop over `FMU2Slave`,
//!    ecospy), each printed in ns per FMU-step and as the ratio to our master and bare loop
//!    (target: master >= 5x ahead of ecos); a peer not installed is printed as such.
//! 2. Plant and controller step cost through the `fmi` crate (inputs held constant).
//! 3. Closed loop: a scenario (default `scenarios/fig6a_tau3.json`, 20 s at 1 ms) as a
//!    multiple of real time, with its recording and without (target >= 500x recorded), the
//!    same with every road flat and with `road_synthesis = "rotation"` (the road table's
//!    share of the run, and what the FMUs' steps alone allow), and
//!    the recording's cost as a multiple of the stepping (target <= 0.3x; also on the
//!    chain of 1. with every output recorded, where the time `harness run` of the same
//!    chain spends without recording beyond its stepping (the FMUs' teardown, summary,
//!    result folder) is left out, and where each part of the recording is timed alone:
//!    row snapshot, pushing the rows, waiting for the writer thread, formatting in ns per
//!    value, writing the bytes; with the floor of a text CSV they give on one and on two
//!    cores).
//!
//! Each timing is the best of `--repeat` runs (the machine is shared). Figures are printed,
//! never asserted.

use cosim::fmi2::baseline::{time_raw_chain, time_single};
use cosim::slave as run_slave;
use cosim::testing::{MockModel, MockSlave};
use cosim::{LoadedScenario, Slave};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod recording;
use recording::recording_breakdown;

/// Command-line arguments of `harness bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Communication steps per timing.
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// FMUs in the oscillator chain.
    #[arg(long, default_value_t = 10)]
    pub chain: usize,
    /// Repetitions per timing (the best is reported).
    #[arg(long, default_value_t = 9)]
    pub repeat: usize,
    /// Closed-loop scenario to time.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Directory holding the packaged FMUs [default: target/fmu].
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// Peers stepping the same oscillator chain in this run, through the venv's Python
    /// (`python/bench_peers.py`): a comma-separated list of fmpy, ecos; empty for none.
    #[arg(long, default_value = "fmpy,ecos")]
    pub peers: String,
    /// The Python that runs the peers [default: .venv/bin/python of the workspace].
    #[arg(long)]
    pub python: Option<PathBuf>,
}

const H: f64 = 0.001;

/// A slave that does no work: `y` is the last `u`. The master's cost per FMU-step with it
/// is the master's own cost plus one virtual call per FMI function.
struct NullSlave {
    name: String,
    vars: Vec<run_slave::VariableInfo>,
    u: f64,
}

impl NullSlave {
    fn new(name: &str) -> Self {
        use run_slave::{Causality, Initial, VarType, Variability, VariableInfo};
        let v = |name: &str, vr, c, i| VariableInfo {
            name: name.into(),
            value_reference: vr,
            var_type: VarType::Real,
            causality: c,
            variability: Variability::Continuous,
            initial: i,
        };
        NullSlave {
            name: name.into(),
            vars: vec![
                v("u", 0, Causality::Input, None),
                v("y", 1, Causality::Output, Some(Initial::Calculated)),
            ],
            u: 0.0,
        }
    }
}

impl Slave for NullSlave {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_name(&self) -> &str {
        "null"
    }
    fn variables(&self) -> &[run_slave::VariableInfo] {
        &self.vars
    }
    fn setup_experiment(&mut self, _: f64, _: Option<f64>) -> run_slave::SlaveResult {
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> run_slave::SlaveResult {
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> run_slave::SlaveResult {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> run_slave::SlaveResult {
        Ok(())
    }
    fn terminate(&mut self) -> run_slave::SlaveResult {
        Ok(())
    }
    fn get_real(&mut self, _: &[u32], values: &mut [f64]) -> run_slave::SlaveResult {
        for v in values {
            *v = self.u;
        }
        Ok(())
    }
    fn set_real(&mut self, _: &[u32], values: &[f64]) -> run_slave::SlaveResult {
        if let Some(v) = values.first() {
            self.u = *v;
        }
        Ok(())
    }
    fn get_integer(&mut self, _: &[u32], _: &mut [i32]) -> run_slave::SlaveResult {
        Ok(())
    }
    fn set_integer(&mut self, _: &[u32], _: &[i32]) -> run_slave::SlaveResult {
        Ok(())
    }
    fn get_boolean(&mut self, _: &[u32], _: &mut [bool]) -> run_slave::SlaveResult {
        Ok(())
    }
    fn set_boolean(&mut self, _: &[u32], _: &[bool]) -> run_slave::SlaveResult {
        Ok(())
    }
    fn get_string(&mut self, vrs: &[u32]) -> run_slave::SlaveResult<Vec<String>> {
        Ok(vec![String::new(); vrs.len()])
    }
    fn set_string(&mut self, _: &[u32], _: &[String]) -> run_slave::SlaveResult {
        Ok(())
    }
}

pub fn chain_scenario(n: usize, steps: u64, path: &str) -> String {
    chain_scenario_recorded(n, steps, path, false)
}

/// The chain scenario; `record_all` records every output of every FMU (as a scenario
/// without `record` does), otherwise nothing.
pub fn chain_scenario_recorded(n: usize, steps: u64, path: &str, record_all: bool) -> String {
    let record = if record_all { "" } else { r#", "record": []"# };
    let fmus: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"name": "m{i}", "path": "{path}"}}"#))
        .collect();
    let conns: Vec<String> = (1..n)
        .map(|i| {
            format!(
                r#"{{"from": "m{}.{}", "to": "m{i}.{}"}}"#,
                i - 1,
                out(path),
                inp(path)
            )
        })
        .collect();
    let order: Vec<String> = (0..n).map(|i| format!("\"m{i}\"")).collect();
    format!(
        r#"{{"fmus": [{}], "stop_time": {}, "step": {H}, "coupling": {{"scheme": "gauss-seidel", "order": [{}]}},
            "connections": [{}], "signals": [{{"to": "m0.{}", "value": 0.0}}]{record}}}"#,
        fmus.join(","),
        steps as f64 * H,
        order.join(","),
        conns.join(","),
        inp(path)
    )
}

fn out(path: &str) -> &'static str {
    if path == "mock" {
        "y"
    } else {
        "x"
    }
}

fn inp(path: &str) -> &'static str {
    if path == "mock" {
        "u"
    } else {
        "F"
    }
}

/// Seconds of a run as `harness run` does it (CSV of the recorded outputs, metrics,
/// summary), without the FMUs' initialization; and that initialization's seconds.
fn time_recorded(sc: &LoadedScenario) -> Result<(f64, f64), String> {
    let out = std::env::temp_dir().join(format!("harness-bench-{}", std::process::id()));
    let slaves = cosim::run::load_fmus(sc).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let o = crate::run::run_loaded(sc, slaves, &cosim::run::Options::quiet(&out))
        .map_err(|e| e.to_string());
    let dt = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    let o = o?;
    match o.failure {
        Some(f) => Err(f.to_string()),
        None => Ok((dt - o.init_seconds, o.init_seconds)),
    }
}

/// "recording = x times the stepping (target <= 0.3x: met)".
fn recording_ratio(stepping: f64, recorded: f64) -> String {
    let r = (recorded - stepping) / stepping;
    format!(
        "recording = {r:.2}x the stepping (target <= 0.3x: {})",
        if r <= 0.3 { "met" } else { "NOT met" }
    )
}

/// The closed loop again with every road made flat (`road_class = "flat"`), and with
/// the rotation synthesis of the road table (`road_synthesis = "rotation"`): what the run
/// costs without the road table (200 cosines per 5 mm knot, built as the car reaches it)
/// and with its cheaper synthesis, so the bench shows how much of the real-time factor
/// the road takes and what the FMUs' steps alone allow. Silent for a scenario without a
/// road parameter.
fn road_variants(sc: &LoadedScenario, repeat: usize, span: f64, stepping: f64, recorded: f64) {
    let variants: [(&str, &str, &str); 2] = [
        ("on a flat road (no road table)", "road_class", "flat"),
        (
            "with road_synthesis = rotation",
            "road_synthesis",
            "rotation",
        ),
    ];
    for (label, name, value) in variants {
        let mut variant = sc.clone();
        let mut roads = 0;
        for fmu in &mut variant.scenario.fmus {
            let rough = fmu.parameters.get("road_class").and_then(|c| c.as_str());
            if rough.is_some_and(|c| !c.eq_ignore_ascii_case("flat")) {
                fmu.parameters
                    .insert(name.into(), serde_json::Value::from(value));
                roads += 1;
            }
        }
        if roads == 0 {
            return;
        }
        let a = best(repeat, || {
            time_master(
                &variant,
                cosim::run::load_fmus(&variant).map_err(|e| e.to_string())?,
            )
        });
        let b = best(repeat.min(3), || time_recorded(&variant).map(|(s, _)| s));
        match (a, b) {
            (Ok(a), Ok(b)) => println!(
                "  {label}: stepping only {a:.3} s = {:.0}x real time ({:.0} % less than above), \
                 recorded {b:.3} s = {:.0}x ({:.0} % less)",
                span / a,
                100.0 * (stepping - a) / stepping,
                span / b,
                100.0 * (recorded - b) / recorded,
            ),
            (a, b) => {
                for e in [a.err(), b.err()].into_iter().flatten() {
                    println!("  {label}: failed: {e}");
                }
            }
        }
    }
}

/// Seconds for `steps` macro steps of the master (initialization not timed).
pub fn time_master(sc: &LoadedScenario, slaves: Vec<Box<dyn Slave>>) -> Result<f64, String> {
    let mut sim = sc.simulation(slaves).map_err(|e| e.to_string())?;
    sim.set_recording(false);
    sim.initialize().map_err(|e| e.to_string())?;
    let t = Instant::now();
    for _ in 0..sim.n_steps() {
        sim.step().map_err(|e| e.to_string())?;
    }
    Ok(t.elapsed().as_secs_f64())
}

fn best(repeat: usize, mut f: impl FnMut() -> Result<f64, String>) -> Result<f64, String> {
    let mut b = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        b = b.min(f()?);
    }
    Ok(b)
}

/// The peers `python/bench_peers.py` knows (its `PEERS`).
const PEERS: [&str; 2] = ["fmpy", "ecos"];

/// Rounds of the chain timing in which the peers run too.
const PEER_ROUNDS: usize = 3;

/// One peer's result from `python/bench_peers.py`: seconds per FMU-step, or why none.
type PeerFigure = Result<f64, String>;

/// Best of each peer over rounds of [`time_peers`] (a round's error if it never succeeded).
fn merge_peers(best: &mut Vec<(String, PeerFigure)>, round: Vec<(String, PeerFigure)>) {
    if best.is_empty() {
        *best = round;
        return;
    }
    for ((_, b), (_, r)) in best.iter_mut().zip(round) {
        match (&*b, r) {
            (Ok(x), Ok(y)) => *b = Ok(x.min(y)),
            (Err(_), Ok(y)) => *b = Ok(y),
            _ => {}
        }
    }
}

/// Runs `python/bench_peers.py` once on the chain; (peer, figure) in the order asked. A peer
/// that is not installed (or no Python at all) is a figure "not installed", not a failure.
fn time_peers(args: &Args, osc: &Path, n: usize) -> Vec<(String, PeerFigure)> {
    let peers: Vec<String> = args
        .peers
        .split(',')
        .filter(|p| !p.is_empty())
        .map(str::to_string)
        .collect();
    if peers.is_empty() {
        return Vec::new();
    }
    let root = crate::package::workspace_root();
    let python = args
        .python
        .clone()
        .unwrap_or_else(|| root.join(".venv").join("bin").join("python"));
    let all = |why: String| {
        peers
            .iter()
            .map(|p| (p.clone(), Err(why.clone())))
            .collect()
    };
    if !python.is_file() {
        return all(format!("not installed (no Python at {})", python.display()));
    }
    let out = std::process::Command::new(&python)
        .arg(root.join("python").join("bench_peers.py"))
        .arg(osc)
        .args([
            "--chain",
            &n.to_string(),
            "--steps",
            &args.steps.to_string(),
        ])
        .args(["--repeat", "1"])
        .args(["--step-size", &H.to_string(), "--peers", &args.peers])
        .stderr(std::process::Stdio::inherit())
        .output();
    let out = match out {
        Err(e) => return all(format!("failed: cannot run {}: {e}", python.display())),
        Ok(o) if !o.status.success() => {
            return all(format!("failed: bench_peers.py exited with {}", o.status))
        }
        Ok(o) => o,
    };
    let json: serde_json::Value = match serde_json::from_slice(&out.stdout) {
        Ok(v) => v,
        Err(e) => return all(format!("failed: bench_peers.py printed no JSON ({e})")),
    };
    peers
        .iter()
        .map(|p| {
            let r = &json["peers"][p];
            let fig = match r["status"].as_str() {
                Some("ok") => r["ns_per_fmu_step"]
                    .as_f64()
                    .map(|x| x * 1e-9)
                    .ok_or_else(|| "failed: no ns_per_fmu_step".to_string()),
                Some("not installed") => Err("not installed".to_string()),
                Some(s) => Err(format!("{s}: {}", r["error"].as_str().unwrap_or("?"))),
                None => Err("failed: missing from bench_peers.py's output".to_string()),
            };
            let label = match r["version"].as_str() {
                Some(v) => format!("{p} {v}"),
                None => p.clone(),
            };
            (label, fig)
        })
        .collect()
}

fn ns(x: f64) -> String {
    format!("{:.1} ns", x * 1e9)
}

/// Entry point of `harness bench`; returns the process exit code.
pub fn main(args: Args) -> std::process::ExitCode {
    cosim::fmi2::logging::install(true);
    if cfg!(debug_assertions) {
        println!(
            "note: a debug build; run `cargo run --release -p harness -- bench` for the figures"
        );
    }
    if let Some(p) = args
        .peers
        .split(',')
        .find(|p| !p.is_empty() && !PEERS.contains(p))
    {
        eprintln!(
            "error: --peers: unknown peer `{p}` (known: {}; empty for none)",
            PEERS.join(", ")
        );
        return std::process::ExitCode::from(2);
    }
    let fmu_dir = args.fmu_dir.clone().unwrap_or_else(crate::package::fmu_dir);
    let mut failed = false;
    let n = args.chain.max(1);
    let steps = args.steps;
    let fmu_steps = (n as u64 * steps) as f64;

    // 1. Master overhead.
    println!(
        "== master overhead: Gauss-Seidel chain of {n}, {steps} steps of {H} s (best of {}) ==",
        args.repeat
    );
    let mock_text = chain_scenario(n, steps, "mock");
    let mock_sc =
        LoadedScenario::parse(&mock_text, Path::new("bench-mock.json")).expect("bench scenario");
    let null = best(args.repeat, || {
        let slaves: Vec<Box<dyn Slave>> = mock_sc
            .scenario
            .fmus
            .iter()
            .map(|f| Box::new(NullSlave::new(&f.name)) as Box<dyn Slave>)
            .collect();
        time_master(&mock_sc, slaves)
    });
    let mock = best(args.repeat, || {
        let slaves: Vec<Box<dyn Slave>> = mock_sc
            .scenario
            .fmus
            .iter()
            .map(|f| {
                Box::new(MockSlave::new(&f.name, MockModel::Gain).without_record())
                    as Box<dyn Slave>
            })
            .collect();
        time_master(&mock_sc, slaves)
    });
    match (null, mock) {
        (Ok(a), Ok(b)) => {
            println!(
                "master alone (null slave, no FFI) per FMU-step: {}  (target <= 50 ns: {})",
                ns(a / fmu_steps),
                if a / fmu_steps <= 50e-9 {
                    "met"
                } else {
                    "NOT met"
                }
            );
            println!(
                "master + mock gain slave per FMU-step:          {}",
                ns(b / fmu_steps)
            );
        }
        (a, b) => {
            for e in [a.err(), b.err()].into_iter().flatten() {
                println!("mock chain failed: {e}");
            }
            failed = true;
        }
    }
    let osc = fmu_dir.join("oscillator.fmu");
    if osc.is_file() {
        let text = chain_scenario(n, steps, "oscillator.fmu");
        let sc = LoadedScenario::parse(&text, &fmu_dir.join("bench-chain.json"))
            .expect("bench scenario");
        // Interleaved, so both see the same load on a shared machine; best of each.
        // The peers too, in at most 3 of the rounds (fmpy takes seconds per round).
        let (mut master, mut raw) = (Ok(f64::INFINITY), Ok(f64::INFINITY));
        let mut peers = Vec::new();
        for round in 0..args.repeat.max(1) {
            if round < PEER_ROUNDS {
                merge_peers(&mut peers, time_peers(&args, &osc, n));
            }
            let m = cosim::run::load_fmus(&sc)
                .map_err(|e| e.to_string())
                .and_then(|sl| time_master(&sc, sl));
            let r = time_raw_chain(&osc, n, steps);
            master = master.and_then(|b: f64| m.map(|x| b.min(x)));
            raw = raw.and_then(|b: f64| r.map(|x| b.min(x)));
        }
        // The same chain with every output recorded to CSV (interleaved with stepping
        // only, so both see the same load).
        let rec_text = chain_scenario_recorded(n, steps, "oscillator.fmu", true);
        let rec_sc = LoadedScenario::parse(&rec_text, &fmu_dir.join("bench-chain.json"))
            .expect("bench scenario");
        // `harness run` of the same chain without recording (its results: nothing), for
        // what that path costs besides the recording (the FMUs' teardown, summary, staging).
        let (mut plain, mut recorded) = (Ok(f64::INFINITY), Ok(f64::INFINITY));
        let (mut plain_run, mut plain_step) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..args.repeat.max(1) {
            let p = cosim::run::load_fmus(&rec_sc)
                .map_err(|e| e.to_string())
                .and_then(|sl| time_master(&rec_sc, sl));
            let r = time_recorded(&rec_sc).map(|(s, _)| s);
            if let Ok((s, _)) = time_recorded(&sc) {
                plain_run = plain_run.min(s);
            }
            if let Ok(s) = cosim::run::load_fmus(&sc)
                .map_err(|e| e.to_string())
                .and_then(|sl| time_master(&sc, sl))
            {
                plain_step = plain_step.min(s);
            }
            plain = plain.and_then(|b: f64| p.map(|x| b.min(x)));
            recorded = recorded.and_then(|b: f64| r.map(|x| b.min(x)));
        }
        match (plain, recorded) {
            (Ok(p), Ok(r)) => {
                // Both `harness run` timings hold the FMUs' teardown and the run's own
                // bookkeeping; the stepping timing does not. Without them:
                let overhead = (plain_run - plain_step).max(0.0);
                let r = (r - overhead).max(p);
                println!(
                    "chain with every output recorded (CSV) per FMU-step: {} against {} stepping only: {}",
                    ns(r / fmu_steps),
                    ns(p / fmu_steps),
                    recording_ratio(p, r)
                );
                println!(
                    "  (left out of the recorded run: {} per FMU-step that `harness run` of the chain spends without recording beyond its stepping: the FMUs' teardown, summary, result folder)",
                    ns(overhead / fmu_steps)
                );
                recording_breakdown(&rec_sc, fmu_steps, p, args.repeat);
            }
            (p, r) => {
                for e in [p.err(), r.err()].into_iter().flatten() {
                    println!("recorded chain failed: {e}");
                }
                failed = true;
            }
        }
        let single = best(args.repeat, || time_single(&osc, steps));
        match (master, raw, single) {
            (Ok(m), Ok(r), Ok(s1)) => {
                println!("oscillator FMU step alone (fmi2DoStep only):   {}", ns(s1));
                println!(
                    "bare fmi-crate loop per FMU-step (set/step/get): {}",
                    ns(r / fmu_steps)
                );
                println!(
                    "master per FMU-step:                          {}",
                    ns(m / fmu_steps)
                );
                let over = (m - r) / fmu_steps;
                println!(
                    "master overhead per FMU-step (master - bare):  {}  (difference of two timings; noisy)",
                    ns(over)
                );
                let ours = [
                    ("master", m / fmu_steps),
                    ("bare fmi-crate loop", r / fmu_steps),
                ];
                println!(
                    "-- peers on the same chain, this run (best of {}) --",
                    args.repeat.clamp(1, PEER_ROUNDS)
                );
                for (peer, fig) in peers {
                    match fig {
                        Ok(p) => {
                            let ratios: Vec<String> = ours
                                .iter()
                                .map(|(name, x)| format!("{name} {:.1}x faster", p / x))
                                .collect();
                            let target = if peer.starts_with("ecos") {
                                let met = p / ours[0].1 >= 5.0;
                                format!(
                                    " (target master >= 5x: {})",
                                    if met { "met" } else { "NOT met" }
                                )
                            } else {
                                String::new()
                            };
                            println!(
                                "{peer} per FMU-step: {}: {}{target}",
                                ns(p),
                                ratios.join(", ")
                            );
                        }
                        Err(why) => println!("{peer}: {why}"),
                    }
                }
            }
            (m, r, s1) => {
                for e in [m.err(), r.err(), s1.err()].into_iter().flatten() {
                    println!("oscillator chain failed: {e}");
                }
                failed = true;
            }
        }
    } else {
        println!(
            "{} is missing: build the FMUs with `cargo run -p harness -- package`",
            osc.display()
        );
        failed = true;
    }

    // 2. Plant and controller step cost.
    println!("== FMU step cost through the fmi crate, {steps} steps of {H} s, inputs at their start values ==");
    for name in ["mrd_aas_plant", "mrd_aas_controller"] {
        let p = fmu_dir.join(format!("{name}.fmu"));
        if !p.is_file() {
            println!(
                "{name}: {} is missing (build with `cargo run -p harness -- package`)",
                p.display()
            );
            failed = true;
            continue;
        }
        match best(args.repeat, || time_single(&p, steps)) {
            Ok(t) => println!("{name}: {} per step ({:.0}x real time alone)", ns(t), H / t),
            Err(e) => {
                println!("{name}: failed: {e}");
                failed = true;
            }
        }
    }

    // 3. Closed loop.
    let scenario = args.scenario.clone().unwrap_or_else(|| {
        crate::package::workspace_root()
            .join("scenarios")
            .join("fig6a_tau3.json")
    });
    println!("== closed loop: {} ==", scenario.display());
    match LoadedScenario::read(&scenario) {
        Err(e) => {
            println!("cannot read the scenario: {e}");
            failed = true;
        }
        Ok(sc) => {
            let span = sc.scenario.stop_time - sc.scenario.start_time;
            let no_rec = best(args.repeat, || {
                time_master(&sc, cosim::run::load_fmus(&sc).map_err(|e| e.to_string())?)
            });
            // run_loaded as `harness run` does it (CSV, metrics, summary); the FMUs'
            // initialization is reported apart.
            let mut init_s = f64::INFINITY;
            let with_rec = best(args.repeat.min(3), || {
                let (s, init) = time_recorded(&sc)?;
                init_s = init_s.min(init);
                Ok(s)
            });
            match (no_rec, with_rec) {
                (Ok(a), Ok(b)) => {
                    println!(
                        "{span} s simulated, initialization (FMUs' set-up) {init_s:.3} s, then:"
                    );
                    println!(
                        "  stepping only (no recording):             {a:.3} s = {:.0}x real time",
                        span / a
                    );
                    println!(
                        "  stepping + CSV of all outputs + metrics:  {b:.3} s = {:.0}x real time (target >= 500x: {})",
                        span / b,
                        if span / b >= 500.0 { "met" } else { "NOT met" }
                    );
                    println!("  {}", recording_ratio(a, b));
                    road_variants(&sc, args.repeat, span, a, b);
                }
                (a, b) => {
                    for e in [a.err(), b.err()].into_iter().flatten() {
                        println!("closed loop failed: {e}");
                    }
                    failed = true;
                }
            }
        }
    }
    std::process::ExitCode::from(if failed { 1 } else { 0 })
}
