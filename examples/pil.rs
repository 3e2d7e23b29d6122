//! Processor in the loop: the paper's circle on the rapier plant, with the whole control
//! tick (`fivebar_core::Tick`, f32) running on an emulated Cortex-M4F (QEMU mps2-an386) and
//! talking to the plant over its UART, in lockstep: plant → encoder counts → UART → firmware
//! tick → torques → plant. Prints the row of `examples/circle.rs` for the computed-torque
//! law three ways: in the simulator's runner (f64), with the same f32 tick on the host, and
//! on the chip; and the largest difference between the chip's torques and the host's f32
//! tick fed the same counts.
//!
//! Needs QEMU (`apt-get install qemu-system-arm`) and the target
//! (`rustup target add thumbv7em-none-eabihf`); builds the firmware (`fw/`, bin `pil`)
//! itself unless `FIVEBAR_PIL_IMAGE` names an image.
//!
//! `cargo run --release --example pil`

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Circle, ComputedTorque, Encoder, FiveBar, JointTrajectory, PATH_MARGIN, Rates, Tick,
    TrackingObserver, paper,
};
use fivebar_sim::log::RunLog;
use fivebar_sim::{
    ControllerSpec, DIVERGED_GAP, Plant, PlantConfig, Sample, Scenario, Series, Summary,
    TrajectorySpec, run, summarize,
};

/// Full-speed turns scored, as in `examples/circle.rs`.
const SCORED_TURNS: u32 = 8;
/// Where the chip's run is logged.
const LOG: &str = "runs/pil.mcap";

/// A frame that does not arrive within this is a hung emulator.
const FRAME_TIMEOUT: Duration = Duration::from_secs(10);

/// One tick's answer: torques (N m) and flags (1 degraded, 2 and 4 saturated, 8 error).
type Answer = (Vector2<f64>, u8);

/// The f32 tick the firmware runs, built the same way on the host (`fw/src/eval.rs`).
type Tick32 = Tick<f32, JointTrajectory<f32, Circle<f32>>, ComputedTorque<f32>>;

fn host_tick(s: &Scenario, duration: f64) -> Result<Tick32, String> {
    let dt = paper::CONTROL_PERIOD;
    let path = JointTrajectory::new(
        FiveBar::<f32>::default_rig(),
        Circle::paper(duration as f32),
        s.mode,
        PATH_MARGIN as f32,
        (dt * 0.5) as f32,
    )
    .map_err(|e| e.to_string())?;
    let (wn, zeta, limit) = (
        paper::CT_NATURAL_FREQUENCY,
        paper::CT_DAMPING,
        paper::TORQUE_LIMIT,
    );
    let ct = ComputedTorque::new(
        FiveBar::default_rig(),
        path.assembly(),
        wn as f32,
        zeta as f32,
        limit as f32,
    )
    .map_err(|e| e.to_string())?;
    let obs = TrackingObserver::new(dt as f32, paper::OBSERVER_BANDWIDTH_HZ as f32)
        .map_err(|e| e.to_string())?;
    Tick::new(
        Encoder::default(),
        Rates::Observer(obs),
        path,
        ct,
        dt as f32,
        0.5,
    )
    .map_err(|e| e.to_string())
}

fn answer_of(o: &fivebar_core::TickOutput<f32>) -> Answer {
    let s = o.status;
    let flags = u8::from(s.degraded)
        | (u8::from(s.saturated[0]) << 1)
        | (u8::from(s.saturated[1]) << 2)
        | (u8::from(s.error.is_some()) << 3);
    (
        Vector2::new(f64::from(o.torque.x), f64::from(o.torque.y)),
        flags,
    )
}

/// The closed loop of the simulator's runner with `control` as the tick: the plant at rest
/// at the path's start, counts read at each tick, the torque held for `substeps` steps.
fn closed_loop(
    s: &Scenario,
    control: &mut dyn FnMut(u64, [i64; 2]) -> Result<Answer, String>,
    log: Option<&std::path::Path>,
) -> Result<Summary, String> {
    let model = FiveBar::new(s.model).map_err(|e| e.to_string())?;
    let TrajectorySpec::Circle(circle) = s.trajectory else {
        return Err("the PIL run follows the circle".into());
    };
    let dt = s.control_period();
    let path = JointTrajectory::new(model, circle, s.mode, s.path_margin, dt * 0.5)
        .map_err(|e| e.to_string())?;
    let start = path.sample(0.0).map_err(|e| e.to_string())?;
    let config = PlantConfig {
        dt: s.physics_step(),
        solver_iterations: s.solver_iterations,
    };
    let mut plant =
        Plant::new(&s.plant, start.theta, path.assembly(), config).map_err(|e| e.to_string())?;
    let enc = Encoder::new(s.encoder_counts).map_err(|e| e.to_string())?;
    let steps = s.steps();
    let mut series = Series::default();
    let mut log = match log {
        Some(p) => Some(RunLog::create(p, s).map_err(|e| e.to_string())?),
        None => None,
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        let state = plant.state();
        if state.gap.is_nan() || state.gap > DIVERGED_GAP {
            return Err(format!("the plant came apart at t = {t:.3} s"));
        }
        let count = |x: f64| enc.counts(x).map_err(|e| e.to_string());
        let counts = [count(state.theta[0])?, count(state.theta[1])?];
        let (tau, flags) = control(k as u64, counts)?;
        let pd = path.task(t).p;
        series.t.push(t);
        series.error.push((pd - state.p).norm());
        series.tau1.push(tau.x);
        series.tau3.push(tau.y);
        series.degraded.push(flags & 1 != 0);
        series.saturated1.push(flags & 2 != 0);
        series.saturated3.push(flags & 4 != 0);
        series.gap.push(state.gap);
        if let Some(l) = log.as_mut() {
            // The chip answers with torques and flags only: its rate estimate and the law's
            // demand before saturation are not on the wire, so those columns hold the
            // applied torque and zero rates.
            let sample = Sample {
                t,
                theta1: state.theta[0],
                theta3: state.theta[1],
                theta2: state.theta[2],
                theta4: state.theta[3],
                theta1_meas: enc.angle(counts[0]),
                theta3_meas: enc.angle(counts[1]),
                omega1: state.omega[0],
                omega3: state.omega[1],
                tau1_cmd: tau.x,
                tau3_cmd: tau.y,
                tau1: tau.x,
                tau3: tau.y,
                pd_x: pd.x,
                pd_y: pd.y,
                p_x: state.p.x,
                p_y: state.p.y,
                error: (pd - state.p).norm(),
                degraded: flags & 1 != 0,
                saturated1: flags & 2 != 0,
                saturated3: flags & 4 != 0,
                gap: state.gap,
                ..Sample::default()
            };
            l.write(&sample).map_err(|e| e.to_string())?;
        }
        if flags & 8 != 0 {
            return Err(format!("the tick reported an error at t = {t:.3} s"));
        }
        if k + 1 < steps {
            plant.set_torque(tau);
            plant.advance(s.substeps);
        }
    }
    if let Some(l) = log {
        l.finish().map_err(|e| e.to_string())?;
    }
    Ok(summarize(&series, s.score))
}

/// The emulated chip: QEMU with the PIL image, UART0 on its stdin and stdout.
struct Chip {
    child: Child,
    stdin: std::process::ChildStdin,
    frames: mpsc::Receiver<Vec<u8>>,
}

impl Chip {
    fn start(image: &PathBuf, duration: f64) -> Result<Self, String> {
        let mut child = Command::new("qemu-system-arm")
            .args(["-cpu", "cortex-m4", "-machine", "mps2-an386"])
            .args(["-display", "none", "-monitor", "none", "-serial", "stdio"])
            .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
            .arg(image)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start qemu-system-arm: {e}"))?;
        let mut stdin = child.stdin.take().ok_or("no stdin")?;
        let mut stdout = child.stdout.take().ok_or("no stdout")?;
        let (tx, frames) = mpsc::channel();
        // Frames: one ready byte, then 9 bytes a tick.
        std::thread::spawn(move || {
            let mut ready = [0u8; 1];
            if stdout.read_exact(&mut ready).is_err() || tx.send(ready.to_vec()).is_err() {
                return;
            }
            let mut buf = [0u8; 9];
            while stdout.read_exact(&mut buf).is_ok() {
                if tx.send(buf.to_vec()).is_err() {
                    return;
                }
            }
        });
        stdin
            .write_all(&duration.to_le_bytes())
            .and_then(|()| stdin.flush())
            .map_err(|e| e.to_string())?;
        let mut chip = Self {
            child,
            stdin,
            frames,
        };
        match chip.frame()?.as_slice() {
            [b'R'] => Ok(chip),
            other => Err(format!("the firmware did not start: {other:?}")),
        }
    }

    fn frame(&mut self) -> Result<Vec<u8>, String> {
        self.frames
            .recv_timeout(FRAME_TIMEOUT)
            .map_err(|_| "no answer from the firmware (timed out)".to_string())
    }

    fn tick(&mut self, k: u64, counts: [i64; 2]) -> Result<Answer, String> {
        let narrow = |n: i64| i32::try_from(n).map_err(|_| "count beyond i32".to_string());
        let k = u32::try_from(k).map_err(|_| "tick index beyond u32")?;
        let mut msg = Vec::with_capacity(12);
        msg.extend_from_slice(&k.to_le_bytes());
        msg.extend_from_slice(&narrow(counts[0])?.to_le_bytes());
        msg.extend_from_slice(&narrow(counts[1])?.to_le_bytes());
        self.stdin
            .write_all(&msg)
            .and_then(|()| self.stdin.flush())
            .map_err(|e| e.to_string())?;
        let f = self.frame()?;
        let word = |i: usize| f32::from_le_bytes([f[i], f[i + 1], f[i + 2], f[i + 3]]);
        Ok((Vector2::new(f64::from(word(0)), f64::from(word(4))), f[8]))
    }

    /// Ends the firmware's loop; true if QEMU then exits with status 0.
    fn finish(mut self) -> bool {
        let mut end = u32::MAX.to_le_bytes().to_vec();
        end.extend_from_slice(&[0; 8]);
        let _ = self.stdin.write_all(&end).and_then(|()| self.stdin.flush());
        for _ in 0..50 {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status.success();
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = self.child.kill();
        false
    }
}

impl Drop for Chip {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn image() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("FIVEBAR_PIL_IMAGE") {
        return Ok(PathBuf::from(p));
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| root.join("target"), PathBuf::from)
        .join("fw");
    eprintln!("building the PIL firmware (fw/, bin pil)...");
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--quiet", "--release", "--bin", "pil"])
        .current_dir(root.join("fw"))
        .env("CARGO_TARGET_DIR", &target)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("the firmware build failed (rustup target add thumbv7em-none-eabihf?)".into());
    }
    Ok(target.join("thumbv7em-none-eabihf/release/pil"))
}

fn row(name: &str, m: &Summary) {
    println!(
        "| {name} | {:.4} | {:.4} | {:.3} | {:.1} % |",
        m.rms_error_mm,
        m.max_error_mm,
        m.peak_torque,
        100.0 * m.saturation_fraction
    );
}

fn main() -> ExitCode {
    if Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        eprintln!(
            "qemu-system-arm is not installed: apt-get install qemu-system-arm (Debian, \
             Ubuntu), or your system's QEMU package with the Arm system emulator"
        );
        return ExitCode::from(2);
    }
    match pil() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn pil() -> Result<bool, String> {
    let s = Scenario::circle(ControllerSpec::COMPUTED_TORQUE, SCORED_TURNS);
    let TrajectorySpec::Circle(circle) = s.trajectory else {
        return Err("the paper's scenario is a circle".into());
    };
    let image = image()?;

    let runner = run(&s, None).map_err(|e| e.to_string())?.summary;

    let mut host = host_tick(&s, circle.duration)?;
    let host_run = closed_loop(
        &s,
        &mut |k, counts| Ok(answer_of(&host.step(k, counts))),
        None,
    )?;

    let mut chip = Chip::start(&image, circle.duration)?;
    // The host's f32 tick fed the chip's counts, to compare torques tick by tick.
    let mut shadow = host_tick(&s, circle.duration)?;
    let (mut worst, mut identical, mut ticks) = (0.0f64, 0usize, 0usize);
    std::fs::create_dir_all("runs").map_err(|e| e.to_string())?;
    let log = std::path::Path::new(LOG);
    let chip_run = closed_loop(
        &s,
        &mut |k, counts| {
            let got = chip.tick(k, counts)?;
            let (want, _) = answer_of(&shadow.step(k, counts));
            worst = worst.max((got.0 - want).amax());
            identical += usize::from(got.0 == want);
            ticks += 1;
            Ok(got)
        },
        Some(log),
    );
    let clean_exit = chip.finish();
    let chip_run = chip_run?;

    println!(
        "Paper's circle on the rapier plant, computed torque (wn 50 rad/s, zeta 1), observer \
         100 Hz, {} Hz control; {SCORED_TURNS} scored turns, t = {:.3}..{:.3} s.\n",
        s.control_rate, chip_run.window.start, chip_run.window.end
    );
    println!("| tick | RMS error (mm) | max error (mm) | peak torque (N m) | saturated |");
    println!("|---|---|---|---|---|");
    row("simulator runner, f64", &runner);
    row("host, f32 Tick", &host_run);
    row("Cortex-M4F on QEMU, f32 Tick (PIL)", &chip_run);
    println!(
        "\nChip against the host's f32 tick on the same counts: {identical} of {ticks} ticks \
         bit-identical, largest torque difference {worst:.2e} N m."
    );
    println!("The PIL run's log: {LOG}");
    if !clean_exit {
        eprintln!("the firmware did not exit cleanly");
    }
    Ok(clean_exit)
}
