//! The quarter vehicle: states, their derivatives, the RK4 step of plant.md section 7,
//! initialization and outputs.

use super::air_spring::{self, AirFlows};
use super::damper::{CoilTerms, Damper};
use super::error::PlantError;
use super::params::{DamperModel, InitMode, PlantInputs, PlantParams, Solver, ValveMode};
use super::road::Road;
use super::tire;
use super::valves::{self, ValveOrifice};
use crate::gas::PA_PER_BAR;
use crate::ranges::{MAX_ROAD_SUM_TERMS_PER_STEP, MAX_SUBSTEPS_PER_STEP};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

mod dopri5;
mod report;
mod rk4;
mod snapshot;
pub use dopri5::Dopri5State;
pub use report::{AirFlowsReport, PlantOutputs, RateReport, State};
use snapshot::PlantSnapshot;

const Z_S: usize = 0;
const V_S: usize = 1;
const Z_U: usize = 2;
const V_U: usize = 3;
const M_A: usize = 4;
const TEMP: usize = 5;
const ZETA: usize = 6;
const I_EFF: usize = 7;
const AIR_IN: usize = 8;
const AIR_OUT: usize = 9;
const AIR_DIST: usize = 10;
/// Time with the wheel off the road: the RK4 quadrature of the lift-off indicator.
const LIFT: usize = 11;
const N: usize = 12;

type X = [f64; N];

/// What an RK4 segment leaves for the outputs at its end `b`: `road_at(b)`, and the
/// smooth damper's position term of the end state (`None` for the other models).
#[derive(Debug, Clone, Copy)]
struct SegmentEnd {
    road: (f64, f64),
    position: Option<f64>,
}

/// Relative tolerance for rounding `h / h_int` and for comparing times.
const TIME_RTOL: f64 = 1e-9;

/// Inputs as seen by the derivative within one segment of a step.
#[derive(Debug, Clone, Copy)]
struct Drive {
    /// Coil terms when the coil is settled (`i_eff == I` exactly, so it stays there).
    steady_coil: Option<CoilTerms>,
    m_s: f64,
    inv_m_s: f64,
    open_in: f64,
    open_out: f64,
    i_cmd: f64,
    d_n_pa: f64,
    z_r_ext: f64,
}

impl Drive {
    /// No air flows: both valves closed (the right-hand side opens one at `open_* > 0`)
    /// and no disturbance (NaN is not quiet). `air_spring::rates_without_flow` then has
    /// the bits of `rates` given `c_p > 0` and a finite `T_s` (`Plant::quiet_segment`).
    fn is_quiet(&self) -> bool {
        self.open_in <= 0.0 && self.open_out <= 0.0 && self.d_n_pa == 0.0
    }
}

/// Constants derived once from the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Derived {
    p_atm: f64,
    p_reservoir: f64,
    f_t0: f64,
    speed: f64,
    h_int: f64,
    c_v: f64,
    c_p: f64,
    inv_m_u: f64,
    damper: Damper,
    valve: ValveOrifice,
}

impl Derived {
    fn new(p: &PlantParams) -> Derived {
        let c_v = p.gas.c_v();
        Derived {
            c_v,
            c_p: p.gas.gamma * c_v,
            inv_m_u: 1.0 / p.m_u,
            damper: Damper::new(p),
            valve: ValveOrifice::new(p.valve, p.gas),
            p_atm: p.p_atm_bar * PA_PER_BAR,
            p_reservoir: p.p_reservoir_bar * PA_PER_BAR,
            f_t0: (p.m_s_design + p.m_u) * p.g,
            speed: p.speed_mps(),
            h_int: p.effective_h_int().0,
        }
    }
}

/// The quarter-vehicle plant. `Clone` and serde give FMU state save/restore; the road
/// table is not serialized but rebuilt from the parameters (same bits).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "PlantSnapshot", into = "PlantSnapshot")]
pub struct Plant {
    params: PlantParams,
    derived: Derived,
    road: Arc<Road>,
    x: X,
    time: f64,
    t_start: f64,
    lift_off_time: f64,
    inputs: PlantInputs,
    outputs: PlantOutputs,
    notices: Vec<String>,
    /// DOPRI5's step-size state (unused by RK4).
    dopri5: Dopri5State,
}

/// Number of equal substeps for a span: `ceil(span / h_int)` after rounding the ratio
/// with a relative tolerance (a master's `h = 0.0010000000000012` is 10 substeps of 1e-4).
/// Callers bound it first ([`Plant::step`] refuses more than `MAX_SUBSTEPS_PER_STEP`).
pub fn substep_count(span: f64, h_int: f64) -> usize {
    substep_count_f64(span, h_int) as usize
}

/// [`substep_count`] as a float (>= 1, not cast), to bound the work before doing it.
fn substep_count_f64(span: f64, h_int: f64) -> f64 {
    let r = span / h_int;
    let nearest = r.round();
    let n = if nearest >= 1.0 && (r - nearest).abs() <= TIME_RTOL * nearest {
        nearest
    } else {
        r.ceil()
    };
    n.max(1.0)
}

impl Plant {
    /// Builds the plant at `t_start` with the inputs it starts with. `stop_time` (if known)
    /// plans the road table (built as the steps reach it); without it the table grows as
    /// the run goes on.
    pub fn new(
        params: PlantParams,
        inputs: &PlantInputs,
        t_start: f64,
        stop_time: Option<f64>,
    ) -> Result<Plant, PlantError> {
        // Until the stop time is known, plan the first 10 s; the table grows on demand.
        let horizon = match stop_time {
            Some(stop) if stop.is_finite() && stop > t_start => stop - t_start,
            _ => 10.0,
        };
        Plant::build(params, inputs, t_start, Some(horizon))
    }

    /// The outputs at the start, without building the road table (cheap: for an FMU's
    /// outputs in initialization mode). The same values as `Plant::new(..).outputs()`.
    pub fn initial_outputs(
        params: PlantParams,
        inputs: &PlantInputs,
        t_start: f64,
    ) -> Result<PlantOutputs, PlantError> {
        Ok(Plant::build(params, inputs, t_start, None)?.outputs)
    }

    fn build(
        params: PlantParams,
        inputs: &PlantInputs,
        t_start: f64,
        horizon: Option<f64>,
    ) -> Result<Plant, PlantError> {
        params.validate()?;
        if !t_start.is_finite() {
            return Err(PlantError::BadParameter {
                name: "start_time",
                value: format!("{t_start}"),
                reason: "must be finite".into(),
            });
        }
        let (u, mut notices) = inputs.validated()?;
        let derived = Derived::new(&params);
        if let Some(note) = params.effective_h_int().1 {
            notices.push(note);
        }
        let mut road = Road::new(&params);
        if let Some(horizon) = horizon {
            let distance = derived.speed * horizon;
            road.plan(distance);
            if distance > road.planned_covered() && !road.is_flat() {
                notices.push(format!(
                    "the road table covers {} m of the run's {distance} m (at most {} knots); \
                     beyond it the road is the exact sum of its {} harmonics (slower)",
                    road.planned_covered(),
                    road.knot_capacity(),
                    params.n_road
                ));
            }
        }
        let z_r0 = road.eval(0.0).0 + u.z_r_ext;

        let p = &params;
        let gas = &p.gas;
        // Wheel on the road, compressed by the load beyond the design load; spring at its
        // design height, so the damper exerts no force.
        let z_u = z_r0 - ((u.m_s + p.m_u) * p.g - derived.f_t0) / p.k_t;
        let volume = p.a_as * p.h0;
        let pressure = match p.init_mode {
            InitMode::StaticEquilibrium => derived.p_atm + u.m_s * p.g / p.a_as,
            InitMode::GivenPressure => p.p0_bar * PA_PER_BAR,
        };
        let mut x = [0.0; N];
        x[Z_S] = z_u;
        x[Z_U] = z_u;
        x[TEMP] = p.t_amb;
        x[M_A] = pressure * volume / (gas.r * p.t_amb);
        x[I_EFF] = u.damper_current;

        let mut plant = Plant {
            params,
            derived,
            road: Arc::new(road),
            x,
            time: t_start,
            t_start,
            lift_off_time: 0.0,
            inputs: u,
            outputs: PlantOutputs::default(),
            notices,
            dopri5: Dopri5State::default(),
        };
        if let Err(what) = plant.check_domain(&plant.x) {
            return Err(PlantError::LeftDomain {
                time: t_start,
                last_good_time: t_start,
                what,
            });
        }
        plant.outputs = plant.compute_outputs(t_start, t_start, &plant.x, &u);
        Ok(plant)
    }

    pub fn params(&self) -> &PlantParams {
        &self.params
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn state(&self) -> State {
        State::from_array(&self.x)
    }
    /// Outputs at the plant's time (computed at the end of the last step).
    pub fn outputs(&self) -> &PlantOutputs {
        &self.outputs
    }
    /// The inputs of the last step (after clamping).
    pub fn last_inputs(&self) -> &PlantInputs {
        &self.inputs
    }
    /// Informational messages from initialization (e.g. the Bouc-Wen step cap).
    pub fn notices(&self) -> &[String] {
        &self.notices
    }
    /// DOPRI5's proposed step and its accepted and rejected steps (zeros with RK4).
    pub fn dopri5_state(&self) -> Dopri5State {
        self.dopri5
    }

    /// The RK4 step actually used, s.
    pub fn h_int_effective(&self) -> f64 {
        self.derived.h_int
    }
    /// Changes the RK4 step between two steps (capped as `PlantParams::effective_h_int`).
    pub fn set_h_int(&mut self, h_int: f64) -> Result<(), PlantError> {
        let mut params = self.params.clone();
        params.h_int = h_int;
        params.validate()?;
        self.derived = Derived::new(&params);
        self.params = params;
        Ok(())
    }

    /// The road (profile table) this plant runs on.
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// Advances from `t` (the plant's time) to `t + h` with the inputs held. Returns the
    /// warnings about clamped inputs. On an error the state of `t` is kept.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &PlantInputs,
    ) -> Result<Vec<String>, PlantError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(PlantError::BadStepSize { h });
        }
        if !t.is_finite() || (t - self.time).abs() > TIME_RTOL * t.abs().max(1.0) {
            return Err(PlantError::TimeMismatch {
                requested: t,
                plant_time: self.time,
            });
        }
        let (u, warnings) = inputs.validated()?;
        let t_end = t + h;
        if t_end <= t {
            return Err(PlantError::StepBelowResolution { t, h });
        }
        self.check_work(h, &u)?;
        let x_end = self.derived.speed * (t_end - self.t_start);
        self.check_road_work(t, h, x_end)?;
        if x_end >= self.road.covered() && !self.road.is_flat() {
            Arc::make_mut(&mut self.road).ensure_covered(x_end);
        }

        let mut x = self.x;
        let mut dopri5 = self.dopri5;
        // Start of the last segment: the outputs show the valves as they were over it.
        let mut last_segment_start = t;
        // RK4 returns the road (and the damper's position term) at the segment's end,
        // which the outputs at `t_end` reuse.
        let mut segment = |a: f64, b: f64, x: &mut X| match self.params.solver {
            Solver::Rk4 => self.integrate_segment(a, b, t, &u, x).map(Some),
            Solver::Dopri5 => self
                .integrate_segment_dopri5((a, b), t, &u, x, &mut dopri5)
                .map(|()| None),
        };
        let result = match self.params.valve_mode {
            ValveMode::Averaged => segment(t, t_end, &mut x),
            ValveMode::Switching => {
                let mut r = Ok(None);
                let mut a = t;
                // The edges in a stack buffer (a heap one only for a step of many periods).
                let heap;
                let inline = self.pwm_edges_inline(t, h, &u);
                let edges: &[f64] = match &inline {
                    Some((buffer, n)) => &buffer[..*n],
                    None => {
                        heap = self.pwm_edges(t, h, &u);
                        &heap
                    }
                };
                for &b in edges.iter().chain([&t_end]) {
                    r = segment(a, b, &mut x);
                    if r.is_err() {
                        break;
                    }
                    last_segment_start = a;
                    a = b;
                }
                r
            }
        };
        let segment_end = result?;
        self.x = x;
        self.dopri5 = dopri5;
        self.lift_off_time = x[LIFT];
        self.time = t_end;
        self.inputs = u;
        // Left limit at t_end: the valve state of the last segment (its midpoint), not
        // `open_fraction(t_end)`, which at a PWM edge depends on the rounding of
        // (t_end - t_start) / T_pwm.
        let valve_time = 0.5 * (last_segment_start + t_end);
        self.outputs = self.compute_outputs_on(t_end, valve_time, &x, &u, segment_end);
        Ok(warnings)
    }

    /// Refuses a step that needs more than [`MAX_SUBSTEPS_PER_STEP`] substeps, before
    /// any allocation: `ceil(h/h_int)`, plus in switching mode one per PWM segment (at
    /// most 3 edges per period of each of the two valves: a bound, not a count).
    fn check_work(&self, h: f64, u: &PlantInputs) -> Result<(), PlantError> {
        let h_int = self.derived.h_int;
        let mut substeps = substep_count_f64(h, h_int);
        if self.params.valve_mode == ValveMode::Switching {
            let switching = [u.duty_inflate, u.duty_deflate]
                .iter()
                .filter(|d| **d > 0.0 && **d < 1.0)
                .count() as f64;
            if switching > 0.0 {
                substeps += (1.0 + switching) * (h / self.params.t_pwm + 4.0) + 1.0;
            }
        }
        if substeps.is_nan() || substeps > MAX_SUBSTEPS_PER_STEP as f64 {
            return Err(PlantError::StepTooLong {
                h,
                substeps,
                h_int,
                max: MAX_SUBSTEPS_PER_STEP,
            });
        }
        Ok(())
    }

    /// Refuses a step whose part beyond the road table's reach (where each lookup sums
    /// the harmonics) costs more than [`MAX_ROAD_SUM_TERMS_PER_STEP`] substep-harmonic
    /// terms, before any work; the substeps there are counted as a share of the step's.
    fn check_road_work(&self, t: f64, h: f64, x_end: f64) -> Result<(), PlantError> {
        let reach = self.road.reach();
        if self.road.is_flat() || x_end <= reach {
            return Ok(());
        }
        let x_start = self.derived.speed * (t - self.t_start);
        let beyond = x_end - x_start.max(reach);
        let share = if x_end > x_start {
            beyond / (x_end - x_start)
        } else {
            1.0
        };
        let n_road = self.road.harmonics();
        let terms = share * substep_count_f64(h, self.derived.h_int) * n_road as f64;
        if terms > MAX_ROAD_SUM_TERMS_PER_STEP {
            return Err(PlantError::RoadSumTooLong {
                h,
                beyond,
                reach,
                n_road,
                terms,
                max: MAX_ROAD_SUM_TERMS_PER_STEP,
            });
        }
        Ok(())
    }

    /// The substep boundaries `step(t, h, inputs)` uses, from `t` to `t + h` inclusive.
    /// In switching mode every PWM edge inside the step is one of them. Refused like the
    /// step when it would need too many.
    pub fn substep_times(
        &self,
        t: f64,
        h: f64,
        inputs: &PlantInputs,
    ) -> Result<Vec<f64>, PlantError> {
        let u = inputs.validated().map(|v| v.0).unwrap_or(*inputs);
        if !(h.is_finite() && h > 0.0) {
            return Err(PlantError::BadStepSize { h });
        }
        self.check_work(h, &u)?;
        let mut bounds = vec![t];
        if self.params.valve_mode == ValveMode::Switching {
            bounds.extend(self.pwm_edges(t, h, &u));
        }
        bounds.push(t + h);
        let mut times = vec![t];
        for w in bounds.windows(2) {
            let n = substep_count(w[1] - w[0], self.derived.h_int);
            let hs = (w[1] - w[0]) / n as f64;
            times.extend((1..n).map(|j| w[0] + j as f64 * hs));
            times.push(w[1]);
        }
        Ok(times)
    }

    /// State derivatives and intermediate quantities at time `t` for the current state,
    /// with the valves as the valve mode sets them at `t`.
    pub fn derivatives(&self, t: f64, inputs: &PlantInputs) -> RateReport {
        let u = inputs.validated().map(|v| v.0).unwrap_or(*inputs);
        let drive = self.drive(&u, t);
        let (dx, aux) = self.rhs(t, &self.x, &drive);
        RateReport {
            rates: State::from_array(&dx),
            ..aux
        }
    }

    fn pwm_edges(&self, t: f64, h: f64, u: &PlantInputs) -> Vec<f64> {
        valves::pwm_edges(
            t,
            h,
            self.t_start,
            self.params.t_pwm,
            &[u.duty_inflate, u.duty_deflate],
            pwm_tolerance(t, h),
        )
    }

    /// `pwm_edges` without allocating, when the step has few candidate instants.
    fn pwm_edges_inline(
        &self,
        t: f64,
        h: f64,
        u: &PlantInputs,
    ) -> Option<([f64; valves::INLINE_EDGES], usize)> {
        valves::pwm_edges_inline(
            t,
            h,
            self.t_start,
            self.params.t_pwm,
            &[u.duty_inflate, u.duty_deflate],
            pwm_tolerance(t, h),
        )
    }

    fn drive(&self, u: &PlantInputs, t: f64) -> Drive {
        let p = &self.params;
        Drive {
            steady_coil: None,
            m_s: u.m_s,
            inv_m_s: 1.0 / u.m_s,
            open_in: valves::open_fraction(p.valve_mode, u.duty_inflate, t, self.t_start, p.t_pwm),
            open_out: valves::open_fraction(p.valve_mode, u.duty_deflate, t, self.t_start, p.t_pwm),
            i_cmd: u.damper_current,
            d_n_pa: u.d_n * PA_PER_BAR,
            z_r_ext: u.z_r_ext,
        }
    }

    /// `check_domain(x).is_ok()`, without the messages: the substeps' test. Branch-free:
    /// `v * 0.0` is 0 for a finite `v` and NaN otherwise, so the sum is 0 exactly when
    /// every state is finite; the other tests are `check_domain`'s, negated (with every
    /// state finite no operand is NaN, and `h0 + z_s - z_u` cannot become NaN).
    #[inline(always)]
    fn in_domain(&self, x: &X) -> bool {
        // Summed in two lanes (the order does not matter: any NaN gives NaN, zeros 0).
        let mut lanes = [0.0; 2];
        for pair in x.chunks_exact(2) {
            lanes[0] += pair[0] * 0.0;
            lanes[1] += pair[1] * 0.0;
        }
        let finite = lanes[0] + lanes[1] == 0.0;
        let height = self.params.h0 + x[Z_S] - x[Z_U];
        finite & (x[M_A] > 0.0) & (x[TEMP] >= 1.0) & (height >= self.params.h_min_spring)
    }

    /// The end of a substep, `x` at `time`, checked: the fast `in_domain` test first,
    /// `LeftDomain` with `check_domain`'s reason if it fails.
    #[inline(always)]
    fn stays_in_domain(&self, x: &X, time: f64, last_good_time: f64) -> Result<(), PlantError> {
        if !self.in_domain(x) {
            if let Err(what) = self.check_domain(x) {
                return Err(PlantError::LeftDomain {
                    time,
                    last_good_time,
                    what,
                });
            }
        }
        Ok(())
    }

    fn check_domain(&self, x: &X) -> Result<(), String> {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let names = [
                "z_s",
                "v_s",
                "z_u",
                "v_u",
                "m_a",
                "T",
                "zeta",
                "i_eff",
                "air_inflated",
                "air_deflated",
                "air_disturbance",
                "lift_off_time",
            ];
            return Err(format!("state {} became {}", names[i], x[i]));
        }
        if x[M_A] <= 0.0 {
            return Err(format!("air mass m_a = {} kg is not positive", x[M_A]));
        }
        if x[TEMP] < 1.0 {
            return Err(format!("air temperature T = {} K is below 1 K", x[TEMP]));
        }
        let height = self.params.h0 + x[Z_S] - x[Z_U];
        if height < self.params.h_min_spring {
            return Err(format!(
                "spring height h0 + delta = {height} m is below h_min_spring = {} m (bump stop)",
                self.params.h_min_spring
            ));
        }
        Ok(())
    }

    /// The road under the wheel at time `t`: height (m) and slope `dz/dx` (-).
    #[inline(always)]
    fn road_at(&self, t: f64) -> (f64, f64) {
        self.road.eval(self.derived.speed * (t - self.t_start))
    }

    /// The right-hand side of the model at time `t`.
    #[inline(always)]
    fn rhs(&self, t: f64, x: &X, u: &Drive) -> (X, RateReport) {
        self.rhs_on(x, u, self.road_at(t))
    }

    /// The right-hand side with the road under the wheel given (`road_at` of the time).
    #[inline(always)]
    fn rhs_on(&self, x: &X, u: &Drive, road: (f64, f64)) -> (X, RateReport) {
        let damper = &self.derived.damper;
        if damper.model == DamperModel::SmoothHysteretic {
            let position = damper.position_term(x[Z_S] - x[Z_U]);
            self.rhs_at::<true, false>(x, u, road, position)
        } else {
            self.rhs_at::<false, false>(x, u, road, 0.0)
        }
    }

    /// As `rhs_on`, with the damper's position term of this state given
    /// (`Damper::position_term_of_model` of `z_s - z_u`). `SMOOTH`: the caller knows
    /// that the damper model is the smooth hysteretic one. `QUIET`: the caller knows that
    /// no air flows ([`Drive::is_quiet`]), so the flow terms are left out (same bits).
    #[inline(always)]
    fn rhs_at<const SMOOTH: bool, const QUIET: bool>(
        &self,
        x: &X,
        u: &Drive,
        (z_road, slope): (f64, f64),
        position: f64,
    ) -> (X, RateReport) {
        let p = &self.params;
        let d = &self.derived;
        let gas = &p.gas;
        let delta = x[Z_S] - x[Z_U];
        let delta_dot = x[V_S] - x[V_U];
        let m_a = x[M_A];
        let temp = x[TEMP];

        let volume = p.a_as * (p.h0 + delta);
        let dvolume = p.a_as * delta_dot;
        let pressure = m_a * gas.r * temp / volume;
        let f_as = p.a_as * (pressure - d.p_atm);

        let z_r = z_road + u.z_r_ext;
        let zr_dot = d.speed * slope;
        let (f_tire, lifted) = tire::force(d.f_t0, p.k_t, p.c_t, x[Z_U], x[V_U], z_r, zr_dot);

        let dmp = if SMOOTH {
            d.damper.smooth_rates_at(
                delta,
                delta_dot,
                x[ZETA],
                x[I_EFF],
                u.i_cmd,
                u.steady_coil.as_ref(),
                position,
            )
        } else {
            d.damper.rates_at(
                delta,
                delta_dot,
                x[ZETA],
                x[I_EFF],
                u.i_cmd,
                u.steady_coil.as_ref(),
                position,
            )
        };

        let flows = if QUIET {
            AirFlows::default()
        } else {
            AirFlows {
                mdot_in: if u.open_in > 0.0 {
                    u.open_in * d.valve.mass_flow(d.p_reservoir, p.t_supply, pressure)
                } else {
                    0.0
                },
                mdot_out: if u.open_out > 0.0 {
                    u.open_out * d.valve.mass_flow(pressure, temp, d.p_atm)
                } else {
                    0.0
                },
                mdot_dist: if u.d_n_pa != 0.0 {
                    air_spring::disturbance_flow(gas, u.d_n_pa, volume, temp)
                } else {
                    0.0
                },
            }
        };
        let qdot = p.h_heat * p.a_heat_surf * (p.t_amb - temp);
        let (dm_a, dtemp) = if QUIET {
            air_spring::rates_without_flow(d.c_v, m_a, pressure, dvolume, qdot)
        } else {
            air_spring::rates(
                d.c_v, d.c_p, m_a, temp, pressure, dvolume, qdot, p.t_supply, &flows,
            )
        };

        let mut dx = [0.0; N];
        dx[Z_S] = x[V_S];
        dx[V_S] = (f_as - dmp.force - u.m_s * p.g) * u.inv_m_s;
        dx[Z_U] = x[V_U];
        dx[V_U] = (-f_as + dmp.force + f_tire - p.m_u * p.g) * d.inv_m_u;
        dx[M_A] = dm_a;
        dx[TEMP] = dtemp;
        dx[ZETA] = dmp.dzeta;
        dx[I_EFF] = dmp.di_eff;
        dx[AIR_IN] = flows.mdot_in;
        dx[AIR_OUT] = flows.mdot_out;
        dx[AIR_DIST] = flows.mdot_dist;
        dx[LIFT] = if lifted { 1.0 } else { 0.0 };
        let aux = RateReport {
            rates: State::default(),
            p: pressure,
            volume,
            dvolume,
            qdot,
            flows: AirFlowsReport {
                mdot_in: flows.mdot_in,
                mdot_out: flows.mdot_out,
                mdot_dist: flows.mdot_dist,
            },
            f_as,
            f_d: dmp.force,
            f_tire,
            lifted,
            z_r,
            zr_dot,
        };
        (dx, aux)
    }

    /// Outputs at `t` with the valves as they are at `valve_time` (the midpoint of the
    /// step's last segment; `t` itself at the start).
    fn compute_outputs(&self, t: f64, valve_time: f64, x: &X, u: &PlantInputs) -> PlantOutputs {
        self.compute_outputs_on(t, valve_time, x, u, None)
    }

    /// As `compute_outputs`, with what the last segment left at `t` when the caller has it.
    fn compute_outputs_on(
        &self,
        t: f64,
        valve_time: f64,
        x: &X,
        u: &PlantInputs,
        end: Option<SegmentEnd>,
    ) -> PlantOutputs {
        let drive = self.drive(u, valve_time);
        let road = end.map_or_else(|| self.road_at(t), |e| e.road);
        let position = match end.and_then(|e| e.position) {
            Some(p) => p,
            None => self.derived.damper.position_term_of_model(x[Z_S] - x[Z_U]),
        };
        let (dx, aux) = self.rhs_at::<false, false>(x, &drive, road, position);
        let delta = x[Z_S] - x[Z_U];
        let delta_dot = x[V_S] - x[V_U];
        PlantOutputs {
            time: t,
            z_s: x[Z_S],
            v_s: x[V_S],
            a_s: dx[V_S],
            z_u: x[Z_U],
            v_u: x[V_U],
            a_u: dx[V_U],
            delta,
            delta_dot,
            p_bar: aux.p / PA_PER_BAR,
            temperature: x[TEMP],
            m_a: x[M_A],
            volume: aux.volume,
            spring_height: self.params.h0 + delta,
            f_as: aux.f_as,
            f_d: aux.f_d,
            f_tire: aux.f_tire,
            z_r: aux.z_r,
            zr_dot: aux.zr_dot,
            mdot_in: aux.flows.mdot_in,
            mdot_out: aux.flows.mdot_out,
            mdot_dist: aux.flows.mdot_dist,
            qdot: aux.qdot,
            f_d_tanh: self
                .params
                .damper_tanh
                .force(delta, delta_dot, u.damper_current, 0.0),
            lift_off_time: self.lift_off_time,
            zeta: x[ZETA],
            i_eff: x[I_EFF],
            air_inflated: x[AIR_IN],
            air_deflated: x[AIR_OUT],
            distance: self.derived.speed * (t - self.t_start),
        }
    }
}

/// Tolerance for merging PWM edges of the step `(t, t + h)`.
fn pwm_tolerance(t: f64, h: f64) -> f64 {
    TIME_RTOL * h.max(t.abs() * 1e-3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substeps_round_with_relative_tolerance() {
        assert_eq!(substep_count(0.0010000000000012, 1e-4), 10);
        assert_eq!(substep_count(0.001, 1e-4), 10);
        assert_eq!(substep_count(0.00105, 1e-4), 11);
        assert_eq!(substep_count(1e-9, 1e-4), 1);
        assert_eq!(substep_count(0.0005, 1e-4), 5);
    }
}
