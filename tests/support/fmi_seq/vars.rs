//! The scalar variables of a model description, as the sequences pick them.

use super::St;
use crate::Vr;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Debug, Clone)]
pub struct Var {
    pub name: String,
    pub vr: Vr,
    pub ty: Ty,
    pub causality: String,
    pub variability: String,
    pub start: Option<String>,
}

impl Var {
    /// May `fmi2Set*` write this variable in state `s` (the table's footnotes)?
    pub fn settable(&self, s: St) -> bool {
        let param = self.causality == "parameter";
        let input = self.causality == "input";
        match s {
            St::Instantiated | St::Init => param || input,
            St::StepComplete => input || (param && self.variability == "tunable"),
            _ => false,
        }
    }
}

/// The scalar variables of a model description, in document order.
pub fn variables(xml: &str) -> Vec<Var> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find("<ScalarVariable") {
        rest = &rest[at..];
        let end = rest.find("</ScalarVariable>").unwrap_or(rest.len());
        let el = &rest[..end];
        let head_end = el.find('>').unwrap_or(el.len());
        let head = &el[..head_end];
        let body = &el[head_end..];
        let ty = [
            ("<Real", Ty::Real),
            ("<Integer", Ty::Integer),
            ("<Enumeration", Ty::Integer),
            ("<Boolean", Ty::Boolean),
            ("<String", Ty::String),
        ]
        .into_iter()
        .find(|(tag, _)| body.contains(tag))
        .map(|(_, t)| t)
        .expect("a ScalarVariable without a type element");
        out.push(Var {
            name: crate::attr(head, "name").expect("name"),
            vr: crate::attr(head, "valueReference")
                .expect("valueReference")
                .parse()
                .expect("numeric valueReference"),
            ty,
            causality: crate::attr(head, "causality").unwrap_or_else(|| "local".into()),
            variability: crate::attr(head, "variability").unwrap_or_else(|| "continuous".into()),
            start: crate::attr(body, "start"),
        });
        rest = &rest[end.min(rest.len())..];
        if end == rest.len() {
            break;
        }
    }
    out
}
