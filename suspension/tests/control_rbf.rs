//! The RBF network (controller.md section 5): default grid, evaluation, derivatives, and
//! JSON load/save with errors that name the file and the field.
use std::path::PathBuf;
use suspension::rbf::{InputScaling, RbfNetwork};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("control_rbf_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn default_grid_shape_scaling_and_widths() {
    let net = RbfNetwork::default_grid();
    assert_eq!(net.len(), 6 * 9 * 4);
    let c = net.centres();
    // Axis 0 fastest: first six centres step along chi1 from -1 to 1 by 0.4.
    for (k, ck) in c.iter().take(6).enumerate() {
        assert!((ck[0] - (-1.0 + 0.4 * k as f64)).abs() < 1e-15);
        assert_eq!((ck[1], ck[2]), (-1.0, 0.0));
    }
    assert!((c[6][1] - (-0.75)).abs() < 1e-15);
    assert_eq!(c[215], [1.0, 1.0, 1.0]);
    let b = (0.4 + 0.25 + 1.0 / 3.0) / 3.0;
    assert!(net.widths().iter().all(|w| (w - b).abs() < 1e-15));
    assert!(net.weights().iter().all(|&w| w == 0.0));
    // chi of the range ends.
    let s = InputScaling::default();
    let lo = s.scale(-0.025, -0.6, 0.0);
    let hi = s.scale(0.065, 0.6, 3.0);
    for (a, b) in lo.iter().zip([-1.0, -1.0, 0.0]) {
        assert!((a - b).abs() < 1e-12);
    }
    for (a, b) in hi.iter().zip([1.0, 1.0, 1.0]) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn evaluation_gradient_and_rate_agree_with_finite_differences() {
    let mut net = RbfNetwork::default_grid();
    for (j, w) in net.weights_mut().iter_mut().enumerate() {
        *w = ((j * 37 % 11) as f64 - 5.0) * 3.0;
    }
    let chi = [0.13, -0.41, 0.2];
    let mut h = vec![0.0; net.len()];
    let e = net.evaluate(&chi, &mut h);
    // Output against the direct formula, neuron by neuron.
    let direct: f64 = (0..net.len())
        .map(|j| net.weights()[j] * net.basis_direct(j, &chi))
        .sum();
    assert!((e.output - direct).abs() < 1e-12 * direct.abs().max(1.0));
    assert!((e.basis_sq_sum - h.iter().map(|x| x * x).sum::<f64>()).abs() < 1e-14);
    for i in 0..3 {
        let d = 1e-6;
        let (mut a, mut b) = (chi, chi);
        a[i] += d;
        b[i] -= d;
        let fd = (net.output(&a) - net.output(&b)) / (2.0 * d);
        assert!(
            (fd - e.gradient[i]).abs() < 1e-6 * fd.abs().max(1.0),
            "axis {i}: {fd} vs {}",
            e.gradient[i]
        );
    }
    // Training gradients of one neuron against finite differences of its parameters.
    let j = 100;
    let (dw, dphi, db) = net.neuron_gradients(j, &chi);
    assert!((dw - net.basis_direct(j, &chi)).abs() < 1e-15);
    let f = |n: &RbfNetwork| n.output(&chi);
    let d = 1e-6;
    let mut c_plus = net.centres().to_vec();
    let mut c_minus = c_plus.clone();
    c_plus[j][1] += d;
    c_minus[j][1] -= d;
    let (mut np, mut nm) = (net.clone(), net.clone());
    np.set_centres_and_widths(c_plus, net.widths().to_vec())
        .unwrap();
    nm.set_centres_and_widths(c_minus, net.widths().to_vec())
        .unwrap();
    let fd = (f(&np) - f(&nm)) / (2.0 * d);
    assert!(
        (fd - dphi[1]).abs() < 1e-6 * fd.abs().max(1.0),
        "{fd} vs {}",
        dphi[1]
    );
    let mut w_plus = net.widths().to_vec();
    let mut w_minus = w_plus.clone();
    w_plus[j] += d;
    w_minus[j] -= d;
    let (mut np, mut nm) = (net.clone(), net.clone());
    np.set_centres_and_widths(net.centres().to_vec(), w_plus)
        .unwrap();
    nm.set_centres_and_widths(net.centres().to_vec(), w_minus)
        .unwrap();
    let fd = (f(&np) - f(&nm)) / (2.0 * d);
    assert!((fd - db).abs() < 1e-6 * fd.abs().max(1.0), "{fd} vs {db}");
}

#[test]
fn json_round_trip_is_exact() {
    let mut net = RbfNetwork::default_grid();
    for (j, w) in net.weights_mut().iter_mut().enumerate() {
        *w = (j as f64).sin() * 17.3;
    }
    let path = tmp("round_trip.json");
    net.save(&path).unwrap();
    let back = RbfNetwork::load(&path).unwrap();
    // Bit-exact (and no Debug dump of 216 neurons on failure).
    assert!(back == net, "network changed in the JSON round trip");
}

fn load_error(name: &str, text: &str) -> String {
    let path = tmp(name);
    std::fs::write(&path, text).unwrap();
    let e = RbfNetwork::load(&path).unwrap_err().to_string();
    assert!(
        e.contains(&path.display().to_string()),
        "names the file: {e}"
    );
    e
}

fn good_json() -> serde_json::Value {
    serde_json::from_str(&RbfNetwork::grid([2, 2, 1]).unwrap().to_json_string()).unwrap()
}

#[test]
fn missing_file_names_the_file() {
    let path = tmp("does_not_exist.json");
    let e = RbfNetwork::load(&path).unwrap_err().to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn malformed_files_name_the_field() {
    let mut v = good_json();
    v.as_object_mut().unwrap().remove("widths");
    let e = load_error("missing.json", &v.to_string());
    assert!(e.contains("`widths`") && e.contains("missing"), "{e}");

    let mut v = good_json();
    v["weights"].as_array_mut().unwrap().pop();
    let e = load_error("short.json", &v.to_string());
    assert!(e.contains("`weights`") && e.contains("expected 4"), "{e}");

    let mut v = good_json();
    v["centres"][1] = serde_json::json!([0.1, 0.2]);
    let e = load_error("shape.json", &v.to_string());
    assert!(
        e.contains("`centres[1]`") && e.contains("expected 3 numbers"),
        "{e}"
    );

    let mut v = good_json();
    v["widths"][2] = serde_json::Value::Null; // how serde_json writes NaN
    let e = load_error("nan.json", &v.to_string());
    assert!(e.contains("`widths[2]`") && e.contains("finite"), "{e}");

    let mut v = good_json();
    v["widths"][0] = serde_json::json!(-0.3);
    let e = load_error("negative.json", &v.to_string());
    assert!(e.contains("`widths[0]`") && e.contains("positive"), "{e}");

    let mut v = good_json();
    v["input_scaling"]["v_s"] = serde_json::json!("fast");
    let e = load_error("scaling.json", &v.to_string());
    assert!(e.contains("`input_scaling.v_s`"), "{e}");

    let text = good_json().to_string();
    let cut = text.find("\"weights\"").unwrap() + 14;
    let e = load_error("truncated.json", &text[..cut]);
    assert!(e.contains("truncated") && e.contains("`weights`"), "{e}");

    let e = load_error("overflow.json", &text.replacen("0.0", "1e999", 1));
    assert!(e.contains("not valid JSON"), "{e}");
}

#[test]
fn tensor_factorised_and_direct_evaluations_agree() {
    let mut grid = RbfNetwork::default_grid();
    for (j, w) in grid.weights_mut().iter_mut().enumerate() {
        *w = ((j * 13 % 7) as f64 - 3.0) * 2.5;
    }
    // Same neurons in reverse order: factorised, but not in tensor order.
    let rev = |v: &[f64]| v.iter().rev().cloned().collect::<Vec<f64>>();
    let reversed = RbfNetwork::from_parts(
        *grid.scaling(),
        grid.centres().iter().rev().cloned().collect(),
        rev(grid.widths()),
        rev(grid.weights()),
        String::new(),
    )
    .unwrap();
    assert!(reversed.is_factorised());
    // Widths all different: direct evaluation.
    let widths: Vec<f64> = (0..grid.len())
        .map(|j| grid.widths()[j] * (1.0 + 1e-9 * j as f64))
        .collect();
    let direct = RbfNetwork::from_parts(
        *grid.scaling(),
        grid.centres().to_vec(),
        widths,
        grid.weights().to_vec(),
        String::new(),
    )
    .unwrap();
    assert!(!direct.is_factorised());
    for chi in [[0.3, -0.7, 0.0], [-1.4, 0.05, 0.6], [0.9, 1.2, 1.0]] {
        let mut h = vec![0.0; grid.len()];
        let a = grid.evaluate(&chi, &mut h);
        let ha = h.clone();
        let b = reversed.evaluate(&chi, &mut h);
        let hb: Vec<f64> = h.iter().rev().cloned().collect();
        let c = direct.evaluate(&chi, &mut h);
        let scale = 1e-12 * a.output.abs().max(1.0);
        assert!(
            (a.output - b.output).abs() < scale
                && (a.output - c.output).abs() < 1e-6 * a.output.abs().max(1.0)
        );
        assert!((a.basis_sq_sum - b.basis_sq_sum).abs() < 1e-12);
        for i in 0..3 {
            assert!((a.gradient[i] - b.gradient[i]).abs() < 1e-10 * a.gradient[i].abs().max(1.0));
        }
        for (x, y) in ha.iter().zip(&hb) {
            assert!((x - y).abs() <= 1e-14 * x.abs().max(1e-300));
        }
    }
}

fn shipped(name: &str) -> RbfNetwork {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-controller/resources")
        .join(name);
    RbfNetwork::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn bits(e: &suspension::rbf::Evaluation) -> [u64; 5] {
    [
        e.output.to_bits(),
        e.basis_sq_sum.to_bits(),
        e.gradient[0].to_bits(),
        e.gradient[1].to_bits(),
        e.gradient[2].to_bits(),
    ]
}

/// Networks of every evaluation path: tensor grids with 6 and 7 factors on axis 0 (the
/// shipped ones), another tensor grid, and centres off any grid.
fn networks() -> Vec<(&'static str, RbfNetwork)> {
    let weighted = |mut n: RbfNetwork| {
        for (j, w) in n.weights_mut().iter_mut().enumerate() {
            *w = ((j * 37 % 11) as f64 - 5.0) * 3.0 + 0.1 * j as f64;
        }
        n
    };
    let mut off_grid = weighted(RbfNetwork::default_grid());
    let mut c = off_grid.centres().to_vec();
    for (j, cj) in c.iter_mut().enumerate() {
        cj[0] += 1e-3 * j as f64;
    }
    let w = off_grid.widths().to_vec();
    off_grid.set_centres_and_widths(c, w).unwrap();
    vec![
        ("shipped", shipped("rbf_network.json")),
        ("wide", shipped("network_wide.json")),
        ("grid 5x3x2", weighted(RbfNetwork::grid([5, 3, 2]).unwrap())),
        ("default grid", weighted(RbfNetwork::default_grid())),
        ("off grid", off_grid),
    ]
}

#[test]
fn cached_evaluation_is_the_evaluation_bit_for_bit() {
    for (name, mut net) in networks() {
        let n = net.len();
        let (mut h, mut hc) = (vec![0.0; n], vec![0.0; n]);
        // Inputs that change on every axis, on some, on none, and come back.
        let mut hits = 0;
        for k in 0..200 {
            let chi = [
                if k % 3 == 0 {
                    0.3
                } else {
                    -1.2 + 0.013 * k as f64
                },
                if k % 5 < 2 {
                    -0.25
                } else {
                    (0.07 * k as f64).sin()
                },
                [0.0, 1.0 / 3.0, 0.9][k / 70],
            ];
            let want = net.evaluate(&chi, &mut h);
            let fill = k % 2 == 0;
            let got = net.evaluate_cached(&chi, &mut hc, fill);
            assert_eq!(bits(&got), bits(&want), "{name}, step {k}, chi {chi:?}");
            if fill || !net.is_factorised() {
                assert!(
                    h.iter().zip(&hc).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{name}, step {k}: basis"
                );
                hits += 1;
            }
        }
        assert!(hits >= 100, "{name}");
    }
}

#[test]
fn tensor_evaluation_keeps_its_order_of_operations() {
    // The sums of the factorised evaluation, written out in the order the controller's
    // results were produced with (axis-0 sums per grid line, lines in neuron order): a
    // change of that order changes bits of every controller run.
    let net = shipped("rbf_network.json");
    let n = [6, 9, 4];
    let axis = |i: usize, k: usize| {
        let j = [k, 6 * k, 54 * k][i];
        let b = net.widths()[j];
        (net.centres()[j][i], 1.0 / (2.0 * b * b))
    };
    let mut h = vec![0.0; net.len()];
    for chi in [[0.1, -0.3, 0.0], [-1.2, 0.77, 0.5], [0.95, 0.02, 1.0]] {
        let mut t = [[0.0; 9]; 3];
        let mut d = [[0.0; 9]; 3];
        let mut sq = [0.0; 3];
        for i in 0..3 {
            for k in 0..n[i] {
                let (phi, inv) = axis(i, k);
                let x = chi[i] - phi;
                let e = (-(x * x) * inv).exp();
                t[i][k] = e;
                d[i][k] = -2.0 * inv * x * e;
                sq[i] += e * e;
            }
        }
        let (mut out, mut g) = (0.0, [0.0; 3]);
        for c in 0..n[2] {
            for b in 0..n[1] {
                let row = 6 * (b + 9 * c);
                let t12 = t[1][b] * t[2][c];
                let (mut s, mut sd) = (0.0, 0.0);
                for a in 0..6 {
                    s += net.weights()[row + a] * t[0][a];
                    sd += net.weights()[row + a] * d[0][a];
                }
                out += t12 * s;
                g[0] += t12 * sd;
                g[1] += d[1][b] * t[2][c] * s;
                g[2] += t[1][b] * d[2][c] * s;
            }
        }
        let e = net.evaluate(&chi, &mut h);
        assert_eq!(
            bits(&e),
            [
                out.to_bits(),
                (sq[0] * sq[1] * sq[2]).to_bits(),
                g[0].to_bits(),
                g[1].to_bits(),
                g[2].to_bits()
            ],
            "{chi:?}"
        );
    }
}
