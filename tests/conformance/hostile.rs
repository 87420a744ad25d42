//! A hostile host (issue 16): nothing on the host's stderr, crafted FMU states.

use super::{osc, rerun_alone, stepped_into_a_panic};
use mrd_aas::*;
use std::ffi::c_void;
use std::ptr::null_mut;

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
        let c = stepped_into_a_panic(&f, &sink);
        assert!(
            sink.contains("panic_in_step is set (test hook)") && sink.contains("lib.rs:"),
            "{:?}",
            sink.take()
        );
        f.free(c);
        eprintln!("child done");
        return;
    }
    let out = rerun_alone(
        module_path!(),
        NAME,
        &[(CHILD, "1"), ("RUST_BACKTRACE", "full")],
    );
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
