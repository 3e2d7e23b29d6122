//! Regressions found by review of the first test suite:
//! - `guard` compared `measure < margin`, so a hand-built configuration holding NaN passed
//!   the singularity check and `jacobian`, `passive_jacobian`, `inverse_dynamics` returned
//!   `Ok(NaN)`;
//! - finite but absurd rates (1e154 rad/s and up, whose squares overflow) gave `Ok(NaN)` from
//!   the bias terms and inverse dynamics, and `Singular` from forward dynamics;
//! - forward kinematics with B = D reported `Singular` even when l2 != l4, where the chains
//!   simply cannot meet (`Unreachable`).

use fivebar_core::nalgebra::{Vector2, Vector4};
use fivebar_core::{Assembly, Error, FiveBar, Params, WorkingMode};

fn rig_and_config() -> (FiveBar<f64>, fivebar_core::Configuration<f64>) {
    let rig = FiveBar::default_rig();
    let q = rig
        .ik_configuration(Vector2::new(0.01, 0.24), WorkingMode::OUTWARD)
        .unwrap();
    (rig, q)
}

#[test]
fn hand_built_nan_configuration_is_refused() {
    let (rig, mut q) = rig_and_config();
    q.e[1] = Vector2::new(f64::NAN, 0.0);
    let w = Vector2::new(1.0, 1.0);
    assert!(rig.jacobian(&q).is_err());
    assert!(rig.inverse_jacobian(&q).is_err());
    assert!(rig.passive_jacobian(&q).is_err());
    assert!(rig.w_matrix(&q).is_err());
    assert!(rig.inverse_dynamics(&q, w, w).is_err());
    assert!(rig.forward_dynamics(&q, w, w).is_err());
    assert!(rig.serial_dynamics(&q, Vector4::repeat(1.0)).is_err());
}

#[test]
fn overflowing_rates_are_non_finite_errors() {
    let (rig, q) = rig_and_config();
    let huge = Vector2::new(1e200, -1e200);
    let a = Vector2::new(1.0, 2.0);
    for r in [
        rig.w_bias(&q, huge).map(|v| v.norm()),
        rig.jacobian_bias(&q, huge).map(|v| v.norm()),
        rig.inverse_dynamics(&q, huge, a).map(|v| v.norm()),
        rig.forward_dynamics(&q, huge, a).map(|v| v.norm()),
        rig.reduced_model(&q, huge).map(|m| m.ha.norm()),
    ] {
        assert!(
            matches!(r, Err(Error::NonFinite { .. })),
            "expected NonFinite, got {r:?}"
        );
    }
}

#[test]
fn coincident_elbows_with_unequal_distal_links_are_unreachable() {
    // d = 0 and l1 = l3: theta1 = theta3 puts B on D.
    let mut p = Params::<f64>::with_bars([0.2, 0.25, 0.2, 0.22], 0.0, [0.3, 0.2, 0.3, 0.2]);
    let rig = FiveBar::new(p).unwrap();
    let r = rig.forward_kinematics(Vector2::new(1.0, 1.0), Assembly::Negative);
    assert_eq!(r, Err(Error::Unreachable));
    // With l2 = l4 the same pose is the degenerate type II case.
    p.l4 = 0.25;
    let rig = FiveBar::new(p).unwrap();
    let r = rig.forward_kinematics(Vector2::new(1.0, 1.0), Assembly::Negative);
    assert!(matches!(r, Err(Error::Singular { measure, .. }) if measure == 0.0));
}

/// Inverse kinematics finds the proximal link's direction without trigonometry, dividing by
/// the squared distance of P from the motor axis: a tip on the axis (equal links, folded
/// flat) must be a type I singularity, not NaN.
#[test]
fn tip_on_the_motor_axis_is_a_type_i_singularity() {
    let rig = FiveBar::new(Params::<f64>::with_bars(
        [0.2, 0.2, 0.25, 0.25],
        0.15,
        [0.3, 0.2, 0.3, 0.2],
    ))
    .unwrap();
    let r = rig.inverse_kinematics(rig.a(), WorkingMode::OUTWARD);
    assert!(
        matches!(r, Err(Error::Singular { kind: fivebar_core::SingularityKind::TypeIRight, measure, .. }) if measure == 0.0),
        "{r:?}"
    );
}
