//! Random FMI 2.0 co-simulation call sequences run through the C ABI of a packaged FMU,
//! checked against the standard's state table (section 4.2.4). Shared by the proptest
//! state-machine test (`tests/fmi_sequences.rs`) and the cargo-fuzz targets (`fuzz/`).
//!
//! The oracle, per call, with the state the standard says the instance is in:
//! - an illegal call (wrong state, unknown value reference, a variable that may not be
//!   set now, a NULL argument) answers fmi2Error, never fmi2OK or fmi2Warning;
//! - no call answers fmi2Fatal (a caught panic), fmi2Pending, or a status outside 0..=4;
//!   fmi2Discard only from fmi2DoStep; a logger call is always `"%s", message`;
//! - fmi2Reset outside the fatal state answers fmi2OK (an instance is never stuck);
//! - fmi2Instantiate with valid arguments returns an instance, with invalid ones NULL;
//! - a bystander instance stepped after every call is bit-identical to a solo run.
//!
//! The model tracks the state from the statuses the FMU answers: fmi2Error moves to the
//! error state, fmi2Discard from a step to stepFailed, a restored FMU state brings back
//! the state it was taken in.
//!
//! Parts: `vars` (the model description's variables), `ops` (the calls and their decoding
//! from bytes), `runner` (an FMU prepared for sequences), `session` (one run: the state
//! model and the bystander) and `apply` (one call, judged), `crafted` (FMU-state seeds and
//! their check), `watchdog` (hung calls).

mod apply;
mod crafted;
mod ops;
mod runner;
mod session;
mod vars;
pub mod watchdog;

pub use ops::{decode, Cp, InstArgs, Op, RealV, StrV, VarPick};
pub use runner::{Finding, Runner, MAX_BYSTANDER_STEPS, PLANT_PROFILES};
pub use vars::{variables, Ty, Var};

/// Co-simulation states of the standard's table (stepInProgress and stepCanceled are
/// never entered by a synchronous FMU, so no legal sequence reaches them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

/// The FMI 2.0 functions whose legality depends on the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// Legality per the co-simulation state table of FMI 2.0 (section 4.2.4), written from
/// the standard independently of the export layer's masks.
pub fn legal(f: Function, s: St) -> bool {
    use Function::*;
    use St::*;
    match f {
        SetDebugLogging | Reset | FmuState => s != Fatal,
        SetupExperiment | EnterInitializationMode => s == Instantiated,
        ExitInitializationMode => s == Init,
        Terminate => matches!(s, StepComplete | StepFailed),
        Get | GetDirectionalDerivative => {
            matches!(s, Init | StepComplete | StepFailed | Terminated | Error)
        }
        Set | SetRealInputDerivatives => matches!(s, Instantiated | Init | StepComplete),
        GetRealOutputDerivatives => matches!(s, StepComplete | StepFailed | Terminated | Error),
        DoStep => s == StepComplete,
        CancelStep => false,
        GetStatus => matches!(s, StepComplete | StepFailed | Terminated),
    }
}
