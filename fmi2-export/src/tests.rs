//! The layer's state machine, dispatch and FMU state on a toy model, through the same
//! generic functions the C shims call (the C-ABI suites in `tests/` cover the shipped
//! FMUs as a foreign host sees them).

use crate::api;
use crate::ffi::*;
use crate::model::*;
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_void, CStr};
use std::ptr::null_mut;
use std::sync::Mutex;

/// A counter: `level` integrates `rate` each step; `gain` has a declared range and
/// `rate` a clamping check. `panic_now` makes the next step panic.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Toy {
    gain: f64,
    rate: f64,
    level: f64,
    steps: i32,
    panic_now: bool,
    mode: String,
}

fn clamp_rate(name: &str, v: &mut f64) -> SetOutcome {
    if *v > 10.0 {
        let asked = *v;
        *v = 10.0;
        SetOutcome::Warning(format!("{name} = {asked} clamped to 10"))
    } else {
        SetOutcome::Accepted
    }
}

fn parse_mode(s: &str) -> Result<String, String> {
    match s {
        "up" | "down" => Ok(s.to_string()),
        _ => Err(format!("unknown mode \"{s}\"; allowed: up, down")),
    }
}

impl Model for Toy {
    const INFO: ModelInfo = ModelInfo::new(
        "toy",
        "{00000000-0000-0000-0000-000000000001}",
        "A counter for the layer's own tests",
    )
    .author("tests")
    .version("1.2.3")
    .experiment(0.0, 1.0, 0.1);

    fn variables() -> Vec<Variable<Self>> {
        crate::variables![Toy;
            [parameter Real "gain" in "1", "Gain", gain, min = 0.0, max = 5.0],
            [parameter String "mode", "Direction", mode, show = String::as_str, parse = parse_mode],
            [tunable Boolean "panic_now", "Panic in the next step", panic_now],
            [input Real "rate" in "1/s", "Rate", rate, check = clamp_rate],
            [output Real "level" in "1", "Integral of gain * rate", |m| m.level],
            [output Integer "steps", "Completed steps", |m| m.steps],
        ]
    }

    fn new_default() -> Self {
        Toy {
            gain: 1.0,
            mode: "up".into(),
            ..Toy::default()
        }
    }

    fn exit_initialization(&mut self, _t: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> StepOutcome {
        if self.panic_now {
            panic!("toy panic");
        }
        let sign = if self.mode == "up" { 1.0 } else { -1.0 };
        self.level += sign * self.gain * self.rate * h;
        self.steps += 1;
        StepOutcome::Ok
    }
}

/// What the toy instance logged.
#[derive(Default)]
struct Sink(Mutex<Vec<(i32, String)>>);

impl Sink {
    fn has(&self, status: i32, needle: &str) -> bool {
        self.0
            .lock()
            .unwrap()
            .iter()
            .any(|(s, m)| *s == status && m.contains(needle))
    }
    fn count(&self) -> usize {
        self.0.lock().unwrap().len()
    }
}

/// A fixed six-argument logger: on x86-64 System V a variadic call passes the sixth
/// argument where a fixed one is read (stable Rust cannot define a variadic function).
unsafe extern "C" fn logger(
    env: *mut c_void,
    _instance: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    _format: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the layer passes the `Sink` given as environment and a C string message.
    let (sink, text) = unsafe {
        (
            &*(env as *const Sink),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    sink.0.lock().unwrap().push((status, text));
}

struct Toyed {
    c: fmi2Component,
    sink: Box<Sink>,
}

impl Toyed {
    fn new() -> Toyed {
        let sink = Box::new(Sink::default());
        let functions = fmi2CallbackFunctions {
            // SAFETY: same ABI for the fixed arguments (see `logger`); a non-null function
            // pointer is the `Some` of the `Option`.
            logger: unsafe {
                std::mem::transmute::<*const (), fmi2CallbackLogger>(logger as *const ())
            },
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*sink as *const Sink as *mut c_void,
        };
        // SAFETY: valid C strings and callbacks that outlive the instance.
        let c = unsafe {
            api::instantiate::<Toy>(
                c"toy".as_ptr(),
                FMI2_CO_SIMULATION,
                c"{00000000-0000-0000-0000-000000000001}".as_ptr(),
                std::ptr::null(),
                &functions,
                FMI2_FALSE,
                FMI2_TRUE,
            )
        };
        assert!(!c.is_null());
        Toyed { c, sink }
    }
    fn ready() -> Toyed {
        let t = Toyed::new();
        assert_eq!(t.setup(), FMI2_OK);
        assert_eq!(
            unsafe { api::enter_initialization_mode::<Toy>(t.c) },
            FMI2_OK
        );
        assert_eq!(
            unsafe { api::exit_initialization_mode::<Toy>(t.c) },
            FMI2_OK
        );
        t
    }
    fn setup(&self) -> fmi2Status {
        unsafe { api::setup_experiment::<Toy>(self.c, 0, 0.0, 0.0, 1, 1.0) }
    }
    fn set_real(&self, vr: u32, x: f64) -> fmi2Status {
        unsafe { api::set::<Toy, f64>(self.c, &vr, 1, &x) }
    }
    fn set_reals(&self, vrs: &[u32], xs: &[f64]) -> fmi2Status {
        unsafe { api::set::<Toy, f64>(self.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
    }
    fn get_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        let s = unsafe { api::get::<Toy, f64>(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; vrs.len()];
        let s = unsafe { api::get::<Toy, f64>(self.c, vrs.as_ptr(), vrs.len(), x.as_mut_ptr()) };
        (s, x)
    }
    fn step(&self, k: u32) -> fmi2Status {
        unsafe { api::do_step::<Toy>(self.c, k as f64 * 0.1, 0.1, 1) }
    }
    fn state(&self) -> crate::instance::State {
        // SAFETY: a live instance of `Toy`, not used concurrently.
        unsafe { (*(self.c as *const crate::instance::Instance<Toy>)).state }
    }
    fn serialize(&self) -> Vec<u8> {
        let mut st: fmi2FMUstate = null_mut();
        unsafe {
            assert_eq!(api::get_fmu_state::<Toy>(self.c, &mut st), FMI2_OK);
            let mut n = 0usize;
            assert_eq!(
                api::serialized_fmu_state_size::<Toy>(self.c, st, &mut n),
                FMI2_OK
            );
            let mut bytes = vec![0u8; n];
            assert_eq!(
                api::serialize_fmu_state::<Toy>(self.c, st, bytes.as_mut_ptr() as *mut c_char, n),
                FMI2_OK
            );
            assert_eq!(api::free_fmu_state::<Toy>(self.c, &mut st), FMI2_OK);
            bytes
        }
    }
    /// Deserializes and, when that succeeds, restores; returns the deserialize status.
    fn restore(&self, bytes: &[u8]) -> fmi2Status {
        let mut st: fmi2FMUstate = null_mut();
        unsafe {
            let s = api::deserialize_fmu_state::<Toy>(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut st,
            );
            if s == FMI2_OK {
                assert_eq!(api::set_fmu_state::<Toy>(self.c, st), FMI2_OK);
                assert_eq!(api::free_fmu_state::<Toy>(self.c, &mut st), FMI2_OK);
            }
            s
        }
    }
}

impl Drop for Toyed {
    fn drop(&mut self) {
        unsafe { api::free_instance::<Toy>(self.c) };
    }
}

// Real value references in table order: gain 0, rate 1, level 2.
const GAIN: u32 = 0;
const RATE: u32 = 1;
const LEVEL: u32 = 2;

#[test]
fn life_cycle_follows_the_state_machine() {
    use crate::instance::State;
    let t = Toyed::new();
    assert_eq!(t.state(), State::Instantiated);
    // Stepping before initialization is an illegal call: fmi2Error, state error.
    assert_eq!(t.step(0), FMI2_ERROR);
    assert!(t.sink.has(FMI2_ERROR, "fmi2DoStep: illegal call sequence"));
    assert_eq!(t.state(), State::Error);
    // fmi2Reset leaves the error state; a full run then works.
    assert_eq!(unsafe { api::reset::<Toy>(t.c) }, FMI2_OK);
    assert_eq!(t.state(), State::Instantiated);
    assert_eq!(t.setup(), FMI2_OK);
    assert_eq!(
        unsafe { api::exit_initialization_mode::<Toy>(t.c) },
        FMI2_ERROR
    );
    assert_eq!(unsafe { api::reset::<Toy>(t.c) }, FMI2_OK);
    assert_eq!(t.setup(), FMI2_OK);
    assert_eq!(
        unsafe { api::enter_initialization_mode::<Toy>(t.c) },
        FMI2_OK
    );
    assert_eq!(t.state(), State::InitializationMode);
    assert_eq!(
        unsafe { api::exit_initialization_mode::<Toy>(t.c) },
        FMI2_OK
    );
    assert_eq!(t.state(), State::StepComplete);
    assert_eq!(t.set_real(RATE, 2.0), FMI2_OK);
    for k in 0..10 {
        assert_eq!(t.step(k), FMI2_OK);
    }
    // Past the stop time (1.0): refused.
    assert_eq!(t.step(10), FMI2_ERROR);
    assert!(t.sink.has(FMI2_ERROR, "past the stop time"));
}

#[test]
fn getters_and_setters_check_references_states_and_values() {
    let t = Toyed::ready();
    // An output may not be set; an unknown reference is refused; both name the problem.
    assert_eq!(t.set_real(LEVEL, 1.0), FMI2_ERROR);
    assert!(t.sink.has(FMI2_ERROR, "variable 'level'"));
    let t = Toyed::ready();
    assert_eq!(t.get_real(7).0, FMI2_ERROR);
    assert!(t.sink.has(FMI2_ERROR, "unknown Real value reference 7"));
    // A fixed parameter may not be set after initialization.
    let t = Toyed::ready();
    assert_eq!(t.set_real(GAIN, 2.0), FMI2_ERROR);
    assert!(t
        .sink
        .has(FMI2_ERROR, "may not be set in state stepComplete"));
    // Non-finite: refused before the model sees it.
    let t = Toyed::ready();
    assert_eq!(t.set_real(RATE, f64::NAN), FMI2_ERROR);
    assert!(t.sink.has(FMI2_ERROR, "'rate' = NaN: not finite"));
    // A check's warning is fmi2Warning with the stored (clamped) value.
    let t = Toyed::ready();
    assert_eq!(t.set_real(RATE, 12.0), FMI2_WARNING);
    assert!(t.sink.has(FMI2_WARNING, "rate = 12 clamped to 10"));
    assert_eq!(t.get_real(RATE), (FMI2_OK, 10.0));
}

#[test]
fn declared_ranges_are_enforced_and_written_into_the_xml() {
    let t = Toyed::new();
    assert_eq!(t.set_real(GAIN, 6.0), FMI2_ERROR);
    assert!(t
        .sink
        .has(FMI2_ERROR, "gain = 6 is outside the valid range [0, 5]"));
    let t = Toyed::new();
    assert_eq!(t.set_real(GAIN, 5.0), FMI2_OK);
    assert_eq!(t.setup(), FMI2_OK);
    assert_eq!(
        unsafe { api::enter_initialization_mode::<Toy>(t.c) },
        FMI2_OK
    );
    assert_eq!(t.get_real(GAIN), (FMI2_OK, 5.0));
    let xml = crate::xml::model_description::<Toy>();
    assert!(
        xml.contains(r#"<Real unit="1" min="0.0" max="5.0" start="1.0"/>"#),
        "{xml}"
    );
    // Without a range nothing is written.
    assert!(xml.contains(r#"<Real unit="1/s" start="0.0"/>"#), "{xml}");
}

#[test]
fn many_values_in_one_call_match_one_at_a_time() {
    let t = Toyed::ready();
    assert_eq!(t.set_reals(&[RATE, RATE], &[1.0, 3.0]), FMI2_OK);
    assert_eq!(t.step(0), FMI2_OK);
    let (s, many) = t.get_reals(&[LEVEL, RATE, GAIN]);
    assert_eq!(s, FMI2_OK);
    let one: Vec<f64> = [LEVEL, RATE, GAIN]
        .iter()
        .map(|&v| t.get_real(v).1)
        .collect();
    assert_eq!(many, one);
    assert_eq!(many, vec![0.1 * 3.0, 3.0, 1.0]);
    // A warning among several values: fmi2Warning, every value stored.
    assert_eq!(t.set_reals(&[RATE, RATE], &[20.0, 4.0]), FMI2_WARNING);
    assert_eq!(t.get_real(RATE).1, 4.0);
    // An unknown reference in the middle stops there.
    assert_eq!(t.get_reals(&[LEVEL, 9]).0, FMI2_ERROR);
}

#[test]
fn strings_are_options_checked_by_name() {
    let t = Toyed::new();
    let vr = 0u32;
    let bad = [c"sideways".as_ptr()];
    assert_eq!(
        unsafe { api::set_string::<Toy>(t.c, &vr, 1, bad.as_ptr()) },
        FMI2_ERROR
    );
    assert!(t.sink.has(
        FMI2_ERROR,
        "mode: unknown mode \"sideways\"; allowed: up, down"
    ));
    let t = Toyed::new();
    let good = [c"down".as_ptr()];
    assert_eq!(
        unsafe { api::set_string::<Toy>(t.c, &vr, 1, good.as_ptr()) },
        FMI2_OK
    );
    let mut out: [fmi2String; 1] = [std::ptr::null()];
    let early = Toyed::new();
    assert_eq!(
        unsafe { api::get_string::<Toy>(early.c, &vr, 1, out.as_mut_ptr()) },
        FMI2_ERROR,
        "not readable before initialization mode"
    );
    assert_eq!(t.setup(), FMI2_OK);
    assert_eq!(
        unsafe { api::enter_initialization_mode::<Toy>(t.c) },
        FMI2_OK
    );
    assert_eq!(
        unsafe { api::get_string::<Toy>(t.c, &vr, 1, out.as_mut_ptr()) },
        FMI2_OK
    );
    assert_eq!(unsafe { CStr::from_ptr(out[0]) }.to_str().unwrap(), "down");
}

#[test]
fn a_panic_is_fatal_and_logged_with_its_location() {
    let t = Toyed::ready();
    let flag = 0u32;
    assert_eq!(unsafe { api::set::<Toy, bool>(t.c, &flag, 1, &1) }, FMI2_OK);
    assert_eq!(t.step(0), FMI2_FATAL);
    assert!(t.sink.has(
        FMI2_ERROR,
        "fmi2DoStep: internal error (panic caught): toy panic (at "
    ));
    assert!(t.sink.has(FMI2_ERROR, "tests.rs:"));
    // After fmi2Fatal every call is refused without logging.
    let n = t.sink.count();
    assert_eq!(t.get_real(LEVEL).0, FMI2_ERROR);
    assert_eq!(unsafe { api::reset::<Toy>(t.c) }, FMI2_ERROR);
    assert_eq!(t.sink.count(), n);
}

#[test]
fn a_restored_state_continues_bit_identically() {
    let t = Toyed::ready();
    assert_eq!(t.set_real(RATE, 1.5), FMI2_OK);
    for k in 0..3 {
        assert_eq!(t.step(k), FMI2_OK);
    }
    let bytes = t.serialize();
    let run = |t: &Toyed| -> Vec<u64> {
        (3..8)
            .map(|k| {
                assert_eq!(t.step(k), FMI2_OK);
                t.get_real(LEVEL).1.to_bits()
            })
            .collect()
    };
    let reference = run(&t);
    let fresh = Toyed::new();
    assert_eq!(fresh.restore(&bytes), FMI2_OK);
    assert_eq!(run(&fresh), reference);
}

/// Offset of the status field in a serialized toy state.
fn status_offset(bytes: &[u8]) -> usize {
    let guid = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
    let v_at = 12 + guid;
    let version = u32::from_le_bytes(bytes[v_at..v_at + 4].try_into().unwrap()) as usize;
    v_at + 4 + version
}

#[test]
fn a_crafted_state_is_refused_naming_the_field_and_the_instance_must_be_reset() {
    use crate::instance::State;
    let good = Toyed::ready();
    assert_eq!(good.step(0), FMI2_OK);
    let bytes = good.serialize();
    let at = status_offset(&bytes);
    let patch = |offset: usize, new: &[u8]| {
        let mut b = bytes.clone();
        b[offset..offset + new.len()].copy_from_slice(new);
        b
    };
    let f64_at = |i: usize| at + 2 + 8 * i; // base, step, k, start
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            patch(at, &(State::StepInProgress as u16).to_le_bytes()),
            "status = stepInProgress",
        ),
        (
            patch(at, &(State::StepCanceled as u16).to_le_bytes()),
            "status = stepCanceled",
        ),
        (
            patch(at, &(State::Fatal as u16).to_le_bytes()),
            "status = fatal",
        ),
        (patch(at, &3u16.to_le_bytes()), "status = 3"),
        (
            patch(f64_at(0), &f64::NAN.to_bits().to_le_bytes()),
            "clock base time = NaN",
        ),
        (
            patch(f64_at(1), &0f64.to_bits().to_le_bytes()),
            "clock step size = 0 with 1 steps",
        ),
        (
            patch(f64_at(2), &(1u64 << 60).to_le_bytes()),
            "clock step count = 1152921504606846976",
        ),
        (
            patch(f64_at(2), &7u64.to_le_bytes()),
            "last successful time = 0.1",
        ),
        (
            patch(f64_at(3), &5f64.to_bits().to_le_bytes()),
            "clock base time = 0",
        ),
        (patch(f64_at(4), &[2]), "stop time defined = 2"),
        (
            patch(f64_at(4) + 1 + 16, &[1]),
            "terminated = true in state stepComplete",
        ),
        (patch(12, b"X"), "guid = 'X"),
        (
            patch(status_offset(&bytes) - 1, b"9"),
            "version = '1.2.9', this FMU has '1.2.3'",
        ),
        (patch(0, b"FMI2RSv1"), "magic"),
        ([bytes.as_slice(), &[0]].concat(), "1 trailing bytes"),
        (bytes[..bytes.len() - 1].to_vec(), "truncated"),
    ];
    for (crafted, reason) in cases {
        let t = Toyed::ready();
        assert_eq!(t.set_real(RATE, 2.0), FMI2_OK);
        assert_eq!(t.step(0), FMI2_OK);
        assert_eq!(t.restore(&crafted), FMI2_ERROR, "{reason}");
        assert!(
            t.sink.has(FMI2_ERROR, "fmi2DeSerializeFMUstate: ") && t.sink.has(FMI2_ERROR, reason),
            "{reason}: {:?}",
            t.sink.0.lock().unwrap()
        );
        // Nothing was restored (the value reads back as it was), and the instance is in
        // the error state as after any fmi2Error: no step, no fmi2CancelStep, but
        // fmi2Reset brings it back.
        assert_eq!(t.state(), State::Error, "{reason}");
        assert_eq!(t.get_real(LEVEL), (FMI2_OK, 2.0 * 0.1), "{reason}");
        assert_eq!(t.step(1), FMI2_ERROR, "{reason}");
        assert_eq!(unsafe { api::cancel_step::<Toy>(t.c) }, FMI2_ERROR);
        assert_eq!(unsafe { api::reset::<Toy>(t.c) }, FMI2_OK);
        assert_eq!(t.state(), State::Instantiated, "{reason}");
    }
}

/// As a program linking models names them (`use super::*` sees only the model).
mod linked {
    use super::Toy;
    crate::fmi2_functions!(toy_shims, Toy);
}
use linked::toy_shims;

/// The shims without `#[no_mangle]` (as the fuzz targets link them): `lookup` knows every
/// FMI 2.0 co-simulation function, each a different function, and nothing else.
#[test]
fn the_shim_table_gives_each_co_simulation_function_by_name() {
    let names = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ];
    let mut seen = std::collections::HashSet::new();
    for n in names {
        let f = toy_shims::lookup(n).unwrap_or_else(|| panic!("lookup lacks {n}"));
        assert!(seen.insert(f as usize), "{n} is another name's function");
    }
    assert_eq!(seen.len(), 34);
    // Model-exchange functions are not co-simulation ones.
    assert!(toy_shims::lookup("fmi2GetDerivatives").is_none());
    let version = unsafe { CStr::from_ptr(toy_shims::fmi2GetVersion()) };
    assert_eq!(version.to_str(), Ok("2.0"));
    let toy = crate::instance::Slots::new(&Toy::variables());
    assert_eq!(toy.real.len(), 3);
}

/// The step-size check on the bits agrees with `h > 0 && h < inf` on every class of
/// double (zeros, subnormals, normals, the largest, infinities, NaNs of both signs) and
/// on random bit patterns.
#[test]
fn step_size_check_on_the_bits_is_the_float_compare() {
    let mut xs = vec![
        0.0,
        -0.0,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::MIN_POSITIVE,
        1e-3,
        -1e-3,
        f64::MAX,
        f64::MIN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7FF0_0000_0000_0001),
        f64::from_bits(u64::MAX),
    ];
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    for _ in 0..100_000 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        xs.push(f64::from_bits(s));
    }
    for h in xs {
        assert_eq!(
            crate::api::positive_finite(h),
            h > 0.0 && h < f64::INFINITY,
            "{h:e} ({:#x})",
            h.to_bits()
        );
    }
}
