//! Symbols, instantiation (arguments, resource URIs, copied callbacks), logging and
//! freeing.

use super::osc;
use mrd_aas::*;
use std::ffi::{c_int, c_void, CStr, CString};
use std::ptr::{null, null_mut};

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
    let sink = LogSink::default();
    let mut no_logger = callbacks(&sink);
    no_logger.logger = null();
    for cb in [None, Some(&*no_logger)] {
        let c = instantiate_raw(&f, Some("a"), CO_SIMULATION, Some(&f.guid), Some(&res), cb);
        assert!(
            c.is_null(),
            "callbacks {:?}",
            cb.map(|_| "without a logger")
        );
    }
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
                                                         // The sink is boxed: its address is the componentEnvironment the instance keeps.
    let with_resources = |uri: &str| {
        let sink = Box::<LogSink>::default();
        let cb = callbacks(&sink);
        let c = instantiate_raw(
            &f,
            Some("a"),
            CO_SIMULATION,
            Some(&f.guid),
            Some(uri),
            Some(&cb),
        );
        (c, sink)
    };
    for uri in [encoded.as_str(), short.as_str()] {
        let (c, sink) = with_resources(uri);
        assert!(!c.is_null(), "{uri}: {:?}", sink.take());
        f.free(c);
    }
    let (c, sink) = with_resources("http://example/res");
    assert!(c.is_null());
    assert!(sink.contains("fmuResourceLocation"), "{:?}", sink.take());
}

#[test]
fn copies_instance_name_and_callbacks() {
    let f = osc();
    let sink = LogSink::default();
    let c = {
        let cb = callbacks(&sink);
        // The name's memory is freed when this returns.
        let c = instantiate_raw(
            &f,
            Some("copied-name"),
            CO_SIMULATION,
            Some(&f.guid),
            Some(&f.resource_uri()),
            Some(&cb),
        );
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
