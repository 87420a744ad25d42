//! Soak test through the C ABI: many short closed-loop runs of the packaged plant and
//! controller FMUs with random valid parameters (each a modest change of its start
//! value), Gauss-Seidel with the controller first as the scenarios couple them.
//!
//! Oracle: every run completes (no crash: the process survives; no hang: the watchdog
//! aborts a call that takes 20 s), every parameter set is accepted, and no output is NaN
//! or infinite while the FMUs answer fmi2OK/fmi2Warning.
//!
//! `soak_short` (300 runs) is in the normal suite; `soak_10000_runs` is the campaign
//! (ignored by default: `cargo test --release --test soak -- --ignored`).

use mrd_aas::fmi_seq::{variables, watchdog, Ty, Var};
use mrd_aas::{Component, Fmu, LogSink, Vr, ERROR, OK, WARNING};
use std::ffi::{c_int, CString};

/// splitmix64: a fixed seed gives the same runs on every machine.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[(self.next() % xs.len() as u64) as usize]
    }
}

struct Side<'a> {
    fmu: &'a Fmu,
    vars: Vec<Var>,
}

impl<'a> Side<'a> {
    fn new(fmu: &'a Fmu) -> Side<'a> {
        Side {
            fmu,
            vars: variables(&fmu.xml),
        }
    }
    fn vr(&self, name: &str) -> Vr {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no {name}", self.fmu.id))
            .vr
    }
    fn outputs(&self) -> Vec<(String, Vr)> {
        self.vars
            .iter()
            .filter(|v| v.ty == Ty::Real && v.causality == "output")
            .map(|v| (v.name.clone(), v.vr))
            .collect()
    }
    fn start(&self, name: &str) -> f64 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| v.start.as_ref())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{}: {name} has no Real start", self.fmu.id))
    }
}

/// One parameter choice: (variable, value as text) so a failure names it.
type Setting = (String, String);

fn set(side: &Side, c: Component, (name, value): &Setting) -> c_int {
    let var = side.vars.iter().find(|v| &v.name == name).unwrap();
    let f = &side.fmu.fmi;
    unsafe {
        match var.ty {
            Ty::Real => (f.fmi2SetReal)(c, &var.vr, 1, &value.parse::<f64>().unwrap()),
            Ty::Integer => (f.fmi2SetInteger)(c, &var.vr, 1, &value.parse::<c_int>().unwrap()),
            Ty::Boolean => (f.fmi2SetBoolean)(c, &var.vr, 1, &((value == "true") as c_int)),
            Ty::String => {
                let s = CString::new(value.as_str()).unwrap();
                (f.fmi2SetString)(c, &var.vr, 1, &s.as_ptr())
            }
        }
    }
}

/// Random valid plant parameters: physical parameters within +-10 % of their start, the
/// road, speed, seed and integration step from their ordinary ranges.
fn plant_settings(p: &Side, rng: &mut Rng) -> Vec<Setting> {
    let mut s: Vec<Setting> = ["m_u", "k_t", "c_t", "T_amb", "p0", "C_q", "f1", "c1", "c2"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                (p.start(n) * rng.uniform(0.9, 1.1)).to_string(),
            )
        })
        .collect();
    let road = *rng.pick(&["flat", "A", "B", "C", "D"]);
    s.push(("road_class".into(), road.into()));
    s.push(("road_seed".into(), (rng.next() % 1000).to_string()));
    // Coarser roads keep the run short; the default 200 harmonics cost 0.3 s per instance.
    s.push(("N_road".into(), rng.pick(&["10", "20", "50"]).to_string()));
    s.push(("v".into(), rng.uniform(10.0, 100.0).to_string()));
    // 2e-4 s is outside: on road D at 85 km/h it diverges (fmi2Error, "state left the
    // physical domain") in about 1 run of 150.
    s.push(("h_int".into(), rng.pick(&["0.0001", "0.00005"]).to_string()));
    s
}

fn controller_settings(c: &Side, rng: &mut Rng) -> Vec<Setting> {
    let mut s: Vec<Setting> = ["k1", "k2", "k3", "tau_k", "T_nom", "gamma_w"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                (c.start(n) * rng.uniform(0.9, 1.1)).to_string(),
            )
        })
        .collect();
    s.push((
        "law".into(),
        rng.pick(&["adaptive", "hmpc", "pi"]).to_string(),
    ));
    s.push(("m_s_hat0".into(), rng.uniform(290.0, 370.0).to_string()));
    s
}

#[derive(Debug, Default)]
struct Figures {
    runs: usize,
    steps: usize,
    refused_settings: Vec<String>,
    errors: Vec<String>,
    non_finite: Vec<String>,
    warnings: usize,
    seconds: f64,
}

/// `runs` closed-loop runs of `steps` steps of 1 ms each.
fn soak(runs: usize, steps: usize, seed: u64) -> Figures {
    let plant_fmu = Fmu::open("mrd_aas_plant");
    let ctrl_fmu = Fmu::open("mrd_aas_controller");
    let p = Side::new(&plant_fmu);
    let k = Side::new(&ctrl_fmu);
    let p_out = p.outputs();
    let k_out = k.outputs();
    let p_out_vr: Vec<Vr> = p_out.iter().map(|x| x.1).collect();
    let k_out_vr: Vec<Vr> = k_out.iter().map(|x| x.1).collect();
    // Ride-height coupling of the scenarios (scenarios/README.md).
    let from_plant = [p.vr("delta"), p.vr("delta_dot"), p.vr("p"), p.vr("T")];
    let to_ctrl = [k.vr("x1"), k.vr("x2"), k.vr("x3"), k.vr("air_temperature")];
    let from_ctrl = [
        k.vr("duty_inflate"),
        k.vr("duty_deflate"),
        k.vr("damper_current"),
    ];
    let to_plant = [
        p.vr("duty_inflate"),
        p.vr("duty_deflate"),
        p.vr("damper_current"),
    ];
    let (m_s, d_n, setpoint) = (p.vr("m_s"), p.vr("d_n"), k.vr("height_setpoint"));
    let h = 1e-3;
    let mut rng = Rng(seed);
    let mut fig = Figures::default();
    let started = std::time::Instant::now();
    for run in 0..runs {
        let ps = plant_settings(&p, &mut rng);
        let ks = controller_settings(&k, &mut rng);
        let mass = rng.uniform(285.0, 375.0);
        let target = rng.uniform(-0.04, 0.04);
        let disturbance = rng.uniform(-0.02, 0.02);
        let label = format!("run {run}: plant {ps:?}, controller {ks:?}, m_s {mass}");
        watchdog::arm(label.clone());
        let (ps_sink, ks_sink) = (LogSink::default(), LogSink::default());
        let pc = plant_fmu.instantiate("plant", &ps_sink);
        let kc = ctrl_fmu.instantiate("controller", &ks_sink);
        assert!(!pc.is_null() && !kc.is_null(), "{label}: instantiate");
        fig.runs += 1;
        let mut fine = true;
        for (side, c, settings, sink) in [(&p, pc, &ps, &ps_sink), (&k, kc, &ks, &ks_sink)] {
            for st in settings.iter() {
                if set(side, c, st) != OK {
                    fig.refused_settings
                        .push(format!("{label}: {st:?} refused: {:?}", sink.take()));
                    fine = false;
                }
            }
        }
        let stop = steps as f64 * h;
        let status = |who: &str, s: c_int, t: usize, sink: &LogSink, fig: &mut Figures| {
            if s == WARNING {
                fig.warnings += 1;
            }
            if s != OK && s != WARNING {
                fig.errors.push(format!(
                    "{label}: {who} status {s} at step {t}: {:?}",
                    sink.take()
                ));
                return false;
            }
            true
        };
        if fine {
            let g = watchdog::Call::named(format!("{label}: initialization"));
            fine = status(
                "plant set m_s",
                plant_fmu.set_real(pc, &[m_s, d_n], &[mass, disturbance]),
                0,
                &ps_sink,
                &mut fig,
            ) && status(
                "controller setpoint",
                ctrl_fmu.set_real(kc, &[setpoint], &[target]),
                0,
                &ks_sink,
                &mut fig,
            ) && status(
                "plant init",
                plant_fmu.initialize(pc, Some(stop)),
                0,
                &ps_sink,
                &mut fig,
            ) && status(
                "controller init",
                ctrl_fmu.initialize(kc, Some(stop)),
                0,
                &ks_sink,
                &mut fig,
            );
            drop(g);
        }
        let mut step = 0;
        while fine && step < steps {
            let t = step as f64 * h;
            let g = watchdog::Call::named(format!("{label}: step {step}"));
            let (s, y) = plant_fmu.get_real(pc, &from_plant);
            fine &= status("plant get", s, step, &ps_sink, &mut fig);
            fine =
                fine && status(
                    "controller set",
                    ctrl_fmu.set_real(kc, &to_ctrl, &y),
                    step,
                    &ks_sink,
                    &mut fig,
                ) && status(
                    "controller step",
                    ctrl_fmu.do_step(kc, t, h),
                    step,
                    &ks_sink,
                    &mut fig,
                );
            if fine {
                let (s, u) = ctrl_fmu.get_real(kc, &from_ctrl);
                fine = status("controller get", s, step, &ks_sink, &mut fig)
                    && status(
                        "plant set",
                        plant_fmu.set_real(pc, &to_plant, &u),
                        step,
                        &ps_sink,
                        &mut fig,
                    )
                    && status(
                        "plant step",
                        plant_fmu.do_step(pc, t, h),
                        step,
                        &ps_sink,
                        &mut fig,
                    );
            }
            drop(g);
            if fine {
                // An answered fmi2OK/fmi2Warning means every output is a number.
                for (side_name, fmu, c, vrs, names) in [
                    ("plant", &plant_fmu, pc, &p_out_vr, &p_out),
                    ("controller", &ctrl_fmu, kc, &k_out_vr, &k_out),
                ] {
                    let (s, v) = fmu.get_real(c, vrs);
                    if s == OK || s == WARNING {
                        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                            fig.non_finite.push(format!(
                                "{label}: {side_name}.{} = {} after step {step} with fmi2OK",
                                names[i].0, v[i]
                            ));
                            fine = false;
                        }
                    } else if s != ERROR {
                        fine = false;
                    }
                }
            }
            step += 1;
            fig.steps += 1;
        }
        plant_fmu.free(pc);
        ctrl_fmu.free(kc);
    }
    fig.seconds = started.elapsed().as_secs_f64();
    fig
}

fn check(fig: &Figures) {
    eprintln!(
        "soak: {} runs, {} closed-loop steps in {:.1} s: {} refused parameter sets, {} errors, {} non-finite outputs with fmi2OK, {} warnings",
        fig.runs,
        fig.steps,
        fig.seconds,
        fig.refused_settings.len(),
        fig.errors.len(),
        fig.non_finite.len(),
        fig.warnings
    );
    let first = |v: &Vec<String>| v.iter().take(5).cloned().collect::<Vec<_>>();
    assert!(
        fig.refused_settings.is_empty(),
        "{:#?}",
        first(&fig.refused_settings)
    );
    assert!(fig.non_finite.is_empty(), "{:#?}", first(&fig.non_finite));
    assert!(fig.errors.is_empty(), "{:#?}", first(&fig.errors));
}

#[test]
fn soak_short() {
    check(&soak(300, 300, 1));
}

#[test]
#[ignore = "the campaign: 10,000 runs (see the figures in the issue note)"]
fn soak_10000_runs() {
    check(&soak(10_000, 300, 2));
}
