//! A scenario file as an SSP 1.0 package (`harness ssp export SCENARIO.json OUT.ssp`).
//!
//! What SSP 1.0 has no element for becomes an FMU of the system:
//! - each group of up to four delayed connections with the same delay (expression,
//!   `max_delay`, mode) goes through one delay FMU (`delay`, `delay2`, ...): `from ->
//!   delay.u<i>`, `delay.y<i> -> to`; its parameters are the delay's text, the bound (the
//!   declared one, or the largest value the expression takes at the run's communication
//!   points, as the master sizes its own lines) and the mode;
//! - each group of up to four signals goes through one signal FMU (`signals`,
//!   `signals2`, ...): `signals.y<i> -> to`, the signal as text in `signal<i>`.
//!
//! The Gauss-Seidel order of the annotation puts each delay FMU right after the last of
//! its senders and the signal FMUs last: then every value arrives at the communication
//! point the master's own delay or signal has it (`docs/ssp.md` says when it cannot).

use crate::model::read_model;
use crate::xml::Xml;
use crate::{SspError, ANNOTATION_NS, ANNOTATION_TYPE, PARAMETER_SET};
use cosim::algorithm::DelaySpec;
use cosim::fmi2::model_description::ModelXml;
use cosim::scenario::split_ref;
use cosim::{LoadedScenario, Scheme};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use transport_delay::source::{constant_text, table_text};
use transport_delay::{Interpolation, Table};

/// The delay FMU's model identifier and channel count (fmu-delay).
pub const DELAY_FMU: &str = "mrd_aas_delay";
/// The signal FMU's model identifier (fmu-signal).
pub const SIGNAL_FMU: &str = "mrd_aas_signal";
/// Channels per delay or signal FMU.
pub const CHANNELS: usize = 4;

/// Where the delay and signal FMUs come from.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    pub delay_fmu: PathBuf,
    pub signal_fmu: PathBuf,
}

impl ExportOptions {
    /// Beside the scenario's first FMU (`target/fmu/`, where `scripts/package` puts them).
    pub fn beside_first_fmu(sc: &LoadedScenario) -> Self {
        let dir = sc
            .fmu_path(0)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        ExportOptions {
            delay_fmu: dir.join(format!("{DELAY_FMU}.fmu")),
            signal_fmu: dir.join(format!("{SIGNAL_FMU}.fmu")),
        }
    }
}

/// What was written.
#[derive(Debug, Clone, Default)]
pub struct ExportReport {
    pub components: Vec<String>,
    pub delay_components: Vec<String>,
    pub signal_components: Vec<String>,
    pub connections: usize,
    /// Where the package's run cannot equal the scenario's run bit for bit, and why.
    pub warnings: Vec<String>,
}

/// One component of the package.
struct Component {
    name: String,
    /// `resources/<file>.fmu`.
    source: String,
    model: ModelXml,
    /// Parameter (and start) values: name -> typed value.
    values: Vec<(String, Typed)>,
}

#[derive(Debug, Clone, PartialEq)]
enum Typed {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    Str(String),
}

impl Typed {
    fn tag(&self) -> &'static str {
        match self {
            Typed::Real(_) => "ssv:Real",
            Typed::Integer(_) => "ssv:Integer",
            Typed::Boolean(_) => "ssv:Boolean",
            Typed::Str(_) => "ssv:String",
        }
    }

    fn text(&self) -> String {
        match self {
            Typed::Real(x) => format!("{x:?}"),
            Typed::Integer(i) => i.to_string(),
            Typed::Boolean(b) => b.to_string(),
            Typed::Str(s) => s.clone(),
        }
    }
}

fn typed(
    file: &Path,
    field: &str,
    model: &ModelXml,
    name: &str,
    v: &serde_json::Value,
) -> Result<Typed, SspError> {
    let var = model.variable(name).ok_or_else(|| {
        SspError::new(
            file,
            format!("field `{field}`"),
            format!("{} has no variable '{name}'", model.model_name),
        )
    })?;
    let bad = |what: &str| {
        SspError::new(
            file,
            format!("field `{field}`"),
            format!("'{name}' is {}; {v} is not {what}", var.type_name),
        )
    };
    Ok(match var.type_name.as_str() {
        "Real" => Typed::Real(v.as_f64().ok_or_else(|| bad("a number"))?),
        "Integer" => Typed::Integer(
            v.as_i64()
                .filter(|i| i32::try_from(*i).is_ok())
                .ok_or_else(|| bad("a whole number within 32 bits"))?,
        ),
        "Boolean" => Typed::Boolean(v.as_bool().ok_or_else(|| bad("true or false"))?),
        "String" => Typed::Str(v.as_str().ok_or_else(|| bad("a string"))?.to_string()),
        t => return Err(bad(&format!("settable in SSP (type {t})"))),
    })
}

/// A component name not yet taken: `base`, `base2`, `base3`...
fn fresh_name(base: &str, taken: &[String]) -> String {
    (1..)
        .map(|i| {
            if i == 1 {
                base.to_string()
            } else {
                format!("{base}{i}")
            }
        })
        .find(|n| !taken.contains(n))
        .expect("some name is free")
}

/// `(component, variable)`.
type End = (String, String);

/// Delayed connections sharing one delay FMU: `(tau text, max_delay, mode)` and the
/// connections `(index in the scenario, from, to)`.
type DelayGroup = ((String, f64, String), Vec<(usize, End, End)>);

/// Write the package of `sc` to `out`.
pub fn export(
    sc: &LoadedScenario,
    opts: &ExportOptions,
    out: &Path,
) -> Result<ExportReport, SspError> {
    let s = &sc.scenario;
    let file = sc.file.as_path();
    let mut report = ExportReport::default();
    let mut components: Vec<Component> = Vec::new();
    // resources/<name> -> the FMU file it holds.
    let mut resources: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut add_resource = |path: &Path, id: &str| -> String {
        let existing = resources
            .iter()
            .find(|(_, p)| p.as_path() == path)
            .map(|(n, _)| n.clone());
        if let Some(n) = existing {
            return n;
        }
        let mut name = format!("resources/{id}.fmu");
        let mut i = 2;
        while resources.contains_key(&name) {
            name = format!("resources/{id}_{i}.fmu");
            i += 1;
        }
        resources.insert(name.clone(), path.to_path_buf());
        name
    };
    let load = |path: &Path, field: &str| {
        read_model(path).map_err(|m| {
            SspError::new(file, format!("field `{field}` = \"{}\"", path.display()), m)
        })
    };

    for (i, f) in s.fmus.iter().enumerate() {
        let path = sc.fmu_path(i);
        let model = load(&path, &format!("fmus[{i}].path"))?;
        let id = model
            .cs_model_identifier
            .clone()
            .unwrap_or_else(|| model.model_name.clone());
        let mut values = Vec::new();
        for (kind, map) in [("parameters", &f.parameters), ("start", &f.start)] {
            for (name, v) in map {
                let field = format!("fmus[{i}].{kind}.{name}");
                values.push((name.clone(), typed(file, &field, &model, name, v)?));
            }
        }
        components.push(Component {
            name: f.name.clone(),
            source: add_resource(&path, &id),
            model,
            values,
        });
    }
    let taken = |c: &[Component]| c.iter().map(|c| c.name.clone()).collect::<Vec<_>>();

    // Plain connections, and the delayed ones grouped by their delay.
    let mut connections: Vec<(String, String, String, String)> = Vec::new();
    let split = |field: String, r: &str| {
        split_ref(r)
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .ok_or_else(|| {
                SspError::new(
                    file,
                    format!("field `{field}`"),
                    format!("\"{r}\" is not \"fmu.variable\""),
                )
            })
    };
    let h = s.step;
    let n_steps = cosim::scenario::step_count(s.start_time, s.stop_time, h)
        .map_err(|m| SspError::new(file, "field `stop_time`", m))?;
    let mut groups: Vec<DelayGroup> = Vec::new();
    for (ci, c) in s.connections.iter().enumerate() {
        let from = split(format!("connections[{ci}].from"), &c.from)?;
        let to = split(format!("connections[{ci}].to"), &c.to)?;
        let Some(d) = &c.delay else {
            connections.push((from.0, from.1, to.0, to.1));
            continue;
        };
        let field = format!("connections[{ci}].delay");
        let spec = d
            .resolve()
            .map_err(|m| SspError::new(file, format!("field `{field}`"), m))?;
        let max = spec
            .max_seconds(s.start_time, h, n_steps)
            .map_err(|m| SspError::new(file, format!("field `{field}`"), m))?;
        let key = match &spec {
            DelaySpec::Steps(_) => (constant_text(max), max, "exact".to_string()),
            DelaySpec::Expr { expr, mode, .. } => {
                (expr.text().to_string(), max, mode.name().to_string())
            }
        };
        match groups
            .iter_mut()
            .find(|(k, v)| *k == key && v.len() < CHANNELS)
        {
            Some((_, v)) => v.push((ci, from, to)),
            None => groups.push((key, vec![(ci, from, to)])),
        }
    }

    let user_order: Vec<String> = match &s.coupling.order {
        Some(o) => o.clone(),
        None => s.fmus.iter().map(|f| f.name.clone()).collect(),
    };
    let mut order = user_order.clone();
    let rank = |n: &str| user_order.iter().position(|x| x == n);

    if !groups.is_empty() {
        let model = load(&opts.delay_fmu, "--delay-fmu")?;
        let source = add_resource(&opts.delay_fmu, DELAY_FMU);
        for ((tau, max, mode), conns) in &groups {
            let name = fresh_name("delay", &taken(&components));
            for (j, (ci, from, to)) in conns.iter().enumerate() {
                connections.push((
                    from.0.clone(),
                    from.1.clone(),
                    name.clone(),
                    format!("u{}", j + 1),
                ));
                connections.push((
                    name.clone(),
                    format!("y{}", j + 1),
                    to.0.clone(),
                    to.1.clone(),
                ));
                match s.coupling.scheme {
                    Scheme::GaussSeidel if rank(&from.0) > rank(&to.0) => report.warnings.push(format!(
                        "connections[{ci}] ({}.{} -> {}.{}): the receiver is stepped before the sender, so through the delay FMU it gets the value one step later than the master's delayed connection",
                        from.0, from.1, to.0, to.1
                    )),
                    Scheme::Jacobi => report.warnings.push(format!(
                        "connections[{ci}] ({}.{} -> {}.{}): in Jacobi coupling the delay FMU adds one communication step to the delay (two connections instead of one)",
                        from.0, from.1, to.0, to.1
                    )),
                    _ => {}
                }
            }
            // Right after the last sender, so the senders' new outputs are its inputs.
            let after = conns
                .iter()
                .filter_map(|(_, from, _)| order.iter().position(|x| *x == from.0))
                .max()
                .unwrap_or(order.len() - 1);
            order.insert(after + 1, name.clone());
            report.delay_components.push(name.clone());
            components.push(Component {
                name,
                source: source.clone(),
                model: model.clone(),
                values: vec![
                    ("tau_expr".into(), Typed::Str(tau.clone())),
                    ("max_delay".into(), Typed::Real(*max)),
                    ("mode".into(), Typed::Str(mode.clone())),
                ],
            });
        }
    }

    if !s.signals.is_empty() {
        let model = load(&opts.signal_fmu, "--signal-fmu")?;
        let source = add_resource(&opts.signal_fmu, SIGNAL_FMU);
        for chunk in s
            .signals
            .iter()
            .enumerate()
            .collect::<Vec<_>>()
            .chunks(CHANNELS)
        {
            let name = fresh_name("signals", &taken(&components));
            let mut values = Vec::new();
            for (j, (gi, g)) in chunk.iter().enumerate() {
                let field = format!("signals[{gi}]");
                let text = match (&g.value, &g.expr, &g.table) {
                    (Some(v), None, None) => constant_text(*v),
                    (None, Some(e), None) => {
                        transport_delay::TimeExpr::parse(e)
                            .map_err(|m| SspError::new(file, format!("field `{field}.expr`"), m))?;
                        e.clone()
                    }
                    (None, None, Some(points)) => {
                        let interp = match g.interpolation.as_deref() {
                            None | Some("linear") => Interpolation::Linear,
                            Some("step") => Interpolation::Step,
                            Some(o) => {
                                return Err(SspError::new(
                                    file,
                                    format!("field `{field}.interpolation`"),
                                    format!("\"{o}\" is not linear or step"),
                                ))
                            }
                        };
                        let t = Table::new(points, interp).map_err(|m| {
                            SspError::new(file, format!("field `{field}.table`"), m)
                        })?;
                        table_text(&t)
                    }
                    _ => {
                        return Err(SspError::new(
                            file,
                            format!("field `{field}`"),
                            "give exactly one of value, expr, table",
                        ))
                    }
                };
                let to = split(format!("{field}.to"), &g.to)?;
                connections.push((name.clone(), format!("y{}", j + 1), to.0, to.1));
                values.push((format!("signal{}", j + 1), Typed::Str(text)));
            }
            order.push(name.clone());
            report.signal_components.push(name.clone());
            components.push(Component {
                name,
                source: source.clone(),
                model: model.clone(),
                values,
            });
        }
    }

    // Every connection end must name a variable of its component.
    for (a, x, b, y) in &connections {
        for (c, v) in [(a, x), (b, y)] {
            let comp = components.iter().find(|k| &k.name == c).ok_or_else(|| {
                SspError::new(
                    file,
                    "field `connections`",
                    format!("no FMU named '{c}' (in \"{c}.{v}\")"),
                )
            })?;
            if comp.model.variable(v).is_none() {
                return Err(SspError::new(
                    file,
                    "field `connections`",
                    format!(
                        "\"{c}.{v}\": {} has no variable '{v}'",
                        comp.model.model_name
                    ),
                ));
            }
        }
    }

    let system_name = sc
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "system".into());
    let scheme = match s.coupling.scheme {
        Scheme::Jacobi => "jacobi",
        Scheme::GaussSeidel => "gauss-seidel",
    };
    let annotation = serde_json::json!({
        "scheme": scheme,
        "order": order,
        "step": h,
        "record": s.record.clone().unwrap_or_else(|| {
            s.fmus.iter().map(|f| format!("{}.*", f.name)).collect()
        }),
        "metrics": s.metrics,
        "scenario": sc.file.file_name().map(|n| n.to_string_lossy().into_owned()),
    });
    let ssd = write_ssd(
        &system_name,
        &s.description,
        s.start_time,
        s.stop_time,
        h,
        &components,
        &connections,
        &annotation,
    );

    // The archive: deterministic (entries in a fixed order, zip's default timestamp).
    let tmp = out.with_extension("ssp.partial");
    let write = || -> std::io::Result<()> {
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&tmp)?);
        let deflate = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file("SystemStructure.ssd", deflate)?;
        zip.write_all(ssd.as_bytes())?;
        for c in &components {
            zip.start_file(format!("resources/{}.ssv", c.name), deflate)?;
            zip.write_all(write_ssv(&c.values).as_bytes())?;
        }
        // An FMU is a zip already.
        for (name, path) in &resources {
            zip.start_file(name.as_str(), stored)?;
            zip.write_all(&std::fs::read(path)?)?;
        }
        zip.finish()?;
        std::fs::rename(&tmp, out)
    };
    write().map_err(|e| {
        // A half-written archive is never left where a package is expected.
        let _ = std::fs::remove_file(&tmp);
        SspError::new(out, "", format!("cannot write the package: {e}"))
    })?;
    report.components = components.iter().map(|c| c.name.clone()).collect();
    report.connections = connections.len();
    Ok(report)
}

const NS: [(&str, &str); 3] = [
    (
        "xmlns:ssc",
        "http://ssp-standard.org/SSP1/SystemStructureCommon",
    ),
    (
        "xmlns:ssd",
        "http://ssp-standard.org/SSP1/SystemStructureDescription",
    ),
    (
        "xmlns:ssv",
        "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    ),
];

/// The connector kinds written: what can be connected or parameterized.
fn connector_kind(causality: &str) -> Option<&'static str> {
    match causality {
        "input" => Some("input"),
        "output" => Some("output"),
        "parameter" => Some("parameter"),
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)] // one call site: the parts of one document
fn write_ssd(
    name: &str,
    description: &str,
    start: f64,
    stop: f64,
    step: f64,
    components: &[Component],
    connections: &[(String, String, String, String)],
    annotation: &serde_json::Value,
) -> String {
    let mut x = Xml::new();
    let tool = concat!("mrd-aas harness ", env!("CARGO_PKG_VERSION"));
    let mut attrs: Vec<(&str, &str)> = NS.to_vec();
    attrs.push((
        "xmlns:osp",
        "http://opensimulationplatform.com/SSP/OSPAnnotations",
    ));
    attrs.push(("xmlns:mrd", ANNOTATION_NS));
    attrs.extend([("version", "1.0"), ("name", name), ("generationTool", tool)]);
    x.elem("ssd:SystemStructureDescription", &attrs, |x| {
        x.elem(
            "ssd:System",
            &[("name", name), ("description", description)],
            |x| {
                x.elem("ssd:Elements", &[], |x| {
                    for c in components {
                        let attrs = [
                            ("name", c.name.as_str()),
                            ("type", "application/x-fmu-sharedlibrary"),
                            ("source", c.source.as_str()),
                        ];
                        x.elem("ssd:Component", &attrs, |x| {
                            x.elem("ssd:Connectors", &[], |x| {
                                for v in &c.model.variables {
                                    let Some(kind) = connector_kind(&v.causality) else {
                                        continue;
                                    };
                                    let tag = match v.type_name.as_str() {
                                        "Real" => "ssc:Real",
                                        "Integer" => "ssc:Integer",
                                        "Boolean" => "ssc:Boolean",
                                        "String" => "ssc:String",
                                        _ => continue,
                                    };
                                    x.elem(
                                        "ssd:Connector",
                                        &[("name", v.name.as_str()), ("kind", kind)],
                                        |x| {
                                            x.empty(tag, &[]);
                                        },
                                    );
                                }
                            });
                            if !c.values.is_empty() {
                                let ssv = format!("resources/{}.ssv", c.name);
                                x.elem("ssd:ParameterBindings", &[], |x| {
                                    x.empty("ssd:ParameterBinding", &[("source", ssv.as_str())]);
                                });
                            }
                        });
                    }
                });
                x.elem("ssd:Connections", &[], |x| {
                    for (a, va, b, vb) in connections {
                        x.empty(
                            "ssd:Connection",
                            &[
                                ("startElement", a),
                                ("startConnector", va),
                                ("endElement", b),
                                ("endConnector", vb),
                            ],
                        );
                    }
                });
            },
        );
        let (start, stop, step) = (
            format!("{start:?}"),
            format!("{stop:?}"),
            format!("{step:?}"),
        );
        x.elem(
            "ssd:DefaultExperiment",
            &[("startTime", &start), ("stopTime", &stop)],
            |x| {
                x.elem("ssd:Annotations", &[], |x| {
                    x.elem(
                        "ssc:Annotation",
                        &[("type", "com.opensimulationplatform")],
                        |x| {
                            x.elem("osp:Algorithm", &[], |x| {
                                x.empty("osp:FixedStepAlgorithm", &[("baseStepSize", &step)]);
                            });
                        },
                    );
                    x.elem("ssc:Annotation", &[("type", ANNOTATION_TYPE)], |x| {
                        let json = serde_json::to_string(annotation).expect("JSON of plain values");
                        x.text_elem("mrd:Run", &[], &json);
                    });
                });
            },
        );
    });
    x.finish()
}

fn write_ssv(values: &[(String, Typed)]) -> String {
    let mut x = Xml::new();
    let mut attrs: Vec<(&str, &str)> = NS.to_vec();
    attrs.extend([("version", "1.0"), ("name", PARAMETER_SET)]);
    x.elem("ssv:ParameterSet", &attrs, |x| {
        x.elem("ssv:Parameters", &[], |x| {
            for (name, v) in values {
                x.elem("ssv:Parameter", &[("name", name.as_str())], |x| {
                    x.empty(v.tag(), &[("value", v.text().as_str())]);
                });
            }
        });
    });
    x.finish()
}
