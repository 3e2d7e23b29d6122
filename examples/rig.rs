//! Why the default rig suits the paper's experiment: how far the circle stays from the
//! singularities and the workspace boundary, and the torque its feed-forward needs, lying
//! flat and standing upright.
//!
//! `cargo run --release --example rig`

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Circle, Error, FiveBar, JointTrajectory, PATH_MARGIN, PATH_STEP, Params, WorkingMode,
};

fn main() -> Result<(), Error> {
    let rig = FiveBar::<f64>::default_rig();
    let p = rig.params();
    let circle = Circle::paper(3.0);
    let path = JointTrajectory::new(rig, circle, WorkingMode::OUTWARD, PATH_MARGIN, PATH_STEP)?;
    let mut upright = *p;
    upright.gravity = Vector2::new(0.0, -9.81);
    let upright = FiveBar::new(upright)?;

    let (mut type1, mut type2, mut reach, mut flat, mut standing) =
        (1.0f64, 1.0f64, 0.0f64, 0.0f64, 0.0f64);
    let steps = 3000;
    for k in 0..=steps {
        let t = circle.duration * k as f64 / steps as f64;
        let j = path.sample(t)?;
        let q = rig.forward_kinematics(j.theta, path.assembly())?;
        let m = q.singularity();
        type1 = type1.min(m.type1_right.min(m.type1_left));
        type2 = type2.min(m.type2);
        reach = reach
            .max((q.p - rig.a()).norm())
            .max((q.p - rig.c()).norm());
        flat = flat.max(rig.inverse_dynamics(&q, j.omega, j.alpha)?.amax());
        standing = standing.max(upright.inverse_dynamics(&q, j.omega, j.alpha)?.amax());
    }
    let print_params = |name: &str, p: &Params<f64>| {
        println!(
            "{name}: d {} m, l ({}, {}, {}, {}) m, m ({}, {}, {}, {}) kg, rotor {} kg m2",
            p.d,
            p.l1,
            p.l2,
            p.l3,
            p.l4,
            p.links[0].mass,
            p.links[1].mass,
            p.links[2].mass,
            p.links[3].mass,
            p.rotor.x
        )
    };
    print_params("default rig", p);
    println!(
        "paper's circle: centre ({}, {}) m, diameter {} m, {} m/s, elbows outward, assembly {:?}",
        circle.center.x,
        circle.center.y,
        circle.diameter,
        circle.speed,
        path.assembly()
    );
    println!();
    println!("| along the circle (3 s, 1 ms steps) | value |");
    println!("|---|---|");
    println!("| smallest type I measure, min(abs(sin theta2), abs(sin theta4)) | {type1:.3} |");
    println!("| smallest type II measure, abs(sin(phi4 - phi2)) | {type2:.3} |");
    println!(
        "| farthest distance of P from a motor axis | {reach:.3} m (reach {:.3} m) |",
        p.l1 + p.l2
    );
    println!("| peak feed-forward torque, horizontal | {flat:.3} N m |");
    println!("| peak feed-forward torque, upright (g = 9.81 m/s2) | {standing:.3} N m |");
    println!("| motor limit | 1 N m |");
    Ok(())
}
