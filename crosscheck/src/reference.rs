//! The plant's reference scenarios, shipped in the FMI Cross-Check layout under
//! `crosscheck/cases/<scenario>/` by `harness crosscheck <plant.fmu> --write-reference crosscheck/cases`:
//!
//! - `<model>_in.csv`: the synthetic input profiles below (piecewise linear; a repeated
//!   time is a jump),
//! - `<model>_start.txt`: the parameters that make the scenario (`name=value` lines),
//! - `<model>_ref.opt`: StartTime, StopTime, StepSize (the communication step), RelTol
//!   (0: fixed-step RK4, no tolerance), OutputIntervalLength,
//! - `<model>_ref.csv`: every output of the plant, sampled every `OutputIntervalLength`
//!   (the Cross-Check rules cap a file at 1 MB).
//!
//! Physical parameters are left at the FMU's defaults on purpose: a changed default is
//! drift too.

use super::files::{RefOptions, Table};

/// A piecewise-linear signal: `(t, v)` points in time order; a repeated time is a jump
/// (the first point there is the value before it, the last the value after it).
#[derive(Debug, Clone)]
pub struct Profile(pub Vec<(f64, f64)>);

impl Profile {
    pub fn constant(v: f64) -> Profile {
        Profile(vec![(0.0, v)])
    }

    /// The value just before (`after = false`) or just after `t`.
    pub fn at(&self, t: f64, after: bool) -> f64 {
        let p = &self.0;
        if t <= p[0].0 && !(after && t == p[0].0) {
            return p[0].1;
        }
        let last = p[p.len() - 1];
        if t > last.0 {
            return last.1;
        }
        // Points exactly at t: before -> the first of them, after -> the last.
        let first_at = p.partition_point(|q| q.0 < t);
        let past = p.partition_point(|q| q.0 <= t);
        if first_at < past {
            return if after { p[past - 1].1 } else { p[first_at].1 };
        }
        let (a, b) = (p[first_at - 1], p[first_at]);
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    }

    fn jumps_at(&self, t: f64) -> bool {
        self.0.iter().filter(|q| q.0 == t).count() > 1
    }
}

/// One reference scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: &'static str,
    pub description: &'static str,
    pub start_values: Vec<(&'static str, String)>,
    /// Input name -> profile.
    pub inputs: Vec<(&'static str, Profile)>,
    pub stop: f64,
    pub step: f64,
    pub output_interval: f64,
}

impl Scenario {
    /// The input table: one row per breakpoint time of any profile, two rows where one
    /// of them jumps.
    pub fn input_table(&self) -> Table {
        let mut times: Vec<f64> = self
            .inputs
            .iter()
            .flat_map(|(_, p)| p.0.iter().map(|q| q.0))
            .chain([0.0, self.stop])
            .filter(|t| *t >= 0.0 && *t <= self.stop)
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut table = Table::new(self.inputs.iter().map(|(n, _)| n.to_string()).collect());
        for t in times {
            let before: Vec<f64> = self.inputs.iter().map(|(_, p)| p.at(t, false)).collect();
            let after: Vec<f64> = self.inputs.iter().map(|(_, p)| p.at(t, true)).collect();
            if self.inputs.iter().any(|(_, p)| p.jumps_at(t)) && before != after {
                table.push_row(t, &before);
            }
            table.push_row(t, &after);
        }
        table
    }

    pub fn options(&self) -> RefOptions {
        RefOptions {
            start_time: Some(0.0),
            stop_time: Some(self.stop),
            step_size: Some(self.step),
            rel_tol: Some(0.0),
            abs_tol: None,
            output_interval: Some(self.output_interval),
        }
    }

    pub fn start_values(&self) -> Vec<(String, String)> {
        self.start_values
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    }
}

fn jump_pulses(pulses: &[(f64, f64, f64)]) -> Profile {
    // (on, off, value) with 0 between pulses.
    let mut p = vec![(0.0, 0.0)];
    for &(on, off, v) in pulses {
        p.extend([(on, 0.0), (on, v), (off, v), (off, 0.0)]);
    }
    Profile(p)
}

/// Inflation: 0.8 on [0.5, 1.5) s; a ramp 0 -> 0.5 over [6, 7] s held to 8 s; 0.3 on
/// [15, 16) s.
fn duty_inflate() -> Profile {
    let mut p = jump_pulses(&[(0.5, 1.5, 0.8)]).0;
    p.extend([(6.0, 0.0), (7.0, 0.5), (8.0, 0.5), (8.0, 0.0)]);
    p.extend(jump_pulses(&[(15.0, 16.0, 0.3)]).0.into_iter().skip(1));
    Profile(p)
}

/// Deflation: 0.7 on [2, 3.5) s; 0.45 on [10, 12) s; a ramp 0 -> 0.4 over [17, 18] s,
/// then off.
fn duty_deflate() -> Profile {
    let mut p = jump_pulses(&[(2.0, 3.5, 0.7), (10.0, 12.0, 0.45)]).0;
    p.extend([(17.0, 0.0), (18.0, 0.4), (18.0, 0.0)]);
    Profile(p)
}

/// Damper current: 0 A, 1 A from 1 s, a ramp to 2.5 A over [2.5, 3] s, 0.5 A from 9 s,
/// a ramp to 0 at 19 s.
fn damper_current() -> Profile {
    Profile(vec![
        (0.0, 0.0),
        (1.0, 0.0),
        (1.0, 1.0),
        (2.5, 1.0),
        (3.0, 2.5),
        (9.0, 2.5),
        (9.0, 0.5),
        (19.0, 0.0),
    ])
}

/// The paper's disturbance `0.018 cos(0.01 t)` bar/s, tabulated every 5 s (it changes by
/// 0.1 % over 20 s; the table is what both sides get).
fn disturbance(stop: f64) -> Profile {
    let n = (stop / 5.0).ceil() as usize;
    Profile(
        (0..=n)
            .map(|i| {
                let t = i as f64 * 5.0;
                (t, 0.018 * (0.01 * t).cos())
            })
            .collect(),
    )
}

/// scenarios.md's mass stages: 300 kg, 330 from 4 s, 360 from 8 s, 330 from 12 s,
/// 300 from 16 s, each change a 0.5 s ramp.
fn mass_stages() -> Profile {
    let mut p = vec![(0.0, 300.0)];
    for (t, from, to) in [
        (4.0, 300.0, 330.0),
        (8.0, 330.0, 360.0),
        (12.0, 360.0, 330.0),
        (16.0, 330.0, 300.0),
    ] {
        p.push((t, from));
        p.push((t + 0.5, to));
    }
    Profile(p)
}

/// A 30 mm plateau through `z_r_ext`: up over 50 ms from 1.2 s, held, down in 4 ms at
/// 1.5 s: faster than the wheel can fall (about 110 m/s^2 with the tire unloaded), so it
/// leaves the road for about 20 ms.
fn bump() -> Profile {
    Profile(vec![
        (0.0, 0.0),
        (1.2, 0.0),
        (1.25, 0.03),
        (1.5, 0.03),
        (1.504, 0.0),
    ])
}

fn scenario(
    name: &'static str,
    description: &'static str,
    road: &str,
    damper: &str,
    valves: &str,
    mass: Profile,
    z_r_ext: Profile,
) -> Scenario {
    let stop = 20.0;
    Scenario {
        name,
        description,
        start_values: vec![
            ("road_class", road.to_string()),
            ("road_seed", "1".to_string()),
            ("v", "40".to_string()),
            ("damper_model", damper.to_string()),
            ("valve_mode", valves.to_string()),
            ("init_mode", "static_equilibrium".to_string()),
        ],
        inputs: vec![
            ("m_s", mass),
            ("duty_inflate", duty_inflate()),
            ("duty_deflate", duty_deflate()),
            ("damper_current", damper_current()),
            ("d_n", disturbance(stop)),
            ("z_r_ext", z_r_ext),
        ],
        stop,
        step: 1e-3,
        output_interval: 0.02,
    }
}

/// Every reference scenario.
pub fn scenarios() -> Vec<Scenario> {
    let m = || Profile::constant(300.0);
    let flat = || Profile::constant(0.0);
    vec![
        scenario("flat_tanh", "flat road, tanh damper, averaged valves", "flat", "tanh", "averaged", m(), flat()),
        scenario(
            "flat_smooth_hysteretic",
            "flat road, smooth hysteretic damper, averaged valves",
            "flat",
            "smooth_hysteretic",
            "averaged",
            m(),
            flat(),
        ),
        scenario("flat_bouc_wen", "flat road, Bouc-Wen damper, averaged valves", "flat", "bouc_wen", "averaged", m(), flat()),
        scenario("classB_tanh", "class B road at 40 km/h, tanh damper, averaged valves", "B", "tanh", "averaged", m(), flat()),
        scenario(
            "classB_smooth_hysteretic",
            "class B road at 40 km/h, smooth hysteretic damper, averaged valves",
            "B",
            "smooth_hysteretic",
            "averaged",
            m(),
            flat(),
        ),
        scenario(
            "classB_bouc_wen",
            "class B road at 40 km/h, Bouc-Wen damper, averaged valves",
            "B",
            "bouc_wen",
            "averaged",
            m(),
            flat(),
        ),
        scenario(
            "flat_switching",
            "flat road, smooth hysteretic damper, switching (PWM) valves",
            "flat",
            "smooth_hysteretic",
            "switching",
            m(),
            flat(),
        ),
        scenario(
            "classB_switching",
            "class B road at 40 km/h, smooth hysteretic damper, switching (PWM) valves",
            "B",
            "smooth_hysteretic",
            "switching",
            m(),
            flat(),
        ),
        scenario(
            "classB_mass_ramp",
            "class B road at 40 km/h, smooth hysteretic damper, averaged valves, the five mass stages",
            "B",
            "smooth_hysteretic",
            "averaged",
            mass_stages(),
            flat(),
        ),
        scenario(
            "flat_bump_lift_off",
            "flat road with a 30 mm plateau through z_r_ext (wheel lift-off), smooth hysteretic damper",
            "flat",
            "smooth_hysteretic",
            "averaged",
            m(),
            bump(),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::{InputTable, Interpolation};

    #[test]
    fn profile_values_before_and_after_jumps() {
        let p = damper_current();
        assert_eq!(p.at(0.5, true), 0.0);
        assert_eq!(p.at(1.0, false), 0.0);
        assert_eq!(p.at(1.0, true), 1.0);
        assert_eq!(p.at(2.75, true), 1.75);
        assert_eq!(p.at(9.0, false), 2.5);
        assert_eq!(p.at(9.0, true), 0.5);
        assert_eq!(p.at(25.0, true), 0.0);
        // A jump at the last point.
        let q = duty_inflate();
        assert_eq!(q.at(16.0, false), 0.3);
        assert_eq!(q.at(16.0, true), 0.0);
        assert_eq!(q.at(15.5, true), 0.3);
    }

    #[test]
    fn input_table_reproduces_the_profiles_when_sampled_like_fmpy() {
        for sc in scenarios() {
            let inp = InputTable {
                table: sc.input_table(),
                interpolation: Interpolation::Linear,
            };
            let mut u = Vec::new();
            for k in 0..=2000 {
                let t = k as f64 * 0.01;
                inp.sample(t, true, &mut u);
                for (j, (name, p)) in sc.inputs.iter().enumerate() {
                    let want = p.at(t, true);
                    assert!(
                        (u[j] - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "{} {name} at {t}: {} vs {want}",
                        sc.name,
                        u[j]
                    );
                }
            }
        }
    }

    #[test]
    fn names_are_unique_and_cover_the_issue() {
        let all = scenarios();
        let mut names: Vec<&str> = all.iter().map(|s| s.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), all.len());
        let has = |k: &str, v: &str| {
            all.iter()
                .any(|s| s.start_values.iter().any(|(a, b)| *a == k && b == v))
        };
        for (k, v) in [
            ("road_class", "flat"),
            ("road_class", "B"),
            ("damper_model", "tanh"),
            ("damper_model", "smooth_hysteretic"),
            ("damper_model", "bouc_wen"),
            ("valve_mode", "averaged"),
            ("valve_mode", "switching"),
        ] {
            assert!(has(k, v), "{k}={v}");
        }
    }
}
