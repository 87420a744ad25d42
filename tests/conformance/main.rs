//! The Exporter section of shared/spec/fmi2-conformance.md, one test per line where a
//! line is testable, run against the packaged test FMU `oscillator` through its C ABI
//! exactly as a foreign host would load it.
//!
//! One module per topic: `instantiation`, `state_machine`, `stepping`, `independence`,
//! `hostile` (issue 16's hostile host).

mod hostile;
mod independence;
mod instantiation;
mod state_machine;
mod stepping;

use mrd_aas::*;
use std::process::{Command, Output};

fn osc() -> Fmu {
    Fmu::open("oscillator")
}

/// Outputs of an instance stepped `n` times by 1 ms with input F = 0.3.
fn trajectory(f: &Fmu, c: Component, n: usize) -> Vec<[f64; 3]> {
    let vrs = [f.vr("x"), f.vr("v"), f.vr("a")];
    let mut out = Vec::new();
    assert_eq!(f.set_real(c, &[f.vr("F")], &[0.3]), OK);
    for k in 0..n {
        assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
        let (s, v) = f.get_real(c, &vrs);
        assert_eq!(s, OK);
        out.push([v[0], v[1], v[2]]);
    }
    out
}

/// A ready instance whose first step panicked inside the model (the test FMU's
/// `panic_in_step` hook), so the step answered fmi2Fatal.
fn stepped_into_a_panic(f: &Fmu, sink: &LogSink) -> Component {
    let c = f.ready("panic", sink, None);
    let flag = f.vr("panic_in_step");
    assert_eq!(
        unsafe { (f.fmi.fmi2SetBoolean)(c, &flag, 1, [1].as_ptr()) },
        OK
    );
    assert_eq!(f.do_step(c, 0.0, 1e-3), FATAL);
    c
}

/// Re-runs this test binary on the one test `test` of `module` (its `module_path!()`) in a
/// child process with `env` set, so that what the test measures (stderr, resident memory)
/// is the child's own.
fn rerun_alone(module: &str, test: &str, env: &[(&str, &str)]) -> Output {
    // libtest names a test by its path below the crate root.
    let path = match module.split_once("::") {
        Some((_, below)) => format!("{below}::{test}"),
        None => test.to_string(),
    };
    Command::new(std::env::current_exe().unwrap())
        .args(["--exact", &path, "--nocapture", "--test-threads=1"])
        .envs(env.iter().copied())
        .output()
        .unwrap()
}
