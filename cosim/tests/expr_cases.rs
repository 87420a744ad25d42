//! The shared expression cases (`expr_cases.json`, also read by the Python evaluator's
//! test): every value and every refusal, from the Rust evaluator.

use cosim::expr::TimeExpr;
use serde_json::Value;

fn expected(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().expect("number"),
        Value::String(s) => match s.as_str() {
            "inf" => f64::INFINITY,
            "-inf" => f64::NEG_INFINITY,
            "nan" => f64::NAN,
            other => panic!("unknown special value {other}"),
        },
        other => panic!("not a value: {other}"),
    }
}

#[test]
fn every_shared_case_holds_in_rust() {
    let text = include_str!("expr_cases.json");
    let file: Value = serde_json::from_str(text).expect("expr_cases.json is JSON");
    let cases = file["cases"].as_array().expect("cases");
    assert!(cases.len() > 40);
    let mut failures = Vec::new();
    for c in cases {
        let src = c["expr"].as_str().expect("expr");
        let parsed = TimeExpr::parse(src);
        if c["error"] == true {
            match parsed {
                Ok(_) => failures.push(format!("{src:?} was accepted")),
                Err(m) => {
                    if let Some(word) = c["message"].as_str() {
                        if !m.contains(word) {
                            failures.push(format!("{src:?}: message {m:?} lacks {word:?}"));
                        }
                    }
                }
            }
            continue;
        }
        let t = c["t"].as_f64().expect("t");
        let want = expected(&c["value"]);
        let tol = c["tol"].as_f64().unwrap_or(0.0);
        match parsed.and_then(|e| e.eval(t)) {
            Err(m) => failures.push(format!("{src:?} at t = {t}: {m}")),
            Ok(got) => {
                let ok = if want.is_nan() {
                    got.is_nan()
                } else if want.is_infinite() {
                    got == want
                } else {
                    (got - want).abs() <= tol
                };
                if !ok {
                    failures.push(format!("{src:?} at t = {t}: {got:e}, expected {want:e}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
