//! What `harness crosscheck` reads from a `modelDescription.xml` beyond what the `fmi`
//! crate's schema gives (it drops the `unit` attribute): every scalar variable with its
//! causality, type and unit, the unit definitions, the default experiment and the CS
//! model identifier. A small tag scanner, enough for the well-formed files FMUs ship.

use std::collections::HashMap;

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct XmlVariable {
    pub name: String,
    pub causality: String,
    pub variability: String,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub type_name: String,
    /// The `unit` attribute, or the unit of its `declaredType`.
    pub unit: Option<String>,
}

/// `<BaseUnit>` of a unit definition: SI exponents (kg, m, s, A, K, mol, cd, rad), factor
/// and offset.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseUnit {
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelXml {
    pub model_name: String,
    pub guid: String,
    /// `<CoSimulation modelIdentifier>`.
    pub cs_model_identifier: Option<String>,
    pub default_start: Option<f64>,
    pub default_stop: Option<f64>,
    pub default_step: Option<f64>,
    pub variables: Vec<XmlVariable>,
    /// Unit name -> its `<BaseUnit>` (None when the unit has no BaseUnit element).
    pub units: HashMap<String, Option<BaseUnit>>,
}

impl ModelXml {
    pub fn variable(&self, name: &str) -> Option<&XmlVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn outputs(&self) -> impl Iterator<Item = &XmlVariable> {
        self.variables.iter().filter(|v| v.causality == "output")
    }

    pub fn inputs(&self) -> impl Iterator<Item = &XmlVariable> {
        self.variables.iter().filter(|v| v.causality == "input")
    }
}

const BASE_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// A start or empty-element tag with its attributes (entities decoded).
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    closing: bool,
    self_closing: bool,
}

impl Tag {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

fn decode_entities(s: &str) -> String {
    if !s.contains('&') {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        let Some(end) = rest.find(';') else {
            out.push_str(rest);
            return out;
        };
        let ent = &rest[1..end];
        let decoded = match ent {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ if ent.starts_with("#x") => u32::from_str_radix(&ent[2..], 16)
                .ok()
                .and_then(char::from_u32),
            _ if ent.starts_with('#') => ent[1..].parse().ok().and_then(char::from_u32),
            _ => None,
        };
        match decoded {
            Some(c) => out.push(c),
            None => out.push_str(&rest[..=end]),
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

fn parse_tag(body: &str) -> Result<Tag, String> {
    let (closing, body) = match body.strip_prefix('/') {
        Some(b) => (true, b),
        None => (false, body),
    };
    let (self_closing, body) = match body.strip_suffix('/') {
        Some(b) => (true, b),
        None => (false, body),
    };
    let body = body.trim();
    let name_end = body.find(|c: char| c.is_whitespace()).unwrap_or(body.len());
    let name = body[..name_end].to_string();
    let mut attrs = Vec::new();
    let mut rest = body[name_end..].trim_start();
    while !rest.is_empty() {
        let eq = rest
            .find('=')
            .ok_or_else(|| format!("attribute without value in <{name} ...>"))?;
        let key = rest[..eq].trim().to_string();
        let after = rest[eq + 1..].trim_start();
        let quote = after
            .chars()
            .next()
            .filter(|c| *c == '"' || *c == '\'')
            .ok_or_else(|| format!("unquoted attribute {key} in <{name} ...>"))?;
        let close = after[1..]
            .find(quote)
            .ok_or_else(|| format!("unterminated attribute {key} in <{name} ...>"))?;
        attrs.push((key, decode_entities(&after[1..1 + close])));
        rest = after[close + 2..].trim_start();
    }
    Ok(Tag {
        name,
        attrs,
        closing,
        self_closing,
    })
}

/// Iterates over the element tags of `xml`, skipping the declaration, comments, CDATA and
/// the doctype.
fn tags(xml: &str) -> Result<Vec<Tag>, String> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        let skip_to = |end: &str, rest: &str| -> Result<usize, String> {
            rest.find(end)
                .map(|j| j + end.len())
                .ok_or_else(|| format!("unterminated markup (expected {end:?})"))
        };
        let n = if rest.starts_with("<?") {
            skip_to("?>", rest)?
        } else if rest.starts_with("<!--") {
            skip_to("-->", rest)?
        } else if rest.starts_with("<![CDATA[") {
            skip_to("]]>", rest)?
        } else if rest.starts_with("<!") {
            skip_to(">", rest)?
        } else {
            // A '>' inside a quoted attribute value does not end the tag.
            let bytes = rest.as_bytes();
            let mut quote = None;
            let mut end = None;
            for (j, &b) in bytes.iter().enumerate().skip(1) {
                match quote {
                    Some(q) if b == q => quote = None,
                    Some(_) => {}
                    None if b == b'"' || b == b'\'' => quote = Some(b),
                    None if b == b'>' => {
                        end = Some(j);
                        break;
                    }
                    None => {}
                }
            }
            let end = end.ok_or("unterminated tag")?;
            out.push(parse_tag(&rest[1..end])?);
            end + 1
        };
        rest = &rest[n..];
    }
    Ok(out)
}

fn parse_f64(tag: &Tag, key: &str) -> Result<Option<f64>, String> {
    match tag.attr(key) {
        None => Ok(None),
        Some(s) => s
            .trim()
            .parse()
            .map(Some)
            .map_err(|_| format!("<{} {key}=\"{s}\">: not a number", tag.name)),
    }
}

/// Parses the parts of a modelDescription.xml that the cross-check needs.
pub fn parse(xml: &str) -> Result<ModelXml, String> {
    let mut md = ModelXml::default();
    let mut simple_type_units: HashMap<String, Option<String>> = HashMap::new();
    let mut declared: Vec<Option<String>> = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    let mut current_unit: Option<String> = None;
    let mut current_simple_type: Option<String> = None;
    let mut seen_root = false;
    for tag in tags(xml)? {
        if tag.closing {
            match stack.pop() {
                Some(open) if open == tag.name => {}
                Some(open) => {
                    return Err(format!("</{}> closes <{open}>", tag.name));
                }
                None => return Err(format!("</{}> without an open element", tag.name)),
            }
            continue;
        }
        let parent = stack.last().map(String::as_str);
        match (parent, tag.name.as_str()) {
            (None, "fmiModelDescription") => {
                seen_root = true;
                md.model_name = tag.attr("modelName").unwrap_or_default().to_string();
                md.guid = tag.attr("guid").unwrap_or_default().to_string();
            }
            (None, other) => {
                return Err(format!(
                    "root element is <{other}>, not <fmiModelDescription>"
                ))
            }
            (Some("fmiModelDescription"), "CoSimulation") => {
                md.cs_model_identifier = tag.attr("modelIdentifier").map(str::to_string);
            }
            (Some("fmiModelDescription"), "DefaultExperiment") => {
                md.default_start = parse_f64(&tag, "startTime")?;
                md.default_stop = parse_f64(&tag, "stopTime")?;
                md.default_step = parse_f64(&tag, "stepSize")?;
            }
            (Some("UnitDefinitions"), "Unit") => {
                let name = tag.attr("name").unwrap_or_default().to_string();
                md.units.insert(name.clone(), None);
                current_unit = Some(name);
            }
            (Some("Unit"), "BaseUnit") => {
                let mut exponents = [0i32; 8];
                for (i, b) in BASE_NAMES.iter().enumerate() {
                    if let Some(s) = tag.attr(b) {
                        exponents[i] = s
                            .trim()
                            .parse()
                            .map_err(|_| format!("<BaseUnit {b}=\"{s}\">: not an integer"))?;
                    }
                }
                let base = BaseUnit {
                    exponents,
                    factor: parse_f64(&tag, "factor")?.unwrap_or(1.0),
                    offset: parse_f64(&tag, "offset")?.unwrap_or(0.0),
                };
                if let Some(u) = &current_unit {
                    md.units.insert(u.clone(), Some(base));
                }
            }
            (Some("TypeDefinitions"), "SimpleType") => {
                current_simple_type = tag.attr("name").map(str::to_string);
            }
            (Some("SimpleType"), "Real") => {
                if let Some(t) = &current_simple_type {
                    simple_type_units.insert(t.clone(), tag.attr("unit").map(str::to_string));
                }
            }
            (Some("ModelVariables"), "ScalarVariable") => {
                md.variables.push(XmlVariable {
                    name: tag.attr("name").unwrap_or_default().to_string(),
                    causality: tag.attr("causality").unwrap_or("local").to_string(),
                    variability: tag.attr("variability").unwrap_or("continuous").to_string(),
                    type_name: String::new(),
                    unit: None,
                });
                declared.push(None);
            }
            (
                Some("ScalarVariable"),
                t @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration"),
            ) => {
                if let Some(v) = md.variables.last_mut() {
                    v.type_name = t.to_string();
                    v.unit = tag.attr("unit").map(str::to_string);
                    if let Some(d) = declared.last_mut() {
                        *d = tag.attr("declaredType").map(str::to_string);
                    }
                }
            }
            _ => {}
        }
        if !tag.self_closing {
            stack.push(tag.name);
        }
    }
    if !seen_root {
        return Err("no <fmiModelDescription> element".into());
    }
    for (v, d) in md.variables.iter_mut().zip(declared) {
        if v.unit.is_none() {
            if let Some(unit) = d.and_then(|d| simple_type_units.get(&d).cloned().flatten()) {
                v.unit = Some(unit);
            }
        }
    }
    Ok(md)
}

/// How two declared units relate.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitMatch {
    /// Same unit name (or both without a unit).
    Same,
    /// Different names with identical `<BaseUnit>` definitions (exponents, factor, offset).
    Equivalent,
    /// Anything else: the values cannot be compared without guessing a conversion.
    Different,
}

/// Compares unit `a` of model `ma` with unit `b` of model `mb`.
pub fn compare_units(ma: &ModelXml, a: Option<&str>, mb: &ModelXml, b: Option<&str>) -> UnitMatch {
    match (a, b) {
        (None, None) => UnitMatch::Same,
        (Some(x), Some(y)) if x == y => UnitMatch::Same,
        (Some(x), Some(y)) => match (ma.units.get(x), mb.units.get(y)) {
            (Some(Some(bx)), Some(Some(by))) if bx == by => UnitMatch::Equivalent,
            _ => UnitMatch::Different,
        },
        _ => UnitMatch::Different,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- a comment with <tags> -->
<fmiModelDescription fmiVersion="2.0" modelName="demo" guid="{1}">
  <CoSimulation modelIdentifier="demo_id" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="bar"><BaseUnit kg="1" m="-1" s="-2" factor="1e5"/></Unit>
    <Unit name="hPa"><BaseUnit kg="1" m="-1" s="-2" factor="100"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="newton"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Force"><Real unit="N"/></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="p" valueReference="1" causality="output" description="a &lt;b&gt; &amp; c">
      <Real unit="bar"/>
    </ScalarVariable>
    <ScalarVariable name="F" valueReference="2" causality="output"><Real declaredType="Force"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed">
      <String start="a&gt;b"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="input"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_variables_units_and_experiment() {
        let md = parse(XML).unwrap();
        assert_eq!(md.model_name, "demo");
        assert_eq!(md.cs_model_identifier.as_deref(), Some("demo_id"));
        assert_eq!(
            (md.default_start, md.default_stop, md.default_step),
            (Some(0.0), Some(20.0), Some(0.001))
        );
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["p", "F", "mode", "u"]);
        assert_eq!(md.variable("p").unwrap().unit.as_deref(), Some("bar"));
        // The unit of a declared type is the variable's unit.
        assert_eq!(md.variable("F").unwrap().unit.as_deref(), Some("N"));
        assert_eq!(md.variable("mode").unwrap().type_name, "String");
        assert_eq!(md.variable("u").unwrap().causality, "input");
        assert_eq!(md.outputs().count(), 2);
        assert_eq!(
            md.units["bar"].as_ref().unwrap().exponents,
            [1, -1, -2, 0, 0, 0, 0, 0]
        );
        assert_eq!(md.units["bar"].as_ref().unwrap().factor, 1e5);
    }

    #[test]
    fn units_compare_by_name_then_by_definition() {
        let md = parse(XML).unwrap();
        assert_eq!(
            compare_units(&md, Some("N"), &md, Some("N")),
            UnitMatch::Same
        );
        assert_eq!(
            compare_units(&md, Some("N"), &md, Some("newton")),
            UnitMatch::Equivalent
        );
        // Same dimension, different factor: never converted.
        assert_eq!(
            compare_units(&md, Some("bar"), &md, Some("hPa")),
            UnitMatch::Different
        );
        assert_eq!(
            compare_units(&md, Some("N"), &md, None),
            UnitMatch::Different
        );
        assert_eq!(compare_units(&md, None, &md, None), UnitMatch::Same);
    }

    #[test]
    fn entities_and_malformed_input() {
        assert_eq!(decode_entities("a&lt;b&#65;&#x42;&amp;"), "a<bAB&");
        assert!(parse("<notFmi/>").is_err());
        assert!(parse("<fmiModelDescription><ModelVariables></fmiModelDescription>").is_err());
    }
}
