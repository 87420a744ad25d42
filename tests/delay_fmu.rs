//! The delay FMU (`mrd_aas_delay`) through the C ABI: its timing contract (inputs set
//! before a step are the values at its end), interpolation, the value before the start,
//! the two modes, and bad delays (negative, NaN, above `max_delay`, a changed step size)
//! as fmi2Error with a log line naming the value and the time. Values worked out by hand.

use mrd_aas::*;
use std::ffi::c_void;

const H: f64 = 0.001;

struct Delay {
    fmu: Fmu,
}

impl Delay {
    fn new() -> Self {
        Delay {
            fmu: Fmu::open("mrd_aas_delay"),
        }
    }

    /// An instance with `strings` (tau_expr, mode) and `reals` (max_delay, inputs) set
    /// before initialization; `u1` starts at `u0`.
    fn instance(
        &self,
        sink: &LogSink,
        strings: &[(&str, &str)],
        reals: &[(&str, f64)],
    ) -> Component {
        let f = &self.fmu;
        let c = f.instantiate("delay", sink);
        assert!(!c.is_null());
        for (name, value) in strings {
            assert_eq!(
                f.set_string(c, name, value),
                OK,
                "{name}: {:?}",
                sink.take()
            );
        }
        for (name, value) in reals {
            assert_eq!(f.set_real(c, &[f.vr(name)], &[*value]), OK, "{name}");
        }
        c
    }

    fn get(&self, c: Component, name: &str) -> f64 {
        let (s, v) = self.fmu.get_real(c, &[self.fmu.vr(name)]);
        assert_eq!(s, OK);
        v[0]
    }

    /// Sets `u1 = u` (and `tau` if given), steps from `t_k`; the status.
    fn step(&self, c: Component, k: u64, u: f64, tau: Option<f64>) -> Status {
        let f = &self.fmu;
        assert_eq!(f.set_real(c, &[f.vr("u1")], &[u]), OK);
        if let Some(tau) = tau {
            assert_eq!(f.set_real(c, &[f.vr("tau")], &[tau]), OK);
        }
        f.do_step(c, k as f64 * H, H)
    }
}

/// The ramp `u1(t_n) = n` fed one sample per step (`u1 = n + 1` before the step to
/// `t_{n+1}`), `y1` after each step.
fn ramp(d: &Delay, c: Component, steps: u64, tau: impl Fn(u64) -> Option<f64>) -> Vec<f64> {
    (0..steps)
        .map(|k| {
            assert_eq!(d.step(c, k, (k + 1) as f64, tau(k + 1)), OK);
            d.get(c, "y1")
        })
        .collect()
}

#[test]
fn a_constant_delay_of_whole_and_fractional_steps() {
    let d = Delay::new();
    let sink = LogSink::default();
    // 3 steps: y(t_n) = u(t_{n-3}) = n - 3, the initial 0 until then.
    let c = d.instance(&sink, &[("tau_expr", "0.003")], &[("max_delay", 0.01)]);
    assert_eq!(d.fmu.initialize(c, None), OK);
    let y = ramp(&d, c, 10, |_| None);
    assert_eq!(y, [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    d.fmu.free(c);
    // 2.5 steps through the input tau: halfway between samples n - 3 and n - 2.
    let c = d.instance(&sink, &[], &[("max_delay", 0.01), ("tau", 0.0025)]);
    assert_eq!(d.fmu.initialize(c, None), OK);
    let y = ramp(&d, c, 6, |_| Some(0.0025));
    assert_eq!(y, [0.0, 0.0, 0.5, 1.5, 2.5, 3.5]);
    assert_eq!(d.get(c, "tau_used"), 0.0025);
    d.fmu.free(c);
}

#[test]
fn the_value_before_the_start_is_the_input_at_initialization() {
    let d = Delay::new();
    let sink = LogSink::default();
    let c = d.instance(
        &sink,
        &[("tau_expr", "0.002")],
        &[("u1", 7.0), ("u2", -1.5)],
    );
    unsafe {
        assert_eq!((d.fmu.fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((d.fmu.fmi.fmi2EnterInitializationMode)(c), OK);
    }
    // In initialization mode the outputs follow the inputs (the value at the start).
    assert_eq!(d.get(c, "y1"), 7.0);
    assert_eq!(d.fmu.set_real(c, &[d.fmu.vr("u1")], &[8.0]), OK);
    assert_eq!(d.get(c, "y1"), 8.0);
    unsafe { assert_eq!((d.fmu.fmi.fmi2ExitInitializationMode)(c), OK) };
    assert_eq!(d.get(c, "y2"), -1.5);
    // Two steps of the initial value, then the samples 20, 30, ...
    let y: Vec<f64> = (0..4)
        .map(|k| {
            assert_eq!(d.step(c, k, 10.0 * (k + 2) as f64, None), OK);
            d.get(c, "y1")
        })
        .collect();
    assert_eq!(y, [8.0, 8.0, 20.0, 30.0]);
    d.fmu.free(c);
}

#[test]
fn causal_mode_holds_where_exact_mode_replays() {
    let d = Delay::new();
    let sink = LogSink::default();
    // The input tau jumps from 2 to 5 steps at the output time t_6.
    let tau = |n: u64| Some(if n < 6 { 0.002 } else { 0.005 });
    let mut runs = Vec::new();
    for mode in ["exact", "causal"] {
        let c = d.instance(&sink, &[("mode", mode)], &[("max_delay", 0.005)]);
        assert_eq!(d.fmu.initialize(c, None), OK);
        let y = ramp(&d, c, 12, tau);
        runs.push((y, d.get(c, "age")));
        d.fmu.free(c);
    }
    // Exact: n - 2 up to t_5 (3 at t_5), then n - 5: back to 1 at t_6.
    assert_eq!(
        runs[0].0,
        [0.0, 0.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    );
    // Causal: 3 is held until n - 5 passes it (t_9), then n - 5.
    assert_eq!(
        runs[1].0,
        [0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    );
    // Once caught up, the age of the data is the delay in both modes.
    assert!((runs[0].1 - 0.005).abs() < 1e-15 && (runs[1].1 - 0.005).abs() < 1e-15);
}

#[test]
fn the_state_restores_the_history() {
    let d = Delay::new();
    let sink = LogSink::default();
    let c = d.instance(
        &sink,
        &[("tau_expr", "tau1"), ("mode", "causal")],
        &[("max_delay", 0.02)],
    );
    assert_eq!(d.fmu.initialize(c, None), OK);
    let run = |from: u64, n: u64| -> Vec<u64> {
        (from..from + n)
            .map(|k| {
                assert_eq!(d.step(c, k, (k as f64 * 0.37).sin(), None), OK);
                d.get(c, "y1").to_bits()
            })
            .collect()
    };
    run(0, 50);
    let mut st: *mut c_void = std::ptr::null_mut();
    unsafe { assert_eq!((d.fmu.fmi.fmi2GetFMUstate)(c, &mut st), OK) };
    let bytes = d.fmu.serialize_state(c, st);
    let first = run(50, 40);
    unsafe { assert_eq!((d.fmu.fmi.fmi2SetFMUstate)(c, st), OK) };
    assert_eq!(run(50, 40), first, "fmi2SetFMUstate");
    assert_eq!(d.fmu.restore_serialized(c, &bytes), OK);
    assert_eq!(run(50, 40), first, "fmi2DeSerializeFMUstate");
    unsafe { (d.fmu.fmi.fmi2FreeFMUstate)(c, &mut st) };
    d.fmu.free(c);
}

/// Runs steps until one fails; returns its status and the error lines logged.
fn failing(
    d: &Delay,
    strings: &[(&str, &str)],
    reals: &[(&str, f64)],
    tau: impl Fn(u64) -> Option<f64>,
) -> (u64, Status, String) {
    let sink = LogSink::default();
    let c = d.instance(&sink, strings, reals);
    assert_eq!(d.fmu.initialize(c, None), OK, "{:?}", sink.take());
    for k in 0..100 {
        let s = d.step(c, k, 1.0, tau(k + 1));
        if s != OK {
            let errors: Vec<String> = sink
                .take()
                .into_iter()
                .filter(|l| l.status == ERROR)
                .map(|l| l.message)
                .collect();
            d.fmu.free(c);
            return (k, s, errors.join("\n"));
        }
    }
    panic!("no step failed");
}

#[test]
fn bad_delays_are_errors_naming_the_value_and_the_time() {
    let d = Delay::new();
    // A negative input tau at the output time t_4 = 0.004 s.
    let (k, s, log) = failing(&d, &[], &[], |n| Some(if n < 4 { 0.0 } else { -0.001 }));
    assert_eq!((k, s), (3, ERROR));
    assert!(
        log.contains("tau = -0.001 s at t = 0.004 s") && log.contains(">= 0"),
        "{log}"
    );
    // NaN from an expression (sqrt of a negative number) from t = 0.003 s.
    let (k, s, log) = failing(&d, &[("tau_expr", "math::sqrt(0.0025 - t)")], &[], |_| None);
    assert_eq!((k, s), (2, ERROR));
    assert!(log.contains("tau = NaN s at t = 0.003 s"), "{log}");
    assert!(log.contains("math::sqrt(0.0025 - t)"), "{log}");
    // Above max_delay: tau = t grows past 5.5 ms at t = 0.006 s.
    let (k, s, log) = failing(&d, &[("tau_expr", "t")], &[("max_delay", 0.0055)], |_| None);
    assert_eq!((k, s), (5, ERROR));
    assert!(
        log.contains("tau = 0.006 s at t = 0.006 s") && log.contains("max_delay = 0.0055 s"),
        "{log}"
    );
}

#[test]
fn bad_settings_are_refused_with_their_reason() {
    let d = Delay::new();
    let sink = LogSink::default();
    let c = d.fmu.instantiate("delay", &sink);
    assert_eq!(d.fmu.set_string(c, "tau_expr", "tua1"), ERROR);
    assert!(
        sink.contains("tua1") && sink.contains("tau1"),
        "{:?}",
        sink.take()
    );
    d.fmu.free(c);
    let c = d.fmu.instantiate("delay", &sink);
    assert_eq!(d.fmu.set_string(c, "mode", "replay"), ERROR);
    assert!(sink.contains("exact, causal"), "{:?}", sink.take());
    d.fmu.free(c);
    // A ring beyond the memory limit: 1e4 s at 1 ms.
    let (k, s, log) = failing(&d, &[], &[("max_delay", 1e4)], |_| None);
    assert_eq!((k, s), (0, ERROR));
    assert!(
        log.contains("max_delay = 10000 s") && log.contains("samples per channel"),
        "{log}"
    );
    // The history is indexed by a fixed step: a different one is refused.
    let c = d.instance(&sink, &[("tau_expr", "0.002")], &[]);
    assert_eq!(d.fmu.initialize(c, None), OK);
    assert_eq!(d.step(c, 0, 1.0, None), OK);
    assert_eq!(d.fmu.do_step(c, H, 2.0 * H), ERROR);
    assert!(
        sink.contains("communicationStepSize changed from 0.001 s to 0.002 s"),
        "{:?}",
        sink.take()
    );
    d.fmu.free(c);
}

#[test]
fn a_corrupted_state_is_refused_or_steps_without_a_panic() {
    // Byte flips of a real state (after 25 steps of the default profile): each is refused
    // by fmi2DeSerializeFMUstate / fmi2SetFMUstate, or accepted and then stepped; a state
    // that passed the model's checks but broke its invariants would panic (fmi2Fatal).
    let runner = mrd_aas::fmi_seq::Runner::new("mrd_aas_delay", &[], &[]);
    let blob = runner
        .state_blobs()
        .into_iter()
        .find(|(name, _)| name == "stepcomplete")
        .unwrap()
        .1;
    let f = &runner.fmu;
    let (y1, u1) = (f.vr("y1"), f.vr("u1"));
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let (mut accepted, mut stepped, cases) = (0, 0, 3000);
    for case in 0..cases {
        let mut bytes = blob.clone();
        for _ in 0..1 + next() % 4 {
            let i = (next() % bytes.len() as u64) as usize;
            bytes[i] ^= 1 << (next() % 8);
        }
        let sink = LogSink::default();
        let c = f.instantiate("corrupt", &sink);
        let s = f.restore_serialized(c, &bytes);
        assert!(s == OK || s == ERROR, "case {case}: restore answered {s}");
        if s == OK {
            accepted += 1;
            let t = unsafe {
                let mut t = 0.0;
                (f.fmi.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, &mut t);
                t
            };
            for k in 0..5 {
                let s = f.set_real(c, &[u1], &[k as f64]);
                let s2 = f.do_step(c, t + k as f64 * H, H);
                let (s3, _) = f.get_real(c, &[y1]);
                stepped += usize::from(s2 == OK);
                assert!(
                    [s, s2, s3].iter().all(|&s| s != FATAL),
                    "case {case}: {:?}",
                    sink.take()
                );
            }
        }
        f.free(c);
    }
    // Most flips land in stored values (samples, inputs): many states are accepted.
    eprintln!("{accepted} of {cases} corrupted states accepted, {stepped} steps taken");
    assert!(accepted > 0 && stepped > 0);
}
