//! The classical RK4 integrator (`solver = "rk4"`, the default): equal substeps of at
//! most `h_int` between the step's PWM edges, the valves fixed over each segment.

use super::*;

/// The states that can change in a quiet segment (`Plant::quiet_segment`), in the stages
/// and at the end of a substep: the others' rates are `+-0`, which keeps their bits.
const MOVING_IN_STAGES: [usize; 6] = [Z_S, V_S, Z_U, V_U, TEMP, ZETA];
const MOVING: [usize; 7] = [Z_S, V_S, Z_U, V_U, TEMP, ZETA, LIFT];

impl Plant {
    /// RK4 over `[a, b]` in equal substeps with the valves fixed (their state at the
    /// midpoint of the segment). Returns what the outputs at `b` can reuse.
    pub(super) fn integrate_segment(
        &self,
        a: f64,
        b: f64,
        t_step: f64,
        u: &PlantInputs,
        x: &mut X,
    ) -> Result<SegmentEnd, PlantError> {
        let mut drive = self.drive(u, 0.5 * (a + b));
        // A settled coil has a zero rate, so every stage sees the same i_eff bits.
        let steady = x[I_EFF] == u.damper_current;
        if steady {
            drive.steady_coil = Some(self.derived.damper.coil_terms(x[I_EFF]));
        }
        let smooth = self.derived.damper.model == DamperModel::SmoothHysteretic;
        if steady && self.quiet_segment(&drive, x) {
            let start = *x;
            let end = if smooth {
                self.quiet_substeps::<true>(a, b, t_step, &drive, x)
            } else {
                self.quiet_substeps::<false>(a, b, t_step, &drive, x)
            };
            if end.is_ok() {
                return end;
            }
            // Left the domain: a stage went non-finite, where the flow-free terms may differ
            // from the full ones; the full path gives the error (and its message).
            *x = start;
        }
        if smooth {
            self.substeps::<true, false>(a, b, t_step, &drive, x)
        } else {
            self.substeps::<false, false>(a, b, t_step, &drive, x)
        }
    }

    /// `substeps` of a quiet segment, out of line: inlined next to the full path, it made
    /// the full path's code worse (more spills, slower with the valves open).
    #[inline(never)]
    fn quiet_substeps<const SMOOTH: bool>(
        &self,
        a: f64,
        b: f64,
        t_step: f64,
        drive: &Drive,
        x: &mut X,
    ) -> Result<SegmentEnd, PlantError> {
        self.substeps::<SMOOTH, true>(a, b, t_step, drive, x)
    }

    /// A segment from `x` with a settled coil and `drive` is quiet when no air flows
    /// (`Drive::is_quiet`) and the parameters give the flow-free right-hand side the bits
    /// of the full one (`air_spring::rates_without_flow`: `c_p > 0`, finite `T_s`). Then
    /// the rates of `m_a`, `i_eff` (`-eta_c * (+-0)`, `eta_c` finite) and the flow totals
    /// are `+-0`, and adding them keeps a state's bits unless it is `-0` or not finite.
    fn quiet_segment(&self, drive: &Drive, x: &X) -> bool {
        let p = &self.params;
        let kept = |v: f64| v.is_finite() && !(v == 0.0 && v.is_sign_negative());
        drive.is_quiet()
            && self.derived.c_p > 0.0
            && p.t_supply.is_finite()
            && p.eta_c.is_finite()
            && [M_A, I_EFF, AIR_IN, AIR_OUT, AIR_DIST]
                .iter()
                .all(|&i| kept(x[i]))
    }

    /// The substeps of `integrate_segment`. `SMOOTH`: the damper model is the smooth
    /// hysteretic one (whose position term is computed a stage ahead, see below).
    /// `QUIET`: the segment is quiet (`quiet_segment`), so only the `MOVING` states are
    /// integrated (the others keep their bits) and the right-hand side has no flow terms.
    #[inline(always)]
    fn substeps<const SMOOTH: bool, const QUIET: bool>(
        &self,
        a: f64,
        b: f64,
        t_step: f64,
        drive: &Drive,
        x: &mut X,
    ) -> Result<SegmentEnd, PlantError> {
        let n = substep_count(b - a, self.derived.h_int);
        let hs = (b - a) / n as f64;
        let mut road_next = None;
        let mut road_end = (0.0, 0.0);
        // The damper's position term (a tanh of the deflection) of each stage is computed
        // one stage ahead, before the tanh of the stage being evaluated: a stage's
        // deflection needs only the previous stage's velocities (dz/dt = v, copied into
        // the rates), so the two exp calls are independent and overlap. The deflections
        // are formed with the operations of `axpy` and of the final combination, so the
        // terms have the bits `rhs_on` would compute; only the order of work changes.
        // (Other models have no such term: 0, unused.)
        let damper = &self.derived.damper;
        let position = |z_s: f64, z_u: f64| {
            if SMOOTH {
                damper.position_term(z_s - z_u)
            } else {
                0.0
            }
        };
        let mut position_1 = position(x[Z_S], x[Z_U]);
        // A stage's state `x + c k`; in a quiet segment only for the states that change.
        // (The full path keeps the whole-array loops: restricted to the states the
        // right-hand side reads, the same instructions ran slower with the valves open.)
        let stage = |x: &X, c: f64, k: &X| {
            let mut y = *x;
            if QUIET {
                for i in MOVING_IN_STAGES {
                    y[i] += c * k[i];
                }
            } else {
                for i in 0..N {
                    y[i] += c * k[i];
                }
            }
            y
        };
        for j in 0..n {
            let t0 = a + j as f64 * hs;
            let t1 = if j + 1 == n {
                b
            } else {
                a + (j + 1) as f64 * hs
            };
            let tm = t0 + 0.5 * hs;
            // The road depends on time only: stages 2 and 3 share the midpoint's, and
            // stage 4's end is the next substep's start (the same bits of t, so the
            // same value); two lookups per substep instead of four.
            let road0 = match road_next {
                Some(r) => r,
                None => self.road_at(t0),
            };
            let road_m = self.road_at(tm);
            let road1 = self.road_at(t1);
            road_next = (j + 1 < n).then_some(road1);
            road_end = road1;
            let half = 0.5 * hs;
            // k1[Z_S] = x[V_S], k1[Z_U] = x[V_U]: stage 2's deflection.
            let position_2 = position(x[Z_S] + half * x[V_S], x[Z_U] + half * x[V_U]);
            let (k1, _) = self.rhs_at::<SMOOTH, QUIET>(x, drive, road0, position_1);
            let x2 = stage(x, half, &k1);
            let position_3 = position(x[Z_S] + half * x2[V_S], x[Z_U] + half * x2[V_U]);
            let (k2, _) = self.rhs_at::<SMOOTH, QUIET>(&x2, drive, road_m, position_2);
            let x3 = stage(x, half, &k2);
            let position_4 = position(x[Z_S] + hs * x3[V_S], x[Z_U] + hs * x3[V_U]);
            let (k3, _) = self.rhs_at::<SMOOTH, QUIET>(&x3, drive, road_m, position_3);
            let x4 = stage(x, hs, &k3);
            // k4[Z_S] = x4[V_S], k4[Z_U] = x4[V_U]: the next substep's deflection.
            let w = hs / 6.0;
            let next_z = |i: usize, v: usize| x[i] + w * (k1[i] + 2.0 * (k2[i] + k3[i]) + x4[v]);
            let position_next = position(next_z(Z_S, V_S), next_z(Z_U, V_U));
            let (k4, _) = self.rhs_at::<SMOOTH, QUIET>(&x4, drive, road1, position_4);
            let mut next = *x;
            if QUIET {
                for i in MOVING {
                    next[i] += w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
            } else {
                for i in 0..N {
                    next[i] += w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
            }
            self.stays_in_domain(&next, t1, t_step)?;
            *x = next;
            position_1 = position_next;
        }
        Ok(SegmentEnd {
            road: road_end,
            position: SMOOTH.then_some(position_1),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;

    fn axpy(x: &X, a: f64, k: &X) -> X {
        let mut y = *x;
        for i in 0..N {
            y[i] += a * k[i];
        }
        y
    }

    /// The RK4 step as it was written before its work was reordered (the damper's position
    /// term a stage ahead, the outputs reusing the last substep's road): every right-hand
    /// side through `rhs_on`, four road lookups per substep.
    fn plain_rk4(plant: &Plant, t: f64, h: f64, u: &PlantInputs, x: &mut X) {
        let (a, b) = (t, t + h);
        let mut drive = plant.drive(u, 0.5 * (a + b));
        if x[I_EFF] == u.damper_current {
            drive.steady_coil = Some(plant.derived.damper.coil_terms(x[I_EFF]));
        }
        let n = substep_count(b - a, plant.derived.h_int);
        let hs = (b - a) / n as f64;
        for j in 0..n {
            let t0 = a + j as f64 * hs;
            let t1 = if j + 1 == n {
                b
            } else {
                a + (j + 1) as f64 * hs
            };
            let tm = t0 + 0.5 * hs;
            let (k1, _) = plant.rhs(t0, x, &drive);
            let (k2, _) = plant.rhs(tm, &axpy(x, 0.5 * hs, &k1), &drive);
            let (k3, _) = plant.rhs(tm, &axpy(x, 0.5 * hs, &k2), &drive);
            let (k4, _) = plant.rhs(t1, &axpy(x, hs, &k3), &drive);
            for i in 0..N {
                x[i] += hs / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
        }
    }

    #[test]
    fn reordered_rk4_steps_have_the_bits_of_the_plain_rk4() {
        let models = [
            DamperModel::SmoothHysteretic,
            DamperModel::BoucWen,
            DamperModel::Tanh,
        ];
        // The coil settled at 0 A or at 1.5 A at the start: the first phase is quiet
        // (valves closed, no disturbance, settled coil) and takes the flow-free path.
        for (model, held) in models.into_iter().flat_map(|m| [(m, 0.0), (m, 1.5)]) {
            let params = PlantParams {
                damper_model: model,
                ..PlantParams::default()
            };
            let u0 = PlantInputs {
                damper_current: held,
                ..PlantInputs::default()
            };
            let h = 1e-3;
            let mut plant = Plant::new(params, &u0, 0.0, Some(600.0 * h)).unwrap();
            let mut fastest = 0.0f64;
            let mut quiet = 0;
            for k in 0..600 {
                // Valves in turn, a current held (settled coil) or changing, a disturbance.
                let phase = k / 100;
                let u = PlantInputs {
                    duty_inflate: [0.0, 0.6, 0.0, 1.0, 0.0, 0.2][phase],
                    duty_deflate: [0.0, 0.0, 0.5, 0.0, 0.0, 0.2][phase],
                    damper_current: [held, 1.0, 1.0, 2.0 + 0.001 * k as f64, 0.5, 0.0][phase],
                    d_n: [0.0, 0.0, 0.0, 0.0, 0.02, 0.0][phase],
                    ..u0
                };
                let drive = plant.drive(&u, plant.time() + 0.5 * h);
                quiet += (plant.x[I_EFF] == u.damper_current
                    && plant.quiet_segment(&drive, &plant.x)) as u32;
                let t = plant.time();
                let mut stepped = plant.clone();
                stepped.step(t, h, &u).unwrap();
                // The reference runs on the stepped plant's road (the step extends the table).
                let mut x = plant.x;
                plain_rk4(&stepped, t, h, &u, &mut x);
                assert_eq!(
                    stepped.x.map(f64::to_bits),
                    x.map(f64::to_bits),
                    "{model:?}, step {k}"
                );
                let outputs = stepped.compute_outputs(t + h, 0.5 * (t + (t + h)), &x, &u);
                assert_eq!(format!("{:?}", stepped.outputs()), format!("{outputs:?}"));
                fastest = fastest.max(stepped.outputs().delta_dot.abs());
                plant = stepped;
            }
            // The road moved the suspension: the damper terms were exercised.
            assert!(fastest > 1e-3, "{model:?}: {fastest}");
            assert!(quiet >= 100, "{model:?}, {held} A: {quiet} quiet steps");
        }
    }

    /// A quiet step that leaves the domain (a 5 t body on a spring filled for 300 kg: bump stop) reports
    /// the error of the full right-hand side, whose values at a non-finite stage may differ.
    #[test]
    fn a_quiet_step_that_leaves_the_domain_reports_the_full_paths_error() {
        let u = PlantInputs {
            m_s: 5000.0,
            ..PlantInputs::default()
        };
        let h = 1e-3;
        // The spring filled for the design load (300 kg).
        let design = PlantInputs::default();
        let mut plant = Plant::new(PlantParams::default(), &design, 0.0, Some(1.0)).unwrap();
        for _ in 0..1000 {
            let t = plant.time();
            let drive = plant.drive(&u, t + 0.5 * h);
            assert!(plant.x[I_EFF] == u.damper_current && plant.quiet_segment(&drive, &plant.x));
            let before = plant.x;
            let stepped = plant.step(t, h, &u);
            // The full path on the stepped plant's road (the step extends the table).
            let mut full = before;
            let mut coil = drive;
            coil.steady_coil = Some(plant.derived.damper.coil_terms(full[I_EFF]));
            let want = plant.substeps::<true, false>(t, t + h, t, &coil, &mut full);
            match stepped {
                Ok(_) => assert_eq!(plant.x.map(f64::to_bits), full.map(f64::to_bits)),
                Err(e) => {
                    let want = want.expect_err("the full path stays in the domain");
                    assert_eq!(format!("{e:?}"), format!("{want:?}"));
                    assert!(format!("{e:?}").contains("bump stop"), "{e:?}");
                    return;
                }
            }
        }
        panic!("the spring never reached the bump stop");
    }
}
