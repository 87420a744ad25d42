//! Every function in every state against the standard's table, unknown value
//! references, unsettable variables and non-finite inputs.

use super::{osc, trajectory};
use mrd_aas::fmi_seq::{legal, Function, St};
use mrd_aas::*;
use std::ffi::{c_char, c_int, c_void};
use std::ptr::{null, null_mut};

// The state table is `fmi_seq::legal` (one copy, shared with the sequence fuzzer);
// fatal is left out: no call here leads there.
const STATES: [St; 6] = [
    St::Instantiated,
    St::Init,
    St::StepComplete,
    St::StepFailed,
    St::Terminated,
    St::Error,
];

/// The row of the state table that the C function `function` falls under.
fn row(function: &str) -> Function {
    use Function::*;
    match function {
        "fmi2SetDebugLogging" => SetDebugLogging,
        "fmi2Reset" => Reset,
        "fmi2SetupExperiment" => SetupExperiment,
        "fmi2EnterInitializationMode" => EnterInitializationMode,
        "fmi2ExitInitializationMode" => ExitInitializationMode,
        "fmi2Terminate" => Terminate,
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => Get,
        "fmi2GetDirectionalDerivative" => GetDirectionalDerivative,
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => Set,
        "fmi2SetRealInputDerivatives" => SetRealInputDerivatives,
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => FmuState,
        "fmi2GetRealOutputDerivatives" => GetRealOutputDerivatives,
        "fmi2DoStep" => DoStep,
        "fmi2CancelStep" => CancelStep,
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => GetStatus,
        other => panic!("no table row for {other}"),
    }
}

/// An instance driven into state `s`.
fn in_state(f: &Fmu, sink: &LogSink, s: St) -> Component {
    let c = f.instantiate("sm", sink);
    assert!(!c.is_null());
    let fmi = &f.fmi;
    unsafe {
        if s == St::StepFailed {
            assert_eq!(f.set_real(c, &[f.vr("x_limit")], &[0.5]), OK);
        }
        if s == St::Instantiated {
            return c;
        }
        assert_eq!((fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.fmi2EnterInitializationMode)(c), OK);
        if s == St::Init {
            return c;
        }
        assert_eq!((fmi.fmi2ExitInitializationMode)(c), OK);
        match s {
            St::StepComplete => {}
            St::StepFailed => {
                let mut k = 0;
                while f.do_step(c, k as f64 * 1e-3, 1e-3) == OK {
                    k += 1;
                    assert!(k < 10_000);
                }
            }
            St::Terminated => assert_eq!((fmi.fmi2Terminate)(c), OK),
            St::Error => assert_eq!((fmi.fmi2EnterInitializationMode)(c), ERROR),
            _ => unreachable!(),
        }
    }
    sink.take();
    c
}

/// Calls `function` on `c` with arguments that are valid apart from the state; returns
/// its status (void functions report OK).
fn call(
    f: &Fmu,
    c: Component,
    function: &str,
    donor_state: *mut c_void,
    donor_bytes: &[u8],
) -> Status {
    let fmi = &f.fmi;
    let x = f.vr("x");
    let input = f.vr("F");
    let steps = f.vr("steps");
    let flag = f.vr("panic_in_step");
    let label = f.vr("label");
    let mut r = [0.0f64; 1];
    let mut i = [0 as c_int; 1];
    let mut s: [*const c_char; 1] = [null()];
    unsafe {
        match function {
            "fmi2SetDebugLogging" => (fmi.fmi2SetDebugLogging)(c, 1, 0, null()),
            "fmi2SetupExperiment" => (fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => (fmi.fmi2EnterInitializationMode)(c),
            "fmi2ExitInitializationMode" => (fmi.fmi2ExitInitializationMode)(c),
            "fmi2Terminate" => (fmi.fmi2Terminate)(c),
            "fmi2Reset" => (fmi.fmi2Reset)(c),
            "fmi2GetReal" => (fmi.fmi2GetReal)(c, &x, 1, r.as_mut_ptr()),
            "fmi2GetInteger" => (fmi.fmi2GetInteger)(c, &steps, 1, i.as_mut_ptr()),
            "fmi2GetBoolean" => (fmi.fmi2GetBoolean)(c, &flag, 1, i.as_mut_ptr()),
            "fmi2GetString" => (fmi.fmi2GetString)(c, &label, 1, s.as_mut_ptr()),
            "fmi2SetReal" => (fmi.fmi2SetReal)(c, &input, 1, [0.5].as_ptr()),
            "fmi2SetInteger" => (fmi.fmi2SetInteger)(c, null(), 0, null()),
            "fmi2SetBoolean" => (fmi.fmi2SetBoolean)(c, &flag, 1, [0].as_ptr()),
            "fmi2SetString" => (fmi.fmi2SetString)(c, null(), 0, null()),
            "fmi2GetFMUstate" => {
                let mut st: *mut c_void = null_mut();
                let status = (fmi.fmi2GetFMUstate)(c, &mut st);
                if !st.is_null() {
                    (fmi.fmi2FreeFMUstate)(c, &mut st);
                }
                status
            }
            "fmi2SetFMUstate" => (fmi.fmi2SetFMUstate)(c, donor_state),
            "fmi2FreeFMUstate" => {
                let mut st: *mut c_void = null_mut();
                (fmi.fmi2FreeFMUstate)(c, &mut st)
            }
            "fmi2SerializedFMUstateSize" => {
                let mut n = 0usize;
                (fmi.fmi2SerializedFMUstateSize)(c, donor_state, &mut n)
            }
            "fmi2SerializeFMUstate" => {
                let mut buf = vec![0 as c_char; donor_bytes.len()];
                (fmi.fmi2SerializeFMUstate)(c, donor_state, buf.as_mut_ptr(), buf.len())
            }
            "fmi2DeSerializeFMUstate" => {
                let mut st: *mut c_void = null_mut();
                let status = (fmi.fmi2DeSerializeFMUstate)(
                    c,
                    donor_bytes.as_ptr() as *const c_char,
                    donor_bytes.len(),
                    &mut st,
                );
                if !st.is_null() {
                    (fmi.fmi2FreeFMUstate)(c, &mut st);
                }
                status
            }
            "fmi2GetDirectionalDerivative" => {
                (fmi.fmi2GetDirectionalDerivative)(c, null(), 0, null(), 0, null(), null_mut())
            }
            "fmi2SetRealInputDerivatives" => {
                (fmi.fmi2SetRealInputDerivatives)(c, null(), 0, null(), null())
            }
            "fmi2GetRealOutputDerivatives" => {
                (fmi.fmi2GetRealOutputDerivatives)(c, null(), 0, null(), null_mut())
            }
            "fmi2DoStep" => (fmi.fmi2DoStep)(c, 0.0, 1e-3, 1),
            "fmi2CancelStep" => (fmi.fmi2CancelStep)(c),
            "fmi2GetStatus" => {
                let mut v = 0;
                (fmi.fmi2GetStatus)(c, 0, &mut v)
            }
            "fmi2GetRealStatus" => (fmi.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, r.as_mut_ptr()),
            "fmi2GetIntegerStatus" => (fmi.fmi2GetIntegerStatus)(c, 0, i.as_mut_ptr()),
            "fmi2GetBooleanStatus" => (fmi.fmi2GetBooleanStatus)(c, TERMINATED, i.as_mut_ptr()),
            "fmi2GetStringStatus" => (fmi.fmi2GetStringStatus)(c, 0, s.as_mut_ptr()),
            other => panic!("no call for {other}"),
        }
    }
}

#[test]
fn every_function_in_every_state_follows_the_standard_table() {
    let f = osc();
    let skip = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2Instantiate",
        "fmi2FreeInstance",
    ];
    // A donor state and its bytes, from another instance of the same FMU.
    let donor_sink = LogSink::default();
    let donor = f.ready("donor", &donor_sink, None);
    let mut donor_state: *mut c_void = null_mut();
    assert_eq!(
        unsafe { (f.fmi.fmi2GetFMUstate)(donor, &mut donor_state) },
        OK
    );
    let donor_bytes = f.serialize_state(donor, donor_state);
    // A bystander instance stepped between every call must not notice anything.
    let by_sink = LogSink::default();
    let bystander = f.ready("bystander", &by_sink, None);
    assert_eq!(f.set_real(bystander, &[f.vr("F")], &[0.3]), OK);
    let mut by_k = 0usize;
    let mut by_traj = Vec::new();

    let mut checked = 0;
    for name in FUNCTION_NAMES.iter().filter(|n| !skip.contains(n)) {
        for s in STATES {
            let sink = LogSink::default();
            let c = in_state(&f, &sink, s);
            let status = call(&f, c, name, donor_state, &donor_bytes);
            let lines = sink.take();
            let illegal_logged = lines
                .iter()
                .any(|l| l.message.contains("illegal call sequence"));
            if legal(row(name), s) {
                assert!(
                    !illegal_logged,
                    "{name} in {s:?} is legal but was refused: {lines:?}"
                );
            } else {
                assert_eq!(status, ERROR, "{name} in {s:?} must return fmi2Error");
                assert!(
                    illegal_logged,
                    "{name} in {s:?}: no 'illegal call sequence' log: {lines:?}"
                );
                assert!(
                    lines.iter().any(|l| l.message.contains(name)),
                    "{name} not named: {lines:?}"
                );
            }
            f.free(c);
            checked += 1;
            assert_eq!(f.do_step(bystander, by_k as f64 * 1e-3, 1e-3), OK);
            by_k += 1;
            by_traj.push(f.get_real(bystander, &[f.vr("x"), f.vr("v"), f.vr("a")]).1);
        }
    }
    assert_eq!(checked, 30 * STATES.len());
    // The bystander's trajectory equals a solo run, bit for bit.
    let solo_sink = LogSink::default();
    let solo = f.ready("solo", &solo_sink, None);
    let reference = trajectory(&f, solo, by_k);
    for (k, (a, b)) in by_traj.iter().zip(&reference).enumerate() {
        assert_eq!(
            a.as_slice(),
            b.as_slice(),
            "bystander disturbed at step {k}"
        );
    }
    assert!(by_sink.take().is_empty());
    unsafe { (f.fmi.fmi2FreeFMUstate)(donor, &mut donor_state) };
    f.free(donor);
    f.free(bystander);
    f.free(solo);
}

#[test]
fn unknown_value_references_and_unsettable_variables_are_errors() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("v", &sink, None);
    let (s, _) = f.get_real(c, &[9999]);
    assert_eq!(s, ERROR);
    assert!(sink.contains("unknown Real value reference 9999"));
    f.free(c);
    // A fixed parameter after initialization, and an output at any time.
    for (var, value) in [("m", 2.0), ("x", 0.1)] {
        let sink = LogSink::default();
        let c = f.ready("v", &sink, None);
        assert_eq!(f.set_real(c, &[f.vr(var)], &[value]), ERROR);
        assert!(
            sink.contains(&format!("'{var}'")),
            "{var}: {:?}",
            sink.take()
        );
        f.free(c);
    }
    // A refused value names the variable and the value, and loses nothing.
    let sink = LogSink::default();
    let c = f.instantiate("v", &sink);
    assert_eq!(f.set_real(c, &[f.vr("m")], &[-3.0]), ERROR);
    assert!(sink.contains("'m' = -3"), "{:?}", sink.take());
    f.free(c);
}

#[test]
fn non_finite_inputs_are_refused_with_the_name_and_value() {
    let f = osc();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let sink = LogSink::default();
        let c = f.ready("nf", &sink, None);
        assert_eq!(f.do_step(c, 0.0, 1e-3), OK);
        let before = f.get_real(c, &[f.vr("x"), f.vr("F")]).1;
        assert_eq!(f.set_real(c, &[f.vr("F")], &[bad]), ERROR);
        let lines = sink.take();
        assert!(
            lines
                .iter()
                .any(|l| l.message.contains("'F'") && l.message.contains(&format!("{bad}"))),
            "{bad}: {lines:?}"
        );
        // The last good state stays readable.
        let (s, after) = f.get_real(c, &[f.vr("x"), f.vr("F")]);
        assert_eq!(s, OK);
        assert_eq!(before, after);
        f.free(c);
    }
}
