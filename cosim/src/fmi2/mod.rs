//! `Slave` for an FMI 2.0 Co-Simulation FMU, through the `fmi` crate: the archive is
//! unpacked into a temporary directory (removed when the slave is dropped), the model
//! description parsed, the shared library loaded and one CS instance created.

pub mod baseline;
pub mod logging;
pub mod model_description;

use crate::slave::{
    Causality, FailStatus, Initial, Slave, SlaveError, SlaveResult, VarType, Variability,
    VariableInfo,
};
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::fmi2::{import::Fmi2Import, Fmi2Error, Fmi2Res};
use fmi::traits::{FmiImport, FmiInstance};
use fmi::CS;
use logging as fmu_log;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

pub struct Fmi2Slave {
    // Field order matters: the instance (and its library) goes before the unpacked files.
    instance: Instance<CS>,
    /// Shared with other slaves of the same file through an [`ImportCache`].
    import: Arc<Fmi2Import>,
    name: String,
    /// The name the FMU was instantiated with and logs under: `name`, or `name#k` while
    /// another live instance of this process has `name` (`logging::claim_name`).
    log_key: String,
    model_name: String,
    variables: Vec<VariableInfo>,
    bool_scratch: Vec<i32>,
    /// Calls that returned fmi2Warning.
    warnings: std::cell::Cell<u64>,
}

fn unpack(path: &Path) -> Result<Fmi2Import, String> {
    fmi::import::from_path(path).map_err(|e| format!("cannot load FMU {}: {e}", path.display()))
}

/// FMU archives unpacked once and shared by the slaves loaded through the cache (a sweep
/// loads the same FMUs for every point: this saves the unzip of each archive per run; the
/// shared library is then loaded once (and stays loaded) and instantiated many times, which FMI 2.0 allows
/// unless `canBeInstantiatedOnlyOncePerProcess="true"`: such an FMU is unpacked per
/// slave). Keyed by path, size and modification time, so a rebuilt FMU is unpacked again.
/// The unpacked folders are removed when the cache and its slaves are dropped.
#[derive(Default)]
pub struct ImportCache {
    map: Mutex<HashMap<PathBuf, CachedImport>>,
}

/// An unpacked FMU with the size and modification time of the archive it came from, and
/// its shared library held open: each instance opens the library itself, and without this
/// handle the last instance's close would unload it, so the next run (a sweep's next point)
/// would load it afresh and lose what the FMU keeps per process (the plant's road tables).
/// Declared before the import so that it is closed before the folder goes.
type CachedImport = (
    u64,
    Option<SystemTime>,
    Option<fmi::fmi2::binding::Fmi2Binding>,
    Arc<Fmi2Import>,
);

impl ImportCache {
    fn import(&self, path: &Path) -> Result<Arc<Fmi2Import>, String> {
        let meta = std::fs::metadata(path)
            .map_err(|e| format!("cannot read FMU {}: {e}", path.display()))?;
        let key = (meta.len(), meta.modified().ok());
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((len, time, _, import)) = map.get(path) {
            if (*len, *time) == key {
                return Ok(import.clone());
            }
        }
        let import = Arc::new(unpack(path)?);
        let once = import
            .model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process == Some(true));
        if !once {
            // Best effort: an FMU whose library does not open fails in `load_with` anyway.
            let library = import
                .model_description()
                .co_simulation
                .as_ref()
                .and_then(|cs| import.binding(&cs.model_identifier).ok());
            map.insert(path.to_path_buf(), (key.0, key.1, library, import.clone()));
        }
        Ok(import)
    }
}

fn status(call: &'static str, e: Fmi2Error) -> SlaveError {
    SlaveError::new(
        call,
        match e {
            Fmi2Error::Discard => FailStatus::Discard,
            Fmi2Error::Fatal => FailStatus::Fatal,
            _ => FailStatus::Error,
        },
    )
}

impl Fmi2Slave {
    /// Unpack, parse and instantiate `path` as CS instance `instance_name`.
    /// Errors are plain sentences naming the file.
    pub fn load(path: &Path, instance_name: &str) -> Result<Self, String> {
        Self::load_with(path, instance_name, None)
    }

    /// [`Fmi2Slave::load`], taking the unpacked archive from `cache` when it has it.
    pub fn load_with(
        path: &Path,
        instance_name: &str,
        cache: Option<&ImportCache>,
    ) -> Result<Self, String> {
        if path.is_dir() {
            return Err(format!(
                "{} is a directory; an FMU is a .fmu file (a zip archive)",
                path.display()
            ));
        }
        if !path.exists() {
            return Err(format!("FMU file {} does not exist", path.display()));
        }
        if !path.is_file() {
            return Err(format!("{} is not a regular file", path.display()));
        }
        let import = match cache {
            Some(c) => c.import(path)?,
            None => Arc::new(unpack(path)?),
        };
        let md = import.model_description();
        if md.fmi_version.trim() != "2.0" && !md.fmi_version.starts_with("2.") {
            return Err(format!(
                "FMU {} declares fmiVersion=\"{}\"; only FMI 2.0 is supported",
                path.display(),
                md.fmi_version
            ));
        }
        if md.co_simulation.is_none() {
            return Err(format!(
                "FMU {} has no <CoSimulation> element",
                path.display()
            ));
        }
        let model_name = md.model_name.clone();
        let variables = md.get_model_variables().map(variable_info).collect();
        let declared: Vec<String> = md
            .log_categories
            .as_ref()
            .map(|c| c.categories.iter().map(|c| c.name.clone()).collect())
            .unwrap_or_default();
        let level = fmu_log::level();
        let logging_on = level != fmu_log::LogLevel::Off;
        let log_key = fmu_log::claim_name(instance_name);
        fmu_log::reset_warnings(&log_key);
        let instance = import.instantiate_cs(&log_key, false, logging_on);
        let mut instance = instance.map_err(|e| {
            let logged = fmu_log::take_recent(&log_key).join("; ");
            fmu_log::release_name(&log_key);
            format!(
                "fmi2Instantiate of FMU {} (instance '{instance_name}') failed: {e}{}",
                path.display(),
                if logged.is_empty() {
                    String::new()
                } else {
                    format!(" (FMU log: {logged})")
                }
            )
        })?;
        if logging_on {
            let declared: Vec<&str> = declared.iter().map(String::as_str).collect();
            let categories = level.categories(&declared);
            Common::set_debug_logging(&mut instance, true, &categories).map_err(|e| {
                fmu_log::release_name(&log_key);
                format!(
                    "fmi2SetDebugLogging({categories:?}) of FMU {} (instance '{instance_name}') failed: {e}",
                    path.display()
                )
            })?;
        }
        Ok(Fmi2Slave {
            instance,
            import,
            name: instance_name.to_string(),
            log_key,
            model_name,
            variables,
            bool_scratch: Vec::new(),
            warnings: std::cell::Cell::new(0),
        })
    }

    /// Where the archive was unpacked (for tests and diagnostics).
    /// (Slaves of one [`ImportCache`] share it.)
    pub fn unpacked_dir(&self) -> &Path {
        self.import.archive_path()
    }

    fn fail(&self, call: &'static str, e: Fmi2Error) -> SlaveError {
        let mut err = status(call, e);
        err.detail = fmu_log::take_recent(&self.log_key).join("; ");
        err
    }

    fn check(&self, call: &'static str, r: Result<Fmi2Res, Fmi2Error>) -> SlaveResult {
        match r {
            Ok(Fmi2Res::OK) => Ok(()),
            Ok(Fmi2Res::Warning) => {
                self.warnings.set(self.warnings.get() + 1);
                Ok(())
            }
            Ok(Fmi2Res::Pending) => Err(SlaveError::new(call, FailStatus::Pending)),
            Err(e) => Err(self.fail(call, e)),
        }
    }
}

fn variable_info(sv: &fmi::fmi2::schema::ScalarVariable) -> VariableInfo {
    use fmi::fmi2::schema::{Causality as C, Initial as I, Variability as V};
    let causality = match sv.causality {
        C::Parameter => Causality::Parameter,
        C::CalculatedParameter => Causality::CalculatedParameter,
        C::Input => Causality::Input,
        C::Output => Causality::Output,
        C::Local => Causality::Local,
        C::Independent => Causality::Independent,
    };
    let variability = match sv.variability.unwrap_or_default() {
        V::Constant => Variability::Constant,
        V::Fixed => Variability::Fixed,
        V::Tunable => Variability::Tunable,
        V::Discrete => Variability::Discrete,
        V::Continuous => Variability::Continuous,
    };
    let var_type = match sv.elem {
        ScalarVariableElement::Real(_) => VarType::Real,
        ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => VarType::Integer,
        ScalarVariableElement::Boolean(_) => VarType::Boolean,
        ScalarVariableElement::String => VarType::String,
    };
    // FMI 2.0: non-Real variables default to discrete variability.
    let variability = if sv.variability.is_none() && var_type != VarType::Real {
        Variability::Discrete
    } else {
        variability
    };
    let initial = match &sv.initial {
        Some(I::Exact) => Some(Initial::Exact),
        Some(I::Approx) => Some(Initial::Approx),
        Some(I::Calculated) => Some(Initial::Calculated),
        None => VariableInfo::default_initial(causality, variability),
    };
    VariableInfo {
        name: sv.name.clone(),
        value_reference: sv.value_reference,
        var_type,
        causality,
        variability,
        initial,
    }
}

/// A get or set of Real or Integer values the fmi crate takes as they are: nothing for no
/// variables, else the call and its status checked.
macro_rules! values_call {
    ($method:ident, $call:literal, $values:ty) => {
        fn $method(&mut self, vrs: &[u32], values: $values) -> SlaveResult {
            if vrs.is_empty() {
                return Ok(());
            }
            let r = self.instance.$method(vrs, values);
            self.check($call, r)
        }
    };
}

impl Slave for Fmi2Slave {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn model_name(&self) -> &str {
        &self.model_name
    }

    fn variables(&self) -> &[VariableInfo] {
        &self.variables
    }

    fn warnings(&self) -> u64 {
        self.warnings.get()
    }

    fn logged_warnings(&self) -> u64 {
        fmu_log::logged_warnings(&self.log_key)
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> SlaveResult {
        let r = Common::setup_experiment(&mut self.instance, None, start_time, stop_time);
        self.check("fmi2SetupExperiment", r)
    }

    fn enter_initialization_mode(&mut self) -> SlaveResult {
        let r = Common::enter_initialization_mode(&mut self.instance);
        self.check("fmi2EnterInitializationMode", r)
    }

    fn exit_initialization_mode(&mut self) -> SlaveResult {
        let r = Common::exit_initialization_mode(&mut self.instance);
        self.check("fmi2ExitInitializationMode", r)
    }

    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult {
        let r = self.instance.do_step(t, h, true);
        self.check("fmi2DoStep", r)
    }

    fn terminate(&mut self) -> SlaveResult {
        let r = FmiInstance::terminate(&mut self.instance);
        self.check("fmi2Terminate", r)
    }

    values_call!(get_real, "fmi2GetReal", &mut [f64]);
    values_call!(set_real, "fmi2SetReal", &[f64]);
    values_call!(get_integer, "fmi2GetInteger", &mut [i32]);
    values_call!(set_integer, "fmi2SetInteger", &[i32]);

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult {
        if vrs.is_empty() {
            return Ok(());
        }
        self.bool_scratch.clear();
        self.bool_scratch.resize(vrs.len(), 0);
        let r = self.instance.get_boolean(vrs, &mut self.bool_scratch);
        self.check("fmi2GetBoolean", r)?;
        for (v, b) in values.iter_mut().zip(&self.bool_scratch) {
            *v = *b != 0;
        }
        Ok(())
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        if vrs.is_empty() {
            return Ok(());
        }
        self.bool_scratch.clear();
        self.bool_scratch
            .extend(values.iter().map(|&b| i32::from(b)));
        let r = self.instance.set_boolean(vrs, &self.bool_scratch);
        self.check("fmi2SetBoolean", r)
    }

    fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        if vrs.is_empty() {
            return Ok(Vec::new());
        }
        // The fmi crate copies every string into an owned CString before returning.
        let mut out = vec![std::ffi::CString::default(); vrs.len()];
        self.instance
            .get_string(vrs, &mut out)
            .map_err(|e| self.fail("fmi2GetString", e))?;
        Ok(out
            .into_iter()
            .map(|c| c.to_string_lossy().into_owned())
            .collect())
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> SlaveResult {
        if vrs.is_empty() {
            return Ok(());
        }
        let c: Vec<std::ffi::CString> = values
            .iter()
            .map(|s| std::ffi::CString::new(s.as_bytes()).unwrap_or_default())
            .collect();
        self.instance
            .set_string(vrs, &c)
            .map_err(|e| self.fail("fmi2SetString", e))
    }
}

impl Drop for Fmi2Slave {
    fn drop(&mut self) {
        // fmi2FreeInstance is called by the instance's own Drop; here the log name.
        let _ = fmu_log::take_recent(&self.log_key);
        fmu_log::release_name(&self.log_key);
    }
}
