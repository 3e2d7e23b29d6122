//! The regressor form of the inverse dynamics and the base parameters: `Y_a φ` against
//! `inverse_dynamics` (f64 and f32), the base set's size against the numerical rank of
//! stacked full regressors, the base regressor against the torques, and the map from base
//! parameters back to a physically consistent rig.

mod common;

use common::{
    MIN_MEASURE, Rng, Worst, cases, each_case, params_f32, params_f64, random_params, sample_config,
};
use fivebar_core::nalgebra::{SMatrix, SVector, Vector2};
use fivebar_core::{
    Assembly, BaseSet, BaseVector, Error, FULL_PARAMETERS, FiveBar, MAX_BASE, Params,
};

fn motion(rng: &mut Rng) -> (Vector2<f64>, Vector2<f64>) {
    // One case in eight at rest in one joint, so that sign(0) = 0 is exercised.
    let mut w = rng.vec2(-6.0, 6.0);
    if rng.below(8) == 0 {
        w.x = 0.0;
    }
    (w, rng.vec2(-60.0, 60.0))
}

/// The size of the sum `Σ |Y_ij φ_j|` per row: what round-off is relative to.
fn term_scale<const N: usize>(y: &SMatrix<f64, 2, N>, phi: &SVector<f64, N>) -> f64 {
    let mut s: f64 = 0.0;
    for i in 0..2 {
        s = s.max((0..N).map(|j| (y[(i, j)] * phi[j]).abs()).sum::<f64>());
    }
    s.max(1e-300)
}

/// `Y_a φ` equals `inverse_dynamics` on every rig, state and assembly mode.
#[test]
fn regressor_times_parameters_is_inverse_dynamics() {
    let mut w = Worst::new("Y_a phi vs inverse_dynamics, relative", 1e-12);
    let mut seen = [0usize; 2];
    each_case(71, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let tau = rig.inverse_dynamics(&q, qd, qdd).unwrap();
        let y = rig.regressor(&q, qd, qdd).unwrap();
        let phi = rig.parameters();
        seen[usize::from(q.assembly() == Assembly::Positive)] += 1;
        w.record((y * phi - tau).amax() / term_scale(&y, &phi), || {
            format!(
                "{name} theta_a = {:?}, w = {qd:?}, a = {qdd:?}",
                q.theta_a()
            )
        });
    });
    assert!(seen[0] > 10 && seen[1] > 10, "assemblies covered: {seen:?}");
    w.finish();
}

/// The f32 regressor agrees with the f64 torques within f32 round-off amplified by the
/// singularity floor.
#[test]
fn regressor_in_f32() {
    let mut w = Worst::new("f32 Y_a phi vs f64 inverse_dynamics, relative", 1e-3);
    let mut rng = Rng::new(72);
    for _ in 0..20 {
        let p32 = params_f32(&random_params(&mut rng));
        let rig32 = FiveBar::<f32>::new(p32).unwrap();
        let rig = FiveBar::<f64>::new(params_f64(&p32)).unwrap();
        for _ in 0..cases() / 20 {
            let q0 = sample_config(&mut rng, &rig, MIN_MEASURE);
            let t32 = q0.theta_a().map(|x| x as f32);
            let (qd, qdd) = motion(&mut rng);
            let (w32, a32) = (qd.map(|x| x as f32), qdd.map(|x| x as f32));
            let q = rig
                .forward_kinematics(t32.map(f64::from), q0.assembly())
                .unwrap();
            let Ok(q32) = rig32.forward_kinematics(t32, q0.assembly()) else {
                continue;
            };
            let (qd, qdd) = (w32.map(f64::from), a32.map(f64::from));
            let tau = rig.inverse_dynamics(&q, qd, qdd).unwrap();
            let y = rig.regressor(&q, qd, qdd).unwrap();
            let y32 = rig32.regressor(&q32, w32, a32).unwrap();
            let tau32 = (y32 * rig32.parameters()).map(f64::from);
            let s = term_scale(&y, &rig.parameters());
            w.record((tau32 - tau).amax() / s, || format!("theta_a = {t32:?}"));
        }
    }
    w.finish();
}

/// A copy of `p` with or without gravity.
fn with_gravity(p: &Params<f64>, gravity: bool, rng: &mut Rng) -> FiveBar<f64> {
    let mut p = *p;
    p.gravity = if gravity {
        let g = rng.vec2(-10.0, 10.0);
        if g.norm() < 1.0 {
            Vector2::new(0.0, -9.81)
        } else {
            g
        }
    } else {
        Vector2::zeros()
    };
    FiveBar::new(p).unwrap()
}

const ROWS: usize = 60;

/// Singular values of the column-normalised stack of `ROWS / 2` regressors (selected
/// columns; zero columns pad narrower stacks), largest first, and the number above `1e-8` of the largest.
fn rank(rows: &SMatrix<f64, ROWS, FULL_PARAMETERS>) -> (usize, Vec<f64>) {
    let mut m = *rows;
    for mut col in m.column_iter_mut() {
        let n = col.norm();
        if n > 0.0 {
            col /= n;
        }
    }
    let mut s: Vec<f64> = m
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let r = s.iter().filter(|x| **x > 1e-8 * s[0]).count();
    (r, s)
}

/// The base set's K equals the numerical rank of the full regressor (friction columns
/// dropped when friction is off), with and without gravity; the base regressor has full
/// column rank K. A wide gap separates the kept singular values from the dropped ones.
#[test]
fn base_set_size_is_the_numerical_rank() {
    let mut rng = Rng::new(73);
    let mut worst_kept: f64 = 1.0;
    let mut worst_dropped: f64 = 0.0;
    let rigs = (cases() / 100).clamp(5, 40);
    for case in 0..rigs {
        let base = random_params(&mut rng);
        for gravity in [false, true] {
            let rig = with_gravity(&base, gravity, &mut rng);
            let mut full = SMatrix::<f64, ROWS, FULL_PARAMETERS>::zeros();
            let mut based = SMatrix::<f64, ROWS, FULL_PARAMETERS>::zeros();
            for friction in [false, true] {
                let set = rig.base_set(friction);
                assert_eq!((set.gravity(), set.friction()), (gravity, friction));
                for s in 0..ROWS / 2 {
                    let q = sample_config(&mut rng, &rig, MIN_MEASURE);
                    let (qd, qdd) = motion(&mut rng);
                    let y = rig.regressor(&q, qd, qdd).unwrap();
                    let yb = rig.base_regressor(set, &q, qd, qdd).unwrap();
                    full.fixed_rows_mut::<2>(2 * s).copy_from(&y);
                    based.fixed_view_mut::<2, MAX_BASE>(2 * s, 0).copy_from(&yb);
                }
                if !friction {
                    full.fixed_columns_mut::<4>(10).fill(0.0);
                }
                let (r_full, s_full) = rank(&full);
                let (r_base, s_base) = rank(&based);
                let k = set.k();
                assert_eq!(
                    r_full, k,
                    "rig {case}, gravity {gravity}, friction {friction}: full rank {r_full} != K {k}, s = {s_full:?}"
                );
                assert_eq!(
                    r_base, k,
                    "rig {case}, gravity {gravity}, friction {friction}: base rank {r_base}, s = {s_base:?}"
                );
                assert_eq!(set.names().len(), k);
                worst_kept = worst_kept.min(s_full[k - 1] / s_full[0]);
                worst_dropped = worst_dropped.max(s_full[k] / s_full[0]);
            }
        }
    }
    eprintln!(
        "[property] base set rank: {} rigs x 4 sets, smallest kept s/s_max {worst_kept:.3e}, largest dropped {worst_dropped:.3e}",
        rigs
    );
    assert!(worst_kept > 1e3 * worst_dropped.max(1e-16));
}

/// `Y_b φ_b` is the inverse dynamics (less friction when friction is off) for every set.
#[test]
fn base_regressor_times_base_parameters_is_inverse_dynamics() {
    let mut w = Worst::new("Y_b phi_b vs inverse_dynamics, relative", 1e-11);
    each_case(74, cases() / 2, true, |rng, rig, name| {
        let gravity = rng.coin();
        let rig = with_gravity(rig.params(), gravity, rng);
        let friction = rng.coin();
        let set = rig.base_set(friction);
        let q = sample_config(rng, &rig, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let mut tau = rig.inverse_dynamics(&q, qd, qdd).unwrap();
        if !friction {
            tau -= rig.friction(&qd);
        }
        let yb = rig.base_regressor(set, &q, qd, qdd).unwrap();
        let phi = rig.base_parameters(set);
        assert!(phi.iter().skip(set.k()).all(|x| *x == 0.0));
        assert!(
            yb.column_iter()
                .skip(set.k())
                .all(|c| c.iter().all(|x| *x == 0.0))
        );
        let s = term_scale(&rig.regressor(&q, qd, qdd).unwrap(), &rig.parameters());
        w.record((yb * phi - tau).amax() / s, || {
            format!("{name} {set:?} theta_a = {:?}", q.theta_a())
        });
    });
    w.finish();
}

/// A prior with `rig`'s geometry and gravity but other (random) mass properties.
fn other_prior(rig: &FiveBar<f64>, rng: &mut Rng) -> FiveBar<f64> {
    let mut p = random_params(rng);
    let r = rig.params();
    (p.l1, p.l2, p.l3, p.l4, p.d, p.gravity) = (r.l1, r.l2, r.l3, r.l4, r.d, r.gravity);
    FiveBar::new(p).unwrap()
}

fn physically_valid(p: &Params<f64>) -> bool {
    p.links.iter().all(|l| l.mass > 0.0 && l.inertia >= 0.0)
        && p.rotor.min() >= 0.0
        && p.payload >= 0.0
        && p.viscous.min() >= 0.0
        && p.coulomb.min() >= 0.0
}

/// From a rig's base parameters and another prior, the map back gives a valid rig with the
/// prior's geometry, the same base parameters and the same torques; from its own base
/// parameters with itself as prior it gives itself back.
#[test]
fn map_back_reproduces_the_torques() {
    let mut base_err = Worst::new("map back: base parameters, relative", 1e-9);
    let mut torque = Worst::new("map back: torques, relative", 1e-9);
    let mut own = Worst::new("map back with itself as prior: parameters, relative", 1e-9);
    each_case(75, cases() / 4, true, |rng, rig, name| {
        let gravity = rng.coin();
        let rig = with_gravity(rig.params(), gravity, rng);
        let set = rig.base_set(rng.coin());
        let phi = rig.base_parameters(set);
        let prior = other_prior(&rig, rng);
        let back = FiveBar::from_base_parameters(&prior, set, &phi).unwrap();
        // Entries past K are not base parameters of the set: whatever they hold is ignored.
        for junk in [-1.0, f64::NAN] {
            let mut padded = phi;
            for x in padded.iter_mut().skip(set.k()) {
                *x = junk;
            }
            assert_eq!(
                FiveBar::from_base_parameters(&prior, set, &padded),
                Ok(back),
                "{name} {set:?} padded with {junk}"
            );
        }
        let (bp, pp) = (back.params(), prior.params());
        assert!(physically_valid(bp), "{name}: {bp:?}");
        assert_eq!(
            (bp.l1, bp.l2, bp.l3, bp.l4, bp.d, bp.gravity),
            (pp.l1, pp.l2, pp.l3, pp.l4, pp.d, pp.gravity)
        );
        let scale = phi.amax();
        base_err.record((back.base_parameters(set) - phi).amax() / scale, || {
            format!("{name} {set:?}")
        });
        for _ in 0..4 {
            let q = sample_config(rng, &rig, MIN_MEASURE);
            let (qd, qdd) = motion(rng);
            let qb = back.forward_kinematics(q.theta_a(), q.assembly()).unwrap();
            let mut t0 = rig.inverse_dynamics(&q, qd, qdd).unwrap();
            let mut t1 = back.inverse_dynamics(&qb, qd, qdd).unwrap();
            if !set.friction() {
                t0 -= rig.friction(&qd);
                t1 -= back.friction(&qd);
            }
            let s = term_scale(&rig.regressor(&q, qd, qdd).unwrap(), &rig.parameters());
            torque.record((t1 - t0).amax() / s, || format!("{name} {set:?}"));
        }
        let same = FiveBar::from_base_parameters(&rig, set, &phi).unwrap();
        let (a, b) = (rig.parameters(), same.parameters());
        own.record((a - b).amax() / a.amax(), || format!("{name} {set:?}"));
        let (pa, pb) = (rig.params(), same.params());
        let links = pa.links.iter().zip(&pb.links).map(|(x, y)| {
            (x.mass - y.mass)
                .abs()
                .max((x.com - y.com).abs())
                .max((x.inertia - y.inertia).abs() * 100.0)
        });
        let split = links
            .fold(0.0f64, f64::max)
            .max((pa.payload - pb.payload).abs())
            .max((pa.rotor - pb.rotor).amax() * 100.0);
        // Without gravity the split is the prior's exactly where feasible: m, c, J, payload.
        own.record(split / 0.1, || {
            format!("{name} {set:?}: split {pa:?} vs {pb:?}")
        });
    });
    base_err.finish();
    torque.finish();
    own.finish();
}

/// Base vectors that no rig can have give `Infeasible` naming the parameter at fault;
/// a non-finite entry is `NonFinite`.
#[test]
fn infeasible_base_is_named() {
    let mut rng = Rng::new(76);
    let mut n = 0;
    for _ in 0..20 {
        let p = random_params(&mut rng);
        let rig = with_gravity(&p, true, &mut rng);
        let set = rig.base_set(true);
        let phi = rig.base_parameters(set);
        let idx = |name: &str| set.index(name).unwrap();
        let cases: [(&str, f64); 8] = [
            // Negative beyond what the left chain could lend as a point mass at P.
            (
                "ZZ1R",
                -phi[idx("ZZ1R")].abs() - 10.0 * phi[idx("ZZ3R")] * (p.l1 / p.l3).powi(2) - 1e-3,
            ),
            ("ZZ3R", -phi[idx("ZZ3R")].abs() - 1e-3),
            // Barely negative: the left arm's determinant fails too, but ZZ3R comes first.
            ("ZZ3R", -1e-9),
            ("ZZ4R", -1e-3),
            (
                "MX2R",
                1e3 * (phi[idx("ZZ1R")] + phi[idx("ZZ4R")] + phi[idx("ZZ3R")]),
            ),
            ("FV1", -1e-3),
            ("FS3", -1e-6),
            ("FV3", -1.0),
        ];
        for (name, value) in cases {
            let mut bad: BaseVector<f64> = phi;
            bad[idx(name)] = value;
            match FiveBar::from_base_parameters(&rig, set, &bad) {
                Err(Error::Infeasible {
                    name: got,
                    value: v,
                }) => {
                    assert_eq!(got, name, "{bad:?}");
                    assert_eq!(v, value);
                    let msg = Error::Infeasible {
                        name: got,
                        value: v,
                    }
                    .to_string();
                    assert!(msg.contains(name), "{msg}");
                    n += 1;
                }
                other => panic!("{name} = {value}: expected Infeasible, got {other:?}"),
            }
        }
        // ZZ1R = MX2R = 0: the right arm's determinant condition no longer depends on the
        // share (its coefficient is exactly 0) and fails for every share (its inertia
        // matrix is singular at a stretched elbow): refused, naming the right chain.
        // With the left arm's ZZ3R = MX4R = ZZ4R = 0 as well, still the right chain (the
        // first condition that fails).
        for left_too in [false, true] {
            let mut bad: BaseVector<f64> = phi;
            let mut zero = vec![idx("ZZ1R"), idx("MX2R")];
            if left_too {
                zero.extend([idx("ZZ3R"), idx("MX4R"), idx("ZZ4R")]);
            }
            for i in zero {
                bad[i] = 0.0;
            }
            match FiveBar::from_base_parameters(&rig, set, &bad) {
                Err(Error::Infeasible { name, .. }) => {
                    assert!(matches!(name, "ZZ1R" | "MX2R"), "{name} {bad:?}")
                }
                other => panic!("{bad:?}: expected Infeasible, got {other:?}"),
            }
        }
        let mut nan = phi;
        nan[2] = f64::NAN;
        assert!(matches!(
            FiveBar::from_base_parameters(&rig, set, &nan),
            Err(Error::NonFinite { .. })
        ));
    }
    eprintln!("[property] infeasible base vectors named: {n} cases");
}

/// Base names are unique, stable across sets (a name means the same combination in every
/// set) and ordered as documented.
#[test]
fn base_names() {
    let all = BaseSet::new(true, true).names();
    assert_eq!(
        all,
        [
            "ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "MX1R", "MX3R", "FV1", "FV3", "FS1", "FS3"
        ]
    );
    for (g, f, k) in [
        (false, false, 5),
        (true, false, 7),
        (false, true, 9),
        (true, true, 11),
    ] {
        let set = BaseSet::new(g, f);
        assert_eq!((set.gravity(), set.friction()), (g, f));
        assert_eq!(set.k(), k);
        assert_eq!(set.names().len(), k);
        // The friction names are in the set exactly when it has friction.
        assert_eq!(set.index("FV1").is_some(), f);
        assert!(set.names().iter().all(|n| all.contains(n)));
    }
    // The same name, the same value, whichever set it is read from.
    let rig = common::asym_rig();
    let full = rig.base_parameters(BaseSet::new(true, true));
    for (g, f) in [(false, false), (true, false), (false, true)] {
        let set = BaseSet::new(g, f);
        let v = rig.base_parameters(set);
        for (i, n) in set.names().iter().enumerate() {
            assert_eq!(v[i], full[all.iter().position(|m| m == n).unwrap()]);
        }
    }
}

/// Whether some share δ of point mass at P (a fine grid over its possible range) makes
/// both serial arms' inertia matrices positive definite at every elbow angle: each arm's
/// `[[Ia + Ib + 2 la Sb C, Ib + la Sb C], [Ib + la Sb C, Ib]]` (the distal mass folded into
/// Ia) checked at C = ±1 and C = 0, written out as matrices.
fn some_share_works(phi: &BaseVector<f64>, l: [f64; 4]) -> bool {
    let [l1, l2, l3, l4] = l;
    let pd = |ia: f64, sb: f64, ib: f64, la: f64| {
        [-1.0, 0.0, 1.0].iter().all(|c| {
            let m11 = ia + ib + 2.0 * la * sb * c;
            let m12 = ib + la * sb * c;
            m11 > 0.0 && ib > 0.0 && m11 * ib - m12 * m12 > 0.0
        })
    };
    // ZZ2 = δ l2² > 0 and ZZ3 = ZZ3R - δ l3² > 0 bound δ.
    let hi = phi[2] / (l3 * l3);
    (1..20_000).any(|i| {
        let d = hi * f64::from(i) / 20_000.0;
        pd(phi[0] + d * l1 * l1, phi[1] + d * l2, d * l2 * l2, l1)
            && pd(
                phi[2] - d * l3 * l3,
                phi[3] - d * l4,
                phi[4] - d * l4 * l4,
                l3,
            )
    })
}

/// Each arm's `(ia, sb, ib, la)` at share δ of the point mass at P (module docs): the right
/// arm gains δ, the left loses it.
fn arms(phi: &BaseVector<f64>, l: [f64; 4], d: f64) -> [(f64, f64, f64, f64); 2] {
    let [l1, l2, l3, l4] = l;
    [
        (phi[0] + d * l1 * l1, phi[1] + d * l2, d * l2 * l2, l1),
        (
            phi[2] - d * l3 * l3,
            phi[3] - d * l4,
            phi[4] - d * l4 * l4,
            l3,
        ),
    ]
}

/// Whether both arms' inertia matrices are positive definite at every elbow angle at share
/// δ (the matrices of `some_share_works`, at C = ±1 and 0).
fn share_works(phi: &BaseVector<f64>, l: [f64; 4], d: f64) -> bool {
    arms(phi, l, d).iter().all(|&(ia, sb, ib, la)| {
        [-1.0, 0.0, 1.0].iter().all(|c| {
            let m11 = ia + ib + 2.0 * la * sb * c;
            let m12 = ib + la * sb * c;
            m11 > 0.0 && ib > 0.0 && m11 * ib - m12 * m12 > 0.0
        })
    })
}

/// The feasible shares `(lo, hi)`: a grid finds one, bisection both ends (δ = 0 and
/// δ = ZZ3R / l3² are infeasible: ZZ2 or the left arm's inertia vanishes).
fn feasible_shares(phi: &BaseVector<f64>, l: [f64; 4]) -> Option<(f64, f64)> {
    let top = phi[2] / (l[2] * l[2]);
    let d0 = (1..20_000)
        .map(|i| top * f64::from(i) / 20_000.0)
        .find(|&d| share_works(phi, l, d))?;
    let edge = |mut ok: f64, mut bad: f64| {
        for _ in 0..200 {
            let mid = 0.5 * (ok + bad);
            if share_works(phi, l, mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    };
    Some((edge(d0, 0.0), edge(d0, top)))
}

/// `x` against the documented choice within `(lo, hi)`: `x` itself when inside, else moved
/// to just inside the nearer end (within 2e-3 of the width).
fn check_choice(got: f64, prior: f64, lo: f64, hi: f64, what: &str) {
    let w = hi - lo;
    if prior > lo + 1e-9 * w && prior < hi - 1e-9 * w {
        assert!(
            (got - prior).abs() <= 1e-9 * prior.abs(),
            "{what}: {got} vs prior {prior}"
        );
    } else if prior <= lo {
        assert!(
            got > lo && got <= lo + 2e-3 * w,
            "{what}: {got} in ({lo}, {hi}), prior {prior}"
        );
    } else {
        assert!(
            got < hi && got >= hi - 2e-3 * w,
            "{what}: {got} in ({lo}, {hi}), prior {prior}"
        );
    }
}

/// The map back moves what the data leaves free only as far as feasibility asks: the share δ
/// of P's mass is the prior's when feasible (the test's own interval of shares by
/// bisection of the arms' definiteness), else just inside the nearer end; each chain's
/// distal mass M (link plus any payload) is the prior's when inside `(sb² / ib, ia / la²)`
/// at that share, else just inside the nearer end.
#[test]
fn map_back_moves_the_prior_only_as_far_as_needed() {
    let (mut moved, mut kept) = (0, 0);
    each_case(79, cases() / 4, true, |rng, rig, name| {
        let set = rig.base_set(rng.coin());
        let mut phi = rig.base_parameters(set);
        for x in phi.iter_mut().take(5) {
            *x *= 1.0 + 0.3 * rng.uniform(-1.0, 1.0);
        }
        let mut pq = *other_prior(rig, rng).params();
        // Sometimes a payload heavier than its distal link, or proximal links with neither
        // inertia nor rotor.
        if rng.coin() {
            let i = if pq.payload_chain == fivebar_core::Chain::Right {
                1
            } else {
                3
            };
            pq.payload = pq.links[i].mass * rng.uniform(0.5, 3.0);
        }
        if rng.below(4) == 0 {
            (pq.links[0].inertia, pq.links[2].inertia, pq.rotor) = (0.0, 0.0, Vector2::zeros());
        }
        let l = [pq.l1, pq.l2, pq.l3, pq.l4];
        let shares = feasible_shares(&phi, l);
        // Sometimes a prior whose share lies just inside an end of the feasible interval
        // (1e-4 of its width): kept as it is.
        if let (Some((lo, hi)), 0) = (shares, rng.below(3)) {
            let d = if rng.coin() {
                lo + 1e-4 * (hi - lo)
            } else {
                hi - 1e-4 * (hi - lo)
            };
            let right = pq.payload_chain == fivebar_core::Chain::Right;
            let b = pq.links[1];
            let carried = if right {
                pq.payload * pq.l2 * pq.l2
            } else {
                0.0
            };
            let j2 = d * pq.l2 * pq.l2 - b.mass * b.com * b.com - carried;
            if j2 >= 0.0 {
                pq.links[1].inertia = j2;
            }
        }
        let prior = FiveBar::new(pq).unwrap();
        let back = match FiveBar::from_base_parameters(&prior, set, &phi) {
            Ok(back) => back,
            Err(e) => {
                // Refused only when no share works.
                assert!(
                    shares.is_none(),
                    "{name}: {e} though shares {shares:?} work"
                );
                return;
            }
        };
        let (p, pp) = (back.params(), prior.params());
        assert!(physically_valid(p), "{name}: {p:?}");
        let (lo, hi) = shares.expect("a rig was found, so a share works");
        let right = p.payload_chain == fivebar_core::Chain::Right;
        let zz2 = |q: &Params<f64>| {
            let b = &q.links[1];
            b.inertia + b.mass * b.com * b.com + if right { q.payload * q.l2 * q.l2 } else { 0.0 }
        };
        let share = |q: &Params<f64>| zz2(q) / (q.l2 * q.l2);
        let d = share(p);
        check_choice(d, share(pp), lo, hi, &format!("{name} share"));
        if share(pp) > lo && share(pp) < hi {
            kept += 1;
        } else {
            moved += 1;
        }
        let mass = |q: &Params<f64>, i: usize, carries: bool| {
            q.links[i].mass + if carries { q.payload } else { 0.0 }
        };
        for (arm, (i, carries, lb)) in arms(&phi, l, d)
            .iter()
            .zip([(1, right, p.l2), (3, !right, p.l4)])
        {
            let &(ia, sb, ib, la) = arm;
            let (m_lo, m_hi) = (sb * sb / ib, ia / (la * la));
            let mb = mass(p, i, carries);
            check_choice(
                mb,
                mass(pp, i, carries),
                m_lo,
                m_hi,
                &format!("{name} distal mass {i}"),
            );
            if !carries {
                continue;
            }
            // The payload: the prior's, capped just under the distal mass and where the
            // distal link's own inertia J_b(p) = ib - p lb² - (sb - p lb)² / (mb - p) would
            // go negative (the largest p keeping it >= 0, by bisection).
            let jb = |x: f64| ib - x * lb * lb - (sb - x * lb).powi(2) / (mb - x);
            let mut want = pp.payload.min(mb * (1.0 - 1e-3));
            if jb(want) < 0.0 {
                let (mut ok, mut bad) = (0.0, want);
                for _ in 0..200 {
                    let mid = 0.5 * (ok + bad);
                    if jb(mid) >= 0.0 {
                        ok = mid;
                    } else {
                        bad = mid;
                    }
                }
                want = ok;
            }
            assert!(
                (p.payload - want).abs() <= 1e-9 * mb,
                "{name}: payload {} vs {want} (prior {}, mb {mb})",
                p.payload,
                pp.payload
            );
        }
    });
    eprintln!("[property] map back: share kept {kept}, moved {moved}");
    assert!(kept > 0 && moved > 0, "{kept} {moved}");
}

/// Perturbed base vectors: whenever the map back succeeds, the rig is valid and has exactly
/// the base parameters asked for; whenever it refuses, no share of P's mass between the
/// chains gives positive-definite arms (a grid search); both outcomes occur.
#[test]
fn map_back_of_perturbed_base_vectors() {
    let mut w = Worst::new(
        "map back of perturbed bases: base parameters, relative",
        1e-9,
    );
    let (mut ok, mut refused) = (0, 0);
    each_case(77, cases() / 4, true, |rng, rig, name| {
        let set = rig.base_set(true);
        let mut phi = rig.base_parameters(set);
        let spread = if rng.coin() { 0.05 } else { 1.0 };
        for x in phi.iter_mut().take(set.k()) {
            *x *= 1.0 + spread * rng.uniform(-1.0, 1.0);
        }
        match FiveBar::from_base_parameters(rig, set, &phi) {
            Ok(back) => {
                assert!(physically_valid(back.params()), "{name}: {back:?}");
                w.record(
                    (back.base_parameters(set) - phi).amax() / phi.amax(),
                    || format!("{name}: {phi:?}"),
                );
                ok += 1;
            }
            Err(Error::Infeasible { name: n, .. }) => {
                assert!(set.index(n).is_some(), "{n}");
                let p = rig.params();
                assert!(
                    !some_share_works(&phi, [p.l1, p.l2, p.l3, p.l4]),
                    "{name}: refused ({n}) but a share of P's mass works: {phi:?}"
                );
                refused += 1;
            }
            Err(e) => panic!("{name}: {e}"),
        }
    });
    eprintln!("[property] perturbed bases: {ok} mapped back, {refused} refused");
    assert!(ok > 0 && refused > 0);
    w.finish();
}

/// In f32 the base regressor, base parameters and map back agree with f64 on the same rig.
#[test]
fn base_parameters_in_f32() {
    let mut w = Worst::new("f32 base parameters and map back vs f64, relative", 1e-4);
    let mut rng = Rng::new(78);
    for _ in 0..50 {
        let p32 = params_f32(&random_params(&mut rng));
        let rig32 = FiveBar::<f32>::new(p32).unwrap();
        let rig = FiveBar::<f64>::new(params_f64(&p32)).unwrap();
        let set = rig.base_set(true);
        assert_eq!(rig32.base_set(true), set);
        let (b, b32) = (rig.base_parameters(set), rig32.base_parameters(set));
        w.record((b32.map(f64::from) - b).amax() / b.amax(), || {
            format!("{p32:?}")
        });
        let back = FiveBar::from_base_parameters(&rig32, set, &b32).unwrap();
        assert!(physically_valid(&params_f64(back.params())));
        let bb = back.base_parameters(set).map(f64::from);
        w.record((bb - b).amax() / b.amax(), || format!("map back {p32:?}"));
    }
    w.finish();
}
