//! The lag each coupling scheme adds, and the delay on top of it, measured with
//! direct-feedthrough mock slaves (`y = u` after each step, with `u` held over the step)
//! fed by the ramp `s(t) = t`: the lag of a column is `(t - y(t)) / h` steps.

use cosim::testing::{MockModel, MockSlave};
use cosim::Cell;
use cosim::{LoadedScenario, Slave};
use std::path::Path;

const H: f64 = 0.001;

/// Slaves for a scenario whose `path`s name mock models ("gain", "integrator").
fn mocks(sc: &LoadedScenario) -> Vec<Box<dyn Slave>> {
    sc.scenario
        .fmus
        .iter()
        .map(|f| {
            let model = match f.path.as_str() {
                "gain" => MockModel::Gain,
                "integrator" => MockModel::Integrator,
                p => panic!("unknown mock {p}"),
            };
            Box::new(MockSlave::new(&f.name, model)) as Box<dyn Slave>
        })
        .collect()
}

/// A chain of `n` unit gains `m0 -> m1 -> ...`, the ramp into `m0.u`, recording `m{n-1}.y`.
fn chain(
    n: usize,
    scheme: &str,
    order: &[usize],
    delay_on_last: Option<&str>,
    stop: f64,
) -> String {
    let fmus: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"name": "m{i}", "path": "gain"}}"#))
        .collect();
    let conns: Vec<String> = (1..n)
        .map(|i| {
            let d = if i == n - 1 {
                delay_on_last
                    .map(|d| format!(r#", "delay": {d}"#))
                    .unwrap_or_default()
            } else {
                String::new()
            };
            format!(r#"{{"from": "m{}.y", "to": "m{i}.u"{d}}}"#, i - 1)
        })
        .collect();
    let order: Vec<String> = order.iter().map(|i| format!("\"m{i}\"")).collect();
    format!(
        r#"{{
  "fmus": [{}],
  "stop_time": {stop}, "step": {H},
  "coupling": {{"scheme": "{scheme}", "order": [{}]}},
  "connections": [{}],
  "signals": [{{"to": "m0.u", "expr": "t"}}],
  "record": ["m{}.y"]
}}"#,
        fmus.join(", "),
        order.join(", "),
        conns.join(", "),
        n - 1
    )
}

/// `(t, y)` of the first recorded column at every row, final row included.
fn run(text: &str) -> Vec<(f64, f64)> {
    let sc = LoadedScenario::parse(text, Path::new("lag.json")).unwrap();
    let mut sim = sc.simulation(mocks(&sc)).unwrap();
    sim.initialize().unwrap();
    let mut out = Vec::new();
    let real = |c: &Cell| match c {
        Cell::Real(x) => *x,
        other => panic!("{other:?}"),
    };
    for k in 0..sim.n_steps() {
        sim.step().unwrap();
        out.push((sim.time(k), real(&sim.row()[0])));
    }
    sim.final_row().unwrap();
    out.push((sim.time(sim.n_steps()), real(&sim.row()[0])));
    out
}

/// The lag in steps at every row after `skip` rows (the chain has filled by then).
fn lags(rows: &[(f64, f64)], skip: usize) -> Vec<f64> {
    rows[skip..].iter().map(|(t, y)| (t - y) / H).collect()
}

fn assert_lag(rows: &[(f64, f64)], skip: usize, expected: f64) {
    for (i, l) in lags(rows, skip).iter().enumerate() {
        assert!(
            (l - expected).abs() < 1e-6,
            "row {}: lag {l} steps, expected {expected}",
            i + skip
        );
    }
}

#[test]
fn jacobi_adds_one_step_per_hop() {
    for n in 1..=4 {
        let order: Vec<usize> = (0..n).collect();
        let rows = run(&chain(n, "jacobi", &order, None, 0.1));
        // Before the ramp reaches the end of the chain the output is the initial 0.
        for (t, y) in &rows[..n] {
            assert_eq!(*y, 0.0, "t = {t}");
        }
        assert_lag(&rows, n, n as f64);
    }
}

#[test]
fn jacobi_lag_does_not_depend_on_the_call_order() {
    let a = run(&chain(3, "jacobi", &[0, 1, 2], None, 0.05));
    let b = run(&chain(3, "jacobi", &[2, 0, 1], None, 0.05));
    assert_eq!(a, b);
}

#[test]
fn gauss_seidel_in_order_adds_no_lag() {
    for n in 1..=4 {
        let order: Vec<usize> = (0..n).collect();
        let rows = run(&chain(n, "gauss-seidel", &order, None, 0.1));
        // Only the one step every CS output needs (its input is held over the step).
        assert_lag(&rows, 1, 1.0);
    }
}

#[test]
fn gauss_seidel_against_the_order_adds_one_step_per_hop() {
    let rows = run(&chain(3, "gauss-seidel", &[2, 1, 0], None, 0.1));
    assert_lag(&rows, 3, 3.0);
}

#[test]
fn whole_step_delay_adds_exactly_its_steps() {
    let rows = run(&chain(
        2,
        "gauss-seidel",
        &[0, 1],
        Some(r#"{"steps": 5}"#),
        0.1,
    ));
    assert_lag(&rows, 6, 6.0);
    // Before the delayed ramp arrives the receiver sees the sender's initial value.
    assert!(rows[..6].iter().all(|(_, y)| *y == 0.0));
    let rows = run(&chain(2, "jacobi", &[0, 1], Some(r#"{"steps": 5}"#), 0.1));
    assert_lag(&rows, 7, 7.0);
}

#[test]
fn constant_delay_in_seconds_interpolates_between_points() {
    // 2.5 ms at 1 ms: half-way between two recorded points; a ramp interpolates exactly.
    let rows = run(&chain(2, "gauss-seidel", &[0, 1], Some("0.0025"), 0.1));
    assert_lag(&rows, 4, 3.5);
    // 10 ms is a whole number of steps: exact samples, no interpolation error.
    let rows = run(&chain(2, "gauss-seidel", &[0, 1], Some("0.010"), 0.1));
    for (t, y) in &rows[11..] {
        let k = (t / H).round();
        assert_eq!(*y, (k - 11.0) * H, "t = {t}");
    }
}

#[test]
fn time_varying_delay_follows_tau_of_t() {
    // y_B(t) = s(t - h - tau1(t)) = t - h - tau1(t) once t > h + tau1(t).
    let rows = run(&chain(2, "gauss-seidel", &[0, 1], Some("\"tau1\""), 2.0));
    let mut checked = 0;
    for (t, y) in &rows {
        let expected = t - H - cosim::expr::tau1(*t);
        if expected > 0.0 {
            assert!((y - expected).abs() < 1e-12, "t = {t}: {y} vs {expected}");
            checked += 1;
        } else {
            assert_eq!(*y, 0.0, "t = {t}");
        }
    }
    assert!(checked > 1900);
}

#[test]
fn delay_expression_with_math_functions() {
    let rows = run(&chain(
        2,
        "gauss-seidel",
        &[0, 1],
        Some(r#""0.010 + 0.005*math::sin(math::pi*t)""#),
        1.0,
    ));
    let rows2 = run(&chain(2, "gauss-seidel", &[0, 1], Some("\"tau1\""), 1.0));
    assert_eq!(rows, rows2);
}

#[test]
fn ring_buffer_is_sized_from_the_sampled_expression() {
    let text = chain(2, "gauss-seidel", &[0, 1], Some("\"tau3\""), 1.0);
    let sc = LoadedScenario::parse(&text, Path::new("lag.json")).unwrap();
    let sim = sc.simulation(mocks(&sc)).unwrap();
    let c = &sim.connections()[0];
    // tau3 <= 35 ms; over 0..1 s its largest sampled value is below 35 ms, so 35 steps.
    let max_tau = (0..=1000)
        .map(|k| cosim::expr::tau3(k as f64 * H))
        .fold(0.0f64, f64::max);
    assert_eq!(c.delay_capacity_steps, Some((max_tau / H).ceil() as u64));
    assert_eq!(c.extra_lag_steps, 0);
}

#[test]
fn delay_beyond_its_declared_bound_stops_the_run_with_a_clear_error() {
    let text = chain(
        2,
        "gauss-seidel",
        &[0, 1],
        Some(r#"{"expr": "0.010 + 0.01*t", "max_delay": 0.012}"#),
        1.0,
    );
    let sc = LoadedScenario::parse(&text, Path::new("lag.json")).unwrap();
    let mut sim = sc.simulation(mocks(&sc)).unwrap();
    sim.initialize().unwrap();
    let mut err = None;
    for _ in 0..sim.n_steps() {
        if let Err(e) = sim.step() {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("the delay passes 12 ms at t = 0.2 s");
    let msg = e.to_string();
    assert!(msg.contains("connections[0]"), "{msg}");
    assert!(msg.contains("max_delay"), "{msg}");
    // It fails as soon as tau(t_s) > 12 ms: t_s > 0.2 s (with rounding at the boundary).
    assert!((e.time() - 0.2).abs() <= 2.0 * H, "{}", e.time());
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn negative_delay_is_refused_before_the_run() {
    let text = chain(2, "gauss-seidel", &[0, 1], Some(r#""0.001 - 0.01*t""#), 1.0);
    let sc = LoadedScenario::parse(&text, Path::new("lag.json")).unwrap();
    let err = sc.simulation(mocks(&sc)).err().expect("refused");
    let msg = err.to_string();
    assert!(msg.contains("connections[0].delay"), "{msg}");
    assert!(msg.contains(">= 0"), "{msg}");
}
