//! Calibration of a rig that differs from its drawing, as a user runs it on a real one:
//! home the encoders against hard stops, measure P with an outside camera at planned poses,
//! fit the lengths, d, the encoder offsets and the camera's frame, then run the paper's
//! circle with computed torque on the nominal and on the calibrated geometry.
//!
//! `cargo run --release --example calibrate` simulates the whole loop (seeded: the same
//! figures every run) and writes the measurements to `runs/calibration.csv`, then fits that
//! file again as a user's would be. `cargo run --release --example calibrate -- --csv PATH`
//! fits a user's CSV of readings and measurements (columns `theta1,theta3,px,py`: raw
//! encoder readings in rad, P in the instrument's frame in m) on the default rig's drawing.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use fivebar_core::{
    Assembly, Controller, Encoder, FiveBar, Homing, HomingConfig, HomingPhase, JointPoint,
    JointState, Params, Pd, Sign, WorkingMode, wrap_angle,
};
use fivebar_sim::fivebar_fit::{
    Calibration, FitSet, Frame, PosePlan, Quantity, calibrate, plan_poses,
};
use fivebar_sim::{ControllerSpec, HardStops, PdGains, Plant, PlantConfig, Scenario, run};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of the rig's errors and the camera's noise.
const SEED: u64 = 2026;
/// Largest error of each link length, m.
const LENGTH_ERROR: f64 = 2e-3;
/// Largest error of the base width d, m.
const D_ERROR: f64 = 1.5e-3;
/// Largest encoder offset, rad.
const OFFSET_ERROR: f64 = 20e-3;
/// The camera's noise on each coordinate, m.
const CAMERA_NOISE: f64 = 20e-6;
/// Calibration poses.
const POSES: usize = 60;
/// Singularity margin of the planned poses (and of the homing approach).
const MARGIN: f64 = 0.25;
/// Singularity margin of the moves between poses.
const MOVE_MARGIN: f64 = 0.15;
/// Homing torque bound, N m: 5 % of the 1 N m limit.
const HOMING_BOUND: f64 = 0.05;
/// Where the rig rests between tasks (the paper's circle centre), m.
const CENTRE: [f64; 2] = [0.0, 0.25];
/// The simulated data, written and read back.
const CSV_PATH: &str = "runs/calibration.csv";

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// A standard normal draw (Box–Muller; `rand` alone has no normal distribution).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
}

/// The outside camera: its frame in the robot frame, and its seeded noise.
struct Camera {
    frame: Frame,
    rng: ChaCha8Rng,
}

impl Camera {
    /// P (robot frame, m) as the camera reports it, in its own frame.
    fn measure(&mut self, p: Vector2<f64>) -> Vector2<f64> {
        let q = self.frame.to_outside(p);
        q + Vector2::new(gauss(&mut self.rng), gauss(&mut self.rng)) * CAMERA_NOISE
    }
}

/// The encoders of the simulated rig: 32,000 counts, zero `offset` away from the true angle.
struct Encoders {
    enc: Encoder,
    offset: Vector2<f64>,
}

impl Encoders {
    fn read(&self, theta: Vector2<f64>) -> Res<Vector2<f64>> {
        let z = theta - self.offset;
        Ok(Vector2::new(
            self.enc.angle::<f64>(self.enc.counts(z.x)?),
            self.enc.angle::<f64>(self.enc.counts(z.y)?),
        ))
    }
}

fn active(plant: &Plant) -> Vector2<f64> {
    let th = plant.state().theta;
    Vector2::new(th[0], th[1])
}

/// Whether `th` is in `mode` and `assembly` on `rig`, clear of singularities by `margin`.
fn clear(
    rig: &FiveBar<f64>,
    th: Vector2<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    margin: f64,
) -> bool {
    rig.forward_kinematics(th, assembly).is_ok_and(|q| {
        let s = q.singularity();
        q.working_mode() == mode && s.type1_right.min(s.type1_left).min(s.type2) > margin
    })
}

/// Whether the joint-space segment from `a` to `b` stays in `mode` and `assembly`, clear
/// of singularities by `margin`, on `rig`.
fn segment_clear(
    rig: &FiveBar<f64>,
    a: Vector2<f64>,
    b: Vector2<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    margin: f64,
) -> bool {
    (0..=100).all(|k| {
        clear(
            rig,
            a + (b - a) * (f64::from(k) / 100.0),
            mode,
            assembly,
            margin,
        )
    })
}

/// Joint waypoints from `a` to `b` (not including `a`; `b` taken at the turn nearest `a`,
/// so the last waypoint is `b` up to whole turns) clear by `MOVE_MARGIN` on `rig`: a
/// straight line in joint space if that is clear, else a straight line of P (through the
/// inverse kinematics), else `None`.
fn leg(
    rig: &FiveBar<f64>,
    a: Vector2<f64>,
    b: Vector2<f64>,
    mode: WorkingMode,
    assembly: Assembly,
) -> Option<Vec<Vector2<f64>>> {
    let b = a + (b - a).map(wrap_angle);
    if segment_clear(rig, a, b, mode, assembly, MOVE_MARGIN) {
        return Some(vec![b]);
    }
    let pa = rig.forward_kinematics(a, assembly).ok()?.p;
    let pb = rig.forward_kinematics(b, assembly).ok()?.p;
    let mut out = Vec::new();
    let mut last = a;
    for k in 1..=40 {
        let p = pa + (pb - pa) * (f64::from(k) / 40.0);
        let q = rig.ik_configuration(p, mode).ok()?;
        // Continuous angles: the turn of each nearest the previous waypoint.
        let th = last + (q.theta_a - last).map(wrap_angle);
        if q.assembly() != assembly || !clear(rig, th, mode, assembly, MOVE_MARGIN) {
            return None;
        }
        out.push(th);
        last = th;
    }
    Some(out)
}

/// Step 2: homing against hard stops on a plant of the true geometry. Returns the offsets
/// found (rad) and how far each stop gave under the push (rad).
fn home(truth: &Params<f64>, enc: &Encoders, assembly: Assembly) -> Res<(Vector2<f64>, [f64; 2])> {
    let rig = FiveBar::new(*truth)?;
    let start = rig.inverse_kinematics(Vector2::from(CENTRE), WorkingMode::OUTWARD)?;
    // Both motors home counter-clockwise to stops 0.3 rad beyond the rest pose, where the
    // elbows fold in: a real rig has its stops at the ends of its range (the drawing gives
    // their angles); this one has them where the approach is known to stay clear.
    let dir = [Sign::Positive, Sign::Positive];
    let travel = 0.3;
    let stop = start + Vector2::repeat(travel);
    if !segment_clear(
        &rig,
        start,
        Vector2::new(stop.x, start.y),
        WorkingMode::OUTWARD,
        assembly,
        MARGIN,
    ) || !segment_clear(
        &rig,
        Vector2::new(stop.x - 0.05, start.y),
        Vector2::new(stop.x - 0.05, stop.y),
        WorkingMode::OUTWARD,
        assembly,
        MARGIN,
    ) {
        return Err("the homing approach passes near a singularity".into());
    }
    let stops = HardStops {
        a: Some([-PI, stop.x]),
        c: Some([-PI, stop.y]),
    };
    let mut plant =
        Plant::new(truth, start, assembly, PlantConfig::default())?.with_stops(stops)?;
    let mut homing = Homing::new(HomingConfig::new(stop, dir, HOMING_BOUND))?;
    let dt = fivebar_core::paper::CONTROL_PERIOD;
    let mut give = [0.0; 2];
    let mut phase = homing.phase();
    for _ in 0..(20.0 / dt) as usize {
        let th = active(&plant);
        let out = homing.step(enc.read(th)?, dt)?;
        if let (HomingPhase::Approach(m), HomingPhase::BackOff(_)) = (phase, out.phase) {
            let i = usize::from(m);
            give[i] = (th[i] - stop[i]) * dir[i].value::<f64>();
        }
        phase = out.phase;
        if let Some(o) = out.offsets {
            return Ok((o, give));
        }
        plant.set_torque(out.torque);
        plant.advance(5);
    }
    Err("homing did not finish in 20 s".into())
}

/// The rows of a calibration: raw readings `[θ̂1, θ̂3]` (rad) and P in the camera's frame (m).
#[derive(Default)]
struct Rows {
    theta: Vec<[f64; 2]>,
    p: Vec<[f64; 2]>,
}

/// Step 3: drives the true plant to each planned pose with a PD loop on the readings
/// corrected by the homed offsets (so that the poses land where the plan put them, clear of
/// singularities), lets it settle, and records the raw readings and the camera's P.
fn measure(
    truth: &Params<f64>,
    nominal: &FiveBar<f64>,
    plan: &PosePlan,
    assembly: Assembly,
    enc: &Encoders,
    homed: Vector2<f64>,
    camera: &mut Camera,
) -> Res<(Rows, usize)> {
    let mode = WorkingMode::OUTWARD;
    let dt = fivebar_core::paper::CONTROL_PERIOD;
    let centre = nominal.inverse_kinematics(Vector2::from(CENTRE), mode)?;
    // The plant starts at rest where the corrected readings say the centre is.
    let mut plant = Plant::new(
        truth,
        centre + enc.offset - homed,
        assembly,
        PlantConfig::default(),
    )?;
    let g = PdGains::TUNED;
    let mut pd = Pd::with_gains(
        Vector2::repeat(g.kp),
        Vector2::repeat(g.kd),
        Vector2::repeat(g.ki),
        Vector2::repeat(1.0),
        dt,
    )?;
    let mut previous = enc.read(active(&plant))? + homed;
    let mut here = centre;
    let mut rows = Rows::default();
    let mut skipped = 0;
    // One tick of the hold loop toward the reference (theta, omega, alpha).
    let mut tick = |plant: &mut Plant, r: JointPoint<f64>| -> Res<()> {
        let th = enc.read(active(plant))? + homed;
        let omega = (th - previous) / dt;
        previous = th;
        let out = pd.step(&JointState { theta: th, omega }, &r)?;
        plant.set_torque(out.torque);
        plant.advance(5);
        Ok(())
    };
    // The poses in the order the moves allow: next the nearest one a clear move reaches,
    // directly or by way of the centre or another pose.
    let mut remaining: Vec<Vector2<f64>> = plan.theta_a.iter().map(|t| Vector2::from(*t)).collect();
    let mut vias = vec![centre];
    vias.extend(remaining.iter().copied());
    while !remaining.is_empty() {
        let distance = |t: &Vector2<f64>| (t - here).map(wrap_angle).amax();
        let mut order: Vec<usize> = (0..remaining.len()).collect();
        order.sort_by(|i, k| distance(&remaining[*i]).total_cmp(&distance(&remaining[*k])));
        let direct = order
            .iter()
            .find_map(|i| leg(nominal, here, remaining[*i], mode, assembly).map(|r| (*i, r)));
        let found = direct.or_else(|| {
            order.iter().find_map(|i| {
                vias.iter().find_map(|via| {
                    let mut r = leg(nominal, here, *via, mode, assembly)?;
                    let mid = r.last().copied().unwrap_or(*via);
                    r.extend(leg(nominal, mid, remaining[*i], mode, assembly)?);
                    Some((*i, r))
                })
            })
        });
        let Some((i, route)) = found else {
            skipped = remaining.len();
            break;
        };
        let target = remaining.swap_remove(i);
        // The waypoints joined by straight segments, timed by one quintic from rest to rest,
        // slow enough to stay far from the torque limit.
        let mut points = vec![here];
        points.extend(route);
        // The target at the turn the route reaches it.
        let target = points.last().copied().unwrap_or(target);
        let length: f64 = points.windows(2).map(|w| (w[1] - w[0]).amax()).sum();
        let time = 0.3 + 1.5 * length;
        let at = |s: f64| {
            let x = s * (points.len() - 1) as f64;
            let i = (x.floor() as usize).min(points.len() - 2);
            points[i] + (points[i + 1] - points[i]) * (x - i as f64)
        };
        let n = (time / dt).ceil() as usize;
        let mut reference = here;
        for k in 1..=n {
            let u = (k as f64 * dt / time).min(1.0);
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let next = at(s);
            tick(
                &mut plant,
                JointPoint {
                    theta: next,
                    omega: (next - reference) / dt,
                    alpha: Vector2::zeros(),
                },
            )?;
            reference = next;
        }
        here = target;
        // Settle, then read the encoders and the camera at the same instant.
        let hold = JointPoint {
            theta: target,
            omega: Vector2::zeros(),
            alpha: Vector2::zeros(),
        };
        for _ in 0..120 {
            tick(&mut plant, hold)?;
        }
        let st = plant.state();
        if st.gap > 1e-4 {
            return Err("the plant's loop came apart".into());
        }
        // The simulation's own check that the plant kept its assembly on the way (a move
        // too fast near a type II singularity can carry the distal links across it).
        let th = st.theta;
        let sin24 = ((th[1] + th[3]) - (th[0] + th[2])).sin();
        if Assembly::from_sign(Sign::of(sin24)) != assembly {
            return Err("the plant changed assembly on the way to a pose".into());
        }
        let raw = enc.read(active(&plant))?;
        let p = camera.measure(st.p);
        rows.theta.push([raw.x, raw.y]);
        rows.p.push([p.x, p.y]);
    }
    Ok((rows, skipped))
}

/// Units and scale of a quantity for the tables.
fn unit(q: Quantity) -> (&'static str, f64) {
    match q {
        Quantity::OffsetA | Quantity::OffsetC | Quantity::FramePhi => ("mrad", 1e3),
        _ => ("mm", 1e3),
    }
}

/// The nominal (starting) value of a quantity.
fn nominal_value(nominal: &Params<f64>, q: Quantity) -> f64 {
    match q {
        Quantity::L1 => nominal.l1,
        Quantity::L2 => nominal.l2,
        Quantity::L3 => nominal.l3,
        Quantity::L4 => nominal.l4,
        Quantity::D => nominal.d,
        _ => 0.0,
    }
}

/// The table of a fit: nominal, truth (if known), fitted ± std, error.
fn table(
    title: &str,
    cal: &Calibration,
    nominal: &Params<f64>,
    truth: Option<&dyn Fn(Quantity) -> f64>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    match truth {
        Some(_) => {
            let _ = writeln!(
                s,
                "  {:<10} {:>5} {:>10} {:>10} {:>22} {:>9}",
                "quantity", "unit", "nominal", "truth", "fitted +- std", "error"
            );
        }
        None => {
            let _ = writeln!(
                s,
                "  {:<10} {:>5} {:>10} {:>22}",
                "quantity", "unit", "nominal", "fitted +- std"
            );
        }
    }
    for q in Quantity::ALL {
        let (u, k) = unit(q);
        let v = cal.value(q);
        let fitted = match cal.std_of(q) {
            Some(sd) => format!("{:.4} +- {:.4}", v * k, sd * k),
            None => format!("{:.4} (held)", v * k),
        };
        let n = nominal_value(nominal, q) * k;
        match truth {
            Some(t) => {
                let tv = t(q);
                let _ = writeln!(
                    s,
                    "  {:<10} {:>5} {:>10.4} {:>10.4} {:>22} {:>+9.4}",
                    q.name(),
                    u,
                    n,
                    tv * k,
                    fitted,
                    (v - tv) * k
                );
            }
            None => {
                let _ = writeln!(s, "  {:<10} {:>5} {:>10.4} {:>22}", q.name(), u, n, fitted);
            }
        }
    }
    let noise = match truth {
        Some(_) => format!(" (camera noise {:.0} um)", CAMERA_NOISE * 1e6),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "  residual RMS {:.1} um per coordinate{noise}; condition {:.1}; {} iterations",
        cal.rms * 1e6,
        cal.condition,
        cal.iterations
    );
    s
}

fn write_csv(path: &Path, rows: &Rows) -> Res<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut s = String::from(
        "# raw encoder readings theta1, theta3 (rad); P in the instrument's frame px, py (m)\n\
         theta1,theta3,px,py\n",
    );
    for (t, p) in rows.theta.iter().zip(&rows.p) {
        // `{:e}` of an f64 is its shortest exact form: the file reads back bit for bit.
        let _ = writeln!(s, "{:e},{:e},{:e},{:e}", t[0], t[1], p[0], p[1]);
    }
    std::fs::write(path, s)?;
    Ok(())
}

fn read_csv(path: &Path) -> Res<Rows> {
    let text = std::fs::read_to_string(path)?;
    let mut rows = Rows::default();
    let mut header = None;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(cols) = &header else {
            let find = |name: &str| {
                cells
                    .iter()
                    .position(|c| *c == name)
                    .ok_or_else(|| format!("{}: no column {name} in the header", path.display()))
            };
            header = Some([find("theta1")?, find("theta3")?, find("px")?, find("py")?]);
            continue;
        };
        let mut v = [0.0; 4];
        for (x, c) in v.iter_mut().zip(cols) {
            let cell = cells
                .get(*c)
                .ok_or_else(|| format!("{}:{}: too few columns", path.display(), i + 1))?;
            *x = cell
                .parse()
                .map_err(|e| format!("{}:{}: {cell:?}: {e}", path.display(), i + 1))?;
        }
        rows.theta.push([v[0], v[1]]);
        rows.p.push([v[2], v[3]]);
    }
    if header.is_none() {
        return Err(format!("{}: no header line theta1,theta3,px,py", path.display()).into());
    }
    Ok(rows)
}

/// The working mode and assembly the rig runs in: those of the rest pose on the drawing.
fn branch(nominal: &FiveBar<f64>) -> Res<(WorkingMode, Assembly)> {
    let q = nominal.ik_configuration(Vector2::from(CENTRE), WorkingMode::OUTWARD)?;
    Ok((WorkingMode::OUTWARD, q.assembly()))
}

/// `--csv PATH`: the fit of a user's data on the default rig's drawing.
fn fit_user_csv(path: &Path) -> Res<()> {
    let nominal = FiveBar::<f64>::default_rig();
    let (mode, assembly) = branch(&nominal)?;
    let rows = read_csv(path)?;
    println!("{} rows from {}", rows.theta.len(), path.display());
    let cal = calibrate(&rows.theta, &rows.p, &nominal, mode, assembly, &FitSet::ALL)?;
    print!(
        "{}",
        table(
            "Fit, all ten quantities free (raw readings):",
            &cal,
            nominal.params(),
            None
        )
    );
    Ok(())
}

/// One circle run: RMS and max of |true P - desired| (mm), and of the camera's P mapped
/// through the fitted frame against the desired (mm).
fn circle(
    truth: &Params<f64>,
    model: &Params<f64>,
    offset: Vector2<f64>,
    frame: &Frame,
    camera: &mut Camera,
) -> Res<[f64; 4]> {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.plant = *truth;
    s.model = *model;
    s.encoder_offset = offset;
    s.scene_rate = 0.0;
    let r = run(&s, None)?;
    let w = r.summary.window;
    let (mut se, mut max, mut n) = (0.0, 0.0_f64, 0);
    let ser = &r.series;
    for i in 0..ser.len() {
        if ser.t[i] < w.start - 1e-9 || ser.t[i] > w.end + 1e-9 {
            continue;
        }
        let seen = frame.to_robot(camera.measure(Vector2::new(ser.p_x[i], ser.p_y[i])));
        let e = (seen - Vector2::new(ser.pd_x[i], ser.pd_y[i])).norm();
        se += e * e;
        max = max.max(e);
        n += 1;
    }
    Ok([
        r.summary.rms_error_mm,
        r.summary.max_error_mm,
        1e3 * (se / n.max(1) as f64).sqrt(),
        1e3 * max,
    ])
}

fn simulate() -> Res<()> {
    let nominal = FiveBar::<f64>::default_rig();
    let np = *nominal.params();
    let (mode, assembly) = branch(&nominal)?;
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut err = |m: f64| rng.random_range(-m..m);

    // 1. The rig as built.
    let mut truth = np;
    truth.l1 += err(LENGTH_ERROR);
    truth.l2 += err(LENGTH_ERROR);
    truth.l3 += err(LENGTH_ERROR);
    truth.l4 += err(LENGTH_ERROR);
    truth.d += err(D_ERROR);
    let offset = Vector2::new(err(OFFSET_ERROR), err(OFFSET_ERROR));
    let cam_frame = Frame {
        x0: 0.04 + err(0.01),
        y0: -0.03 + err(0.01),
        phi: (3.0 + err(1.0)).to_radians(),
    };
    let truth_of = |q: Quantity| match q {
        Quantity::OffsetA => offset.x,
        Quantity::OffsetC => offset.y,
        Quantity::FrameX => cam_frame.x0,
        Quantity::FrameY => cam_frame.y0,
        Quantity::FramePhi => cam_frame.phi,
        q => nominal_value(&truth, q),
    };
    println!("1. The rig as built (seed {SEED}), against its drawing:");
    for q in Quantity::ALL {
        let (u, k) = unit(q);
        println!(
            "  {:<10} {:>5} nominal {:>9.4}  true {:>9.4}  ({:+.4})",
            q.name(),
            u,
            nominal_value(&np, q) * k,
            truth_of(q) * k,
            (truth_of(q) - nominal_value(&np, q)) * k
        );
    }
    let enc = Encoders {
        enc: Encoder::default(),
        offset,
    };
    let count = enc.enc.resolution::<f64>();

    // 2. Homing.
    let (homed, give) = home(&truth, &enc, assembly)?;
    println!(
        "\n2. Homing against hard stops ({HOMING_BOUND} N m push, 32,000 counts/rev, 1 count = {:.4} mrad):",
        count * 1e3
    );
    println!(
        "  {:<8} {:>10} {:>10} {:>10} {:>9}  {:>10}",
        "motor", "true mrad", "homed mrad", "error mrad", "counts", "stop gave"
    );
    for (i, name) in ["A", "C"].iter().enumerate() {
        let e = homed[i] - offset[i];
        println!(
            "  {:<8} {:>10.4} {:>10.4} {:>+10.4} {:>+9.3}  {:>7.1e} rad{}",
            name,
            offset[i] * 1e3,
            homed[i] * 1e3,
            e * 1e3,
            e / count,
            give[i],
            if e.abs() <= count + give[i].abs() {
                ""
            } else {
                "  (beyond one count + the stop's give)"
            }
        );
    }

    // 3. Poses and measurements.
    let plan = plan_poses(
        &nominal,
        POSES,
        mode,
        assembly,
        MARGIN,
        CAMERA_NOISE,
        &FitSet::ALL,
    )?;
    let mut camera = Camera {
        frame: cam_frame,
        rng: ChaCha8Rng::seed_from_u64(SEED + 1),
    };
    let (rows, skipped) = measure(&truth, &nominal, &plan, assembly, &enc, homed, &mut camera)?;
    println!(
        "\n3. {} poses planned on the drawing (margin {MARGIN}, condition {:.1}); {} measured{}: \
         PD on the homed-corrected readings drives the plant to each, the raw readings and the \
         camera ({} um noise; frame shifted and turned) are recorded.",
        plan.theta_a.len(),
        plan.condition,
        rows.theta.len(),
        if skipped > 0 {
            format!(", {skipped} skipped (no clear move)")
        } else {
            String::new()
        },
        CAMERA_NOISE * 1e6
    );
    println!("  expected std from the plan (camera noise only):");
    for q in Quantity::ALL {
        if let Some(sd) = plan.expected_std_of(q) {
            let (u, k) = unit(q);
            print!(" {} {:.4} {u};", q.name(), sd * k);
        }
    }
    println!();

    // 4. The fits.
    let all = calibrate(&rows.theta, &rows.p, &nominal, mode, assembly, &FitSet::ALL)?;
    println!();
    print!(
        "{}",
        table(
            "4a. Fit, all ten quantities free (raw readings):",
            &all,
            &np,
            Some(&truth_of)
        )
    );
    let corrected: Vec<[f64; 2]> = rows
        .theta
        .iter()
        .map(|t| [t[0] + homed.x, t[1] + homed.y])
        .collect();
    let held_set = FitSet {
        offsets: false,
        ..FitSet::ALL
    };
    let mut held = calibrate(&corrected, &rows.p, &nominal, mode, assembly, &held_set)?;
    // The readings were corrected by the homed offsets: those are the offsets it holds.
    held.offsets = homed;
    println!();
    print!(
        "{}",
        table(
            "4b. Fit with the offsets held at the homed values (readings corrected by them):",
            &held,
            &np,
            Some(&truth_of)
        )
    );
    let worst = |cal: &Calibration| {
        let mut w = [0.0_f64; 3];
        for q in Quantity::ALL {
            let e = (cal.value(q) - truth_of(q)).abs();
            let i = match q {
                Quantity::OffsetA | Quantity::OffsetC | Quantity::FramePhi => 1,
                Quantity::FrameX | Quantity::FrameY => 2,
                _ => 0,
            };
            w[i] = w[i].max(e);
        }
        w
    };
    println!(
        "  The residual holds the camera's noise and the encoders' rounding (a count is {:.0} um \
         of P at 0.25 m, {:.0} um RMS rounded), so it sits above {:.0} um.",
        count * 0.25 * 1e6,
        count * 0.25 / 12f64.sqrt() * 1e6,
        CAMERA_NOISE * 1e6
    );
    for (name, cal) in [("all free", &all), ("offsets held", &held)] {
        let w = worst(cal);
        println!(
            "  {name}: worst error lengths/d {:.4} mm (target 0.05), angles {:.4} mrad (target 0.3), \
             frame origin {:.4} mm (target 0.05)",
            w[0] * 1e3,
            w[1] * 1e3,
            w[2] * 1e3
        );
    }

    // The user's path: the same data through a CSV file.
    let path = Path::new(CSV_PATH);
    write_csv(path, &rows)?;
    let back = read_csv(path)?;
    let again = calibrate(&back.theta, &back.p, &nominal, mode, assembly, &FitSet::ALL)?;
    let diff = Quantity::ALL
        .into_iter()
        .map(|q| (again.value(q) - all.value(q)).abs())
        .fold(0.0, f64::max);
    println!(
        "\n  {} rows written to {CSV_PATH} and read back: the fit of the file differs from 4a by {diff:.1e} at most \
         (`--csv {CSV_PATH}` prints its table).",
        back.theta.len()
    );
    if back.theta != rows.theta || back.p != rows.p {
        return Err("the CSV did not read back exactly".into());
    }

    // 5. The circle.
    println!(
        "\n5. The paper's circle (0.1 m at 0.3142 m/s, 3 scored turns), computed torque, on the true plant:"
    );
    println!(
        "  {:<42} {:>9} {:>9}   {:>9} {:>9}",
        "controller's geometry", "true RMS", "true max", "cam RMS", "cam max"
    );
    // The fitted rig: the fitted lengths and d, the drawing's inertial terms.
    let calibrated = *all.rig.params();
    let cases = [
        ("nominal drawing, readings uncorrected", np, offset),
        // Readings corrected by the fitted offsets: reading + o_fit = true - (o - o_fit),
        // which the scenario expresses as an encoder offset of o - o_fit.
        (
            "calibrated (4a), readings corrected",
            calibrated,
            offset - all.offsets,
        ),
        (
            "exact geometry, exact zeros (reference)",
            truth,
            Vector2::zeros(),
        ),
    ];
    let mut rms = Vec::new();
    for (name, model, off) in cases {
        let e = circle(&truth, &model, off, &all.frame, &mut camera)?;
        println!(
            "  {:<42} {:>9.4} {:>9.4}   {:>9.4} {:>9.4}",
            name, e[0], e[1], e[2], e[3]
        );
        rms.push(e[0]);
    }
    println!(
        "  (mm; true: the plant's P against the desired, both in the robot frame; cam: the camera's \
         P mapped through the fitted frame (4a) against the desired)"
    );
    println!(
        "  calibrated / exact RMS: {:.2} (target <= 2); nominal / calibrated: {:.0}x",
        rms[1] / rms[2],
        rms[0] / rms[1]
    );

    println!(
        "\nOn a real rig:
  - Home the encoders against the hard stops first (the offsets it finds are the fit's check;
    they are only as good as the stops' angles on the drawing: the simulation knows them).
  - Measure P with an outside instrument (camera, probe, laser tracker) at the poses
    `plan_poses` gives for your drawing: {POSES} poses identify all ten quantities with room to
    spare (the fit needs at least 6); let the rig settle and record the raw encoder readings
    and the instrument's P at the same instant.
  - Save them as CSV, one pose a line, a header `theta1,theta3,px,py`: raw readings in rad
    (as the encoders give them, no offset applied), P in the instrument's frame in m;
    `#` starts a comment line. Then: cargo run --release --example calibrate -- --csv PATH
  - Give the controller the fitted lengths and d, and add the fitted offsets to the
    readings (true angle = reading + offset)."
    );
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [] => simulate(),
        [flag, path] if flag == "--csv" => fit_user_csv(Path::new(path)),
        _ => Err("usage: calibrate [--csv PATH]".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
