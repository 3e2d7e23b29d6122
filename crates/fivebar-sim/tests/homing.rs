//! Homing on the rapier plant with hard stops: the core's state machine, fed the plant's
//! angles minus known encoder offsets and quantized to 32,000 counts, finds the offsets
//! within one count plus what the stop gives under the homing torque (measured: 0.17 and
//! 0.13 counts, the stops giving 1e-7 rad, in 2.8 simulated seconds).

use fivebar_core::{
    Assembly, Encoder, FiveBar, Homing, HomingConfig, HomingPhase, Sign, WorkingMode,
};
use fivebar_sim::{HardStops, Plant, PlantConfig};
use nalgebra::Vector2;

/// Homing torque bound, N m: 5 % of the paper's 1 N m limit.
const BOUND: f64 = 0.05;

#[test]
fn homing_on_the_plant_recovers_the_encoder_offsets() {
    let rig = FiveBar::<f64>::default_rig();
    let start = rig
        .inverse_kinematics(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    // Both motors home counter-clockwise (θ up) to stops 0.3 rad away, where the elbows
    // fold in and the chains stay clear of the stretched type II pose.
    let dir = [Sign::Positive, Sign::Positive];
    let travel = 0.3;
    let stop = Vector2::new(start.x + travel, start.y + travel);
    // The linkage stays assembled and clear of singularities along both approaches.
    for k in 0..=30 {
        let s = travel * k as f64 / 30.0;
        for th in [
            Vector2::new(start.x + s, start.y),
            Vector2::new(stop.x - 0.05, start.y + s),
        ] {
            let q = rig.forward_kinematics(th, Assembly::Negative).unwrap();
            let m = q.singularity();
            assert!(m.type1_right.min(m.type1_left).min(m.type2) > 0.1, "{th:?}");
        }
    }
    let stops = HardStops {
        a: Some([-std::f64::consts::PI, stop.x]),
        c: Some([-std::f64::consts::PI, stop.y]),
    };
    let mut plant = Plant::new(
        rig.params(),
        start,
        Assembly::Negative,
        PlantConfig::default(),
    )
    .unwrap()
    .with_stops(stops)
    .unwrap();
    let offset = Vector2::new(0.4137, -1.2291);
    let enc = Encoder::default();
    let count = enc.resolution::<f64>();
    let read = |x: f64| enc.angle::<f64>(enc.counts(x).unwrap());
    let mut homing = Homing::new(HomingConfig::new(stop, dir, BOUND)).unwrap();
    let dt = 1.0 / 400.0;
    let substeps = 5;
    let mut give = [0.0_f64; 2];
    let mut phase = homing.phase();
    let mut found = None;
    for _ in 0..(10.0 / dt) as usize {
        let th = plant.state().theta;
        let reading = Vector2::new(read(th[0] - offset.x), read(th[1] - offset.y));
        let out = homing.step(reading, dt).unwrap();
        assert!(out.torque.amax() <= BOUND && out.torque.iter().all(|t| t.is_finite()));
        if let (HomingPhase::Approach(m), HomingPhase::BackOff(_)) = (phase, out.phase) {
            // How far the stop gave under the push, from the plant's own angle.
            let (i, s) = (m as usize, dir[m as usize].value::<f64>());
            give[i] = (th[i] - stop[i]) * s;
        }
        phase = out.phase;
        if let Some(o) = out.offsets {
            found = Some(o);
            break;
        }
        plant.set_torque(out.torque);
        plant.advance(substeps);
        assert!(plant.state().gap < 1e-4, "the loop came apart");
    }
    let found = found.expect("homing finished");
    let err = found - offset;
    eprintln!(
        "offset error ({:.3}, {:.3}) counts; stops gave ({:.2e}, {:.2e}) rad; t = {:.2} s",
        err.x / count,
        err.y / count,
        give[0],
        give[1],
        plant.time()
    );
    for i in 0..2 {
        assert!(
            give[i].abs() < 0.5 * count,
            "stop {i} gave {:.2e} rad",
            give[i]
        );
        assert!(
            err[i].abs() <= count + give[i].abs(),
            "motor {i}: error {:.3e} rad",
            err[i]
        );
    }
}

#[test]
fn bad_stop_ranges_are_refused() {
    let rig = FiveBar::<f64>::default_rig();
    let start = rig
        .inverse_kinematics(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    let mk = || {
        Plant::new(
            rig.params(),
            start,
            Assembly::Negative,
            PlantConfig::default(),
        )
        .unwrap()
    };
    for stops in [
        HardStops {
            a: Some([1.0, 0.5]),
            c: None,
        },
        HardStops {
            a: None,
            c: Some([f64::NAN, 1.0]),
        },
        HardStops {
            a: Some([-4.0, 1.0]),
            c: None,
        },
        HardStops {
            a: Some([start.x + 0.1, 3.0]),
            c: None,
        },
    ] {
        assert!(mk().with_stops(stops).is_err(), "{stops:?}");
    }
    assert!(mk().with_stops(HardStops::default()).is_ok());
}
