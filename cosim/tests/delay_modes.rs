//! The two delay modes of a connection when the delay jumps from 10 to 40 ms: `exact`
//! (the default) replays 30 ms of history, `causal` holds the newest delivered sample
//! until `t - tau(t)` passes it. Mock slaves, values checked sample by sample against
//! values worked out by hand.

use cosim::testing::{MockModel, MockSlave};
use cosim::{Cell, LoadedScenario, Slave};
use std::path::Path;

const H: f64 = 0.001;
/// 10 ms while the read time is before 0.1005 s, 40 ms after (a step between 100 and 101).
const JUMP: &str = "if(t < 0.1005, 0.010, 0.040)";

/// A ramp of one unit per step (`1000*t`) into gain `m0`, its output into gain `m1`
/// through the jumping delay, Gauss-Seidel `m0` then `m1`; returns `m1.u` per row.
fn run(delay: &str) -> Vec<f64> {
    let text = format!(
        r#"{{
  "fmus": [{{"name": "m0", "path": "gain"}}, {{"name": "m1", "path": "gain"}}],
  "stop_time": 0.2, "step": {H},
  "coupling": {{"scheme": "gauss-seidel", "order": ["m0", "m1"]}},
  "connections": [{{"from": "m0.y", "to": "m1.u", "delay": {delay}}}],
  "signals": [{{"to": "m0.u", "expr": "1000*t"}}],
  "record": ["m1.u"]
}}"#
    );
    let sc = LoadedScenario::parse(&text, Path::new("modes.json")).unwrap();
    let slaves: Vec<Box<dyn Slave>> = ["m0", "m1"]
        .iter()
        .map(|n| Box::new(MockSlave::new(n, MockModel::Gain)) as Box<dyn Slave>)
        .collect();
    let mut sim = sc.simulation(slaves).unwrap();
    sim.initialize().unwrap();
    let real = |c: &Cell| match c {
        Cell::Real(x) => *x,
        other => panic!("{other:?}"),
    };
    let mut out = Vec::new();
    for _ in 0..sim.n_steps() {
        sim.step().unwrap();
        out.push(real(&sim.row()[0]));
    }
    out
}

/// What `m1` receives over step `k`, worked out by hand. The gain's output after a step
/// is its input over that step, so the sender's sample `n` (at `t_n`) is the ramp at
/// `t_{n-1}`: `n - 1` (and 0 at `t0`). `m1` reads after `m0` has stepped to `t_{k+1}`: the
/// delay is evaluated there and the position is `q = k + 1 - tau/h`; the value at `q` is
/// `q - 1`, or the initial 0 for `q <= 1`.
fn by_hand(k: usize, causal: bool) -> f64 {
    let n = k as f64 + 1.0;
    let steps = |n: f64| if n * H < 0.1005 { 10.0 } else { 40.0 };
    let mut q = n - steps(n);
    if causal {
        // The newest position delivered so far: before the jump (n <= 100) positions
        // grow by one per step, the last one at n = 100 is 90.
        q = q.max(if n > 100.0 { 90.0 } else { q });
    }
    (q - 1.0).max(0.0)
}

fn assert_by_hand(got: &[f64], causal: bool) {
    assert_eq!(got.len(), 200);
    for (k, &v) in got.iter().enumerate() {
        let expected = by_hand(k, causal);
        // The ramp's samples are 1000*t_k: k within a few ulps.
        assert!(
            (v - expected).abs() < 1e-9,
            "causal {causal}: step {k}: got {v}, expected {expected}"
        );
    }
}

#[test]
fn exact_mode_replays_history_when_the_delay_jumps() {
    let got = run(&format!(r#""{JUMP}""#));
    assert_by_hand(&got, false);
    // The step where the delay jumps: from 89 back to 60.
    assert!((got[99] - 89.0).abs() < 1e-9 && (got[100] - 60.0).abs() < 1e-9);
    // The explicit default is the same run, bit for bit.
    let explicit = run(&format!(r#"{{"expr": "{JUMP}", "mode": "exact"}}"#));
    assert_eq!(
        got.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        explicit.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn causal_mode_holds_the_newest_delivered_sample() {
    let got = run(&format!(r#"{{"expr": "{JUMP}", "mode": "causal"}}"#));
    assert_by_hand(&got, true);
    // Held at 89 from the jump until 30 steps later, then the ramp 40 steps back.
    for (k, v) in got.iter().enumerate().take(130).skip(99) {
        assert!((v - 89.0).abs() < 1e-9, "step {k}: {v}");
    }
    assert!((got[130] - 90.0).abs() < 1e-9);
    // Never older after newer.
    assert!(got.windows(2).all(|w| w[1] >= w[0]));
}

#[test]
fn modes_agree_bit_for_bit_when_the_delay_never_outruns_time() {
    // tau1 changes by at most 5*pi ms per s: t - tau1(t) always moves forward.
    let a = run(r#""tau1""#);
    let b = run(r#"{"expr": "tau1", "mode": "causal"}"#);
    assert_eq!(
        a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn a_mode_is_checked_and_belongs_to_an_expression() {
    let parse = |d: &str| {
        let text = format!(
            r#"{{"fmus": [{{"name": "m0", "path": "gain"}}, {{"name": "m1", "path": "gain"}}],
  "stop_time": 0.01, "step": {H}, "coupling": {{"scheme": "jacobi"}},
  "connections": [{{"from": "m0.y", "to": "m1.u", "delay": {d}}}]}}"#
        );
        LoadedScenario::parse(&text, Path::new("modes.json"))
            .err()
            .map(|e| e.to_string())
    };
    let e = parse(r#"{"expr": "tau1", "mode": "replay"}"#).expect("unknown mode refused");
    assert!(
        e.contains("connections[0].delay") && e.contains("replay") && e.contains("causal"),
        "{e}"
    );
    let e = parse(r#"{"steps": 3, "mode": "causal"}"#).expect("mode with steps refused");
    assert!(e.contains("\"mode\" goes with \"expr\""), "{e}");
    let ok = parse(r#"{"expr": "tau1", "max_delay": 0.02, "mode": "causal"}"#);
    assert!(ok.is_none(), "{ok:?}");
}
