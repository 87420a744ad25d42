//! From axes to points: each axis (or Latin hypercube block) is a block of columns and
//! rows; `combine` takes products (first factor slowest, like nested loops) and zips
//! (equal lengths) of blocks. Random values come from [`crate::rng`]: sample `k` of an
//! axis is a function of the sweep seed, the axis' name and `k` only.

use crate::rng;
use crate::spec::{self, AxisSpec, Combine, Scale};
use serde_json::Value;

/// Columns (names) and rows (one value per column) of one axis or of a combination.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Indices into the plan's column list.
    pub columns: Vec<usize>,
    pub rows: Vec<Vec<Value>>,
}

/// What kind of values a column holds (figures use it: seeds are repetitions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    Design,
    Random,
    Seed,
}

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

fn count_ok(count: usize, field: &str) -> Result<(), (String, String)> {
    if count == 0 {
        Err((format!("{field}.count"), "must be at least 1".into()))
    } else {
        Ok(())
    }
}

fn scaled(lo: f64, hi: f64, u: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => lo + (hi - lo) * u,
        Scale::Log => (lo.ln() + (hi.ln() - lo.ln()) * u).exp(),
    }
}

fn check_bounds(lo: f64, hi: f64, scale: Scale, field: &str) -> Result<(), (String, String)> {
    if !lo.is_finite() || !hi.is_finite() {
        return Err((
            field.into(),
            format!("bounds must be finite, got {lo} and {hi}"),
        ));
    }
    if scale == Scale::Log && (lo <= 0.0 || hi <= 0.0) {
        return Err((
            field.into(),
            format!("a log scale needs positive bounds, got {lo} and {hi}"),
        ));
    }
    Ok(())
}

/// Rows of an axis (one value per column) and its columns' names and kinds.
pub type AxisValues = (Vec<Vec<Value>>, Vec<(String, ColumnKind)>);

/// The values of one axis (`field`: its path, for errors) and their kind. Errors are
/// `(field path, message)`.
pub fn axis_values(a: &AxisSpec, seed: u64, field: &str) -> Result<AxisValues, (String, String)> {
    spec::exactly_one!(a; values, range, uniform, normal, lognormal, seeds, latin_hypercube)
        .map_err(|m| (field.to_string(), format!("axis \"{}\" {m}", a.name)))?;
    let stream = rng::stream_id(&a.name);
    let one = |v: Vec<Value>, kind| {
        (
            v.into_iter().map(|x| vec![x]).collect(),
            vec![(a.name.clone(), kind)],
        )
    };
    if let Some(vs) = &a.values {
        if vs.is_empty() {
            return Err((format!("{field}.values"), "is empty".into()));
        }
        for (i, v) in vs.iter().enumerate() {
            if !(v.is_number() || v.is_string() || v.is_boolean()) {
                return Err((
                    format!("{field}.values[{i}]"),
                    format!("{v} is not a number, string or boolean"),
                ));
            }
            if vs[..i].contains(v) {
                return Err((
                    format!("{field}.values[{i}]"),
                    format!("{v} is listed twice"),
                ));
            }
        }
        return Ok(one(vs.clone(), ColumnKind::Design));
    }
    if let Some(r) = &a.range {
        let f = format!("{field}.range");
        count_ok(r.count, &f)?;
        check_bounds(r.from, r.to, r.scale, &f)?;
        if r.count > 1 && r.from == r.to {
            return Err((
                f,
                format!(
                    "from = to = {} with count {}: the values repeat",
                    r.from, r.count
                ),
            ));
        }
        let n = r.count;
        let v = (0..n)
            .map(|k| {
                if k == 0 {
                    r.from
                } else if k + 1 == n {
                    r.to
                } else {
                    scaled(r.from, r.to, k as f64 / (n - 1) as f64, r.scale)
                }
            })
            .map(num)
            .collect();
        return Ok(one(v, ColumnKind::Design));
    }
    if let Some(u) = &a.uniform {
        let f = format!("{field}.uniform");
        count_ok(u.count, &f)?;
        check_bounds(u.low, u.high, Scale::Linear, &f)?;
        if u.high <= u.low {
            return Err((
                f,
                format!("high ({}) must be above low ({})", u.high, u.low),
            ));
        }
        let v = (0..u.count as u64)
            .map(|k| {
                num(scaled(
                    u.low,
                    u.high,
                    rng::unit(rng::draw(seed, stream, k, 0)),
                    Scale::Linear,
                ))
            })
            .collect();
        return Ok(one(v, ColumnKind::Random));
    }
    if let Some(nm) = &a.normal {
        let f = format!("{field}.normal");
        count_ok(nm.count, &f)?;
        if !(nm.sd > 0.0 && nm.sd.is_finite() && nm.mean.is_finite()) {
            return Err((
                f,
                format!(
                    "needs a finite mean and a positive sd, got {} and {}",
                    nm.mean, nm.sd
                ),
            ));
        }
        let v = (0..nm.count as u64)
            .map(|k| num(nm.mean + nm.sd * rng::std_normal(seed, stream, k)))
            .collect();
        return Ok(one(v, ColumnKind::Random));
    }
    if let Some(ln) = &a.lognormal {
        let f = format!("{field}.lognormal");
        count_ok(ln.count, &f)?;
        if !(ln.median > 0.0 && ln.sigma > 0.0 && ln.median.is_finite() && ln.sigma.is_finite()) {
            return Err((
                f,
                format!(
                    "needs a positive median and sigma, got {} and {}",
                    ln.median, ln.sigma
                ),
            ));
        }
        let v = (0..ln.count as u64)
            .map(|k| num(ln.median * (ln.sigma * rng::std_normal(seed, stream, k)).exp()))
            .collect();
        return Ok(one(v, ColumnKind::Random));
    }
    if let Some(s) = &a.seeds {
        count_ok(s.count, &format!("{field}.seeds"))?;
        // 31 bits: fits an FMI Integer (int32) and is >= 0.
        let v = (0..s.count as u64)
            .map(|k| Value::from(rng::draw(seed, stream, k, 0) >> 33))
            .collect();
        return Ok(one(v, ColumnKind::Seed));
    }
    let l = a.latin_hypercube.as_ref().expect("one kind is set");
    let f = format!("{field}.latin_hypercube");
    count_ok(l.count, &f)?;
    if l.dims.is_empty() {
        return Err((format!("{f}.dims"), "is empty".into()));
    }
    if a.target.is_some() {
        return Err((
            format!("{field}.target"),
            "a Latin hypercube has its targets in `dims`".into(),
        ));
    }
    let n = l.count;
    let mut cols = Vec::new();
    let mut rows = vec![Vec::new(); n];
    for (j, d) in l.dims.iter().enumerate() {
        let df = format!("{f}.dims[{j}]");
        check_bounds(d.low, d.high, d.scale, &df)?;
        if d.high <= d.low {
            return Err((
                df,
                format!("high ({}) must be above low ({})", d.high, d.low),
            ));
        }
        let s = rng::stream_id(&format!("{}/{}", a.name, d.name));
        // One stratum per sample: a Fisher-Yates permutation of 0..n, then a uniform
        // position inside the stratum.
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let r = (rng::draw(seed, s, i as u64, 1) % (i as u64 + 1)) as usize;
            perm.swap(i, r);
        }
        for (k, row) in rows.iter_mut().enumerate() {
            let u = (perm[k] as f64 + rng::unit(rng::draw(seed, s, k as u64, 0))) / n as f64;
            row.push(num(scaled(d.low, d.high, u, d.scale)));
        }
        cols.push((d.name.clone(), ColumnKind::Random));
    }
    Ok((rows, cols))
}

/// Cartesian product, the first block slowest.
pub fn product(blocks: Vec<Block>) -> Block {
    let mut out = Block {
        columns: Vec::new(),
        rows: vec![Vec::new()],
    };
    for b in blocks {
        let mut rows = Vec::with_capacity(out.rows.len() * b.rows.len());
        for r in &out.rows {
            for s in &b.rows {
                let mut x = r.clone();
                x.extend(s.iter().cloned());
                rows.push(x);
            }
        }
        out.columns.extend(b.columns);
        out.rows = rows;
    }
    out
}

/// Row-wise join of blocks of equal length.
pub fn zip(blocks: Vec<Block>) -> Result<Block, String> {
    let n = blocks.first().map_or(0, |b| b.rows.len());
    if let Some(b) = blocks.iter().find(|b| b.rows.len() != n) {
        return Err(format!(
            "zip of blocks of different lengths ({n} and {})",
            b.rows.len()
        ));
    }
    let mut out = Block {
        columns: Vec::new(),
        rows: vec![Vec::new(); n],
    };
    for b in blocks {
        out.columns.extend(b.columns);
        for (r, s) in out.rows.iter_mut().zip(b.rows) {
            r.extend(s);
        }
    }
    Ok(out)
}

/// Evaluate a combination over named axis blocks. `used` marks each axis once.
pub fn combine(
    c: &Combine,
    field: &str,
    axes: &[(String, Block)],
    used: &mut [bool],
) -> Result<Block, (String, String)> {
    match c {
        Combine::Axis(name) => {
            let i = axes.iter().position(|(n, _)| n == name).ok_or_else(|| {
                let names: Vec<String> = axes.iter().map(|(n, _)| n.clone()).collect();
                (
                    field.to_string(),
                    format!(
                        "\"{name}\" is not an axis (nearest: {})",
                        crate::target::nearest_names(name, &names)
                    ),
                )
            })?;
            if used[i] {
                return Err((field.to_string(), format!("axis \"{name}\" is used twice")));
            }
            used[i] = true;
            Ok(axes[i].1.clone())
        }
        Combine::Node(n) => {
            let (list, is_zip, key) = match (&n.product, &n.zip) {
                (Some(p), None) => (p, false, "product"),
                (None, Some(z)) => (z, true, "zip"),
                _ => {
                    return Err((
                        field.to_string(),
                        "needs exactly one of `product` and `zip`".into(),
                    ))
                }
            };
            if list.is_empty() {
                return Err((format!("{field}.{key}"), "is empty".into()));
            }
            let mut blocks = Vec::new();
            for (i, c) in list.iter().enumerate() {
                blocks.push(combine(c, &format!("{field}.{key}[{i}]"), axes, used)?);
            }
            if is_zip {
                zip(blocks).map_err(|m| (format!("{field}.zip"), m))
            } else {
                Ok(product(blocks))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn axis(j: Value) -> AxisSpec {
        serde_json::from_value(j).unwrap()
    }

    fn block(col: usize, vals: &[i64]) -> Block {
        Block {
            columns: vec![col],
            rows: vals.iter().map(|v| vec![json!(v)]).collect(),
        }
    }

    #[test]
    fn linear_and_log_ranges_include_both_ends() {
        let (rows, _) = axis_values(
            &axis(json!({"name": "v", "range": {"from": 30, "to": 120, "count": 4}})),
            0,
            "a",
        )
        .unwrap();
        assert_eq!(
            rows,
            vec![
                vec![json!(30.0)],
                vec![json!(60.0)],
                vec![json!(90.0)],
                vec![json!(120.0)]
            ]
        );
        let (rows, _) = axis_values(
            &axis(
                json!({"name": "k", "range": {"from": 1, "to": 100, "count": 3, "scale": "log"}}),
            ),
            0,
            "a",
        )
        .unwrap();
        assert_eq!(rows[2][0], json!(100.0));
        assert!((rows[1][0].as_f64().unwrap() - 10.0).abs() < 1e-12);
    }

    #[test]
    fn product_puts_the_first_axis_slowest_and_zip_needs_equal_lengths() {
        let p = product(vec![block(0, &[1, 2]), block(1, &[10, 20, 30])]);
        assert_eq!(p.rows.len(), 6);
        assert_eq!(p.rows[1], vec![json!(1), json!(20)]);
        assert_eq!(p.rows[3], vec![json!(2), json!(10)]);
        let z = zip(vec![block(0, &[1, 2]), block(1, &[10, 20])]).unwrap();
        assert_eq!(z.rows[1], vec![json!(2), json!(20)]);
        assert!(zip(vec![block(0, &[1, 2]), block(1, &[10])])
            .unwrap_err()
            .contains("2 and 1"));
    }

    #[test]
    fn random_axes_depend_on_seed_and_name_only() {
        let a = axis(json!({"name": "m", "uniform": {"low": 280, "high": 380, "count": 50}}));
        let (r1, _) = axis_values(&a, 7, "a").unwrap();
        let (r2, _) = axis_values(&a, 7, "b").unwrap();
        let (r3, _) = axis_values(&a, 8, "a").unwrap();
        assert_eq!(r1, r2);
        assert_ne!(r1, r3);
        assert!(r1
            .iter()
            .all(|r| (280.0..380.0).contains(&r[0].as_f64().unwrap())));
        // The first 10 samples of a 10-sample axis are the first 10 of a 50-sample one.
        let short = axis(json!({"name": "m", "uniform": {"low": 280, "high": 380, "count": 10}}));
        let (r4, _) = axis_values(&short, 7, "a").unwrap();
        assert_eq!(r4[..], r1[..10]);
    }

    #[test]
    fn latin_hypercube_puts_one_sample_in_each_stratum_of_every_dimension() {
        let a = axis(
            json!({"name": "lhs", "latin_hypercube": {"count": 16, "dims": [
            {"name": "v", "target": {"stop_time": true}, "low": 0, "high": 16},
            {"name": "m", "target": {"stop_time": true}, "low": 100, "high": 116}]}}),
        );
        let (rows, cols) = axis_values(&a, 3, "a").unwrap();
        assert_eq!(cols.len(), 2);
        for (j, lo) in [(0, 0.0), (1, 100.0)] {
            let mut strata: Vec<usize> = rows
                .iter()
                .map(|r| (r[j].as_f64().unwrap() - lo).floor() as usize)
                .collect();
            strata.sort();
            assert_eq!(strata, (0..16).collect::<Vec<_>>());
        }
    }

    #[test]
    fn seeds_are_31_bit_integers() {
        let (rows, cols) = axis_values(
            &axis(json!({"name": "road", "seeds": {"count": 8}})),
            1,
            "a",
        )
        .unwrap();
        assert_eq!(cols[0].1, ColumnKind::Seed);
        assert!(rows.iter().all(|r| r[0].as_u64().unwrap() < (1 << 31)));
    }

    #[test]
    fn bad_axes_name_their_field() {
        let e = axis_values(&axis(json!({"name": "v", "values": []})), 0, "axes[2]").unwrap_err();
        assert_eq!(e.0, "axes[2].values");
        let e = axis_values(
            &axis(json!({"name": "v", "range": {"from": 0, "to": 1, "count": 0}})),
            0,
            "axes[0]",
        )
        .unwrap_err();
        assert_eq!(e.0, "axes[0].range.count");
        let e = axis_values(
            &axis(json!({"name": "v", "range": {"from": 0, "to": 1, "count": 2, "scale": "log"}})),
            0,
            "axes[0]",
        )
        .unwrap_err();
        assert!(e.1.contains("positive"), "{e:?}");
        let e = axis_values(&axis(json!({"name": "v"})), 0, "axes[0]").unwrap_err();
        assert!(e.1.contains("exactly one"), "{e:?}");
    }
}
