//! Where the 10-FMU chain's recording time goes (`harness bench`, item 3 of the parent
//! module): each part of the CSV recording timed alone, and the floor of a text CSV.

use super::{ns, H};
use cosim::LoadedScenario;
use std::time::Instant;

/// Where the chain's recording time goes, each part timed alone (best of `repeat`), in ns
/// per FMU-step: the row snapshot in the step loop (stepping with recording on against
/// off), the recorder fed the captured rows without stepping (its step-loop copy and
/// hand-off, then the wait at the end for the writer thread), the formatting of every
/// recorded value single-threaded (ns per value x values per FMU-step), and writing the
/// same bytes to files. The formatting plus the writing is the floor of a text CSV on
/// one core.
pub(super) fn recording_breakdown(
    sc: &LoadedScenario,
    fmu_steps: f64,
    stepping: f64,
    repeat: usize,
) {
    use cosim::algorithm::Cell;
    use cosim::observer::{CsvObserver, Observer, RunInfo};
    type Captured = (
        f64,
        Vec<(f64, Vec<Cell>)>,
        Vec<cosim::algorithm::Column>,
        Vec<String>,
    );
    let run = || -> Result<Captured, String> {
        let on = {
            let mut sim = sc
                .simulation(cosim::run::load_fmus(sc).map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())?;
            sim.initialize().map_err(|e| e.to_string())?;
            let t = Instant::now();
            for _ in 0..sim.n_steps() {
                sim.step().map_err(|e| e.to_string())?;
            }
            t.elapsed().as_secs_f64()
        };
        let mut sim = sc
            .simulation(cosim::run::load_fmus(sc).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?;
        sim.initialize().map_err(|e| e.to_string())?;
        let mut rows = Vec::with_capacity(sim.n_steps() as usize);
        for k in 0..sim.n_steps() {
            sim.step().map_err(|e| e.to_string())?;
            rows.push((sim.time(k), sim.row().to_vec()));
        }
        let names = sim
            .slaves()
            .iter()
            .map(|s| s.instance_name().to_string())
            .collect();
        Ok((on, rows, sim.columns().to_vec(), names))
    };
    let (mut on, rows, columns, names) = match run() {
        Ok(r) => r,
        Err(e) => {
            println!("  breakdown failed: {e}");
            return;
        }
    };
    for _ in 1..repeat {
        if let Ok(r) = run() {
            on = on.min(r.0);
        }
    }
    let info = RunInfo {
        columns: &columns,
        slaves: &names,
        start_time: 0.0,
        stop_time: rows.len() as f64 * H,
        step: H,
        steps_planned: rows.len() as u64,
        steps_done: rows.len() as u64,
    };
    let dir = std::env::temp_dir().join(format!("harness-bench-rec-{}", std::process::id()));
    let (mut push, mut join, mut bytes) = (f64::INFINITY, f64::INFINITY, 0u64);
    for _ in 0..repeat {
        let _ = std::fs::remove_dir_all(&dir);
        let mut obs = CsvObserver::new(&dir);
        if let Err(e) = obs.simulation_started(&info) {
            println!("  breakdown failed: {e}");
            return;
        }
        let t = Instant::now();
        for (time, row) in &rows {
            obs.step_complete(*time, row);
        }
        let t1 = t.elapsed().as_secs_f64();
        let r = obs.simulation_finished(&info);
        let t2 = t.elapsed().as_secs_f64();
        if let Err(e) = r {
            println!("  breakdown failed: {e}");
            return;
        }
        push = push.min(t1);
        join = join.min(t2 - t1);
        bytes = obs
            .files()
            .iter()
            .map(|p| std::fs::metadata(p).map_or(0, |m| m.len()))
            .sum();
    }
    // Formatting alone: every recorded value once, as the writer does (time once per row).
    let (mut reals, mut others) = (Vec::new(), 0usize);
    for (time, row) in &rows {
        reals.push(*time);
        for (c, v) in columns.iter().zip(row) {
            match v {
                Cell::Real(x) if c.csv => reals.push(*x),
                _ if c.csv => others += 1,
                _ => {}
            }
        }
    }
    let mut fmt = f64::INFINITY;
    for _ in 0..repeat {
        let t = Instant::now();
        std::hint::black_box(cosim::observer::format_like_the_writer(&reals));
        fmt = fmt.min(t.elapsed().as_secs_f64());
    }
    // Writing the same bytes in 256 KiB writes, one file per FMU.
    let block = vec![b'1'; 1 << 18];
    let mut write = f64::INFINITY;
    for _ in 0..repeat {
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::create_dir_all(&dir);
        let per = bytes / names.len().max(1) as u64;
        let t = Instant::now();
        for i in 0..names.len() {
            use std::io::Write;
            let Ok(mut f) = std::fs::File::create(dir.join(format!("w{i}.csv"))) else {
                break;
            };
            let mut left = per as usize;
            while left > 0 {
                let n = left.min(block.len());
                if f.write_all(&block[..n]).is_err() {
                    break;
                }
                left -= n;
            }
        }
        write = write.min(t.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_dir_all(&dir);
    let per = |x: f64| ns(x / fmu_steps);
    let work = fmt + write + (on - stepping).max(0.0);
    let one_core = work / stepping;
    // One writer thread on a core of its own: the run ends when the writer is done, so it
    // takes at least the writer's time (the recorder fed the rows without stepping).
    let one_writer = ((push + join) / stepping - 1.0).max(0.0);
    // Two free cores with the work split evenly between them: at least half of it all,
    // and at least the stepping.
    let two_cores = ((stepping + work) / 2.0).max(stepping) / stepping - 1.0;
    println!(
        "  where it goes (ns per FMU-step, each part alone, best of {repeat}; {} bytes of CSV per FMU-step):",
        bytes / fmu_steps as u64
    );
    println!(
        "    row snapshot in the step loop (recording on - off): {}",
        per((on - stepping).max(0.0))
    );
    println!(
        "    recorder fed the rows, no stepping: pushing them {} (blocks while the writer's queue is full), then waiting for the writer thread {}",
        per(push),
        per(join)
    );
    println!(
        "    formatting, single-threaded: {:.1} ns per real x {:.1} reals per FMU-step = {} (+ {:.1} integers/booleans per FMU-step)",
        fmt / reals.len() as f64 * 1e9,
        reals.len() as f64 / fmu_steps,
        per(fmt),
        others as f64 / fmu_steps
    );
    println!("    writing the bytes to files: {}", per(write));
    println!(
        "  floor of a text CSV: {one_core:.2}x the stepping on one core (snapshot + formatting + writing, nothing else); {one_writer:.2}x with the writer thread on a core of its own (the writer's own time); {two_cores:.2}x with two free cores and the formatting split evenly between them{}",
        if one_core > 0.3 && one_writer > 0.3 {
            ": 0.3x is out of reach with one writer thread; it needs two free cores and the formatting split over them (the machine has 2 cores, shared)"
        } else {
            ""
        }
    );
}
