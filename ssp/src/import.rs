//! A `.ssp` package as a scenario (`harness run FILE.ssp`): unpacked into a temporary
//! folder, `SystemStructure.ssd` and its SSV files read with roxmltree, and every element
//! checked against the FMUs' model descriptions before any FMU is loaded.
//!
//! Read: components (FMUs; `source` inside the package), their connectors, parameter
//! bindings (an SSV file or inline `ssd:ParameterValues`, with `prefix`), connections,
//! the default experiment (start and stop time; the step from this project's annotation
//! or the OSP `FixedStepAlgorithm`), and this project's annotation (coupling, record,
//! metrics). Refused, with the element named: nested systems, signal dictionaries,
//! connection transformations, parameter mappings, Enumeration values, anything the FMUs
//! do not declare.

use crate::model::read_model;
use crate::{SspError, ANNOTATION_TYPE};
use cosim::fmi2::model_description::ModelXml;
use cosim::scenario::{FmuSpec, Scenario};
use cosim::system::{Connection, Coupling};
use cosim::{LoadedScenario, Scheme};
use roxmltree::{Document, Node};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system structure file at the package root.
pub const SSD_NAME: &str = "SystemStructure.ssd";

/// An unpacked package; the folder is removed when this is dropped.
#[derive(Debug)]
pub struct SspPackage {
    pub file: PathBuf,
    dir: PathBuf,
}

impl Drop for SspPackage {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Where a node is: `SystemStructure.ssd:12: <ssd:Connection a="b" ...>`.
fn at(doc_name: &str, doc: &Document, n: Node) -> String {
    let pos = doc.text_pos_at(n.range().start);
    let attrs: Vec<String> = n
        .attributes()
        .filter(|a| a.namespace().is_none())
        .map(|a| format!("{}=\"{}\"", a.name(), a.value()))
        .collect();
    let tag = match n.tag_name().namespace().and_then(|ns| n.lookup_prefix(ns)) {
        Some(p) if !p.is_empty() => format!("{p}:{}", n.tag_name().name()),
        _ => n.tag_name().name().to_string(),
    };
    if attrs.is_empty() {
        format!("{doc_name}:{}: <{tag}>", pos.row)
    } else {
        format!("{doc_name}:{}: <{tag} {}>", pos.row, attrs.join(" "))
    }
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    elements(n).find(|c| c.tag_name().name() == name)
}

static UNPACKED: AtomicUsize = AtomicUsize::new(0);

/// A package entry's path made safe: relative, no `..`, `/`-separated.
fn entry_path(name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return None;
    }
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::Normal(s) => out.push(s),
            std::path::Component::CurDir => {}
            _ => return None,
        }
    }
    Some(out)
}

impl SspPackage {
    /// Unpack `path` (a zip archive with `SystemStructure.ssd` at its root).
    pub fn open(path: &Path) -> Result<Self, SspError> {
        let err = |element: &str, m: String| SspError::new(path, element, m);
        let f = std::fs::File::open(path)
            .map_err(|e| err("", format!("cannot read the package: {e}")))?;
        let mut zip = zip::ZipArchive::new(f)
            .map_err(|e| err("", format!("not an SSP package (a zip archive): {e}")))?;
        // A truncated package can still show a zip: an FMU stored inside it, whose own
        // directory is then the last one in the file.
        if zip.offset() != 0 {
            return Err(err(
                "",
                format!(
                    "not an SSP package (a zip archive): the last zip directory in the file describes an archive starting at byte {}, not the file (truncated?)",
                    zip.offset()
                ),
            ));
        }
        let dir = std::env::temp_dir().join(format!(
            "mrd-aas-ssp-{}-{}",
            std::process::id(),
            UNPACKED.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let pkg = SspPackage {
            file: path.to_path_buf(),
            dir,
        };
        for i in 0..zip.len() {
            let mut e = zip
                .by_index(i)
                .map_err(|e| err("", format!("zip entry {i} cannot be read: {e}")))?;
            let name = e.name().to_string();
            let rel = entry_path(&name).ok_or_else(|| {
                err(
                    &format!("zip entry \"{name}\""),
                    "a path outside the package".into(),
                )
            })?;
            let target = pkg.dir.join(rel);
            let io = |x: std::io::Error| {
                err(
                    &format!("zip entry \"{name}\""),
                    format!("cannot unpack: {x}"),
                )
            };
            if e.is_dir() {
                std::fs::create_dir_all(&target).map_err(io)?;
                continue;
            }
            if let Some(d) = target.parent() {
                std::fs::create_dir_all(d).map_err(io)?;
            }
            let mut out = std::fs::File::create(&target).map_err(io)?;
            std::io::copy(&mut e, &mut out).map_err(io)?;
        }
        if !pkg.dir.join(SSD_NAME).is_file() {
            return Err(err("", format!("no {SSD_NAME} at the root of the package")));
        }
        Ok(pkg)
    }

    /// The package's system as a scenario on the unpacked FMUs.
    pub fn scenario(&self) -> Result<LoadedScenario, SspError> {
        let file = self.file.as_path();
        let text = std::fs::read_to_string(self.dir.join(SSD_NAME))
            .map_err(|e| SspError::new(file, SSD_NAME, format!("cannot read: {e}")))?;
        let doc = Document::parse(&text)
            .map_err(|e| SspError::new(file, SSD_NAME, format!("not XML: {e}")))?;
        let here = |n: Node| at(SSD_NAME, &doc, n);
        let bad = |n: Node, m: String| SspError::new(file, here(n), m);
        let root = doc.root_element();
        if root.tag_name().name() != "SystemStructureDescription" {
            return Err(bad(
                root,
                "the root element must be ssd:SystemStructureDescription".into(),
            ));
        }
        let system = child(root, "System").ok_or_else(|| bad(root, "no ssd:System".into()))?;
        let mut fmus: Vec<FmuSpec> = Vec::new();
        let mut models: Vec<ModelXml> = Vec::new();
        // component -> declared connectors
        let mut declared: Vec<Vec<String>> = Vec::new();
        if let Some(els) = child(system, "Elements") {
            for c in elements(els) {
                if c.tag_name().name() != "Component" {
                    return Err(bad(
                        c,
                        format!(
                            "ssd:{} is not supported (only FMU components)",
                            c.tag_name().name()
                        ),
                    ));
                }
                let name = c
                    .attribute("name")
                    .ok_or_else(|| bad(c, "no name".into()))?;
                if let Some(t) = c.attribute("type") {
                    if t != "application/x-fmu-sharedlibrary" {
                        return Err(bad(c, format!("type \"{t}\" is not supported (only application/x-fmu-sharedlibrary)")));
                    }
                }
                let source = c
                    .attribute("source")
                    .ok_or_else(|| bad(c, "no source".into()))?;
                let path = entry_path(source)
                    .map(|p| self.dir.join(p))
                    .filter(|p| p.is_file())
                    .ok_or_else(|| {
                        bad(
                            c,
                            format!("the source \"{source}\" is not a file in the package"),
                        )
                    })?;
                let model = read_model(&path).map_err(|m| bad(c, format!("{source}: {m}")))?;
                let mut conns = Vec::new();
                if let Some(cs) = child(c, "Connectors") {
                    for k in elements(cs) {
                        let kn = k
                            .attribute("name")
                            .ok_or_else(|| bad(k, "no name".into()))?;
                        check_connector(&model, k)
                            .map_err(|m| bad(k, format!("component '{name}': {m}")))?;
                        conns.push(kn.to_string());
                    }
                }
                let mut spec = FmuSpec {
                    name: name.to_string(),
                    path: path.to_string_lossy().into_owned(),
                    parameters: BTreeMap::new(),
                    start: BTreeMap::new(),
                };
                if let Some(bs) = child(c, "ParameterBindings") {
                    for b in elements(bs) {
                        self.bind(name, &model, &doc, b, &mut spec)?;
                    }
                }
                if fmus.iter().any(|f| f.name == name) {
                    return Err(bad(c, format!("a second component named '{name}'")));
                }
                fmus.push(spec);
                models.push(model);
                declared.push(conns);
            }
        }
        if fmus.is_empty() {
            return Err(bad(system, "no components".into()));
        }
        if let Some(sub) = elements(system).find(|n| n.tag_name().name() == "SignalDictionaries") {
            return Err(bad(sub, "signal dictionaries are not supported".into()));
        }
        let mut connections = Vec::new();
        if let Some(cs) = child(system, "Connections") {
            for k in elements(cs) {
                let get = |a: &str| k.attribute(a).ok_or_else(|| bad(k, format!("no {a}")));
                let mut ends = Vec::new();
                for (e, p) in [
                    ("startElement", "startConnector"),
                    ("endElement", "endConnector"),
                ] {
                    let comp = get(e)?;
                    let conn = get(p)?;
                    let i = fmus.iter().position(|f| f.name == comp).ok_or_else(|| {
                        let near = cosim::slave::nearest_names(
                            comp,
                            fmus.iter().map(|f| f.name.as_str()),
                            3,
                        );
                        bad(
                            k,
                            format!(
                                "{e} \"{comp}\" is not a component of the system (nearest: {})",
                                near.join(", ")
                            ),
                        )
                    })?;
                    if !declared[i].iter().any(|d| d == conn) {
                        let near = cosim::slave::nearest_names(
                            conn,
                            declared[i].iter().map(String::as_str),
                            3,
                        );
                        return Err(bad(
                            k,
                            format!(
                            "{p} \"{conn}\" is not a connector of component '{comp}' (nearest: {})",
                            near.join(", ")
                        ),
                        ));
                    }
                    ends.push(format!("{comp}.{conn}"));
                }
                if let Some(t) = elements(k).next() {
                    return Err(bad(
                        t,
                        format!(
                            "ssc:{} on a connection is not supported",
                            t.tag_name().name()
                        ),
                    ));
                }
                connections.push(Connection {
                    from: ends[0].clone(),
                    to: ends[1].clone(),
                    delay: None,
                });
            }
        }

        let ex = child(root, "DefaultExperiment").ok_or_else(|| {
            bad(
                root,
                "no ssd:DefaultExperiment (the start and stop time)".into(),
            )
        })?;
        let num = |n: Node, a: &str| -> Result<Option<f64>, SspError> {
            n.attribute(a)
                .map(|s| {
                    s.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| bad(n, format!("{a} \"{s}\" is not a number")))
                })
                .transpose()
        };
        let start_time = num(ex, "startTime")?.unwrap_or(0.0);
        let stop_time = num(ex, "stopTime")?.ok_or_else(|| bad(ex, "no stopTime".into()))?;
        let mut run = None;
        let mut osp_step = None;
        for a in ex
            .descendants()
            .filter(|n| n.tag_name().name() == "Annotation")
        {
            match a.attribute("type") {
                Some(ANNOTATION_TYPE) => {
                    let t = elements(a).next().and_then(|n| n.text()).unwrap_or("");
                    let v: serde_json::Value = serde_json::from_str(t)
                        .map_err(|e| bad(a, format!("the annotation is not JSON: {e}")))?;
                    run = Some((a, v));
                }
                Some("com.opensimulationplatform") => {
                    if let Some(f) = a
                        .descendants()
                        .find(|n| n.tag_name().name() == "FixedStepAlgorithm")
                    {
                        osp_step = num(f, "baseStepSize")?;
                    }
                }
                _ => {}
            }
        }
        let mut coupling = Coupling {
            scheme: Scheme::Jacobi,
            order: None,
        };
        let (mut record, mut metrics, mut step, mut description) =
            (None, None, osp_step, String::new());
        if let Some((a, v)) = &run {
            let r: RunAnnotation = serde_json::from_value(v.clone())
                .map_err(|e| bad(*a, format!("the annotation's JSON: {e}")))?;
            coupling.scheme = match r.scheme.as_str() {
                "jacobi" => Scheme::Jacobi,
                "gauss-seidel" => Scheme::GaussSeidel,
                o => {
                    return Err(bad(
                        *a,
                        format!("scheme \"{o}\" is not jacobi or gauss-seidel"),
                    ))
                }
            };
            coupling.order = r.order;
            record = r.record;
            metrics = r.metrics.filter(|m| !m.is_null());
            step = r.step.or(step);
        }
        let step = step.ok_or_else(|| {
            bad(ex, "no communication step: neither this project's annotation nor an osp:FixedStepAlgorithm gives one".into())
        })?;
        if let Some(d) = system.attribute("description") {
            description = d.to_string();
        }
        let sc = LoadedScenario {
            file: self.file.clone(),
            scenario: Scenario {
                description,
                fmus,
                start_time,
                stop_time,
                step,
                coupling,
                connections,
                signals: Vec::new(),
                record,
                metrics,
            },
        };
        sc.structure().check().map_err(|e| {
            let element = match &run {
                Some((a, _)) => here(*a),
                None => here(ex),
            };
            SspError::new(file, element, e.message)
        })?;
        Ok(sc)
    }

    /// Apply one `ssd:ParameterBinding` of component `name` to `spec`.
    fn bind(
        &self,
        name: &str,
        model: &ModelXml,
        ssd: &Document,
        b: Node,
        spec: &mut FmuSpec,
    ) -> Result<(), SspError> {
        let file = self.file.as_path();
        if let Some(m) = child(b, "ParameterMapping") {
            return Err(SspError::new(
                file,
                at(SSD_NAME, ssd, m),
                "parameter mappings are not supported",
            ));
        }
        let prefix = b.attribute("prefix").unwrap_or("");
        let apply = |doc_name: &str,
                     doc: &Document,
                     set: Node,
                     spec: &mut FmuSpec|
         -> Result<(), SspError> {
            let params = child(set, "Parameters")
                .ok_or_else(|| SspError::new(file, at(doc_name, doc, set), "no ssv:Parameters"))?;
            for p in elements(params) {
                let here = at(doc_name, doc, p);
                let pname = p
                    .attribute("name")
                    .ok_or_else(|| SspError::new(file, &here, "no name"))?;
                let var_name = pname.strip_prefix(prefix).unwrap_or(pname);
                let var = model.variable(var_name).ok_or_else(|| {
                    let near = cosim::slave::nearest_names(
                        var_name,
                        model.variables.iter().map(|v| v.name.as_str()),
                        3,
                    );
                    SspError::new(
                        file,
                        &here,
                        format!(
                            "component '{name}' ({}) has no variable '{var_name}' (nearest: {})",
                            model.model_name,
                            near.join(", ")
                        ),
                    )
                })?;
                let tv = elements(p)
                    .next()
                    .ok_or_else(|| SspError::new(file, &here, "no value element"))?;
                let value = typed_value(var.type_name.as_str(), tv).map_err(|m| {
                    SspError::new(
                        file,
                        at(doc_name, doc, tv),
                        format!(
                            "parameter '{var_name}' of component '{name}' ({}, {} {}): {m}",
                            model.model_name, var.causality, var.type_name
                        ),
                    )
                })?;
                if var.causality == "parameter" {
                    spec.parameters.insert(var_name.to_string(), value);
                } else {
                    spec.start.insert(var_name.to_string(), value);
                }
            }
            Ok(())
        };
        if let Some(src) = b.attribute("source") {
            let path = entry_path(src)
                .map(|p| self.dir.join(p))
                .filter(|p| p.is_file())
                .ok_or_else(|| {
                    SspError::new(
                        file,
                        at(SSD_NAME, ssd, b),
                        format!("the source \"{src}\" is not a file in the package"),
                    )
                })?;
            let text = std::fs::read_to_string(&path)
                .map_err(|e| SspError::new(file, src, format!("cannot read: {e}")))?;
            let doc = Document::parse(&text)
                .map_err(|e| SspError::new(file, src, format!("not XML: {e}")))?;
            let set = doc.root_element();
            if set.tag_name().name() != "ParameterSet" {
                return Err(SspError::new(
                    file,
                    at(src, &doc, set),
                    "the root element must be ssv:ParameterSet",
                ));
            }
            apply(src, &doc, set, spec)
        } else if let Some(set) = child(b, "ParameterValues").and_then(|v| child(v, "ParameterSet"))
        {
            apply(SSD_NAME, ssd, set, spec)
        } else {
            Err(SspError::new(
                file,
                at(SSD_NAME, ssd, b),
                "neither a source nor ssd:ParameterValues",
            ))
        }
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RunAnnotation {
    scheme: String,
    order: Option<Vec<String>>,
    step: Option<f64>,
    record: Option<Vec<String>>,
    metrics: Option<serde_json::Value>,
    /// The scenario file it was exported from (for people; not read).
    #[allow(dead_code)]
    scenario: Option<String>,
}

/// The connector `k` must be a variable of `model` of the same kind and type.
fn check_connector(model: &ModelXml, k: Node) -> Result<(), String> {
    let name = k.attribute("name").unwrap_or_default();
    let var = model.variable(name).ok_or_else(|| {
        let near =
            cosim::slave::nearest_names(name, model.variables.iter().map(|v| v.name.as_str()), 3);
        format!(
            "{} has no variable '{name}' (nearest: {})",
            model.model_name,
            near.join(", ")
        )
    })?;
    if let Some(kind) = k.attribute("kind") {
        let ok = match kind {
            "input" | "output" | "parameter" | "calculatedParameter" => kind == var.causality,
            "inout" => var.causality == "input" || var.causality == "output",
            _ => false,
        };
        if !ok {
            return Err(format!(
                "kind \"{kind}\", but '{name}' of {} has causality {}",
                model.model_name, var.causality
            ));
        }
    }
    if let Some(t) = elements(k).find(|t| t.tag_name().name() != "Annotations") {
        let tn = t.tag_name().name();
        if tn != var.type_name {
            return Err(format!(
                "type ssc:{tn}, but '{name}' of {} is {}",
                model.model_name, var.type_name
            ));
        }
    }
    Ok(())
}

/// `<ssv:Real value="..."/>` etc. as the JSON value of a variable of type `type_name`.
fn typed_value(type_name: &str, tv: Node) -> Result<serde_json::Value, String> {
    let tag = tv.tag_name().name();
    if tag != type_name {
        return Err(format!(
            "the value is ssv:{tag}; the variable needs ssv:{type_name}"
        ));
    }
    let s = tv.attribute("value").ok_or("no value attribute")?;
    match tag {
        "Real" => s
            .trim()
            .parse::<f64>()
            .ok()
            .and_then(serde_json::Number::from_f64)
            .map(serde_json::Value::Number)
            .ok_or_else(|| format!("\"{s}\" is not a finite number")),
        "Integer" => s
            .trim()
            .parse::<i32>()
            .map(serde_json::Value::from)
            .map_err(|_| format!("\"{s}\" is not a 32-bit integer")),
        "Boolean" => match s.trim() {
            "true" | "1" => Ok(true.into()),
            "false" | "0" => Ok(false.into()),
            o => Err(format!("\"{o}\" is not true or false")),
        },
        "String" => Ok(s.into()),
        t => Err(format!("ssv:{t} values are not supported")),
    }
}
