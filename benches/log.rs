//! What a log costs: the paper's circle for ten simulated seconds, once without a log and
//! once writing its MCAP (the default scene rate), so the two medians give the logged run's
//! speed against the bare one. Ten seconds, so that the file's fixed part (schemas, summary)
//! weighs as it does in a real run.

use criterion::{Criterion, Throughput};
use fivebar_sim::{ControllerSpec, Scenario, ScoreWindow, run};

/// Simulated time per run, s.
const SIMULATED: f64 = 10.0;

pub fn bench(c: &mut Criterion) {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = SIMULATED;
    s.score = ScoreWindow {
        start: 0.0,
        end: SIMULATED,
    };
    let dir = std::env::temp_dir().join(format!("fivebar-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("ten_seconds.mcap");
    // A run that fails early would time nothing worth reading.
    run(&s, Some(&path)).expect("the logged run completes");
    let mut g = c.benchmark_group("log");
    g.sample_size(10);
    // Elements are simulated seconds, so the real-time factor reads as for `simulation`.
    g.throughput(Throughput::Elements(SIMULATED as u64));
    g.bench_function("ten_seconds_ct_unlogged", |b| b.iter(|| run(&s, None)));
    g.bench_function("ten_seconds_ct_logged", |b| b.iter(|| run(&s, Some(&path))));
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}
