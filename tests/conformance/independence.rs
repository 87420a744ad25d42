//! Independence: instances side by side and on threads, reset, FMU state, load/unload
//! cycles.

use super::{osc, rerun_alone, trajectory};
use mrd_aas::*;
use std::ffi::{c_char, c_void, CString};
use std::path::Path;
use std::ptr::null_mut;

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

/// Heap and resident memory are per process and the other tests run in parallel threads,
/// so a cycle measurement runs alone in a child process (this test binary, re-run on
/// `test`) with glibc's per-thread cache (tcache) off: glibc counts freed blocks held there
/// as in use. The parent checks the child passed and printed `marker`; returns true in the
/// child, which measures.
fn measures_in_a_child(test: &str, marker: &str) -> bool {
    if std::env::var_os("MRD_CYCLE_CHILD").is_some() {
        return true;
    }
    let out = rerun_alone(
        module_path!(),
        test,
        &[
            ("MRD_CYCLE_CHILD", "1"),
            ("GLIBC_TUNABLES", "glibc.malloc.tcache_count=0"),
        ],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    print!("{text}");
    assert!(
        out.status.success(),
        "child failed: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains(marker), "the child did not measure: {text}");
    false
}

/// One load, instantiate, `configure`, initialize (with `stop` as the stop time), 1 ms
/// step, free, unload of the library `so` of an unpacked FMU `dir`.
fn load_run_unload(dir: &Path, so: &Path, configure: impl Fn(&Fmi2, Component), stop: Option<f64>) {
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let guid = CString::new(attr(&xml, "guid").unwrap()).unwrap();
    let name = CString::new("cycle").unwrap();
    let res = CString::new(file_uri(&dir.join("resources"))).unwrap();
    let fmi = Fmi2::load(so);
    let sink = LogSink::default();
    let cb = callbacks(&sink);
    // SAFETY: the C strings and callbacks outlive the instance, which is freed before the
    // library is closed.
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
        configure(&fmi, c);
        (fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, stop.is_some() as i32, stop.unwrap_or(0.0));
        assert_eq!((fmi.fmi2EnterInitializationMode)(c), OK);
        assert_eq!((fmi.fmi2ExitInitializationMode)(c), OK);
        assert_eq!((fmi.fmi2DoStep)(c, 0.0, 1e-3, 1), OK, "{:?}", sink.take());
        (fmi.fmi2FreeInstance)(c);
    }
    fmi.lib.unwrap().close().unwrap();
}

#[test]
fn a_thousand_load_instantiate_free_unload_cycles() {
    if !measures_in_a_child(
        "a_thousand_load_instantiate_free_unload_cycles",
        "RSS growth over 1000 cycles",
    ) {
        return;
    }
    let dir = unpack(&fmu_path("oscillator"));
    let so = dir.join("binaries/linux64/oscillator.so");
    let cycle = || load_run_unload(&dir, &so, |_, _| {}, None);
    for _ in 0..50 {
        cycle(); // warm up allocator pools
    }
    // The counter sees what this process holds: 64 kB kept shows as 64 kB.
    let (heap_before, counter) = heap_in_use();
    let kept = std::hint::black_box(vec![1u8; 65536]);
    let seen = heap_in_use().0 as i64 - heap_before as i64;
    assert!(
        (65536..65536 + 4096).contains(&seen),
        "{counter} saw {seen} B of 65536"
    );
    drop(kept);
    // Both heap readings right after a cycle, nothing else between them.
    let before = rss_kb();
    let (heap_before, counter) = heap_in_use();
    for _ in 0..1000 {
        cycle();
    }
    let heap_grown = heap_in_use().0 as i64 - heap_before as i64;
    let rss_grown = rss_kb().saturating_sub(before);
    println!(
        "RSS growth over 1000 cycles: {rss_grown} kB; heap in use: {heap_grown:+} B ({counter})"
    );
    // What a cycle keeps: heap it never frees (the hook box of 94743eb was 16 B per
    // load: 16,000 B here) or a library that does not unload.
    assert!(
        heap_grown < 1000,
        "the heap in use grew by {heap_grown} B over 1000 cycles ({counter})"
    );
    assert_eq!(mappings_of(&so), 0, "oscillator.so is still mapped");
    // The resident set also holds a sanitizer's quarantine and bookkeeping (ASan: 55 MB
    // over these cycles, with no byte leaked): checked only without one.
    if !under_a_memory_checker() {
        assert!(
            rss_grown < 4096,
            "resident memory grew by {rss_grown} kB over 1000 cycles"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// The plant's road tables are shared by the plants of one loaded copy of the library
/// (`suspension`'s process-wide memo); unloading the library frees them (`.fini_array`
/// hook in fmu-plant). Without the hook each load/run/unload on road B would keep that
/// run's table: about 36 kB per cycle here.
#[test]
fn unloading_the_plant_frees_its_shared_road_tables() {
    if !measures_in_a_child(
        "unloading_the_plant_frees_its_shared_road_tables",
        "road B cycles",
    ) {
        return;
    }
    let dir = unpack(&fmu_path("mrd_aas_plant"));
    let so = dir.join("binaries/linux64/mrd_aas_plant.so");
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let road_vr: u32 = {
        let at = xml
            .find(r#"name="road_class""#)
            .expect("road_class in the XML");
        attr(&xml[at..], "valueReference").unwrap().parse().unwrap()
    };
    let class_b = CString::new("B").unwrap();
    let road_b = |fmi: &Fmi2, c: Component| {
        let value: *const c_char = class_b.as_ptr();
        // SAFETY: `c` is a live instance of `fmi`; one value reference, one C string.
        assert_eq!(unsafe { (fmi.fmi2SetString)(c, &road_vr, 1, &value) }, OK);
    };
    // A stop time: the plant builds the table for the whole 1 s run.
    twenty_cycles_keep_no_memory("road B", &so, || {
        load_run_unload(&dir, &so, road_b, Some(1.0))
    });
    let _ = std::fs::remove_dir_all(dir);
}

/// Five warm-up cycles (allocator pools), then 20 measured ones: the heap in use grows by
/// less than 4 kB and the library is unmapped at the end.
fn twenty_cycles_keep_no_memory(what: &str, so: &Path, cycle: impl Fn()) {
    for _ in 0..5 {
        cycle();
    }
    let (heap_before, counter) = heap_in_use();
    for _ in 0..20 {
        cycle();
    }
    let heap_grown = heap_in_use().0 as i64 - heap_before as i64;
    println!("{what} cycles: heap in use {heap_grown:+} B over 20 ({counter})");
    assert!(
        heap_grown < 4096,
        "the heap in use grew by {heap_grown} B over 20 {what} load/run/unload cycles ({counter})"
    );
    assert_eq!(mappings_of(so), 0, "{} is still mapped", so.display());
}

/// The controller's parsed networks are shared by the instances of one loaded copy of
/// the library (`fmu-controller`'s network cache); unloading the library frees them
/// (`.fini_array` hook in fmu-controller). Without the hook each load/run/unload would
/// keep that copy's parsed network and its 31 kB text: tens of kB per cycle.
#[test]
fn unloading_the_controller_frees_its_parsed_networks() {
    if !measures_in_a_child(
        "unloading_the_controller_frees_its_parsed_networks",
        "controller cycles",
    ) {
        return;
    }
    let dir = unpack(&fmu_path("mrd_aas_controller"));
    let so = dir.join("binaries/linux64/mrd_aas_controller.so");
    twenty_cycles_keep_no_memory("controller", &so, || {
        load_run_unload(&dir, &so, |_, _| {}, None)
    });
    let _ = std::fs::remove_dir_all(dir);
}
