//! Saving and restoring the plant (FMU state): a restored plant continues bit-identically.

use suspension::plant::{DamperModel, Plant, PlantInputs, PlantOutputs, PlantParams, ValveMode};

fn inputs_at(k: u64) -> PlantInputs {
    // Valves and current change every 50 ms, so the restored run sees real activity.
    let phase = (k / 50) % 4;
    PlantInputs {
        duty_inflate: [0.6, 0.0, 0.2, 0.0][phase as usize],
        duty_deflate: [0.0, 0.5, 0.0, 0.1][phase as usize],
        damper_current: [0.0, 1.5, 3.0, 0.7][phase as usize],
        d_n: 0.018,
        ..PlantInputs::default()
    }
}

fn advance(p: &mut Plant, from: u64, to: u64) -> Vec<PlantOutputs> {
    (from..to)
        .map(|k| {
            p.step(k as f64 * 1e-3, 1e-3, &inputs_at(k)).unwrap();
            *p.outputs()
        })
        .collect()
}

fn same_bits(a: &[PlantOutputs], b: &[PlantOutputs]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        let bx = bincode::serialize(x).unwrap();
        let by = bincode::serialize(y).unwrap();
        assert_eq!(bx, by, "outputs differ at t = {}", x.time);
    }
}

fn variants() -> Vec<PlantParams> {
    vec![
        PlantParams {
            speed_kmh: 100.0,
            ..PlantParams::default()
        },
        PlantParams {
            valve_mode: ValveMode::Switching,
            ..PlantParams::default()
        },
        PlantParams {
            damper_model: DamperModel::BoucWen,
            ..PlantParams::default()
        },
    ]
}

#[test]
fn clone_restores_and_continues_bit_identically() {
    for params in variants() {
        let mut p = Plant::new(params, &inputs_at(0), 0.0, Some(0.05)).unwrap();
        advance(&mut p, 0, 300);
        let saved = p.clone();
        let first = advance(&mut p, 300, 700);
        let mut restored = saved.clone();
        let second = advance(&mut restored, 300, 700);
        same_bits(&first, &second);
    }
}

#[test]
fn bincode_round_trip_continues_bit_identically() {
    for params in variants() {
        // A short stop-time hint makes the road table grow during the run.
        let mut p = Plant::new(params, &inputs_at(0), 0.0, Some(0.05)).unwrap();
        advance(&mut p, 0, 300);
        let bytes = bincode::serialize(&p).unwrap();
        let mut restored: Plant = bincode::deserialize(&bytes).unwrap();
        assert_eq!(restored.outputs(), p.outputs());
        assert_eq!(restored.state(), p.state());
        let a = advance(&mut p, 300, 700);
        let b = advance(&mut restored, 300, 700);
        same_bits(&a, &b);
        println!(
            "serialized plant: {} bytes (road table rebuilt on restore)",
            bytes.len()
        );
    }
}

#[test]
fn road_table_size_does_not_change_the_bits() {
    // Built for 50 ms and grown on demand vs built for the whole second at once.
    let params = PlantParams {
        speed_kmh: 100.0,
        ..PlantParams::default()
    };
    let mut short = Plant::new(params.clone(), &inputs_at(0), 0.0, Some(0.05)).unwrap();
    let mut long = Plant::new(params, &inputs_at(0), 0.0, Some(1.0)).unwrap();
    same_bits(&advance(&mut short, 0, 1000), &advance(&mut long, 0, 1000));
}

#[test]
fn initial_outputs_without_the_table_equal_those_of_a_built_plant() {
    for params in variants() {
        let inputs = PlantInputs {
            m_s: 330.0,
            ..inputs_at(0)
        };
        let built = Plant::new(params.clone(), &inputs, 2.0, Some(2.5)).unwrap();
        let preview = Plant::initial_outputs(params, &inputs, 2.0).unwrap();
        same_bits(&[*built.outputs()], &[preview]);
        assert!(
            preview.zr_dot != 0.0,
            "the road slope at the start is seen: {}",
            preview.zr_dot
        );
    }
}
