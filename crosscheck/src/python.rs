//! Loading a pythonfmu FMU (such as `python/pyplant`) into this process.
//!
//! pythonfmu's `binaries/linux64/<id>.so` calls the Python C API but is not linked against
//! libpython: `dlopen` fails with `undefined symbol: _Py_NoneStruct` unless libpython is
//! already loaded with its symbols global. The interpreter it starts is the base
//! installation, which does not see a virtual environment's packages (pyplant needs numpy).
//! So before loading such an FMU, [`prepare`]:
//!
//! 1. detects it: the shared library's undefined dynamic symbols include `Py*` C API names
//!    and none of its `DT_NEEDED` entries is a libpython (read from the ELF file), or
//!    `resources/slavemodule.txt` (pythonfmu's marker) is in the archive;
//! 2. picks a Python: `$MRD_PYTHON` if set (and only it), else `$VIRTUAL_ENV/bin/python`,
//!    `.venv/bin/python` in the current directory or one of its parents or of the FMU's
//!    directories, `python3`, `python`; the first that has a shared libpython and can
//!    import every third-party module the FMU's Python files import (those not shipped in
//!    its `resources/`) is taken;
//! 3. `dlopen`s that libpython with `RTLD_NOW | RTLD_GLOBAL` (once per process, never
//!    closed: an interpreter cannot be unloaded) unless the process already has the C API
//!    (e.g. under `LD_PRELOAD`), prepends that Python's `purelib`/`platlib` site-packages
//!    to `PYTHONPATH`, and starts the interpreter itself (`Py_InitializeEx(0)`, then
//!    releases the GIL) so that it lives until the process exits: see
//!    [`start_interpreter`] for why pythonfmu must not own it.
//!
//! The Python must be the version the FMU was built with (pythonfmu's library is built
//! against one C API version). Step 3 changes this process's environment; it is done
//! before any FMU is loaded.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// What the archive says about the FMU's binary.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BinaryInfo {
    /// `binaries/linux64/<id>.so`.
    pub library: String,
    /// Its `DT_NEEDED` entries.
    pub needed: Vec<String>,
    /// Undefined dynamic symbols that belong to the Python C API.
    pub python_symbols: Vec<String>,
    /// `resources/slavemodule.txt` is present (a pythonfmu FMU).
    pub pythonfmu_marker: bool,
    /// Third-party top-level modules the FMU's Python sources import.
    pub python_imports: BTreeSet<String>,
}

impl BinaryInfo {
    /// Does the host have to provide libpython?
    pub fn needs_python(&self) -> bool {
        let linked = self.needed.iter().any(|n| n.starts_with("libpython"));
        !linked && (!self.python_symbols.is_empty() || self.pythonfmu_marker)
    }
}

/// The Python that was made available to FMUs.
#[derive(Debug, Clone, PartialEq)]
pub struct PythonRuntime {
    pub python: PathBuf,
    pub version: String,
    pub libpython: PathBuf,
    pub site_paths: Vec<PathBuf>,
    /// libpython was already in the process (nothing was loaded).
    pub already_loaded: bool,
}

fn u16le(b: &[u8], o: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(o..o + 2)?.try_into().ok()?))
}
fn u32le(b: &[u8], o: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(o..o + 4)?.try_into().ok()?))
}
fn u64le(b: &[u8], o: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(o..o + 8)?.try_into().ok()?))
}

fn c_str(b: &[u8], o: usize) -> Option<String> {
    let s = b.get(o..)?;
    let end = s.iter().position(|&c| c == 0)?;
    Some(String::from_utf8_lossy(&s[..end]).into_owned())
}

struct Section {
    kind: u32,
    offset: usize,
    size: usize,
    link: u32,
    entsize: usize,
}

/// `DT_NEEDED` entries and undefined dynamic symbols of a 64-bit little-endian ELF file.
pub fn elf_dynamic(bytes: &[u8]) -> Result<(Vec<String>, Vec<String>), String> {
    if bytes.get(..4) != Some(b"\x7fELF") {
        return Err("not an ELF file".into());
    }
    if bytes.get(4) != Some(&2) || bytes.get(5) != Some(&1) {
        return Err("not a 64-bit little-endian ELF file".into());
    }
    let bad = || "truncated ELF header".to_string();
    let shoff = u64le(bytes, 0x28).ok_or_else(bad)? as usize;
    let shentsize = u16le(bytes, 0x3A).ok_or_else(bad)? as usize;
    let shnum = u16le(bytes, 0x3C).ok_or_else(bad)? as usize;
    let mut sections = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let o = shoff + i * shentsize;
        sections.push(Section {
            kind: u32le(bytes, o + 4).ok_or_else(bad)?,
            offset: u64le(bytes, o + 0x18).ok_or_else(bad)? as usize,
            size: u64le(bytes, o + 0x20).ok_or_else(bad)? as usize,
            link: u32le(bytes, o + 0x28).ok_or_else(bad)?,
            entsize: u64le(bytes, o + 0x38).ok_or_else(bad)? as usize,
        });
    }
    const SHT_DYNAMIC: u32 = 6;
    const SHT_DYNSYM: u32 = 11;
    const DT_NEEDED: u64 = 1;
    let strtab = |s: &Section| sections.get(s.link as usize).map(|t| t.offset);
    let mut needed = Vec::new();
    let mut undefined = Vec::new();
    for s in &sections {
        match s.kind {
            SHT_DYNAMIC => {
                let Some(str_off) = strtab(s) else { continue };
                for k in 0..s.size / 16 {
                    let o = s.offset + 16 * k;
                    let (Some(tag), Some(val)) = (u64le(bytes, o), u64le(bytes, o + 8)) else {
                        break;
                    };
                    if tag == 0 {
                        break;
                    }
                    if tag == DT_NEEDED {
                        if let Some(n) = c_str(bytes, str_off + val as usize) {
                            needed.push(n);
                        }
                    }
                }
            }
            SHT_DYNSYM => {
                let Some(str_off) = strtab(s) else { continue };
                let ent = if s.entsize == 0 { 24 } else { s.entsize };
                for k in 1..s.size / ent {
                    let o = s.offset + ent * k;
                    let (Some(name), Some(shndx)) = (u32le(bytes, o), u16le(bytes, o + 6)) else {
                        break;
                    };
                    if shndx == 0 && name != 0 {
                        if let Some(n) = c_str(bytes, str_off + name as usize) {
                            undefined.push(n);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok((needed, undefined))
}

fn is_python_api(sym: &str) -> bool {
    let s = sym.trim_start_matches('_');
    s.starts_with("Py") && s.len() > 2
}

/// Top-level modules named by `import a.b, c` and `from a.b import c` lines.
fn imports_of(source: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in source.lines() {
        let l = line.trim_start();
        let (rest, is_from) = if let Some(r) = l.strip_prefix("import ") {
            (r, false)
        } else if let Some(r) = l.strip_prefix("from ") {
            (r, true)
        } else {
            continue;
        };
        let rest = rest.split('#').next().unwrap_or("");
        let names: Vec<&str> = if is_from {
            rest.split_whitespace().take(1).collect()
        } else {
            rest.split(',').collect()
        };
        for n in names {
            let top = n.split_whitespace().next().unwrap_or("");
            let top = top.split('.').next().unwrap_or("");
            // Relative imports (`from . import x`) name the FMU's own package.
            if !top.is_empty() && top.chars().all(|c| c.is_alphanumeric() || c == '_') {
                out.insert(top.to_string());
            }
        }
    }
    out
}

/// Reads what [`BinaryInfo`] needs from the `.fmu` archive.
pub fn inspect(fmu: &Path) -> Result<BinaryInfo, String> {
    let file =
        std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{} is not a zip archive: {e}", fmu.display()))?;
    let mut md = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|_| format!("{} has no modelDescription.xml", fmu.display()))?
        .read_to_string(&mut md)
        .map_err(|e| format!("{}: cannot read modelDescription.xml: {e}", fmu.display()))?;
    let md = cosim::fmi2::model_description::parse(&md)
        .map_err(|e| format!("{}: modelDescription.xml: {e}", fmu.display()))?;
    let id = md
        .cs_model_identifier
        .ok_or_else(|| format!("{}: no <CoSimulation modelIdentifier>", fmu.display()))?;
    let library = format!("binaries/linux64/{id}.so");
    let mut info = BinaryInfo {
        library: library.clone(),
        ..BinaryInfo::default()
    };
    if let Ok(mut f) = zip.by_name(&library) {
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes)
            .map_err(|e| format!("{}: cannot read {library}: {e}", fmu.display()))?;
        let (needed, undefined) =
            elf_dynamic(&bytes).map_err(|e| format!("{}: {library}: {e}", fmu.display()))?;
        info.needed = needed;
        info.python_symbols = undefined.into_iter().filter(|s| is_python_api(s)).collect();
    }
    let names: Vec<String> = zip.file_names().map(str::to_string).collect();
    info.pythonfmu_marker = names.iter().any(|n| n == "resources/slavemodule.txt");
    if info.needs_python() {
        // Modules the FMU ships itself: resources/<name>.py or resources/<name>/...
        let shipped: BTreeSet<String> = names
            .iter()
            .filter_map(|n| n.strip_prefix("resources/"))
            .filter_map(|n| n.split('/').next())
            .map(|n| n.trim_end_matches(".py").to_string())
            .collect();
        let mut imports = BTreeSet::new();
        for n in names
            .iter()
            .filter(|n| n.starts_with("resources/") && n.ends_with(".py"))
        {
            let mut src = String::new();
            if let Ok(mut f) = zip.by_name(n) {
                let _ = f.read_to_string(&mut src);
            }
            imports.extend(imports_of(&src));
        }
        info.python_imports = imports.difference(&shipped).cloned().collect();
    }
    Ok(info)
}

const PROBE: &str = r#"
import importlib.util, json, os, sys, sysconfig
v = sysconfig.get_config_var
lib = v("INSTSONAME") or v("LDLIBRARY") or ""
libdir = v("LIBDIR") or ""
cands = [os.path.join(libdir, lib), os.path.join(sys.base_prefix, "lib", lib)]
path = next((p for p in cands if lib.endswith(".so") or ".so." in lib if os.path.isfile(p)), "")
std = getattr(sys, "stdlib_module_names", set()) | set(sys.builtin_module_names)
missing = [m for m in sys.argv[1:] if m not in std and importlib.util.find_spec(m) is None]
paths = sysconfig.get_paths()
print(json.dumps({"libpython": path, "shared": bool(v("Py_ENABLE_SHARED")),
    "version": sys.version.split()[0], "site": [paths["purelib"], paths["platlib"]],
    "missing": missing}))
"#;

fn probe(python: &Path, modules: &BTreeSet<String>) -> Result<PythonRuntime, String> {
    let out = Command::new(python)
        .arg("-c")
        .arg(PROBE)
        .args(modules)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("{}: unexpected probe output: {e}", python.display()))?;
    let lib = v["libpython"].as_str().unwrap_or_default();
    if lib.is_empty() {
        return Err(format!(
            "{} has no shared libpython (built without --enable-shared)",
            python.display()
        ));
    }
    let missing: Vec<&str> = v["missing"]
        .as_array()
        .map(|a| a.iter().filter_map(|m| m.as_str()).collect())
        .unwrap_or_default();
    if !missing.is_empty() {
        return Err(format!(
            "{} cannot import {} (which the FMU's Python code imports)",
            python.display(),
            missing.join(", ")
        ));
    }
    let mut site: Vec<PathBuf> = Vec::new();
    for p in v["site"].as_array().into_iter().flatten() {
        if let Some(p) = p.as_str() {
            let p = PathBuf::from(p);
            if !site.contains(&p) {
                site.push(p);
            }
        }
    }
    Ok(PythonRuntime {
        python: python.to_path_buf(),
        version: v["version"].as_str().unwrap_or_default().to_string(),
        libpython: PathBuf::from(lib),
        site_paths: site,
        already_loaded: false,
    })
}

fn candidates(fmu: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    if let Some(venv) = std::env::var_os("VIRTUAL_ENV") {
        out.push(PathBuf::from(venv).join("bin/python"));
    }
    let mut roots: Vec<PathBuf> = Vec::new();
    if let Ok(cwd) = std::env::current_dir() {
        roots.push(cwd);
    }
    if let Ok(abs) = std::fs::canonicalize(fmu) {
        if let Some(dir) = abs.parent() {
            roots.push(dir.to_path_buf());
        }
    }
    for root in roots {
        for dir in root.ancestors() {
            let p = dir.join(".venv/bin/python");
            if p.is_file() && !out.contains(&p) {
                out.push(p);
            }
        }
    }
    out.push(PathBuf::from("python3"));
    out.push(PathBuf::from("python"));
    out
}

/// Is the Python C API already in this process (e.g. `LD_PRELOAD`, an earlier load)?
fn python_api_loaded() -> bool {
    #[cfg(unix)]
    {
        let this = libloading::os::unix::Library::this();
        // SAFETY: only looks the symbol up; it is not called.
        unsafe { this.get::<unsafe extern "C" fn() -> i32>(b"Py_IsInitialized\0") }.is_ok()
    }
    #[cfg(not(unix))]
    {
        false
    }
}

static RUNTIME: OnceLock<Mutex<Option<PythonRuntime>>> = OnceLock::new();

/// Makes the FMU at `fmu` loadable if it needs libpython (see the module doc). Returns
/// what the archive says and the Python used (`None` when the FMU needs none).
/// Idempotent.
pub fn prepare(fmu: &Path) -> Result<(BinaryInfo, Option<PythonRuntime>), String> {
    let info = inspect(fmu)?;
    if !info.needs_python() {
        return Ok((info, None));
    }
    let rt = prepare_runtime(fmu, &info)?;
    Ok((info, Some(rt)))
}

fn prepare_runtime(fmu: &Path, info: &BinaryInfo) -> Result<PythonRuntime, String> {
    let slot = RUNTIME.get_or_init(|| Mutex::new(None));
    let mut slot = slot
        .lock()
        .map_err(|_| "python runtime lock poisoned".to_string())?;
    if let Some(rt) = slot.as_ref() {
        return Ok(rt.clone());
    }
    let explicit = std::env::var_os("MRD_PYTHON").map(PathBuf::from);
    let list = match &explicit {
        Some(p) => vec![p.clone()],
        None => candidates(fmu),
    };
    let mut tried = Vec::new();
    let mut chosen = None;
    for c in list {
        match probe(&c, &info.python_imports) {
            Ok(rt) => {
                chosen = Some(rt);
                break;
            }
            Err(e) => tried.push(e),
        }
    }
    let Some(mut rt) = chosen else {
        return Err(format!(
            "{} is a Python FMU ({}) and needs a Python with a shared libpython{}; none found: {}. \
             Set MRD_PYTHON to the python of the environment the FMU was built in \
             (e.g. MRD_PYTHON=.venv/bin/python)",
            fmu.display(),
            if info.python_symbols.is_empty() {
                "pythonfmu".to_string()
            } else {
                format!("{} undefined Py* symbols, no libpython in DT_NEEDED", info.python_symbols.len())
            },
            if info.python_imports.is_empty() {
                ""
            } else {
                " that can import the FMU's third-party modules"
            },
            tried.join("; ")
        ));
    };
    if python_api_loaded() {
        rt.already_loaded = true;
    } else {
        #[cfg(unix)]
        {
            use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
            // SAFETY: loading libpython runs no Python code; its initializers are the C
            // runtime's. It is never unloaded (an interpreter cannot be).
            let lib = unsafe { Library::open(Some(&rt.libpython), RTLD_NOW | RTLD_GLOBAL) }
                .map_err(|e| format!("cannot load {}: {e}", rt.libpython.display()))?;
            std::mem::forget(lib);
        }
    }
    let mut parts: Vec<PathBuf> = rt.site_paths.clone();
    if let Some(old) = std::env::var_os("PYTHONPATH") {
        for p in std::env::split_paths(&old) {
            if !parts.contains(&p) {
                parts.push(p);
            }
        }
    }
    let joined = std::env::join_paths(parts).map_err(|e| format!("bad PYTHONPATH entry: {e}"))?;
    std::env::set_var("PYTHONPATH", joined);
    start_interpreter()?;
    *slot = Some(rt.clone());
    Ok(rt)
}

/// Held beside a loaded pythonfmu FMU and dropped after it: releases pythonfmu's global
/// interpreter state (`finalizePythonInterpreter`, an exported function of its library)
/// once the instance is freed.
///
/// pythonfmu's library has unique C++ symbols, so `dlclose` never unloads it; its state,
/// a static `std::shared_ptr`, is then destroyed by the exit handlers, and its ELF
/// destructor `finalizePythonInterpreter` runs afterwards and decrements the freed
/// control block (valgrind: an invalid write into a block freed in
/// `__run_exit_handlers`), which corrupted the heap and aborted the process at exit in
/// libgfortran's exit handler. Calling it first leaves both exit-time paths a null
/// pointer. With the interpreter started by [`start_interpreter`], pythonfmu does not
/// finalize Python there, so a later pythonfmu FMU in the same process still works.
pub struct PythonFmuGuard {
    #[cfg(unix)]
    lib: Option<libloading::os::unix::Library>,
}

impl PythonFmuGuard {
    /// A guard for the already loaded library at `path` (no new load: `RTLD_NOLOAD`).
    pub fn for_loaded(path: &Path) -> PythonFmuGuard {
        #[cfg(unix)]
        {
            use libloading::os::unix::{Library, RTLD_NOW};
            // <dlfcn.h> on Linux (glibc and musl).
            const RTLD_NOLOAD: i32 = 0x4;
            // SAFETY: RTLD_NOLOAD only takes a reference to a library that is loaded.
            let lib = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_NOLOAD) }.ok();
            PythonFmuGuard { lib }
        }
        #[cfg(not(unix))]
        {
            let _ = path;
            PythonFmuGuard {}
        }
    }
}

impl Drop for PythonFmuGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        if let Some(lib) = &self.lib {
            // SAFETY: `void finalizePythonInterpreter(void)` of pythonfmu; the FMU's
            // instances are freed (the guard is dropped after the slave).
            unsafe {
                if let Ok(f) = lib.get::<unsafe extern "C" fn()>(b"finalizePythonInterpreter\0") {
                    f();
                }
            }
        }
    }
}

/// Starts the interpreter for the process (if nothing did) and releases the GIL, so that
/// pythonfmu finds it running and neither starts nor finalizes one. pythonfmu's own
/// start-up ties the interpreter to its instances and calls `Py_Finalize` when the last
/// is freed; numpy cannot be finalized and re-imported, and the process then corrupted
/// its heap at exit (libgfortran's exit handler aborted in `free`, about one run in
/// three). An interpreter that lives until the process ends avoids both.
fn start_interpreter() -> Result<(), String> {
    #[cfg(unix)]
    {
        let this = libloading::os::unix::Library::this();
        // SAFETY: the C API's signatures; libpython is loaded (checked above) and these
        // are called once, from one thread, before any FMU uses the interpreter.
        unsafe {
            let is_init = this
                .get::<unsafe extern "C" fn() -> i32>(b"Py_IsInitialized\0")
                .map_err(|e| format!("libpython lacks Py_IsInitialized: {e}"))?;
            if is_init() != 0 {
                return Ok(());
            }
            let init = this
                .get::<unsafe extern "C" fn(i32)>(b"Py_InitializeEx\0")
                .map_err(|e| format!("libpython lacks Py_InitializeEx: {e}"))?;
            let save = this
                .get::<unsafe extern "C" fn() -> *mut std::ffi::c_void>(b"PyEval_SaveThread\0")
                .map_err(|e| format!("libpython lacks PyEval_SaveThread: {e}"))?;
            // 0: no signal handlers (the host keeps its own).
            init(0);
            // Release the GIL; the thread state is kept for the life of the process.
            let _main_thread = save();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imports_are_found_with_their_top_level_package() {
        let src = "import math, numpy as np\nfrom pyplant.road import x\n    import os.path\n\
                   from . import sibling\n# import fake\nfrom pythonfmu import Fmi2Slave\n";
        let got: Vec<String> = imports_of(src).into_iter().collect();
        assert_eq!(got, ["math", "numpy", "os", "pyplant", "pythonfmu"]);
    }

    #[test]
    fn python_api_names() {
        assert!(is_python_api("_Py_NoneStruct"));
        assert!(is_python_api("PyGILState_Ensure"));
        assert!(!is_python_api("printf"));
        assert!(!is_python_api("Py"));
    }

    #[test]
    fn elf_reader_finds_needed_and_undefined_symbols_of_this_test_binary() {
        // The test executable links the C runtime dynamically and calls into it.
        let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let (needed, undefined) = elf_dynamic(&exe).unwrap();
        assert!(
            needed.iter().any(|n| n.starts_with("libc.so")),
            "{needed:?}"
        );
        assert!(
            undefined
                .iter()
                .any(|s| s == "malloc" || s.starts_with("malloc")),
            "{undefined:?}"
        );
        assert!(elf_dynamic(b"not elf").is_err());
    }
}
