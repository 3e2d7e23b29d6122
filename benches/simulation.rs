//! The simulator: one second of closed-loop tracking of the paper's circle at the default
//! rates, from the scenario to the summary (plant set-up and path check included). The
//! throughput is in simulated seconds per wall-clock second: the real-time factor.

use criterion::{Criterion, Throughput};
use fivebar_sim::{ControllerSpec, Scenario, ScoreWindow, run};

/// Simulated time per run, s.
const SIMULATED: f64 = 1.0;

fn one_second(controller: ControllerSpec) -> Scenario {
    let mut s = Scenario::paper(controller);
    s.duration = SIMULATED;
    s.score = ScoreWindow {
        start: 0.0,
        end: SIMULATED,
    };
    s
}

pub fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulation");
    // One run takes milliseconds: ten samples already pin the median down.
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    for (name, controller) in [
        ("one_second_ct", ControllerSpec::COMPUTED_TORQUE),
        ("one_second_pd", ControllerSpec::PD),
    ] {
        let scenario = one_second(controller);
        // A run that fails early would time nothing worth reading.
        run(&scenario, None).expect("the one-second run completes");
        g.bench_function(name, |b| b.iter(|| run(&scenario, None)));
    }
    g.finish();
}
