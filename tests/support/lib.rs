//! Helpers shared by the workspace-level tests in `tests/`: find and unpack a packaged
//! FMU, load its shared library through the raw FMI 2.0 C ABI, and collect what it logs.
//!
//! These tests deliberately do not use the project's export layer or importer: they see
//! the FMU exactly as a foreign C host would.
// The helpers hand FMU handles (raw pointers) straight to the FMU under test, whose
// job it is to check them; that is what these tests exercise.
#![allow(
    non_snake_case,
    clippy::missing_safety_doc,
    clippy::not_unsafe_ptr_arg_deref
)]

pub mod fmi_seq;

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub type Component = *mut c_void;
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const CO_SIMULATION: c_int = 1;
pub const LAST_SUCCESSFUL_TIME: c_int = 2;
pub const TERMINATED: c_int = 3;

pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `target/fmu/<id>.fmu` (or `$MRD_AAS_FMU_DIR/<id>.fmu`: scripts/sanitize points the
/// suites at instrumented builds), or a panic that says how to make it.
pub fn fmu_path(id: &str) -> PathBuf {
    let dir = std::env::var_os("MRD_AAS_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target").join("fmu"));
    let p = dir.join(format!("{id}.fmu"));
    assert!(
        p.exists(),
        "{} is missing: run `cargo run -p harness -- package` first (the README's test command does)",
        p.display()
    );
    p
}

/// Unpacks an FMU into a fresh folder whose path contains a space (so resource URIs
/// must be percent-encoded and decoded), and returns the folder.
pub fn unpack(fmu: &Path) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!(
        "mrd aas fmu {} {} {n}",
        fmu.file_stem().unwrap().to_string_lossy(),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = std::fs::File::open(fmu).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    zip.extract(&dir).unwrap();
    dir
}

/// A `file:` URI of a folder, percent-encoding what a URI may not hold.
pub fn file_uri(path: &Path) -> String {
    let mut s = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                s.push(b as char)
            }
            _ => s.push_str(&format!("%{b:02X}")),
        }
    }
    s
}

/// One line the FMU sent to the logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// The message after applying the format: the FMU must always send "%s", message.
    pub message: String,
    pub format_was_percent_s: bool,
}

/// What one instance's logger received; its address is the componentEnvironment.
#[derive(Default)]
pub struct LogSink {
    pub lines: Mutex<Vec<LogLine>>,
}

impl LogSink {
    pub fn take(&self) -> Vec<LogLine> {
        std::mem::take(&mut *self.lines.lock().unwrap())
    }
    pub fn contains(&self, needle: &str) -> bool {
        self.lines
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.message.contains(needle))
    }
}

/// The logger. C calls it variadically; on x86-64 System V a variadic call passes the
/// sixth argument in the same register as a fixed one, so a fixed six-argument function
/// reads `"%s", message` correctly (stable Rust cannot define a variadic function).
unsafe extern "C" fn logger(
    env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let fmt = s(format);
    let percent_s = fmt == "%s";
    let line = LogLine {
        instance: s(instance),
        status,
        category: s(category),
        message: if percent_s { s(arg) } else { fmt },
        format_was_percent_s: percent_s,
    };
    if !env.is_null() {
        let sink = unsafe { &*(env as *const LogSink) };
        sink.lines.lock().unwrap().push(line);
    }
}

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: *const c_void,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: *const c_void,
    pub component_environment: *mut c_void,
}

unsafe extern "C" fn calloc_cb(n: usize, size: usize) -> *mut c_void {
    unsafe { libc_calloc(n, size) }
}
unsafe extern "C" fn free_cb(p: *mut c_void) {
    unsafe { libc_free(p) }
}
extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

/// Callbacks pointing at `sink`; the struct is boxed so a test can free it right after
/// `fmi2Instantiate` (the FMU must have copied it).
pub fn callbacks(sink: &LogSink) -> Box<CallbackFunctions> {
    Box::new(CallbackFunctions {
        logger: logger as *const c_void,
        allocate_memory: Some(calloc_cb),
        free_memory: Some(free_cb),
        step_finished: std::ptr::null(),
        component_environment: sink as *const LogSink as *mut c_void,
    })
}

pub type Vr = c_uint;

macro_rules! fmi2_functions {
    ($($name:ident : $ty:ty),* $(,)?) => {
        /// The 34 FMI 2.0 CS functions of one loaded library (or of a model linked into
        /// this program: `lib` is then None).
        pub struct Fmi2 {
            pub lib: Option<libloading::Library>,
            $(pub $name: $ty,)*
        }
        pub const FUNCTION_NAMES: &[&str] = &[$(stringify!($name)),*];
        impl Fmi2 {
            /// Loads `binaries/linux64/<id>.so` of an unpacked FMU.
            pub fn load(so: &Path) -> Fmi2 {
                unsafe {
                    let lib = libloading::Library::new(so).unwrap_or_else(|e| panic!("{}: {e}", so.display()));
                    $(let $name: $ty = *lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes())
                        .unwrap_or_else(|e| panic!("{} lacks {}: {e}", so.display(), stringify!($name)));)*
                    Fmi2 { lib: Some(lib), $($name,)* }
                }
            }

            /// The functions of a model linked into this program, by FMI name (the
            /// `lookup` of `fmi2_export::fmi2_functions!`): the fuzz targets call the
            /// model in process, so its code is instrumented.
            ///
            /// # Safety
            /// `lookup(name)` must be a function of the FMI 2.0 signature `name` names.
            pub unsafe fn linked(lookup: fn(&str) -> Option<*const c_void>) -> Fmi2 {
                $(let p = lookup(stringify!($name))
                    .unwrap_or_else(|| panic!("linked model lacks {}", stringify!($name)));
                // SAFETY: the caller guarantees `p` has this function's signature.
                let $name = unsafe { std::mem::transmute::<*const c_void, $ty>(p) };)*
                Fmi2 { lib: None, $($name,)* }
            }
        }
    };
}

fmi2_functions! {
    fmi2GetTypesPlatform: unsafe extern "C" fn() -> *const c_char,
    fmi2GetVersion: unsafe extern "C" fn() -> *const c_char,
    fmi2SetDebugLogging: unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> Status,
    fmi2Instantiate: unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int) -> Component,
    fmi2FreeInstance: unsafe extern "C" fn(Component),
    fmi2SetupExperiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status,
    fmi2EnterInitializationMode: unsafe extern "C" fn(Component) -> Status,
    fmi2ExitInitializationMode: unsafe extern "C" fn(Component) -> Status,
    fmi2Terminate: unsafe extern "C" fn(Component) -> Status,
    fmi2Reset: unsafe extern "C" fn(Component) -> Status,
    fmi2GetReal: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status,
    fmi2GetInteger: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status,
    fmi2GetBoolean: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status,
    fmi2GetString: unsafe extern "C" fn(Component, *const Vr, usize, *mut *const c_char) -> Status,
    fmi2SetReal: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> Status,
    fmi2SetInteger: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> Status,
    fmi2SetBoolean: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> Status,
    fmi2SetString: unsafe extern "C" fn(Component, *const Vr, usize, *const *const c_char) -> Status,
    fmi2GetFMUstate: unsafe extern "C" fn(Component, *mut *mut c_void) -> Status,
    fmi2SetFMUstate: unsafe extern "C" fn(Component, *mut c_void) -> Status,
    fmi2FreeFMUstate: unsafe extern "C" fn(Component, *mut *mut c_void) -> Status,
    fmi2SerializedFMUstateSize: unsafe extern "C" fn(Component, *mut c_void, *mut usize) -> Status,
    fmi2SerializeFMUstate: unsafe extern "C" fn(Component, *mut c_void, *mut c_char, usize) -> Status,
    fmi2DeSerializeFMUstate: unsafe extern "C" fn(Component, *const c_char, usize, *mut *mut c_void) -> Status,
    fmi2GetDirectionalDerivative: unsafe extern "C" fn(Component, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> Status,
    fmi2SetRealInputDerivatives: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *const f64) -> Status,
    fmi2GetRealOutputDerivatives: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *mut f64) -> Status,
    fmi2DoStep: unsafe extern "C" fn(Component, f64, f64, c_int) -> Status,
    fmi2CancelStep: unsafe extern "C" fn(Component) -> Status,
    fmi2GetStatus: unsafe extern "C" fn(Component, c_int, *mut Status) -> Status,
    fmi2GetRealStatus: unsafe extern "C" fn(Component, c_int, *mut f64) -> Status,
    fmi2GetIntegerStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> Status,
    fmi2GetBooleanStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> Status,
    fmi2GetStringStatus: unsafe extern "C" fn(Component, c_int, *mut *const c_char) -> Status,
}

/// A loaded, unpacked FMU with its model description text.
pub struct Fmu {
    pub dir: PathBuf,
    pub id: String,
    pub guid: String,
    pub xml: String,
    pub fmi: Fmi2,
}

impl Fmu {
    pub fn open(id: &str) -> Fmu {
        Fmu::open_with(id, |dir| {
            Fmi2::load(&dir.join("binaries/linux64").join(format!("{id}.so")))
        })
    }

    /// As `open` (unpacked: the model description and resources), with the functions
    /// `functions(folder)` gives, e.g. `Fmi2::linked` for a model linked in process.
    pub fn open_with(id: &str, functions: impl FnOnce(&Path) -> Fmi2) -> Fmu {
        let dir = unpack(&fmu_path(id));
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
        let guid = attr(&xml, "guid").expect("guid attribute");
        let fmi = functions(&dir);
        Fmu {
            dir,
            id: id.to_string(),
            guid,
            xml,
            fmi,
        }
    }

    pub fn resource_uri(&self) -> String {
        file_uri(&self.dir.join("resources"))
    }

    /// Value reference of a variable by name (from the model description).
    pub fn vr(&self, name: &str) -> Vr {
        let v = attr(self.element(name), "valueReference").unwrap();
        v.parse().unwrap()
    }

    /// The model description's text of one ScalarVariable, from its name on.
    pub fn element(&self, name: &str) -> &str {
        let key = format!("name=\"{name}\"");
        let at = self
            .xml
            .find(&key)
            .unwrap_or_else(|| panic!("{}: no variable '{name}'", self.id));
        let rest = &self.xml[at..];
        &rest[..rest.find("</ScalarVariable>").unwrap()]
    }

    /// Instantiates with `sink` as logger environment (logging on).
    pub fn instantiate(&self, name: &str, sink: &LogSink) -> Component {
        self.instantiate_with(name, sink, true)
    }

    pub fn instantiate_with(&self, name: &str, sink: &LogSink, logging_on: bool) -> Component {
        let cb = callbacks(sink);
        let name = CString::new(name).unwrap();
        let guid = CString::new(self.guid.clone()).unwrap();
        let res = CString::new(self.resource_uri()).unwrap();
        let c = unsafe {
            (self.fmi.fmi2Instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb,
                0,
                logging_on as c_int,
            )
        };
        drop(cb); // the FMU must have copied the callbacks
        c
    }

    /// Instantiate, set up (start 0, optional stop), initialize: ready for fmi2DoStep.
    pub fn ready(&self, name: &str, sink: &LogSink, stop: Option<f64>) -> Component {
        let c = self.instantiate(name, sink);
        assert!(!c.is_null(), "instantiate failed: {:?}", sink.take());
        unsafe {
            assert_eq!(
                (self.fmi.fmi2SetupExperiment)(
                    c,
                    0,
                    0.0,
                    0.0,
                    stop.is_some() as c_int,
                    stop.unwrap_or(0.0)
                ),
                OK
            );
            assert_eq!((self.fmi.fmi2EnterInitializationMode)(c), OK);
            assert_eq!(
                (self.fmi.fmi2ExitInitializationMode)(c),
                OK,
                "{:?}",
                sink.take()
            );
        }
        c
    }

    /// `fmi2SetupExperiment` (start 0, optional stop), enter and exit initialization;
    /// returns the first status that is not OK, or OK.
    pub fn initialize(&self, c: Component, stop: Option<f64>) -> Status {
        unsafe {
            let s = (self.fmi.fmi2SetupExperiment)(
                c,
                0,
                0.0,
                0.0,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            );
            if s != OK {
                return s;
            }
            let s = (self.fmi.fmi2EnterInitializationMode)(c);
            if s != OK {
                return s;
            }
            (self.fmi.fmi2ExitInitializationMode)(c)
        }
    }

    pub fn set_string(&self, c: Component, name: &str, value: &str) -> Status {
        let vr = self.vr(name);
        let v = CString::new(value).unwrap();
        unsafe { (self.fmi.fmi2SetString)(c, &vr, 1, [v.as_ptr()].as_ptr()) }
    }

    pub fn get_real(&self, c: Component, vrs: &[Vr]) -> (Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { (self.fmi.fmi2GetReal)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn set_real(&self, c: Component, vrs: &[Vr], values: &[f64]) -> Status {
        unsafe { (self.fmi.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn do_step(&self, c: Component, t: f64, h: f64) -> Status {
        unsafe { (self.fmi.fmi2DoStep)(c, t, h, 1) }
    }

    /// The bytes of FMU state `st` (fmi2SerializedFMUstateSize + fmi2SerializeFMUstate).
    pub fn serialize_state(&self, c: Component, st: *mut c_void) -> Vec<u8> {
        let mut n = 0;
        unsafe {
            assert_eq!((self.fmi.fmi2SerializedFMUstateSize)(c, st, &mut n), OK);
            let mut bytes = vec![0u8; n];
            assert_eq!(
                (self.fmi.fmi2SerializeFMUstate)(c, st, bytes.as_mut_ptr() as *mut c_char, n),
                OK
            );
            bytes
        }
    }

    /// Deserializes `bytes` and sets the state into `c`; returns the first status that is
    /// not OK, or OK. The temporary FMU state is freed.
    pub fn restore_serialized(&self, c: Component, bytes: &[u8]) -> Status {
        let mut st: *mut c_void = std::ptr::null_mut();
        unsafe {
            let s = (self.fmi.fmi2DeSerializeFMUstate)(
                c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut st,
            );
            if s != OK {
                assert!(st.is_null(), "a refused state must not be handed out");
                return s;
            }
            let s = (self.fmi.fmi2SetFMUstate)(c, st);
            (self.fmi.fmi2FreeFMUstate)(c, &mut st);
            s
        }
    }

    pub fn free(&self, c: Component) {
        unsafe { (self.fmi.fmi2FreeInstance)(c) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The first `key="value"` attribute value in `text`.
pub fn attr(text: &str, key: &str) -> Option<String> {
    let pat = format!(" {key}=\"");
    let at = text.find(&pat)? + pat.len();
    let end = text[at..].find('"')?;
    Some(text[at..at + end].to_string())
}

/// Resident memory of this process in kB (Linux).
pub fn rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap()
}

/// CPU time this thread has used. An FMU call runs on the caller's thread, so this is
/// its work: unlike the wall clock it does not count the time a loaded machine (or a
/// `nice -n 19` campaign) leaves the thread waiting for a core.
pub fn thread_cpu_time() -> std::time::Duration {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: c_int, t: *mut Timespec) -> c_int;
    }
    const CLOCK_THREAD_CPUTIME_ID: c_int = 3;
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `t` is a valid timespec for the call to fill (x86-64 Linux layout).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    std::time::Duration::new(t.sec as u64, t.nsec as u32)
}

/// Bytes of heap this process holds (handed out by the allocator and not yet freed), and
/// whose count it is. Under AddressSanitizer its own count of live bytes (blocks held in
/// its quarantine after `free` are not live), else glibc's `mallinfo2` (in-use bytes of
/// the arenas plus mmapped blocks). Unlike the resident set, this does not grow with an
/// allocator's or a sanitizer's bookkeeping (quarantine, stack depot, shadow pages), so a
/// growth is memory the program really kept.
pub fn heap_in_use() -> (u64, &'static str) {
    type Count = unsafe extern "C" fn() -> usize;
    let this = libloading::os::unix::Library::this();
    // SAFETY: the ASan runtime's interface function has this signature (no arguments,
    // returns size_t); absent without the sanitizer.
    if let Ok(count) = unsafe { this.get::<Count>(b"__sanitizer_get_current_allocated_bytes\0") } {
        // SAFETY: as above; it only reads the allocator's statistics.
        return (unsafe { count() } as u64, "AddressSanitizer live bytes");
    }
    #[repr(C)]
    struct Mallinfo2 {
        arena: usize,
        ordblks: usize,
        smblks: usize,
        hblks: usize,
        hblkhd: usize,
        usmblks: usize,
        fsmblks: usize,
        uordblks: usize,
        fordblks: usize,
        keepcost: usize,
    }
    extern "C" {
        fn mallinfo2() -> Mallinfo2;
    }
    // SAFETY: glibc >= 2.33 (Debian 12 has 2.36); returns the struct by value.
    let m = unsafe { mallinfo2() };
    ((m.uordblks + m.hblkhd) as u64, "glibc mallinfo2")
}

/// Whether this process runs under a memory checker (AddressSanitizer linked in, or
/// valgrind's preload mapped), whose bookkeeping makes the resident set meaningless.
pub fn under_a_memory_checker() -> bool {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap_or_default();
    heap_in_use().1 != "glibc mallinfo2" || maps.contains("vgpreload")
}

/// Mappings of `path` in this process (0 once a loaded library is really unloaded).
pub fn mappings_of(path: &Path) -> usize {
    let name = path.to_string_lossy();
    std::fs::read_to_string("/proc/self/maps")
        .unwrap_or_default()
        .lines()
        .filter(|l| l.ends_with(name.as_ref()))
        .count()
}

/// Issue 16's contract for a refused call: `what` returned fmi2Error within 1 s and the
/// log has a line holding every needle (the variable, the value, the range).
pub fn assert_refused(
    what: &str,
    status: Status,
    took: std::time::Duration,
    sink: &LogSink,
    needles: &[&str],
) {
    let lines = sink.take();
    assert_eq!(status, ERROR, "{what}: {lines:?}");
    assert!(
        took < std::time::Duration::from_secs(1),
        "{what}: took {took:?}"
    );
    assert!(
        lines
            .iter()
            .any(|l| needles.iter().all(|n| l.message.contains(n))),
        "{what}: no line with {needles:?} in {lines:?}"
    );
}

/// [`assert_refused`] of `call`, timed here.
pub fn assert_call_refused(
    what: &str,
    sink: &LogSink,
    needles: &[&str],
    call: impl FnOnce() -> Status,
) {
    let start = std::time::Instant::now();
    let status = call();
    assert_refused(what, status, start.elapsed(), sink, needles);
}

impl Fmu {
    /// The `min`/`max` a variable declares in the packaged model description.
    pub fn declared_range(&self, name: &str) -> (f64, f64) {
        let element = self.element(name);
        let bound = |key| {
            attr(element, key)
                .unwrap_or_else(|| panic!("{}: '{name}' declares no {key}", self.id))
                .parse()
                .unwrap()
        };
        (bound("min"), bound("max"))
    }

    pub fn set_integer(&self, c: Component, name: &str, v: i32) -> Status {
        let vr = self.vr(name);
        // SAFETY: `c` is a live instance of `self`, and both pointers reference one element.
        unsafe { (self.fmi.fmi2SetInteger)(c, &vr, 1, &v) }
    }
}

/// Just outside `x` away from the range's inside (`dir` -1 below min, +1 above max).
pub fn just_outside(x: f64, dir: f64) -> f64 {
    let step = if x == 0.0 { 1e-9 } else { x.abs() * 1e-9 };
    x + dir * step
}

/// Issue 16 at a range's ends through the C ABI, on a fresh instance each: the declared
/// `min` and `max` are accepted, a value just outside either is fmi2Error with a log line
/// naming the variable, the value and the range (`[min, max]`).
pub fn assert_refused_just_outside_declared_range(f: &Fmu, name: &str) {
    let (min, max) = f.declared_range(name);
    let range = format!("[{min}, {max}]");
    let integer = f.element(name).contains("<Integer");
    let set = |c, v: f64| {
        if integer {
            f.set_integer(c, name, v as i32)
        } else {
            f.set_real(c, &[f.vr(name)], &[v])
        }
    };
    for inside in [min, max] {
        let sink = LogSink::default();
        let c = f.instantiate("inside", &sink);
        assert_eq!(set(c, inside), OK, "{name} = {inside}: {:?}", sink.take());
        f.free(c);
    }
    let outside = if integer {
        vec![min - 1.0, max + 1.0]
    } else {
        vec![just_outside(min, -1.0), just_outside(max, 1.0)]
    };
    // Nothing above i32::MAX can be sent as an fmi2Integer.
    for v in outside
        .into_iter()
        .filter(|&v| !integer || v <= f64::from(i32::MAX))
    {
        let sink = LogSink::default();
        let c = f.instantiate("outside", &sink);
        let value = v.to_string();
        assert_call_refused(name, &sink, &[name, &value, &range], || set(c, v));
        f.free(c);
    }
}
