//! The signal FMU (`mrd_aas_signal`): four Real outputs `y1..y4`, each a function of time
//! given as text in a String parameter `signal1..signal4` (an expression of `t` in the
//! scenario syntax, or a table: `transport_delay::SignalSource`). It carries a scenario's
//! master-fed signals (the mass profile, the setpoint, `d_n`) into tools that have none,
//! such as an SSP package run in libcosim or ecos.
//!
//! Timing: the output after `fmi2DoStep` number `n` is the signal at `t0 + n*h`, with `n`
//! counted here exactly as the master counts its steps, and in initialization mode the
//! signal at the start time; so a receiver that reads it at a communication point gets the
//! value the master's own signal has there (Jacobi; Gauss-Seidel with this FMU stepped
//! after its receivers).

use fmi2_export::{variables, Log, Model, ModelError, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};
use transport_delay::SignalSource;

/// Number of channels (`signal1..signal4 -> y1..y4`).
pub const CHANNELS: usize = 4;

/// The model instance.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SignalFmu {
    signal1: SignalSource,
    signal2: SignalSource,
    signal3: SignalSource,
    signal4: SignalSource,
    start_time: f64,
    /// Steps done since the start.
    n: u64,
    /// Communication step size (s), fixed by the first step (0 before it).
    step: f64,
    y: [f64; CHANNELS],
}

impl SignalFmu {
    fn sources(&self) -> [&SignalSource; CHANNELS] {
        [&self.signal1, &self.signal2, &self.signal3, &self.signal4]
    }

    fn source_text(&self, i: usize) -> String {
        self.sources()[i].text()
    }

    /// After a signal is set (in any state before the first step): the outputs at the start
    /// time, so a master that sets parameters after fmi2SetupExperiment (ecos, in
    /// initialization mode) reads the new signal's start value. A failure shows at
    /// fmi2ExitInitializationMode, which evaluates again.
    fn refresh(&mut self) {
        if self.n == 0 {
            let t = self.start_time;
            let _ = self.eval_all(t);
        }
    }

    /// Every channel at time `t`; the error names the channel and the time.
    fn eval_all(&mut self, t: f64) -> Result<(), ModelError> {
        let mut y = [0.0; CHANNELS];
        for (i, source) in self.sources().into_iter().enumerate() {
            let v = source
                .eval(t)
                .map_err(|e| ModelError::new(format!("signal{}: {e}", i + 1)))?;
            if !v.is_finite() {
                return Err(ModelError::new(format!(
                    "signal{} \"{}\" gives {v} at t = {t} s; a signal must be finite",
                    i + 1,
                    source.text()
                )));
            }
            y[i] = v;
        }
        self.y = y;
        Ok(())
    }
}

fn zero() -> SignalSource {
    SignalSource::parse("0.0").expect("a constant parses")
}

impl Model for SignalFmu {
    const INFO: ModelInfo = ModelInfo::new(
        "mrd_aas_signal",
        "{5b0f3c8e-2a51-4c7e-9d35-7f1e6a4c2b90}",
        "Four Real signals of time, y1..y4, each given by a String parameter \
signal1..signal4: an expression of t in the mrd-aas scenario syntax (t, pi, e, tau1..tau3, \
math::sin, if(c, a, b), a constant) or a table 'linear: t v; t v; ...' / 'step: t v; ...'. \
After fmi2DoStep number n the outputs are the signals at t0 + n*h; in initialization mode at \
the start time. The same tables and expressions as the mrd-aas master's signals.",
    )
    .author("mrd-aas project")
    .version(env!("CARGO_PKG_VERSION"))
    .experiment(0.0, 20.0, 1e-3);

    /// Time is a step count: `t0 + n*h` needs one `h`.
    const VARIABLE_STEP: bool = false;

    fn variables() -> Vec<Variable<Self>> {
        variables![SignalFmu;
            [parameter String "signal1", "Output y1 as a function of t: an expression of t (scenario syntax), or a table 'linear: t v; t v; ...' or 'step: t v; ...'",
                signal1, show = SignalSource::text, parse = SignalSource::parse, then = SignalFmu::refresh],
            [parameter String "signal2", "Output y2 as a function of t (the syntax of signal1)",
                signal2, show = SignalSource::text, parse = SignalSource::parse, then = SignalFmu::refresh],
            [parameter String "signal3", "Output y3 as a function of t (the syntax of signal1)",
                signal3, show = SignalSource::text, parse = SignalSource::parse, then = SignalFmu::refresh],
            [parameter String "signal4", "Output y4 as a function of t (the syntax of signal1)",
                signal4, show = SignalSource::text, parse = SignalSource::parse, then = SignalFmu::refresh],
            [output Real "y1", "signal1 at the current communication point", |m| m.y[0]],
            [output Real "y2", "signal2 at the current communication point", |m| m.y[1]],
            [output Real "y3", "signal3 at the current communication point", |m| m.y[2]],
            [output Real "y4", "signal4 at the current communication point", |m| m.y[3]],
        ]
    }

    fn new_default() -> Self {
        SignalFmu {
            signal1: zero(),
            signal2: zero(),
            signal3: zero(),
            signal4: zero(),
            start_time: 0.0,
            n: 0,
            step: 0.0,
            y: [0.0; CHANNELS],
        }
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        // The outputs in initialization mode are the values at the start.
        self.start_time = start_time;
        self.eval_all(start_time)
    }

    fn exit_initialization(
        &mut self,
        start_time: f64,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.start_time = start_time;
        self.n = 0;
        self.step = 0.0;
        self.eval_all(start_time)?;
        let texts: Vec<String> = (0..CHANNELS)
            .map(|i| format!("signal{} \"{}\"", i + 1, self.source_text(i)))
            .collect();
        log.info(&texts.join(", "));
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> StepOutcome {
        if self.step == 0.0 {
            self.step = h;
        } else if h != self.step {
            return StepOutcome::Error(ModelError::new(format!(
                "communicationStepSize changed from {} s to {h} s; time is counted in steps of the first",
                self.step
            )));
        }
        self.n += 1;
        // The output time from the step count, exactly as the master computes its own.
        let t = self.start_time + self.n as f64 * self.step;
        match self.eval_all(t) {
            Ok(()) => StepOutcome::Ok,
            Err(e) => StepOutcome::Error(ModelError::new(format!("t = {t} s: {e}"))),
        }
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        let sound = self.start_time.is_finite()
            && self.step.is_finite()
            && self.step >= 0.0
            && self.y.iter().all(|y| y.is_finite());
        if sound {
            Ok(())
        } else {
            Err("a stored value is not finite".into())
        }
    }
}

fmi2_export::export_fmi2!(SignalFmu);
