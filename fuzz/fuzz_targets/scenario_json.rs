//! Text into the input layers of the master: scenario JSON (parse, checks, and the whole
//! resolution a run does before its first FMU call: names, types, delays, signals,
//! record patterns), sweep JSON (parse and the study built from it, each point's scenario
//! resolved the same way) and delay/signal expressions (parse, evaluate). No FMU is
//! loaded: stand-in slaves carry the variable tables of the project's model descriptions.
//! Oracle: no panic, no hang, no huge allocation; every refusal is an `Err`.
#![no_main]
use cosim::expr::TimeExpr;
use cosim::slave::{Causality, SlaveResult, VarType, Variability, VariableInfo};
use cosim::{LoadedScenario, Slave};
use libfuzzer_sys::fuzz_target;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Variable tables of the plant, the controller and the oscillator (modelDescription/).
fn tables() -> &'static [(String, Vec<VariableInfo>)] {
    static T: OnceLock<Vec<(String, Vec<VariableInfo>)>> = OnceLock::new();
    T.get_or_init(|| {
        ["mrd_aas_plant", "mrd_aas_controller", "oscillator"]
            .iter()
            .map(|id| {
                let p = root().join("modelDescription").join(format!("{id}.xml"));
                let xml = std::fs::read_to_string(&p).expect("model description");
                let md = cosim::fmi2::model_description::parse(&xml).expect("parses");
                let vars = md
                    .variables
                    .iter()
                    .enumerate()
                    .map(|(i, v)| info(i as u32, v))
                    .collect();
                (id.to_string(), vars)
            })
            .collect()
    })
}

fn info(vr: u32, v: &cosim::fmi2::model_description::XmlVariable) -> VariableInfo {
    let causality = match v.causality.as_str() {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "independent" => Causality::Independent,
        _ => Causality::Local,
    };
    let variability = match v.variability.as_str() {
        "constant" => Variability::Constant,
        "fixed" => Variability::Fixed,
        "tunable" => Variability::Tunable,
        "discrete" => Variability::Discrete,
        _ => Variability::Continuous,
    };
    VariableInfo {
        name: v.name.clone(),
        value_reference: vr,
        var_type: match v.type_name.as_str() {
            "Integer" | "Enumeration" => VarType::Integer,
            "Boolean" => VarType::Boolean,
            "String" => VarType::String,
            _ => VarType::Real,
        },
        causality,
        variability,
        initial: VariableInfo::default_initial(causality, variability),
    }
}

/// The table an FMU path names (by file stem; anything else: the plant's).
fn table_for(path: &str) -> &'static [VariableInfo] {
    let t = tables();
    let i = t.iter().position(|(id, _)| path.contains(id.as_str()));
    &t[i.unwrap_or(0)].1
}

/// A slave that has a variable table and answers every call with zeros.
struct Stand {
    name: String,
    vars: &'static [VariableInfo],
}

impl Slave for Stand {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_name(&self) -> &str {
        "stand-in"
    }
    fn variables(&self) -> &[VariableInfo] {
        self.vars
    }
    fn setup_experiment(&mut self, _: f64, _: Option<f64>) -> SlaveResult {
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> SlaveResult {
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> SlaveResult {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> SlaveResult {
        Ok(())
    }
    fn terminate(&mut self) -> SlaveResult {
        Ok(())
    }
    fn get_real(&mut self, _: &[u32], values: &mut [f64]) -> SlaveResult {
        values.fill(0.0);
        Ok(())
    }
    fn set_real(&mut self, _: &[u32], _: &[f64]) -> SlaveResult {
        Ok(())
    }
    fn get_integer(&mut self, _: &[u32], values: &mut [i32]) -> SlaveResult {
        values.fill(0);
        Ok(())
    }
    fn set_integer(&mut self, _: &[u32], _: &[i32]) -> SlaveResult {
        Ok(())
    }
    fn get_boolean(&mut self, _: &[u32], values: &mut [bool]) -> SlaveResult {
        values.fill(false);
        Ok(())
    }
    fn set_boolean(&mut self, _: &[u32], _: &[bool]) -> SlaveResult {
        Ok(())
    }
    fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        Ok(vec![String::new(); vrs.len()])
    }
    fn set_string(&mut self, _: &[u32], _: &[String]) -> SlaveResult {
        Ok(())
    }
}

fn stand_ins(sc: &LoadedScenario) -> Vec<Box<dyn Slave>> {
    sc.scenario
        .fmus
        .iter()
        .map(|f| {
            Box::new(Stand {
                name: f.name.clone(),
                vars: table_for(&f.path),
            }) as Box<dyn Slave>
        })
        .collect()
}

/// Communication points a resolution may visit at most (a delay expression without
/// `max_delay` is sampled at every point: work proportional to the run, not a hang).
const MAX_POINTS: u64 = 20_000;

/// Everything a run does with a scenario before its first FMU call.
fn resolve(text: &str, file: &Path) {
    let Ok(sc) = LoadedScenario::parse(text, file) else {
        return;
    };
    let s = &sc.scenario;
    let n = cosim::system::step_count(s.start_time, s.stop_time, s.step).unwrap_or(u64::MAX);
    if n <= MAX_POINTS {
        let _ = sc.simulation(stand_ins(&sc));
    }
}

/// The sweep engine's view of a base scenario, from the stand-ins' tables.
struct Describe(Value);

impl sweep::Runner for Describe {
    fn describe(&self, base: &Value, file: &Path) -> Result<sweep::Catalog, String> {
        let sc = LoadedScenario::parse(&base.to_string(), file).map_err(|e| e.to_string())?;
        let fmus = sc
            .scenario
            .fmus
            .iter()
            .map(|f| sweep::FmuVars {
                name: f.name.clone(),
                variables: table_for(&f.path)
                    .iter()
                    .map(|v| sweep::VarInfo {
                        name: v.name.clone(),
                        causality: v.causality.to_string(),
                        var_type: match v.var_type {
                            VarType::Real => sweep::VarType::Real,
                            VarType::Integer => sweep::VarType::Integer,
                            VarType::Boolean => sweep::VarType::Boolean,
                            VarType::String => sweep::VarType::String,
                        },
                    })
                    .collect(),
            })
            .collect();
        Ok(sweep::Catalog {
            fmus,
            summary_shape: self.0.clone(),
        })
    }

    fn run(&self, _: &Value, _: &Path, _: Option<&Path>) -> Result<Value, String> {
        Err("not run".into())
    }
}

fn describe() -> &'static Describe {
    static D: OnceLock<Describe> = OnceLock::new();
    D.get_or_init(|| {
        let p = root().join("report/runs/table3_adaptive.summary.json");
        let text = std::fs::read_to_string(&p).expect("a checked-in run summary");
        Describe(serde_json::from_str(&text).expect("JSON"))
    })
}

/// Points of a sweep whose scenarios are resolved at most.
const MAX_SWEEP_POINTS: usize = 4;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // As if beside the shipped files, so relative FMU and base paths resolve as theirs.
    let scenario_file = root().join("scenarios/fuzz.json");
    resolve(text, &scenario_file);

    let sweep_file = root().join("studies/fuzz.json");
    if let Ok(spec) = sweep::spec::parse(text, &sweep_file) {
        if let Ok(study) = sweep::Study::from_spec(spec, &sweep_file, describe()) {
            for values in study.points.iter().take(MAX_SWEEP_POINTS) {
                if let Ok(scn) = study.scenario(values) {
                    resolve(&scn.to_string(), &study.base_file);
                }
            }
        }
    }

    if let Ok(e) = TimeExpr::parse(text) {
        for t in [0.0, 0.5, 20.0, -1.0, 1e300, f64::NAN] {
            let _ = e.eval(t);
        }
    }
});
