//! The physics as in-process slaves (after libcosim's `mock_slave`: a slave built from
//! code): `suspension`'s plant and controller stepped by `cosim`, without FMUs. Every
//! variable is Real; inputs have value references `0..`, outputs follow them.

use cosim::slave::{
    Causality, FailStatus, Initial, Slave, SlaveError, SlaveResult, VarType, Variability,
    VariableInfo,
};

/// A model stepped in process.
pub trait InProcessModel {
    const MODEL_NAME: &'static str;
    const INPUTS: &'static [&'static str];
    const OUTPUTS: &'static [&'static str];
    /// Called by `enter_initialization_mode` with the start and stop times, before any
    /// input is set: the model starts from the inputs it was built with. By default it
    /// needs nothing there.
    fn start(&mut self, _start_time: f64, _stop_time: Option<f64>) -> Result<(), String> {
        Ok(())
    }
    /// Advance from `t` by `h` with `inputs` (in `INPUTS` order) held over the step.
    fn step(&mut self, t: f64, h: f64, inputs: &[f64]) -> Result<(), String>;
    /// The outputs now, in `OUTPUTS` order.
    fn outputs(&self, out: &mut [f64]);
}

pub struct InProcessSlave<M> {
    name: String,
    model: M,
    variables: Vec<VariableInfo>,
    /// Inputs, then outputs, by value reference.
    values: Vec<f64>,
    start_time: f64,
    stop_time: Option<f64>,
}

impl<M: InProcessModel> InProcessSlave<M> {
    /// `initial_inputs` in `M::INPUTS` order: what the inputs hold until the master sets them.
    pub fn new(name: &str, model: M, initial_inputs: &[f64]) -> Self {
        assert_eq!(initial_inputs.len(), M::INPUTS.len(), "one value per input");
        let var = |i: usize, name: &str, causality| VariableInfo {
            name: name.to_string(),
            value_reference: i as u32,
            var_type: VarType::Real,
            causality,
            variability: Variability::Continuous,
            initial: (causality == Causality::Output).then_some(Initial::Calculated),
        };
        let n_in = M::INPUTS.len();
        let mut variables: Vec<VariableInfo> = M::INPUTS
            .iter()
            .enumerate()
            .map(|(i, n)| var(i, n, Causality::Input))
            .collect();
        variables.extend(
            M::OUTPUTS
                .iter()
                .enumerate()
                .map(|(i, n)| var(n_in + i, n, Causality::Output)),
        );
        let mut values = initial_inputs.to_vec();
        values.resize(n_in + M::OUTPUTS.len(), 0.0);
        InProcessSlave {
            name: name.to_string(),
            model,
            variables,
            values,
            start_time: 0.0,
            stop_time: None,
        }
    }

    fn refresh_outputs(&mut self) {
        let n_in = M::INPUTS.len();
        self.model.outputs(&mut self.values[n_in..]);
    }

    fn fail(&self, call: &'static str, message: String) -> SlaveError {
        let mut e = SlaveError::new(call, FailStatus::Error);
        e.detail = message;
        e
    }

    fn slot(&self, call: &'static str, vr: u32) -> SlaveResult<usize> {
        let i = vr as usize;
        if i < self.values.len() {
            Ok(i)
        } else {
            Err(self.fail(call, format!("no Real variable with value reference {vr}")))
        }
    }
}

impl<M: InProcessModel> Slave for InProcessSlave<M> {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_name(&self) -> &str {
        M::MODEL_NAME
    }
    fn variables(&self) -> &[VariableInfo] {
        &self.variables
    }
    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> SlaveResult {
        self.start_time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> SlaveResult {
        self.model
            .start(self.start_time, self.stop_time)
            .map_err(|m| self.fail("enter_initialization_mode", m))?;
        self.refresh_outputs();
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> SlaveResult {
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult {
        let n_in = M::INPUTS.len();
        self.model
            .step(t, h, &self.values[..n_in])
            .map_err(|m| self.fail("do_step", m))?;
        self.refresh_outputs();
        Ok(())
    }
    fn terminate(&mut self) -> SlaveResult {
        Ok(())
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult {
        for (vr, v) in vrs.iter().zip(values) {
            *v = self.values[self.slot("get_real", *vr)?];
        }
        Ok(())
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        for (vr, v) in vrs.iter().zip(values) {
            let i = self.slot("set_real", *vr)?;
            if i >= M::INPUTS.len() {
                return Err(self.fail(
                    "set_real",
                    format!("'{}' is an output", self.variables[i].name),
                ));
            }
            self.values[i] = *v;
        }
        Ok(())
    }
    fn get_integer(&mut self, vrs: &[u32], _: &mut [i32]) -> SlaveResult {
        no_such("get_integer", vrs)
    }
    fn set_integer(&mut self, vrs: &[u32], _: &[i32]) -> SlaveResult {
        no_such("set_integer", vrs)
    }
    fn get_boolean(&mut self, vrs: &[u32], _: &mut [bool]) -> SlaveResult {
        no_such("get_boolean", vrs)
    }
    fn set_boolean(&mut self, vrs: &[u32], _: &[bool]) -> SlaveResult {
        no_such("set_boolean", vrs)
    }
    fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        no_such("get_string", vrs).map(|_| Vec::new())
    }
    fn set_string(&mut self, vrs: &[u32], _: &[String]) -> SlaveResult {
        no_such("set_string", vrs)
    }
}

/// Only Real variables exist; an empty call is legal.
fn no_such(call: &'static str, vrs: &[u32]) -> SlaveResult {
    if vrs.is_empty() {
        Ok(())
    } else {
        let mut e = SlaveError::new(call, FailStatus::Error);
        e.detail = "an in-process slave has Real variables only".into();
        Err(e)
    }
}
