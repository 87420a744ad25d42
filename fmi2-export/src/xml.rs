//! modelDescription.xml, generated from the variable table (the single source of truth).
//! Deterministic: no date, so the checked-in file can be compared byte for byte.

use crate::instance::{value_references, LAYER_LOG_CATEGORIES};
use crate::model::*;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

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

/// The `<BaseUnit>` attributes of a unit name, or `None` when it is not SI-parsable.
fn base_unit_attributes(name: &str) -> Option<Vec<(&'static str, String)>> {
    let (exps, factor) = base_unit(name)?;
    let mut attrs: Vec<(&'static str, String)> = BASE_NAMES
        .iter()
        .zip(exps)
        .filter(|(_, e)| *e != 0)
        .map(|(n, e)| (*n, e.to_string()))
        .collect();
    if factor != 1.0 {
        attrs.push(("factor", real(factor)));
    }
    Some(attrs)
}

fn start_value<M>(v: &Variable<M>, m: &M) -> Option<String> {
    if !has_start(v) {
        return None;
    }
    Some(match &v.access {
        Access::Real { get, .. } => real(get(m)),
        Access::Integer { get, .. } => get(m).to_string(),
        Access::Boolean { get, .. } => get(m).to_string(),
        Access::String { get, .. } => get(m),
    })
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

type XmlWriter = Writer<Vec<u8>>;

/// An element with one attribute per line (the layout of the checked-in files).
fn element_on_lines<'a>(
    w: &'a mut XmlWriter,
    name: &'a str,
    attrs: &[(&str, &str)],
) -> quick_xml::writer::ElementWriter<'a, Vec<u8>> {
    let mut e = w.create_element(name);
    for a in attrs {
        e = e.new_line().with_attribute(*a);
    }
    e
}

/// An element written on one line: `<name a="..">` / `<name a=".."/>`.
fn start<'a>(name: &'a str, attrs: &[(&str, &str)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(name);
    for a in attrs {
        e.push_attribute(*a);
    }
    e
}

/// Keeps the next element on the current line (quick-xml breaks lines before elements).
fn same_line(w: &mut XmlWriter) -> std::io::Result<()> {
    w.write_event(Event::Text(BytesText::new("")))
}

/// The complete modelDescription.xml of model `M`.
pub fn model_description<M: Model>() -> String {
    let info = &M::INFO;
    let vars = M::variables();
    if let Err(e) = check_table(&vars) {
        panic!("variable table of {}: {e}", info.model_identifier);
    }
    // Writing into a Vec cannot fail.
    write_model_description::<M>(info, &vars).expect("XML into memory")
}

fn write_model_description<M: Model>(
    info: &ModelInfo,
    vars: &[Variable<M>],
) -> std::io::Result<String> {
    let vrs = value_references(vars);
    let defaults = M::new_default();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    element_on_lines(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0"),
            ("modelName", info.model_name),
            ("guid", info.guid),
            ("description", info.description),
            ("author", info.author),
            ("version", info.version),
            ("generationTool", "fmi2-export (mrd-aas)"),
            ("variableNamingConvention", "flat"),
            ("numberOfEventIndicators", "0"),
        ],
    )
    .write_inner_content(|w| {
        element_on_lines(
            w,
            "CoSimulation",
            &[
                ("modelIdentifier", info.model_identifier),
                ("needsExecutionTool", "false"),
                (
                    "canHandleVariableCommunicationStepSize",
                    if M::VARIABLE_STEP { "true" } else { "false" },
                ),
                ("canInterpolateInputs", "false"),
                ("maxOutputDerivativeOrder", "0"),
                ("canRunAsynchronuously", "false"),
                ("canBeInstantiatedOnlyOncePerProcess", "false"),
                ("canNotUseMemoryManagementFunctions", "true"),
                ("canGetAndSetFMUstate", "true"),
                ("canSerializeFMUstate", "true"),
                ("providesDirectionalDerivative", "false"),
            ],
        )
        .write_empty()?;
        write_units(w, vars)?;
        w.create_element("LogCategories").write_inner_content(|w| {
            for (name, desc) in LAYER_LOG_CATEGORIES.iter().chain(info.extra_log_categories) {
                w.write_event(Event::Empty(start(
                    "Category",
                    &[("name", name), ("description", desc)],
                )))?;
            }
            Ok(())
        })?;
        let (t0, t1, dt) = (
            real(info.default_start),
            real(info.default_stop),
            real(info.default_step),
        );
        w.write_event(Event::Empty(start(
            "DefaultExperiment",
            &[("startTime", &t0), ("stopTime", &t1), ("stepSize", &dt)],
        )))?;
        w.create_element("ModelVariables")
            .write_inner_content(|w| {
                for (i, v) in vars.iter().enumerate() {
                    write_variable(w, i, vrs[i], v, &defaults)?;
                }
                Ok(())
            })?;
        write_model_structure(w, vars)
    })?;
    let mut text = String::from_utf8(w.into_inner()).expect("UTF-8 from UTF-8 input");
    text.push('\n');
    Ok(text)
}

fn write_units<M>(w: &mut XmlWriter, vars: &[Variable<M>]) -> std::io::Result<()> {
    let mut units: Vec<&str> = vars.iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    if units.is_empty() {
        return Ok(());
    }
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for u in &units {
                match base_unit_attributes(u) {
                    Some(attrs) => {
                        let attrs: Vec<(&str, &str)> =
                            attrs.iter().map(|(k, v)| (*k, v.as_str())).collect();
                        w.write_event(Event::Start(start("Unit", &[("name", u)])))?;
                        same_line(w)?;
                        w.write_event(Event::Empty(start("BaseUnit", &attrs)))?;
                        same_line(w)?;
                        w.write_event(Event::End(BytesEnd::new("Unit")))?;
                    }
                    None => w.write_event(Event::Empty(start("Unit", &[("name", u)])))?,
                }
            }
            Ok(())
        })?;
    Ok(())
}

fn write_variable<M>(
    w: &mut XmlWriter,
    i: usize,
    vr: u32,
    v: &Variable<M>,
    defaults: &M,
) -> std::io::Result<()> {
    w.write_event(Event::Comment(BytesText::from_escaped(format!(
        " {} ",
        i + 1
    ))))?;
    let vr = vr.to_string();
    let mut attrs = vec![
        ("name", v.name),
        ("valueReference", vr.as_str()),
        ("description", v.description),
        ("causality", causality_name(v.causality)),
        ("variability", variability_name(v.variability)),
    ];
    if let Some(i) = v.initial {
        attrs.push(("initial", initial_name(i)));
    }
    w.write_event(Event::Start(start("ScalarVariable", &attrs)))?;
    let start_value = start_value(v, defaults);
    let (min, max) = (v.min.map(real), v.max.map(real));
    // An Integer's bounds are whole numbers well inside f64's exact range.
    let integer = |x: f64| format!("{}", x as i64);
    let (min_int, max_int) = (v.min.map(integer), v.max.map(integer));
    let mut type_attrs: Vec<(&str, &str)> = Vec::new();
    let type_name = match v.access.base_type() {
        BaseType::Real => {
            if let Some(u) = v.unit {
                type_attrs.push(("unit", u));
            }
            if let Some(x) = &min {
                type_attrs.push(("min", x));
            }
            if let Some(x) = &max {
                type_attrs.push(("max", x));
            }
            "Real"
        }
        BaseType::Integer => {
            if let Some(x) = &min_int {
                type_attrs.push(("min", x));
            }
            if let Some(x) = &max_int {
                type_attrs.push(("max", x));
            }
            "Integer"
        }
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    };
    if let Some(s) = &start_value {
        type_attrs.push(("start", s));
    }
    w.write_event(Event::Empty(start(type_name, &type_attrs)))?;
    w.write_event(Event::End(BytesEnd::new("ScalarVariable")))
}

fn write_model_structure<M>(w: &mut XmlWriter, vars: &[Variable<M>]) -> std::io::Result<()> {
    let position = |name: &str| vars.iter().position(|v| v.name == name).map(|p| p + 1);
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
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
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            if !outputs.is_empty() {
                w.create_element("Outputs").write_inner_content(|w| {
                    for &i in &outputs {
                        let deps: Vec<String> = vars[i]
                            .depends_on
                            .iter()
                            .filter_map(|d| position(d))
                            .map(|p| p.to_string())
                            .collect();
                        let (index, deps) = ((i + 1).to_string(), deps.join(" "));
                        w.write_event(Event::Empty(start(
                            "Unknown",
                            &[("index", &index), ("dependencies", &deps)],
                        )))?;
                    }
                    Ok(())
                })?;
            }
            if !initial_unknowns.is_empty() {
                w.create_element("InitialUnknowns")
                    .write_inner_content(|w| {
                        for &i in &initial_unknowns {
                            // No `dependencies`: may depend on every known (inputs, parameters).
                            let index = (i + 1).to_string();
                            w.write_event(Event::Empty(start("Unknown", &[("index", &index)])))?;
                        }
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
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
