//! Bare loops over the `fmi` crate: the baseline `study::bench` measures the master's own
//! cost against (the same FMI calls the master makes, without the master). Kept here so
//! that only this crate steps FMUs.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiInstance};
use std::path::Path;
use std::time::Instant;

/// Communication step of the baselines (s).
pub const H: f64 = 0.001;

/// Seconds for the same chain stepped by a bare loop over the fmi crate.
pub fn time_raw_chain(fmu: &Path, n: usize, steps: u64) -> Result<f64, String> {
    let imports: Vec<Fmi2Import> = (0..n)
        .map(|_| fmi::import::from_path(fmu).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let mut inst = imports
        .iter()
        .enumerate()
        .map(|(i, im)| {
            im.instantiate_cs(&format!("raw{i}"), false, false)
                .map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let md = imports[0].model_description();
    let vr = |name: &str| {
        md.get_model_variables()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
            .ok_or(format!("oscillator has no {name}"))
    };
    let (vr_f, vr_x) = (vr("F")?, vr("x")?);
    for i in inst.iter_mut() {
        FmiInstance::enter_initialization_mode(i, None, 0.0, Some(steps as f64 * H))
            .map_err(|e| e.to_string())?;
        FmiInstance::exit_initialization_mode(i).map_err(|e| e.to_string())?;
    }
    let mut x = vec![0.0; n];
    let t0 = Instant::now();
    for k in 0..steps {
        let t = k as f64 * H;
        let mut f = 0.0;
        for (i, s) in inst.iter_mut().enumerate() {
            s.set_real(&[vr_f], &[f]).map_err(|e| e.to_string())?;
            s.do_step(t, H, true).map_err(|e| e.to_string())?;
            s.get_real(&[vr_x], std::slice::from_mut(&mut x[i]))
                .map_err(|e| e.to_string())?;
            f = x[i];
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    std::hint::black_box(&x);
    Ok(dt)
}

/// Seconds per step of one FMU with its inputs held at their start values.
pub fn time_single(fmu: &Path, steps: u64) -> Result<f64, String> {
    let im: Fmi2Import = fmi::import::from_path(fmu).map_err(|e| e.to_string())?;
    let mut s = im
        .instantiate_cs("single", false, false)
        .map_err(|e| e.to_string())?;
    FmiInstance::enter_initialization_mode(&mut s, None, 0.0, Some(steps as f64 * H))
        .map_err(|e| e.to_string())?;
    FmiInstance::exit_initialization_mode(&mut s).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    for k in 0..steps {
        s.do_step(k as f64 * H, H, true)
            .map_err(|e| format!("fmi2DoStep at t = {}: {e}", k as f64 * H))?;
    }
    Ok(t0.elapsed().as_secs_f64() / steps as f64)
}
