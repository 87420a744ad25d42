//! The network's JSON file (the controller's resources file and the training tool's
//! output): reading with errors that name the file and the field, and writing.

use super::{InputScaling, NetworkData, RbfError, RbfNetwork};
use std::path::Path;

impl RbfNetwork {
    /// Reads and validates a network JSON file. Errors name the file and the field.
    pub fn load(path: &Path) -> Result<Self, RbfError> {
        let text = Self::read_file(path)?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// The text of a network file, unparsed, with [`RbfNetwork::load`]'s error when it
    /// cannot be read (for callers that keep parsed networks by their text):
    /// `from_json_str(&read_file(p)?, &p.display().to_string())` is `load(p)`.
    pub fn read_file(path: &Path) -> Result<String, RbfError> {
        std::fs::read_to_string(path).map_err(|e| RbfError {
            source: path.display().to_string(),
            field: None,
            problem: format!("cannot read the network file: {e}"),
        })
    }

    /// Parses and validates network JSON; `source` names it in errors (a file path).
    pub fn from_json_str(text: &str, source: &str) -> Result<Self, RbfError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            let problem = if e.is_eof() {
                match last_field_before_end(text) {
                    Some(field) => format!("truncated: the file ends inside field `{field}` ({e})"),
                    None => format!("truncated ({e})"),
                }
            } else {
                format!("not valid JSON ({e})")
            };
            RbfError {
                source: source.to_string(),
                field: None,
                problem,
            }
        })?;
        let data = extract_data(&value).map_err(|(field, problem)| RbfError {
            source: source.to_string(),
            field: Some(field),
            problem,
        })?;
        Self::from_data(data, source)
    }

    /// Pretty JSON of the network (the resources file format).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(&self.to_data()).expect("network data serialises")
    }

    /// Writes the network as JSON.
    pub fn save(&self, path: &Path) -> Result<(), RbfError> {
        std::fs::write(path, self.to_json_string() + "\n").map_err(|e| RbfError {
            source: path.display().to_string(),
            field: None,
            problem: format!("cannot write the network file: {e}"),
        })
    }
}

/// The last top-level field name that starts before the end of a truncated file.
fn last_field_before_end(text: &str) -> Option<&'static str> {
    [
        "format",
        "version",
        "description",
        "input_scaling",
        "centres",
        "widths",
        "weights",
    ]
    .into_iter()
    .filter_map(|f| text.rfind(&format!("\"{f}\"")).map(|pos| (pos, f)))
    .max_by_key(|&(pos, _)| pos)
    .map(|(_, f)| f)
}

type FieldError = (String, String);

/// A value as JSON for an error message: its first 40 bytes at most, cut at a character
/// boundary.
fn describe(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        let end = (0..=40).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
        format!("{}...", &s[..end])
    } else {
        s
    }
}

fn get<'a>(
    obj: &'a serde_json::Map<String, serde_json::Value>,
    field: &str,
    prefix: &str,
) -> Result<&'a serde_json::Value, FieldError> {
    obj.get(field)
        .ok_or_else(|| (format!("{prefix}{field}"), "missing".to_string()))
}

fn number(v: &serde_json::Value, field: &str) -> Result<f64, FieldError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err((
            field.to_string(),
            format!("expected a finite number, found {}", describe(v)),
        )),
    }
}

fn number_list(v: &serde_json::Value, field: &str) -> Result<Vec<f64>, FieldError> {
    let arr = v.as_array().ok_or_else(|| {
        (
            field.to_string(),
            format!("expected a list of numbers, found {}", describe(v)),
        )
    })?;
    arr.iter()
        .enumerate()
        .map(|(j, x)| number(x, &format!("{field}[{j}]")))
        .collect()
}

fn extract_data(value: &serde_json::Value) -> Result<NetworkData, FieldError> {
    let obj = value.as_object().ok_or_else(|| {
        (
            "(top level)".to_string(),
            format!("expected a JSON object, found {}", describe(value)),
        )
    })?;
    let format = get(obj, "format", "")?
        .as_str()
        .ok_or_else(|| ("format".to_string(), "expected a string".to_string()))?
        .to_string();
    let version = get(obj, "version", "")?.as_u64().ok_or_else(|| {
        (
            "version".to_string(),
            "expected a non-negative integer".to_string(),
        )
    })?;
    let description = match obj.get("description") {
        None => String::new(),
        Some(v) => v
            .as_str()
            .ok_or_else(|| ("description".to_string(), "expected a string".to_string()))?
            .to_string(),
    };
    let sc = get(obj, "input_scaling", "")?.as_object().ok_or_else(|| {
        (
            "input_scaling".to_string(),
            "expected an object with x_centre, x_half_range, v_s, v_max, i_max".to_string(),
        )
    })?;
    let sf = |name: &str| -> Result<f64, FieldError> {
        number(
            get(sc, name, "input_scaling.")?,
            &format!("input_scaling.{name}"),
        )
    };
    let input_scaling = InputScaling {
        x_centre: sf("x_centre")?,
        x_half_range: sf("x_half_range")?,
        v_s: sf("v_s")?,
        v_max: sf("v_max")?,
        i_max: sf("i_max")?,
    };
    let centres_v = get(obj, "centres", "")?;
    let centres_a = centres_v.as_array().ok_or_else(|| {
        (
            "centres".to_string(),
            format!(
                "expected a list of [chi1, chi2, chi3] triples, found {}",
                describe(centres_v)
            ),
        )
    })?;
    let mut centres = Vec::with_capacity(centres_a.len());
    for (j, c) in centres_a.iter().enumerate() {
        let field = format!("centres[{j}]");
        let xs = number_list(c, &field)?;
        if xs.len() != 3 {
            return Err((field, format!("expected 3 numbers, found {}", xs.len())));
        }
        centres.push([xs[0], xs[1], xs[2]]);
    }
    let widths = number_list(get(obj, "widths", "")?, "widths")?;
    let weights = number_list(get(obj, "weights", "")?, "weights")?;
    Ok(NetworkData {
        format,
        version,
        description,
        input_scaling,
        centres,
        widths,
        weights,
    })
}

#[cfg(test)]
mod tests {
    use super::describe;
    use crate::rbf::RbfNetwork;

    /// Found by the `network_json` fuzz target (fuzz/regressions/network_json/): a value
    /// whose 40th byte falls inside a character panicked while the message was written.
    #[test]
    fn a_long_value_in_a_message_is_cut_at_a_character_boundary() {
        let v = serde_json::Value::String(format!("{}\u{6666}", "a".repeat(37)));
        // "\"" + 37 a's is 38 bytes, then U+6666 takes bytes 38..41.
        assert_eq!(describe(&v), format!("\"{}...", "a".repeat(37)));
        let found = r#""&&&&&&&&&&&&&&&&&&&}\"ax_c\u66666~]\"}\"a\u66666~""#;
        let err = RbfNetwork::from_json_str(found, "found.json").unwrap_err();
        assert!(err.to_string().contains("found.json"), "{err}");
    }
}
