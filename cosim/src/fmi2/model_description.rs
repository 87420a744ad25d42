//! The parts of a `modelDescription.xml` that the `fmi` crate's schema does not keep,
//! read with `roxmltree`: every scalar variable with its causality, type and unit, the unit
//! definitions, the default experiment and the CS model identifier.
//!
//! Why not `fmi-schema` (what the `fmi` crate parses with): it drops the `unit` attribute
//! of variables and the `start` of String variables, and unit comparison is what
//! `crosscheck` needs this for. `Fmi2Slave` still takes value references, causalities and
//! start values from the `fmi` crate.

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

fn parse_f64(node: roxmltree::Node, key: &str) -> Result<Option<f64>, String> {
    match node.attribute(key) {
        None => Ok(None),
        Some(s) => s
            .trim()
            .parse()
            .map(Some)
            .map_err(|_| format!("<{} {key}=\"{s}\">: not a number", node.tag_name().name())),
    }
}

fn children<'a, 'i>(
    node: roxmltree::Node<'a, 'i>,
    name: &'static str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn base_unit(b: roxmltree::Node) -> Result<BaseUnit, String> {
    let mut exponents = [0i32; 8];
    for (i, name) in BASE_NAMES.iter().enumerate() {
        if let Some(s) = b.attribute(*name) {
            exponents[i] = s
                .trim()
                .parse()
                .map_err(|_| format!("<BaseUnit {name}=\"{s}\">: not an integer"))?;
        }
    }
    Ok(BaseUnit {
        exponents,
        factor: parse_f64(b, "factor")?.unwrap_or(1.0),
        offset: parse_f64(b, "offset")?.unwrap_or(0.0),
    })
}

/// Parse the text of a `modelDescription.xml`; errors name the element (or the XML
/// position of a syntax error).
pub fn parse(xml: &str) -> Result<ModelXml, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("not well-formed XML: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(format!(
            "root element is <{}>, not <fmiModelDescription>",
            root.tag_name().name()
        ));
    }
    let mut md = ModelXml {
        model_name: root.attribute("modelName").unwrap_or_default().to_string(),
        guid: root.attribute("guid").unwrap_or_default().to_string(),
        ..ModelXml::default()
    };
    if let Some(cs) = children(root, "CoSimulation").next() {
        md.cs_model_identifier = cs.attribute("modelIdentifier").map(str::to_string);
    }
    if let Some(de) = children(root, "DefaultExperiment").next() {
        md.default_start = parse_f64(de, "startTime")?;
        md.default_stop = parse_f64(de, "stopTime")?;
        md.default_step = parse_f64(de, "stepSize")?;
    }
    for defs in children(root, "UnitDefinitions") {
        for u in children(defs, "Unit") {
            let base = children(u, "BaseUnit").next().map(base_unit).transpose()?;
            md.units
                .insert(u.attribute("name").unwrap_or_default().to_string(), base);
        }
    }
    let mut simple_type_units: HashMap<&str, &str> = HashMap::new();
    for defs in children(root, "TypeDefinitions") {
        for t in children(defs, "SimpleType") {
            let unit = children(t, "Real").next().and_then(|r| r.attribute("unit"));
            if let (Some(name), Some(unit)) = (t.attribute("name"), unit) {
                simple_type_units.insert(name, unit);
            }
        }
    }
    for vars in children(root, "ModelVariables") {
        for sv in children(vars, "ScalarVariable") {
            let ty = sv.children().find(|c| {
                c.is_element()
                    && matches!(
                        c.tag_name().name(),
                        "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                    )
            });
            let unit = ty.and_then(|t| {
                t.attribute("unit").or_else(|| {
                    t.attribute("declaredType")
                        .and_then(|d| simple_type_units.get(d).copied())
                })
            });
            md.variables.push(XmlVariable {
                name: sv.attribute("name").unwrap_or_default().to_string(),
                causality: sv.attribute("causality").unwrap_or("local").to_string(),
                variability: sv
                    .attribute("variability")
                    .unwrap_or("continuous")
                    .to_string(),
                type_name: ty
                    .map(|t| t.tag_name().name().to_string())
                    .unwrap_or_default(),
                unit: unit.map(str::to_string),
            });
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
        // Entities are decoded (the old hand scanner's own decoder is gone with it).
        let md = parse(&XML.replace("name=\"mode\"", "name=\"m&lt;o&#65;&#x42;&amp;\"")).unwrap();
        assert_eq!(md.variables[2].name, "m<oAB&");
        assert!(parse("<notFmi/>").is_err());
        assert!(parse("<fmiModelDescription><ModelVariables></fmiModelDescription>").is_err());
    }
}
