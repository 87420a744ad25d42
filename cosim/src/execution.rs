//! [`Execution`]: a co-simulation built in code (after libcosim's `execution`): add
//! slaves, connect them, add observers, simulate. A scenario file only turns its JSON into
//! these calls ([`crate::scenario::LoadedScenario::execution`]).

use crate::algorithm::{ConnectionInfo, Simulation};
use crate::error::RunError;
use crate::observer::{Observer, RunInfo};
use crate::scenario::Scheme;
use crate::slave::Slave;
use crate::system::{Connection, Coupling, Delay, SignalSpec, SlaveSetup, SystemStructure};
use std::path::PathBuf;
use std::time::Instant;

/// A system being assembled, then run once by [`Execution::simulate_until`].
pub struct Execution {
    system: SystemStructure,
    slaves: Vec<Box<dyn Slave>>,
    observers: Vec<Box<dyn Observer>>,
}

/// One slave as the summary shows it.
#[derive(Debug, Clone)]
pub struct SlaveSummary {
    pub name: String,
    pub model_name: String,
    /// Calls that returned fmi2Warning.
    pub warnings: u64,
    /// Warning messages it logged.
    pub logged_warnings: u64,
}

/// What a run did. Problems found before the first slave call are `Err` from
/// `simulate_until`; a failure once rows exist is `failure`, with every observer told.
#[derive(Debug)]
pub struct ExecutionOutcome {
    pub failure: Option<RunError>,
    pub start_time: f64,
    pub stop_time: f64,
    pub step: f64,
    pub steps_planned: u64,
    pub steps_done: u64,
    /// Time of the last row (None if none).
    pub last_time: Option<f64>,
    /// Initialization succeeded (a failure, if any, came while stepping).
    pub initialized: bool,
    pub slaves: Vec<SlaveSummary>,
    pub connections: Vec<ConnectionInfo>,
    /// `fmi2Terminate` failures, as sentences.
    pub terminate_errors: Vec<String>,
    /// Summary sections the observers returned, in observer order.
    pub sections: Vec<(String, serde_json::Value)>,
    /// Seconds in initialization (the slaves' own set-up).
    pub init_seconds: f64,
    /// Seconds from initialization to the last row.
    pub wall_seconds: f64,
}

impl ExecutionOutcome {
    pub fn complete(&self) -> bool {
        self.failure.is_none()
    }
}

impl Execution {
    /// An empty system starting at `start_time` with communication step `step` (s);
    /// Jacobi coupling until [`Execution::set_coupling`] says otherwise.
    pub fn new(start_time: f64, step: f64) -> Self {
        Execution {
            system: SystemStructure {
                origin: PathBuf::from("execution"),
                start_time,
                stop_time: f64::NAN,
                step,
                coupling: Coupling {
                    scheme: Scheme::Jacobi,
                    order: None,
                },
                slaves: Vec::new(),
                connections: Vec::new(),
                signals: Vec::new(),
                record: None,
                observed: Vec::new(),
            },
            slaves: Vec::new(),
            observers: Vec::new(),
        }
    }

    /// Name `origin` (a scenario file) as the source in error messages.
    pub fn with_origin(mut self, origin: impl Into<PathBuf>) -> Self {
        self.system.origin = origin.into();
        self
    }

    /// Jacobi or Gauss-Seidel; `order` (instance names, first stepped first) is required
    /// for Gauss-Seidel with more than one slave.
    pub fn set_coupling(&mut self, scheme: Scheme, order: Option<Vec<String>>) {
        self.system.coupling = Coupling { scheme, order };
    }

    /// Add a slave; returns its index. Its instance name is how connections name it.
    pub fn add_slave(&mut self, slave: impl Slave + 'static) -> usize {
        self.add_boxed_slave(Box::new(slave))
    }

    pub fn add_boxed_slave(&mut self, slave: Box<dyn Slave>) -> usize {
        self.system.slaves.push(SlaveSetup {
            name: slave.instance_name().to_string(),
            ..SlaveSetup::default()
        });
        self.slaves.push(slave);
        self.slaves.len() - 1
    }

    /// Set parameter `name` of slave `slave` before initialization (a JSON number, whole
    /// number, bool or string, checked against the variable's type when the run starts).
    pub fn set_parameter(&mut self, slave: usize, name: &str, value: impl Into<serde_json::Value>) {
        self.system.slaves[slave]
            .parameters
            .insert(name.to_string(), value.into());
    }

    /// Start value of an input (set in initialization mode) or of a variable with initial
    /// exact/approx (set before initialization).
    pub fn set_start(&mut self, slave: usize, name: &str, value: impl Into<serde_json::Value>) {
        self.system.slaves[slave]
            .start
            .insert(name.to_string(), value.into());
    }

    /// Connect output `from` to input `to` (`"slave.variable"`), optionally delayed;
    /// returns the connection's index (`connections[i]` in errors). Names, causalities and
    /// types are checked when the run starts.
    pub fn connect(&mut self, from: &str, to: &str, delay: impl Into<Option<Delay>>) -> usize {
        self.system.connections.push(Connection {
            from: from.to_string(),
            to: to.to_string(),
            delay: delay.into(),
        });
        self.system.connections.len() - 1
    }

    /// Feed a Real input from a constant, an expression of `t` or a table.
    pub fn add_signal(&mut self, signal: SignalSpec) -> usize {
        self.system.signals.push(signal);
        self.system.signals.len() - 1
    }

    /// Record only these variables (`"slave.var"` or `"slave.*"`); by default every output.
    pub fn record(&mut self, refs: Vec<String>) {
        self.system.record = Some(refs);
    }

    pub fn add_observer(&mut self, observer: impl Observer + 'static) -> usize {
        self.add_boxed_observer(Box::new(observer))
    }

    pub fn add_boxed_observer(&mut self, observer: Box<dyn Observer>) -> usize {
        self.observers.push(observer);
        self.observers.len() - 1
    }

    /// The system as assembled so far.
    pub fn system(&self) -> &SystemStructure {
        &self.system
    }

    /// Resolve the system (every name checked before any slave call) into a
    /// [`Simulation`] stepping to `stop_time`, without running it (benchmarks, tests).
    pub fn into_simulation(mut self, stop_time: f64) -> Result<Simulation, RunError> {
        self.system.stop_time = stop_time;
        Simulation::build(&self.system, self.slaves)
    }

    /// Initialize, step to `stop_time` (a whole number of steps from the start), terminate;
    /// every observer sees every row.
    pub fn simulate_until(mut self, stop_time: f64) -> Result<ExecutionOutcome, RunError> {
        for o in &self.observers {
            self.system.observed.extend(o.observed());
        }
        self.system.stop_time = stop_time;
        let mut sim = Simulation::build(&self.system, self.slaves)?;
        // Nobody looks at the rows: do not assemble them.
        sim.set_recording(!self.observers.is_empty());
        let names: Vec<String> = sim
            .slaves()
            .iter()
            .map(|s| s.instance_name().to_string())
            .collect();
        let n = sim.n_steps();
        fn info<'a>(sim: &'a Simulation, names: &'a [String]) -> RunInfo<'a> {
            RunInfo {
                columns: sim.columns(),
                slaves: names,
                start_time: sim.start_time(),
                stop_time: sim.stop_time(),
                step: sim.step_size(),
                steps_planned: sim.n_steps(),
                steps_done: sim.steps_done(),
            }
        }
        let mut observers = self.observers;
        for o in observers.iter_mut() {
            o.simulation_started(&info(&sim, &names))
                .map_err(RunError::Output)?;
        }
        let mut emit = |t: f64, sim: &Simulation| {
            for o in observers.iter_mut() {
                o.step_complete(t, sim.row());
            }
        };

        let started = Instant::now();
        let mut failure: Option<RunError> = None;
        let mut last_time = None;
        let init = sim.initialize();
        let initialized = init.is_ok();
        let init_seconds = started.elapsed().as_secs_f64();
        let started = Instant::now();
        match init {
            Err(e) => failure = Some(e),
            Ok(()) => {
                for k in 0..n {
                    if let Err(e) = sim.step() {
                        failure = Some(e.into());
                        break;
                    }
                    let t = sim.time(k);
                    emit(t, &sim);
                    last_time = Some(t);
                }
                if failure.is_none() {
                    match sim.final_row() {
                        Ok(()) => {
                            let t = sim.time(n);
                            emit(t, &sim);
                            last_time = Some(t);
                        }
                        Err(e) => failure = Some(e.into()),
                    }
                }
            }
        }
        let wall_seconds = started.elapsed().as_secs_f64();
        let terminate_errors = sim.terminate();
        let mut sections = Vec::new();
        for o in observers.iter_mut() {
            sections.extend(
                o.simulation_finished(&info(&sim, &names))
                    .map_err(RunError::Output)?,
            );
        }
        Ok(ExecutionOutcome {
            failure,
            start_time: sim.start_time(),
            stop_time: sim.stop_time(),
            step: sim.step_size(),
            steps_planned: n,
            steps_done: sim.steps_done(),
            last_time,
            initialized,
            slaves: sim
                .slaves()
                .iter()
                .map(|s| SlaveSummary {
                    name: s.instance_name().to_string(),
                    model_name: s.model_name().to_string(),
                    warnings: s.warnings(),
                    logged_warnings: s.logged_warnings(),
                })
                .collect(),
            connections: sim.connections().to_vec(),
            terminate_errors,
            sections,
            init_seconds,
            wall_seconds,
        })
    }
}
