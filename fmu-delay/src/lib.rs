//! The delay FMU (`mrd_aas_delay`): a variable transport delay of four Real signals,
//! `u1..u4 -> y1..y4`, as an FMI 2.0 Co-Simulation FMU. The delay semantics are
//! `transport_delay::DelayLine`, the same code as the master's delay lines, so a run with
//! this FMU inserted in a connection gives the same bits as the connection's own delay.
//!
//! Timing (the contract a master relies on):
//! - The inputs set before `fmi2DoStep(t, h)` are the signals' values at `t + h`: the
//!   sender's outputs after its own step when the master steps the sender first
//!   (Gauss-Seidel sender, delay, receiver), so the chain adds no step of lag. Sample 0 is
//!   the inputs' value at `fmi2ExitInitializationMode`, which is also the value before the
//!   start.
//! - After the step, `y_i(t + h) = u_i(t + h - tau(t + h))`, linearly interpolated between
//!   the communication points (exact samples when `tau` is a whole number of steps), and
//!   sample 0 for a time at or before the start. `tau` comes from the String parameter
//!   `tau_expr` (an expression of `t` in the scenario syntax: `tau1`..`tau3`, `math::sin`,
//!   ...) or, when that is empty, from the Real input `tau` set before the step.
//! - In initialization mode `y_i = u_i` (the value at the start).
//! - `mode = causal`: the delivered time never goes backwards; when `tau` grows faster
//!   than time the outputs hold the newest value delivered until `t - tau(t)` passes it.
//! - The history is a ring of `max_delay / h` samples per channel, sized at the first
//!   step: a fixed communication step size is required, and a delay above `max_delay`,
//!   a negative one or NaN is `fmi2Error` with a message naming the value and the time.

use fmi2_export::{variables, Log, Model, ModelError, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};
use transport_delay::{is_valid_delay, seconds_to_steps, DelayLine, DelayMode, TimeExpr};

/// Number of delayed channels (`u1..u4 -> y1..y4`).
pub const CHANNELS: usize = 4;

/// Most samples one channel's ring may hold (32 MiB a channel): a `max_delay` that needs
/// more at the step size in use is refused rather than exhausting the host's memory.
pub const MAX_HISTORY_STEPS: f64 = (1u64 << 22) as f64;

/// Where the delay comes from.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum TauSource {
    /// The Real input `tau`, as set before each step.
    Input,
    /// An expression of `t` (s), evaluated at each output time.
    Expr(TimeExpr),
}

impl TauSource {
    /// The `tau_expr` parameter's value: the expression, or empty for the input.
    pub fn text(&self) -> &str {
        match self {
            TauSource::Input => "",
            TauSource::Expr(e) => e.text(),
        }
    }

    pub fn parse(text: &str) -> Result<TauSource, String> {
        if text.trim().is_empty() {
            Ok(TauSource::Input)
        } else {
            TimeExpr::parse(text).map(TauSource::Expr)
        }
    }
}

/// The model instance: parameters and inputs as the master set them, and the delay lines
/// once the first step has fixed the step size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DelayFmu {
    source: TauSource,
    max_delay: f64,
    mode: DelayMode,
    inputs: Inputs,
    /// `fmi2ExitInitializationMode` done: the outputs are the lines' values from now on.
    initialized: bool,
    start_time: f64,
    /// The inputs at the start: each line's sample 0 and its value before the start.
    initial: [f64; CHANNELS],
    /// Communication step size (s), fixed by the first step (0 before it).
    step: f64,
    /// One line per channel; empty before the first step.
    lines: Vec<DelayLine>,
    y: [f64; CHANNELS],
    tau_used: f64,
    age: f64,
}

/// The inputs as the master set them.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Inputs {
    pub u1: f64,
    pub u2: f64,
    pub u3: f64,
    pub u4: f64,
    pub tau: f64,
}

impl Inputs {
    fn channels(&self) -> [f64; CHANNELS] {
        [self.u1, self.u2, self.u3, self.u4]
    }
}

fn parse_mode(s: &str) -> Result<DelayMode, String> {
    DelayMode::parse(s)
        .ok_or_else(|| format!("unknown mode \"{s}\"; allowed: {}", DelayMode::NAMES))
}

impl DelayFmu {
    fn output(&self, i: usize) -> f64 {
        if self.initialized {
            self.y[i]
        } else {
            self.inputs.channels()[i]
        }
    }

    /// The delay (s) for output time `t`, checked against the bound.
    fn delay_at(&self, t: f64) -> Result<f64, ModelError> {
        let tau = match &self.source {
            TauSource::Input => self.inputs.tau,
            TauSource::Expr(e) => e.eval(t).map_err(ModelError::new)?,
        };
        let what = match &self.source {
            TauSource::Input => "the input tau".to_string(),
            TauSource::Expr(e) => format!("tau_expr \"{}\"", e.text()),
        };
        if !is_valid_delay(tau) {
            return Err(ModelError::new(format!(
                "{what} gives tau = {tau} s at t = {t} s; a delay must be finite and >= 0"
            )));
        }
        if tau > self.max_delay {
            return Err(ModelError::new(format!(
                "{what} gives tau = {tau} s at t = {t} s, more than max_delay = {} s (the history it keeps)",
                self.max_delay
            )));
        }
        Ok(tau)
    }

    /// The lines for step size `h`, each starting from the inputs at the start.
    fn size_lines(&self, h: f64) -> Result<Vec<DelayLine>, ModelError> {
        let max_steps = seconds_to_steps(self.max_delay, h);
        if max_steps > MAX_HISTORY_STEPS {
            return Err(ModelError::new(format!(
                "max_delay = {} s at a communication step of {h} s needs {max_steps} samples per channel; at most {MAX_HISTORY_STEPS} are kept (lower max_delay or use a larger step)",
                self.max_delay
            )));
        }
        Ok(self
            .initial
            .iter()
            .map(|&x| {
                let mut l = DelayLine::new(max_steps, self.mode);
                l.reset(x);
                l
            })
            .collect())
    }
}

impl Model for DelayFmu {
    const INFO: ModelInfo = ModelInfo::new(
        "mrd_aas_delay",
        "{303fcad1-bdc7-48f4-806f-54d53dce2caf}",
        "Variable transport delay of four Real signals, u1..u4 -> y1..y4: \
y_i(t) = u_i(t - tau(t)), linearly interpolated between communication points, the value at \
the start before it. The inputs set before fmi2DoStep(t, h) are the values at t + h (a sender \
stepped first); tau from tau_expr (an expression of t: tau1..tau3, math::sin, ...) or, when it \
is empty, the input tau. mode = causal never delivers older data after newer. The history \
holds max_delay (s) at a fixed communication step; a delay above it, negative or NaN is \
fmi2Error. The same delay line as the mrd-aas master's delayed connections.",
    )
    .author("mrd-aas project")
    .version(env!("CARGO_PKG_VERSION"))
    .experiment(0.0, 20.0, 1e-3);

    /// The history is a ring of communication steps.
    const VARIABLE_STEP: bool = false;

    fn variables() -> Vec<Variable<Self>> {
        variables![DelayFmu;
            [parameter String "tau_expr", "Delay (s) as an expression of t in the scenario syntax (t, pi, e, tau1, tau2, tau3, math::sin, if(c, a, b), ...), evaluated at each output time; empty: the input tau",
                source, show = TauSource::text, parse = TauSource::parse],
            [parameter Real "max_delay" in "s", "Largest delay the history keeps (ring of max_delay/h samples per channel); a larger delay is fmi2Error",
                max_delay, min = 0.0],
            [parameter String "mode", "exact: y(t) = u(t - tau(t)) whichever way t - tau(t) moves (a fast-growing delay replays history); causal: the delivered time never goes backwards (the newest delivered value is held)",
                mode, show = DelayMode::name, parse = parse_mode],
            [input Real "u1", "Channel 1 input: its value at the end of the coming step", inputs.u1],
            [input Real "u2", "Channel 2 input: its value at the end of the coming step", inputs.u2],
            [input Real "u3", "Channel 3 input: its value at the end of the coming step", inputs.u3],
            [input Real "u4", "Channel 4 input: its value at the end of the coming step", inputs.u4],
            [input Real "tau" in "s", "Delay at the end of the coming step, used when tau_expr is empty; must be >= 0 and <= max_delay",
                inputs.tau],
            [output Real "y1", "Channel 1 delayed: u1(t - tau(t))", |m| m.output(0), depends ["u1", "tau"]],
            [output Real "y2", "Channel 2 delayed: u2(t - tau(t))", |m| m.output(1), depends ["u2", "tau"]],
            [output Real "y3", "Channel 3 delayed: u3(t - tau(t))", |m| m.output(2), depends ["u3", "tau"]],
            [output Real "y4", "Channel 4 delayed: u4(t - tau(t))", |m| m.output(3), depends ["u4", "tau"]],
            [output Real "tau_used" in "s", "The delay applied to the current outputs", |m| m.tau_used, depends ["tau"]],
            [output Real "age" in "s", "Age of the delivered data: tau_used in mode exact (until the start is reached), more while mode causal holds a value", |m| m.age, depends ["tau"]],
        ]
    }

    fn new_default() -> Self {
        DelayFmu {
            source: TauSource::Input,
            max_delay: 1.0,
            mode: DelayMode::Exact,
            inputs: Inputs::default(),
            initialized: false,
            start_time: 0.0,
            initial: [0.0; CHANNELS],
            step: 0.0,
            lines: Vec::new(),
            y: [0.0; CHANNELS],
            tau_used: 0.0,
            age: 0.0,
        }
    }

    fn exit_initialization(
        &mut self,
        start_time: f64,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.start_time = start_time;
        // The delay at the start is a delay too: a bad one fails here, not a step later.
        self.tau_used = self.delay_at(start_time)?;
        self.age = 0.0;
        self.initial = self.inputs.channels();
        self.y = self.initial;
        self.lines.clear();
        self.step = 0.0;
        self.initialized = true;
        log.info(&format!(
            "delay from {}, max_delay {} s, mode {}",
            match &self.source {
                TauSource::Input => "the input tau".to_string(),
                TauSource::Expr(e) => format!("tau_expr \"{}\"", e.text()),
            },
            self.max_delay,
            self.mode.name()
        ));
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> StepOutcome {
        if !self.initialized {
            return StepOutcome::Error("fmi2DoStep before initialization".into());
        }
        if self.lines.is_empty() {
            match self.size_lines(h) {
                Ok(lines) => self.lines = lines,
                Err(e) => return StepOutcome::Error(e),
            }
            self.step = h;
        } else if h != self.step {
            return StepOutcome::Error(ModelError::new(format!(
                "communicationStepSize changed from {} s to {h} s; the history is indexed by a fixed step",
                self.step
            )));
        }
        // The output time, from the step count exactly as the master computes its own.
        let n = self.lines[0].newest() + 1;
        let t_out = self.start_time + n as f64 * self.step;
        let tau = match self.delay_at(t_out) {
            Ok(tau) => tau,
            Err(e) => return StepOutcome::Error(e),
        };
        let steps = seconds_to_steps(tau, self.step);
        let u = self.inputs.channels();
        for (i, line) in self.lines.iter_mut().enumerate() {
            line.push(u[i]);
            match line.read(steps) {
                Ok(v) => self.y[i] = v,
                // Unreachable: tau <= max_delay, for which the ring was sized.
                Err(e) => {
                    return StepOutcome::Error(ModelError::new(format!(
                        "t = {t_out} s: a delay of {} steps exceeds the history of {} steps",
                        e.steps, e.capacity_steps
                    )))
                }
            }
        }
        self.tau_used = tau;
        self.age = (n as f64 - self.lines[0].position().max(0.0)) * self.step;
        StepOutcome::Ok
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        let finite = self
            .inputs
            .channels()
            .iter()
            .chain(&self.initial)
            .chain(&self.y)
            .all(|x| x.is_finite())
            && self.inputs.tau.is_finite()
            && self.start_time.is_finite()
            && self.tau_used.is_finite()
            && self.age.is_finite();
        if !finite {
            return Err("a stored value is not finite".into());
        }
        if !(self.max_delay.is_finite() && self.max_delay >= 0.0) {
            return Err(format!("max_delay = {} is not a delay", self.max_delay).into());
        }
        if self.lines.is_empty() {
            return Ok(());
        }
        let newest = self.lines[0].newest();
        let slots = |h: f64| DelayLine::slots_for(seconds_to_steps(self.max_delay, h));
        let sound = self.initialized
            && self.step > 0.0
            && self.step.is_finite()
            && seconds_to_steps(self.max_delay, self.step) <= MAX_HISTORY_STEPS
            && self.lines.len() == CHANNELS
            && self.lines.iter().all(|l| {
                l.is_consistent()
                    && l.newest() == newest
                    && l.mode() == self.mode
                    && l.capacity_steps() as usize + 2 == slots(self.step)
            });
        if sound {
            Ok(())
        } else {
            Err("the stored delay lines do not match the stored parameters".into())
        }
    }
}

#[cfg(feature = "export")]
fmi2_export::export_fmi2!(DelayFmu);
