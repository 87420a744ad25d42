//! modelDescription.xml, generated from the variable table (the single source of truth).
//! Deterministic: no date, so the checked-in file can be compared byte for byte.

use crate::instance::{VariableIndex, LAYER_LOG_CATEGORIES};
use crate::model::*;
use std::fmt::Write;

/// Checks the table against the FMI 2.0 rules a generator can get wrong, so a bad row
/// fails at build/test time rather than in a user's tool.
pub fn check_table<M: Model>(vars: &[Variable<M>]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    for v in vars {
        if !names.insert(v.name) {
            return Err(format!("duplicate variable name '{}'", v.name));
        }
        use Causality::*;
        use Variability::*;
        let ok = match (v.causality, v.variability) {
            (Parameter, Fixed | Tunable) => matches!(v.initial, None | Some(Initial::Exact)),
            (CalculatedParameter, Fixed | Tunable) => {
                matches!(
                    v.initial,
                    None | Some(Initial::Calculated) | Some(Initial::Approx)
                )
            }
            (Input, Discrete | Continuous) => v.initial.is_none(),
            (Output, Constant) => matches!(v.initial, None | Some(Initial::Exact)),
            (Output, Discrete | Continuous) => true,
            (Local, _) => true,
            (Independent, Continuous) => v.initial.is_none(),
            _ => false,
        };
        if !ok {
            return Err(format!(
                "variable '{}': causality {:?} with variability {:?} and initial {:?} is not allowed by FMI 2.0",
                v.name, v.causality, v.variability, v.initial
            ));
        }
        if v.causality == Input && !v.access.is_settable() {
            return Err(format!("input '{}' has no setter", v.name));
        }
        if v.causality == Parameter && !v.access.is_settable() {
            return Err(format!("parameter '{}' has no setter", v.name));
        }
        for d in v.depends_on {
            if !vars.iter().any(|u| u.name == *d && u.causality == Input) {
                return Err(format!(
                    "variable '{}' depends on '{d}', which is not an input",
                    v.name
                ));
            }
        }
    }
    Ok(())
}

/// The effective `initial` of a variable (explicit, or the standard's default).
fn effective_initial<M>(v: &Variable<M>) -> Option<Initial> {
    if v.initial.is_some() {
        return v.initial;
    }
    match (v.causality, v.variability) {
        (Causality::Parameter, _) => Some(Initial::Exact),
        (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
        (Causality::Output | Causality::Local, Variability::Constant) => Some(Initial::Exact),
        (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
        _ => None,
    }
}

fn has_start<M>(v: &Variable<M>) -> bool {
    v.causality == Causality::Input
        || matches!(
            effective_initial(v),
            Some(Initial::Exact) | Some(Initial::Approx)
        )
}

pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A Real as text that parses back to the same bits.
pub fn real(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{x:?}")
    } else {
        format!("{x:e}")
    }
}

/// Exponents of the SI base units kg, m, s, A, K, mol, cd, rad and a factor.
type BaseUnit = ([i32; 8], f64);
const BASE_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// One unit symbol as base-unit exponents and factor.
fn unit_symbol(sym: &str) -> Option<BaseUnit> {
    let e = |kg, m, s, a, k| [kg, m, s, a, k, 0, 0, 0];
    Some(match sym {
        "kg" => (e(1, 0, 0, 0, 0), 1.0),
        "g" => (e(1, 0, 0, 0, 0), 1e-3),
        "m" => (e(0, 1, 0, 0, 0), 1.0),
        "mm" => (e(0, 1, 0, 0, 0), 1e-3),
        "km" => (e(0, 1, 0, 0, 0), 1e3),
        "s" => (e(0, 0, 1, 0, 0), 1.0),
        "ms" => (e(0, 0, 1, 0, 0), 1e-3),
        "h" => (e(0, 0, 1, 0, 0), 3600.0),
        "A" => (e(0, 0, 0, 1, 0), 1.0),
        "K" => (e(0, 0, 0, 0, 1), 1.0),
        "N" => (e(1, 1, -2, 0, 0), 1.0),
        "Pa" => (e(1, -1, -2, 0, 0), 1.0),
        "bar" => (e(1, -1, -2, 0, 0), 1e5),
        "J" => (e(1, 2, -2, 0, 0), 1.0),
        "W" => (e(1, 2, -3, 0, 0), 1.0),
        "Hz" => (e(0, 0, -1, 0, 0), 1.0),
        "rad" => ([0, 0, 0, 0, 0, 0, 0, 1], 1.0),
        "1" => ([0; 8], 1.0),
        _ => return None,
    })
}

/// Parses unit names such as `m/s2`, `N.s/(m.A)`, `1/m2`, `km/h`, `W/(m2.K)` into base
/// units: symbols joined by `.` (product) and `/` (quotient, one optional parenthesised
/// denominator), each with an optional integer exponent. `None` for anything else.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    let (num, den) = match name.split_once('/') {
        Some((n, d)) => (n, Some(d.trim_start_matches('(').trim_end_matches(')'))),
        None => (name, None),
    };
    let mut exps = [0i32; 8];
    let mut factor = 1.0;
    let mut apply = |part: &str, sign: i32| -> Option<()> {
        for sym in part.split('.') {
            let digits = sym.trim_start_matches(|c: char| !c.is_ascii_digit() && c != '-');
            let (base, power) = if digits.is_empty() || digits == sym {
                (sym, 1)
            } else {
                (
                    &sym[..sym.len() - digits.len()],
                    digits.parse::<i32>().ok()?,
                )
            };
            let (e, f) = unit_symbol(if base.is_empty() { sym } else { base })?;
            for (x, y) in exps.iter_mut().zip(e) {
                *x += sign * power * y;
            }
            factor *= f.powi(sign * power);
        }
        Some(())
    };
    apply(num, 1)?;
    if let Some(d) = den {
        if d.contains('/') {
            return None;
        }
        apply(d, -1)?;
    }
    Some((exps, factor))
}

fn base_unit_element(name: &str) -> Option<String> {
    let (exps, factor) = base_unit(name)?;
    let mut attrs: Vec<String> = BASE_NAMES
        .iter()
        .zip(exps)
        .filter(|(_, e)| *e != 0)
        .map(|(n, e)| format!("{n}=\"{e}\""))
        .collect();
    if factor != 1.0 {
        attrs.push(format!("factor=\"{}\"", real(factor)));
    }
    Some(format!("<BaseUnit {}/>", attrs.join(" ")).replace("<BaseUnit />", "<BaseUnit/>"))
}

fn start_attr<M>(v: &Variable<M>, m: &M) -> String {
    if !has_start(v) {
        return String::new();
    }
    let value = match &v.access {
        Access::Real { get, .. } => real(get(m)),
        Access::Integer { get, .. } => get(m).to_string(),
        Access::Boolean { get, .. } => get(m).to_string(),
        Access::String { get, .. } => escape(&get(m)),
    };
    format!(" start=\"{value}\"")
}

/// The complete modelDescription.xml of model `M`.
pub fn model_description<M: Model>() -> String {
    let info = M::info();
    let vars = M::variables();
    if let Err(e) = check_table(&vars) {
        panic!("variable table of {}: {e}", info.model_identifier);
    }
    let index = VariableIndex::new(&vars);
    let defaults = M::new_default();
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  description=\"{}\"\n  author=\"{}\"\n  version=\"{}\"\n  generationTool=\"fmi2-export (mrd-aas)\"\n  variableNamingConvention=\"flat\"\n  numberOfEventIndicators=\"0\">",
        escape(info.model_name),
        escape(info.guid),
        escape(info.description),
        escape(info.author),
        escape(info.version)
    );
    let _ = writeln!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    providesDirectionalDerivative=\"false\"/>",
        info.model_identifier
    );
    let mut units: Vec<&str> = vars.iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            match base_unit_element(u) {
                Some(b) => {
                    let _ = writeln!(x, "    <Unit name=\"{}\">{b}</Unit>", escape(u));
                }
                None => {
                    let _ = writeln!(x, "    <Unit name=\"{}\"/>", escape(u));
                }
            }
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    for (name, desc) in LAYER_LOG_CATEGORIES.iter().chain(info.extra_log_categories) {
        let _ = writeln!(
            x,
            "    <Category name=\"{}\" description=\"{}\"/>",
            escape(name),
            escape(desc)
        );
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(info.default_start),
        real(info.default_stop),
        real(info.default_step)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in vars.iter().enumerate() {
        let t = v.access.base_type();
        let vr = index.value_reference(t, i);
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        };
        let variability = match v.variability {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        };
        let initial = match v.initial {
            Some(Initial::Exact) => " initial=\"exact\"",
            Some(Initial::Approx) => " initial=\"approx\"",
            Some(Initial::Calculated) => " initial=\"calculated\"",
            None => "",
        };
        let _ = writeln!(
            x,
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{initial}>",
            i + 1,
            escape(v.name),
            escape(v.description)
        );
        let start = start_attr(v, &defaults);
        let elem = match t {
            BaseType::Real => {
                let unit = v
                    .unit
                    .map(|u| format!(" unit=\"{}\"", escape(u)))
                    .unwrap_or_default();
                format!("<Real{unit}{start}/>")
            }
            BaseType::Integer => format!("<Integer{start}/>"),
            BaseType::Boolean => format!("<Boolean{start}/>"),
            BaseType::String => format!("<String{start}/>"),
        };
        let _ = writeln!(x, "      {elem}\n    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let position = |name: &str| vars.iter().position(|v| v.name == name).map(|p| p + 1);
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for &i in &outputs {
            let deps: Vec<String> = vars[i]
                .depends_on
                .iter()
                .filter_map(|d| position(d))
                .map(|p| p.to_string())
                .collect();
            let _ = writeln!(
                x,
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                i + 1,
                deps.join(" ")
            );
        }
        let _ = writeln!(x, "    </Outputs>");
    }
    let initial_unknowns: Vec<usize> = (0..vars.len())
        .filter(|&i| {
            let v = &vars[i];
            (v.causality == Causality::Output
                && matches!(
                    effective_initial(v),
                    Some(Initial::Approx) | Some(Initial::Calculated)
                ))
                || (v.causality == Causality::CalculatedParameter)
        })
        .collect();
    if !initial_unknowns.is_empty() {
        let _ = writeln!(x, "    <InitialUnknowns>");
        for &i in &initial_unknowns {
            // No `dependencies` attribute: may depend on every known (inputs, parameters).
            let _ = writeln!(x, "      <Unknown index=\"{}\"/>", i + 1);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// Prints the model description to stdout: the body of each FMU's
/// `<id>-model-description` binary, which the packager runs.
pub fn print_model_description<M: Model>() {
    print!("{}", model_description::<M>());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composite_units_resolve_to_base_units() {
        let n = |name: &str| base_unit(name).unwrap();
        assert_eq!(n("N.s/(m.A)"), ([1, 0, -1, -1, 0, 0, 0, 0], 1.0));
        assert_eq!(n("m/s2"), ([0, 1, -2, 0, 0, 0, 0, 0], 1.0));
        assert_eq!(n("1/m2"), ([0, -2, 0, 0, 0, 0, 0, 0], 1.0));
        assert_eq!(n("W/(m2.K)"), ([1, 0, -3, 0, -1, 0, 0, 0], 1.0));
        assert_eq!(n("bar/s").1, 1e5);
        let (e, f) = n("km/h");
        assert_eq!(e, [0, 1, -1, 0, 0, 0, 0, 0]);
        assert!((f - 1.0 / 3.6).abs() < 1e-15);
        assert_eq!(n("Pa/bar"), ([0; 8], 1e-5));
        assert!(base_unit("furlong").is_none());
        assert!(base_unit("m/s/s").is_none());
    }

    #[test]
    fn reals_round_trip_through_text() {
        for x in [
            0.0,
            1e-5,
            0.1,
            1.0 / 3.0,
            6.02e23,
            -2.5e-300,
            39.47841760435743,
        ] {
            assert_eq!(
                real(x).parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x}"
            );
        }
    }
}
