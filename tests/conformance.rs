//! The Exporter section of shared/spec/fmi2-conformance.md, one test per line where a
//! line is testable, run against the packaged test FMU `oscillator` through its C ABI
//! exactly as a foreign host would load it.

use mrd_aas::fmi_seq::{legal, Function, St};
use mrd_aas::*;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr::{null, null_mut};

fn osc() -> Fmu {
    Fmu::open("oscillator")
}

// ------------------------------------------------------------------ symbols and basics

#[test]
fn exports_the_34_cs_functions_with_platform_and_version() {
    let f = osc();
    assert_eq!(FUNCTION_NAMES.len(), 34);
    unsafe {
        assert_eq!(
            CStr::from_ptr((f.fmi.fmi2GetTypesPlatform)())
                .to_str()
                .unwrap(),
            "default"
        );
        assert_eq!(
            CStr::from_ptr((f.fmi.fmi2GetVersion)()).to_str().unwrap(),
            "2.0"
        );
    }
}

// ------------------------------------------------------------------ instantiation

fn instantiate_raw(
    f: &Fmu,
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&str>,
    resources: Option<&str>,
    cb: Option<&CallbackFunctions>,
) -> Component {
    let name = name.map(|s| CString::new(s).unwrap());
    let guid = guid.map(|s| CString::new(s).unwrap());
    let res = resources.map(|s| CString::new(s).unwrap());
    let p = |s: &Option<CString>| s.as_ref().map(|s| s.as_ptr()).unwrap_or(null());
    unsafe {
        (f.fmi.fmi2Instantiate)(
            p(&name),
            fmu_type,
            p(&guid),
            p(&res),
            cb.map(|c| c as *const _).unwrap_or(null()),
            0,
            1,
        )
    }
}

#[test]
fn refuses_bad_instantiation_arguments_and_says_why() {
    let f = osc();
    let res = f.resource_uri();
    // (case, instance name, fmu type, GUID, expected log text)
    type Case<'a> = (&'a str, Option<&'a str>, c_int, Option<&'a str>, &'a str);
    let cases: [Case; 5] = [
        (
            "NULL GUID",
            Some("a"),
            CO_SIMULATION,
            None,
            "fmuGUID is NULL",
        ),
        (
            "wrong GUID",
            Some("a"),
            CO_SIMULATION,
            Some("{00000000-0000-0000-0000-000000000000}"),
            "does not match",
        ),
        (
            "empty name",
            Some(""),
            CO_SIMULATION,
            Some(&f.guid),
            "instanceName is empty",
        ),
        (
            "NULL name",
            None,
            CO_SIMULATION,
            Some(&f.guid),
            "instanceName is NULL",
        ),
        ("model exchange", Some("a"), 0, Some(&f.guid), "fmuType = 0"),
    ];
    for (what, name, ty, guid, expect) in cases {
        let sink = LogSink::default();
        let cb = callbacks(&sink);
        let c = instantiate_raw(&f, name, ty, guid, Some(&res), Some(&cb));
        assert!(c.is_null(), "{what}: instance returned");
        let lines = sink.take();
        assert!(
            lines
                .iter()
                .any(|l| l.message.contains(expect) && l.status == ERROR),
            "{what}: expected a log line with '{expect}', got {lines:?}"
        );
    }
    // No callbacks at all, or no logger: NULL, and nothing to crash on.
    assert!(instantiate_raw(
        &f,
        Some("a"),
        CO_SIMULATION,
        Some(&f.guid),
        Some(&res),
        None
    )
    .is_null());
    let sink = LogSink::default();
    let mut cb = callbacks(&sink);
    cb.logger = null();
    assert!(instantiate_raw(
        &f,
        Some("a"),
        CO_SIMULATION,
        Some(&f.guid),
        Some(&res),
        Some(&cb)
    )
    .is_null());
}

#[test]
fn accepts_both_file_uri_forms_with_spaces_and_refuses_other_schemes() {
    let f = osc();
    let path = f.dir.join("resources");
    assert!(
        path.to_string_lossy().contains(' '),
        "the test folder must contain a space"
    );
    let encoded = file_uri(&path); // file:///...%20...
    let short = encoded.replacen("file://", "file:", 1); // file:/...
    for uri in [encoded.as_str(), short.as_str()] {
        let sink = LogSink::default();
        let cb = callbacks(&sink);
        let c = instantiate_raw(
            &f,
            Some("a"),
            CO_SIMULATION,
            Some(&f.guid),
            Some(uri),
            Some(&cb),
        );
        assert!(!c.is_null(), "{uri}: {:?}", sink.take());
        f.free(c);
    }
    let sink = LogSink::default();
    let cb = callbacks(&sink);
    let c = instantiate_raw(
        &f,
        Some("a"),
        CO_SIMULATION,
        Some(&f.guid),
        Some("http://example/res"),
        Some(&cb),
    );
    assert!(c.is_null());
    assert!(sink.contains("fmuResourceLocation"), "{:?}", sink.take());
}

#[test]
fn copies_instance_name_and_callbacks() {
    let f = osc();
    let sink = LogSink::default();
    let c = {
        let cb = callbacks(&sink);
        let name = CString::new("copied-name").unwrap();
        let guid = CString::new(f.guid.clone()).unwrap();
        let res = CString::new(f.resource_uri()).unwrap();
        let c = unsafe {
            (f.fmi.fmi2Instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb,
                0,
                1,
            )
        };
        // Overwrite then free the caller's memory: the FMU must not read it again.
        let raw = Box::into_raw(cb);
        unsafe {
            std::ptr::write_bytes(
                raw as *mut u8,
                0xAB,
                std::mem::size_of::<CallbackFunctions>(),
            );
            drop(Box::from_raw(raw));
        }
        c
    };
    assert!(!c.is_null());
    // An illegal call makes the FMU log through the copied logger and name.
    assert_eq!(unsafe { (f.fmi.fmi2ExitInitializationMode)(c) }, ERROR);
    let lines = sink.take();
    assert!(
        lines.iter().any(|l| l.instance == "copied-name"),
        "{lines:?}"
    );
    f.free(c);
}

#[test]
fn logs_through_percent_s_with_declared_categories_only_when_enabled() {
    let f = osc();
    let declared: Vec<String> = f
        .xml
        .split("<Category name=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect();
    assert!(declared.len() >= 3, "{declared:?}");

    let sink = LogSink::default();
    let c = f.instantiate("log", &sink);
    // A '%' in a message must be harmless: ask for a category named with printf directives.
    let weird = CString::new("%s%n%s%d").unwrap();
    let cats = [weird.as_ptr()];
    assert_eq!(
        unsafe { (f.fmi.fmi2SetDebugLogging)(c, 1, 1, cats.as_ptr()) },
        ERROR
    );
    let lines = sink.take();
    assert!(
        lines.iter().any(|l| l.message.contains("%s%n%s%d")),
        "{lines:?}"
    );
    for l in &lines {
        assert!(
            l.format_was_percent_s,
            "logger called without \"%s\": {l:?}"
        );
        assert!(declared.contains(&l.category), "undeclared category {l:?}");
    }
    f.free(c);

    // Discard messages only when their category is on.
    let run_to_discard = |logging_on: bool, enable: Option<&str>| {
        let sink = LogSink::default();
        let c = f.instantiate_with("d", &sink, logging_on);
        if let Some(cat) = enable {
            let cat = CString::new(cat).unwrap();
            let cats = [cat.as_ptr()];
            assert_eq!(
                unsafe { (f.fmi.fmi2SetDebugLogging)(c, 1, 1, cats.as_ptr()) },
                OK
            );
        }
        assert_eq!(f.set_real(c, &[f.vr("x_limit")], &[0.5]), OK);
        assert_eq!(f.initialize(c, None), OK);
        let mut t = 0.0;
        let mut status = OK;
        for k in 0..2000 {
            status = f.do_step(c, t, 1e-3);
            if status != OK {
                break;
            }
            t = (k + 1) as f64 * 1e-3;
        }
        assert_eq!(status, DISCARD);
        f.free(c);
        sink.take()
    };
    let off = run_to_discard(false, None);
    assert!(
        off.iter().all(|l| l.category != "logStatusDiscard"),
        "{off:?}"
    );
    let on = run_to_discard(false, Some("logStatusDiscard"));
    assert!(
        on.iter()
            .any(|l| l.category == "logStatusDiscard" && l.status == DISCARD),
        "{on:?}"
    );
    let all = run_to_discard(true, None);
    assert!(
        all.iter().any(|l| l.category == "logStatusDiscard"),
        "{all:?}"
    );
}

#[test]
fn freeing_null_instance_and_null_state_are_no_ops() {
    let f = osc();
    unsafe { (f.fmi.fmi2FreeInstance)(null_mut()) };
    let sink = LogSink::default();
    let c = f.ready("s", &sink, None);
    let mut state: *mut c_void = null_mut();
    assert_eq!(unsafe { (f.fmi.fmi2FreeFMUstate)(c, &mut state) }, OK);
    assert_eq!(unsafe { (f.fmi.fmi2FreeFMUstate)(c, null_mut()) }, OK);
    f.free(c);
}

// ------------------------------------------------------------------ state machine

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

/// Outputs of an instance stepped `n` times by 1 ms with input F = 0.3.
fn trajectory(f: &Fmu, c: Component, n: usize) -> Vec<[f64; 3]> {
    let vrs = [f.vr("x"), f.vr("v"), f.vr("a")];
    let mut out = Vec::new();
    assert_eq!(f.set_real(c, &[f.vr("F")], &[0.3]), OK);
    for k in 0..n {
        assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
        let (s, v) = f.get_real(c, &vrs);
        assert_eq!(s, OK);
        out.push([v[0], v[1], v[2]]);
    }
    out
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

// ------------------------------------------------------------------ stepping

#[test]
fn steps_track_the_exact_solution() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("exact", &sink, None);
    let traj = trajectory(&f, c, 5000);
    // Exact: x'' + 0.4 x' + (2 pi)^2 x = 0.3, x(0) = 1, v(0) = 0, written out here.
    let k = (2.0 * std::f64::consts::PI).powi(2);
    let (sigma, w0) = (0.2f64, k.sqrt());
    let wd = (w0 * w0 - sigma * sigma).sqrt();
    let xe = 0.3 / k;
    let mut worst = 0.0f64;
    for (n, p) in traj.iter().enumerate() {
        let t = (n + 1) as f64 * 1e-3;
        let y0 = 1.0 - xe;
        let x = xe + (-sigma * t).exp() * (y0 * (wd * t).cos() + sigma * y0 / wd * (wd * t).sin());
        worst = worst.max((p[0] - x).abs());
    }
    assert!(worst < 1e-12, "max |x - exact| = {worst}");
    f.free(c);
}

#[test]
fn communication_points_from_rounding_masters_are_accepted() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("round", &sink, None);
    let reference_sink = LogSink::default();
    let r = f.ready("ref", &reference_sink, None);
    // Masters send 1 ms as these; the FMU must compare with a tolerance.
    assert_eq!(
        f.do_step(c, 0.0, 0.0010000000000012),
        OK,
        "{:?}",
        sink.take()
    );
    assert_eq!(f.do_step(c, 0.0009999999985, 1e-3), OK, "{:?}", sink.take());
    assert_eq!(
        f.do_step(c, 0.0020000000000012, 0.0009999999985),
        OK,
        "{:?}",
        sink.take()
    );
    for k in 0..3 {
        assert_eq!(f.do_step(r, k as f64 * 1e-3, 1e-3), OK);
    }
    let a = f.get_real(c, &[f.vr("x")]).1[0];
    let b = f.get_real(r, &[f.vr("x")]).1[0];
    assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    // A point that is really off is refused.
    assert_eq!(f.do_step(c, 0.0035, 1e-3), ERROR);
    assert!(sink.contains("does not match"));
    f.free(c);
    f.free(r);
}

#[test]
fn bad_step_sizes_and_steps_past_the_stop_time_are_errors() {
    let f = osc();
    for h in [0.0, -1e-3, f64::NAN] {
        let sink = LogSink::default();
        let c = f.ready("h", &sink, None);
        assert_eq!(f.do_step(c, 0.0, h), ERROR, "h = {h}");
        assert!(sink.contains("communicationStepSize"));
        f.free(c);
    }
    let sink = LogSink::default();
    let c = f.ready("stop", &sink, Some(0.01));
    for k in 0..10 {
        assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK, "step {k}");
    }
    assert_eq!(f.do_step(c, 0.01, 1e-3), ERROR);
    assert!(sink.contains("stop time"), "{:?}", sink.take());
    f.free(c);
}

#[test]
fn discard_reports_last_successful_time_and_terminated() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.instantiate("disc", &sink);
    // x starts at 0.5 and swings towards 2*F/k - 0.5 = 1.02 around the equilibrium 0.76.
    assert_eq!(f.set_real(c, &[f.vr("x_limit")], &[0.9]), OK);
    assert_eq!(f.set_real(c, &[f.vr("x0")], &[0.5]), OK);
    assert_eq!(f.set_real(c, &[f.vr("F")], &[30.0]), OK);
    assert_eq!(f.initialize(c, None), OK);
    let mut k = 0;
    let mut last_good = f.get_real(c, &[f.vr("x")]).1[0];
    while f.do_step(c, k as f64 * 1e-3, 1e-3) == OK {
        k += 1;
        last_good = f.get_real(c, &[f.vr("x")]).1[0];
        assert!(k < 2000, "no discard within 2 s");
    }
    assert!(k > 10, "the limit is reached after some steps, not at once");
    let mut t = f64::NAN;
    let mut terminated = 0;
    unsafe {
        assert_eq!(
            (f.fmi.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, &mut t),
            OK
        );
        assert_eq!(
            (f.fmi.fmi2GetBooleanStatus)(c, TERMINATED, &mut terminated),
            OK
        );
    }
    assert_eq!(t, k as f64 * 1e-3);
    assert_eq!(terminated, 1);
    // Values of the last good state stay readable.
    let (s, x) = f.get_real(c, &[f.vr("x")]);
    assert_eq!(s, OK);
    assert_eq!(x[0], last_good);
    f.free(c);
}

#[test]
fn getters_work_after_terminate() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("term", &sink, None);
    let traj = trajectory(&f, c, 100);
    assert_eq!(unsafe { (f.fmi.fmi2Terminate)(c) }, OK);
    let (s, v) = f.get_real(c, &[f.vr("x"), f.vr("v"), f.vr("a")]);
    assert_eq!(s, OK);
    assert_eq!(v.as_slice(), traj.last().unwrap().as_slice());
    f.free(c);
}

#[test]
fn panics_inside_the_model_are_caught() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("panic", &sink, None);
    let flag = f.vr("panic_in_step");
    assert_eq!(
        unsafe { (f.fmi.fmi2SetBoolean)(c, &flag, 1, [1].as_ptr()) },
        OK
    );
    assert_eq!(f.do_step(c, 0.0, 1e-3), FATAL);
    assert!(sink.contains("panic"), "{:?}", sink.take());
    // After fmi2Fatal nothing but fmi2FreeInstance: every call is refused, none crashes.
    assert_ne!(f.do_step(c, 0.0, 1e-3), OK);
    assert_ne!(f.get_real(c, &[f.vr("x")]).0, OK);
    f.free(c);
}

// ------------------------------------------------------------------ independence

#[test]
fn two_instances_interleaved_and_on_two_threads_match_solo_runs() {
    let f = osc();
    let solo = |m: f64| {
        let sink = LogSink::default();
        let c = f.instantiate("solo", &sink);
        assert_eq!(f.set_real(c, &[f.vr("m")], &[m]), OK);
        assert_eq!(f.initialize(c, None), OK);
        let t = trajectory(&f, c, 500);
        f.free(c);
        t
    };
    let (ra, rb) = (solo(1.0), solo(2.0));
    assert_ne!(ra, rb);
    // Interleaved in one thread.
    let (sa, sb) = (LogSink::default(), LogSink::default());
    let (a, b) = (f.instantiate("a", &sa), f.instantiate("b", &sb));
    assert_eq!(f.set_real(b, &[f.vr("m")], &[2.0]), OK);
    for c in [a, b] {
        assert_eq!(f.initialize(c, None), OK);
        assert_eq!(f.set_real(c, &[f.vr("F")], &[0.3]), OK);
    }
    let vrs = [f.vr("x"), f.vr("v"), f.vr("a")];
    for k in 0..500 {
        for (c, r) in [(a, &ra), (b, &rb)] {
            assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
            assert_eq!(f.get_real(c, &vrs).1.as_slice(), r[k].as_slice());
        }
    }
    // Free in the other order than created.
    f.free(b);
    f.free(a);
    // Two threads at once.
    struct Send(Component);
    unsafe impl std::marker::Send for Send {}
    let f = std::sync::Arc::new(f);
    let handles: Vec<_> = [(1.0, ra), (2.0, rb)]
        .into_iter()
        .map(|(m, reference)| {
            let f = f.clone();
            std::thread::spawn(move || {
                let sink = LogSink::default();
                let c = Send(f.instantiate("thread", &sink));
                let c = c.0;
                assert_eq!(f.set_real(c, &[f.vr("m")], &[m]), OK);
                assert_eq!(f.initialize(c, None), OK);
                let t = trajectory(&f, c, 500);
                f.free(c);
                assert_eq!(t, reference);
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}

#[test]
fn reset_behaves_exactly_like_a_fresh_instance_also_after_an_error() {
    let f = osc();
    let sink = LogSink::default();
    let fresh = f.ready("fresh", &sink, None);
    let reference = trajectory(&f, fresh, 300);
    f.free(fresh);

    let c = f.ready("reset", &sink, None);
    trajectory(&f, c, 123);
    assert_eq!(f.set_real(c, &[f.vr("F")], &[f64::NAN]), ERROR); // now in the error state
    assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK);
    assert_eq!(f.initialize(c, None), OK);
    assert_eq!(trajectory(&f, c, 300), reference);
    f.free(c);
}

#[test]
fn fmu_state_restore_and_serialization_are_bit_identical() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("state", &sink, None);
    trajectory(&f, c, 250);
    let mut st: *mut c_void = null_mut();
    assert_eq!(unsafe { (f.fmi.fmi2GetFMUstate)(c, &mut st) }, OK);
    let after = |c: Component| {
        let vrs = [f.vr("x"), f.vr("v"), f.vr("a")];
        let mut out = Vec::new();
        for k in 250..500 {
            assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
            out.push(f.get_real(c, &vrs).1);
        }
        out
    };
    let first = after(c);
    assert_eq!(unsafe { (f.fmi.fmi2SetFMUstate)(c, st) }, OK);
    assert_eq!(after(c), first, "set state, step again");

    // Serialize, free everything, deserialize into a fresh instance.
    let bytes = f.serialize_state(c, st);
    let n = bytes.len();
    assert_eq!(unsafe { (f.fmi.fmi2FreeFMUstate)(c, &mut st) }, OK);
    assert!(st.is_null());
    f.free(c);
    let sink2 = LogSink::default();
    let fresh = f.instantiate("fresh", &sink2);
    assert_eq!(f.restore_serialized(fresh, &bytes), OK);
    assert_eq!(after(fresh), first, "deserialized into a fresh instance");
    // Damaged bytes are refused with a reason.
    for damaged in [&bytes[..n / 2], &bytes[1..]] {
        let mut st3: *mut c_void = null_mut();
        let s = unsafe {
            (f.fmi.fmi2DeSerializeFMUstate)(
                fresh,
                damaged.as_ptr() as *const c_char,
                damaged.len(),
                &mut st3,
            )
        };
        assert_eq!(s, ERROR);
        assert!(st3.is_null());
    }
    assert!(sink2.contains("fmi2DeSerializeFMUstate"));
    f.free(fresh);
}

#[test]
fn a_thousand_load_instantiate_free_unload_cycles() {
    // Resident memory is per process and the other tests run in parallel threads, so the
    // measurement runs alone in a child process: this test binary, re-run on this test.
    if std::env::var_os("MRD_CYCLE_CHILD").is_none() {
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "a_thousand_load_instantiate_free_unload_cycles",
                "--exact",
                "--test-threads=1",
                "--nocapture",
            ])
            .env("MRD_CYCLE_CHILD", "1")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        print!("{text}");
        assert!(
            out.status.success(),
            "child failed: {text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains("RSS growth over 1000 cycles"),
            "the child did not measure: {text}"
        );
        return;
    }
    let dir = unpack(&fmu_path("oscillator"));
    let so = dir.join("binaries/linux64/oscillator.so");
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let guid = CString::new(attr(&xml, "guid").unwrap()).unwrap();
    let name = CString::new("cycle").unwrap();
    let res = CString::new(file_uri(&dir.join("resources"))).unwrap();
    let cycle = || {
        let fmi = Fmi2::load(&so);
        let sink = LogSink::default();
        let cb = callbacks(&sink);
        unsafe {
            let c = (fmi.fmi2Instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb,
                0,
                1,
            );
            assert!(!c.is_null());
            (fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0);
            (fmi.fmi2EnterInitializationMode)(c);
            (fmi.fmi2ExitInitializationMode)(c);
            assert_eq!((fmi.fmi2DoStep)(c, 0.0, 1e-3, 1), OK);
            (fmi.fmi2FreeInstance)(c);
        }
        fmi.lib.close().unwrap();
    };
    for _ in 0..50 {
        cycle(); // warm up allocator pools
    }
    let before = rss_kb();
    for _ in 0..1000 {
        cycle();
    }
    let grown = rss_kb().saturating_sub(before);
    println!("RSS growth over 1000 cycles: {grown} kB");
    assert!(
        grown < 4096,
        "resident memory grew by {grown} kB over 1000 cycles"
    );
    let _ = std::fs::remove_dir_all(dir);
}

// ------------------------------------------------------------------ hostile host (issue 16)

/// D3: a panic inside the model is fmi2Fatal with its message and location in the FMU's
/// log, and nothing on the host's stderr (no panic message, no backtrace). Run in a child
/// process (this test binary, filtered to this test) so its stderr can be captured.
#[test]
fn a_caught_panic_prints_nothing_on_the_hosts_stderr() {
    const CHILD: &str = "MRD_AAS_PANIC_STDERR_CHILD";
    const NAME: &str = "a_caught_panic_prints_nothing_on_the_hosts_stderr";
    if std::env::var_os(CHILD).is_some() {
        let f = osc();
        let sink = LogSink::default();
        let c = f.ready("panic", &sink, None);
        let flag = f.vr("panic_in_step");
        assert_eq!(
            unsafe { (f.fmi.fmi2SetBoolean)(c, &flag, 1, [1].as_ptr()) },
            OK
        );
        assert_eq!(f.do_step(c, 0.0, 1e-3), FATAL);
        assert!(
            sink.contains("panic_in_step is set (test hook)") && sink.contains("lib.rs:"),
            "{:?}",
            sink.take()
        );
        f.free(c);
        eprintln!("child done");
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", NAME, "--nocapture", "--test-threads=1"])
        .env(CHILD, "1")
        .env("RUST_BACKTRACE", "full")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed: {stderr}");
    assert!(
        stderr.contains("child done"),
        "the child did not run: {stderr}"
    );
    for leak in ["panicked", "panic_in_step", "backtrace", "stack backtrace"] {
        assert!(
            !stderr.contains(leak),
            "'{leak}' on the host's stderr: {stderr}"
        );
    }
}

/// D4: a serialized state whose status says stepInProgress, stepCanceled or fatal (or
/// whose times are not a history the FMU could have) is refused with fmi2Error naming the
/// field and the value; nothing is restored (the values read back unchanged), the instance
/// enters the error state as after any fmi2Error (FMI 2.0, 2.1.3): stepping and
/// fmi2CancelStep are illegal, and fmi2Reset brings it back to a usable instance.
#[test]
fn a_crafted_fmu_state_is_refused_and_the_instance_can_be_reset() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("source", &sink, None);
    assert_eq!(f.do_step(c, 0.0, 1e-3), OK);
    let mut st: *mut c_void = null_mut();
    assert_eq!(unsafe { (f.fmi.fmi2GetFMUstate)(c, &mut st) }, OK);
    let bytes = f.serialize_state(c, st);
    assert_eq!(unsafe { (f.fmi.fmi2FreeFMUstate)(c, &mut st) }, OK);
    f.free(c);
    // Layout (fmi2-export/src/state.rs): magic, guid and version tags, then the status.
    let tag = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let version_at = 12 + tag(8);
    let status_at = version_at + 4 + tag(version_at);
    let with = |offset: usize, new: &[u8]| {
        let mut b = bytes.clone();
        b[offset..offset + new.len()].copy_from_slice(new);
        b
    };
    let x = [f.vr("x")];
    for (crafted, field) in [
        (
            with(status_at, &(1u16 << 3).to_le_bytes()),
            "status = stepInProgress",
        ),
        (
            with(status_at, &(1u16 << 5).to_le_bytes()),
            "status = stepCanceled",
        ),
        (
            with(status_at, &(1u16 << 8).to_le_bytes()),
            "status = fatal",
        ),
        (
            with(status_at + 2 + 8, &f64::INFINITY.to_bits().to_le_bytes()),
            "clock step size = inf",
        ),
        (
            with(status_at + 2 + 16, &u64::MAX.to_le_bytes()),
            "clock step count = 18446744073709551615",
        ),
    ] {
        let sink = LogSink::default();
        let c = f.ready("target", &sink, None);
        assert_eq!(f.do_step(c, 0.0, 1e-3), OK);
        let before = f.get_real(c, &x);
        assert_eq!(f.restore_serialized(c, &crafted), ERROR, "{field}");
        assert!(
            sink.contains("fmi2DeSerializeFMUstate") && sink.contains(field),
            "{field}: {:?}",
            sink.take()
        );
        assert_eq!(f.get_real(c, &x), before, "{field}");
        assert_eq!(
            f.do_step(c, 1e-3, 1e-3),
            ERROR,
            "{field}: stepping after fmi2Error"
        );
        assert_eq!(unsafe { (f.fmi.fmi2CancelStep)(c) }, ERROR, "{field}");
        assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK, "{field}");
        assert_eq!(
            unsafe { (f.fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0) },
            OK,
            "{field}: usable after fmi2Reset"
        );
        f.free(c);
    }
}
