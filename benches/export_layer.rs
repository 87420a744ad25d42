//! Cost of the export layer through the C ABI, on the test FMU: one `fmi2DoStep` plus
//! two `fmi2SetReal` and four `fmi2GetReal`, as a master's inner loop does them.
//! Prints figures; asserts nothing about time. Run: `cargo bench --bench export_layer`
//! (after `cargo run -p harness -- package`). Target: <= 30 ns per iteration.

use mrd_aas::*;
use std::time::Instant;

fn main() {
    let f = Fmu::open("oscillator");
    let sink = LogSink::default();
    let c = f.ready("bench", &sink, None);
    let (force, limit) = (f.vr("F"), f.vr("x_limit"));
    let outs = [f.vr("x"), f.vr("v"), f.vr("a"), f.vr("F")];
    let h = 1e-3;
    let mut k: u64 = 0;
    let mut sink_value = 0.0;
    let mut iteration = |n: u64| {
        for _ in 0..n {
            let t = k as f64 * h;
            let mut y = [0.0f64; 1];
            unsafe {
                (f.fmi.fmi2SetReal)(c, &force, 1, [0.3].as_ptr());
                (f.fmi.fmi2SetReal)(c, &limit, 1, [1e3].as_ptr());
                (f.fmi.fmi2DoStep)(c, t, h, 1);
                for vr in &outs {
                    (f.fmi.fmi2GetReal)(c, vr, 1, y.as_mut_ptr());
                    sink_value += y[0];
                }
            }
            k += 1;
        }
    };
    // `EXPORT_LAYER_ITERATIONS=n`: run n iterations and stop, for an instruction count
    // (`valgrind --tool=callgrind`), which does not depend on the machine's load.
    if let Some(n) = std::env::var("EXPORT_LAYER_ITERATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        iteration(n);
        println!("{n} iterations");
        assert!(sink_value.is_finite());
        f.free(c);
        return;
    }
    iteration(100_000); // warm up
    let batch = 100_000u64;
    let mut samples: Vec<f64> = (0..31)
        .map(|_| {
            let t0 = Instant::now();
            iteration(batch);
            t0.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    println!(
        "export layer, oscillator: 1 fmi2DoStep + 2 fmi2SetReal + 4 fmi2GetReal = {:.1} ns median, {:.1} ns fastest batch (31 batches of {batch}; target <= 30 ns)",
        samples[samples.len() / 2],
        samples[0]
    );
    assert!(sink_value.is_finite());
    f.free(c);
}
