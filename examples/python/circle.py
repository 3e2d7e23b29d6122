"""The paper's experiment from Python: PD against computed torque on the 0.1 m circle.

Runs both controllers on the rapier plant of the default rig (400 Hz control, 1 N m limit,
32,000-count encoders), prints the table the Rust example prints, writes one MCAP log per
run, and saves the paper's Fig. 6 and 7 (desired and actual circle for each controller)
plus the tracking error and the torques against time.

    python examples/python/circle.py [--out docs/img] [--logs runs/python]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import fivebar  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="where the PNGs go")
    ap.add_argument("--logs", type=Path, default=ROOT / "runs" / "python", help="where the MCAP logs go")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    args.logs.mkdir(parents=True, exist_ok=True)

    runs = {}
    for label, gains in (("PD", fivebar.PdGains()), ("Computed torque", fivebar.ComputedTorqueGains())):
        scenario = fivebar.Scenario.paper(gains)
        log = args.logs / f"circle-{gains.name.lower()}.mcap"
        runs[label] = fivebar.simulate(scenario, log=log)

    print(f"{'controller':<16} {'RMS error mm':>12} {'max error mm':>12} {'peak torque N m':>16} {'saturated':>10}")
    for label, run in runs.items():
        m = run.summary
        print(
            f"{label:<16} {m.rms_error_mm:12.4f} {m.max_error_mm:12.4f} "
            f"{m.peak_torque:16.3f} {m.saturation_fraction:10.3f}"
        )
    for label, run in runs.items():
        print(f"log ({label}): {run.log}")

    fig6_7(runs, args.out / "python-circle-paths.png")
    error_and_torque(runs, args.out / "python-circle-error-torque.png")


def scored(run):
    s, (t0, t1) = run.series, run.summary.window
    return (s.t >= t0) & (s.t <= t1)


def fig6_7(runs, path: Path) -> None:
    """Desired and actual circle per controller, the error magnified alike for both."""
    worst = max(run.series.error[scored(run)].max() for run in runs.values())
    radius = runs["PD"].scenario.trajectory.diameter / 2
    # Magnify so that the larger error shows as about a third of the radius (1-2-5 steps).
    target = 0.3 * radius / worst
    steps = [m * 10**k for k in range(-1, 7) for m in (1, 2, 5)]
    gain = max([g for g in steps if g <= target] or [1])
    fig, axes = plt.subplots(1, 2, figsize=(10, 5), sharex=True, sharey=True)
    for ax, (label, run) in zip(axes, runs.items()):
        s, k = run.series, scored(run)
        ax.plot(1e3 * s.pd_x[k], 1e3 * s.pd_y[k], color="0.6", lw=3, label="desired")
        ax.plot(
            1e3 * (s.pd_x[k] + gain * (s.p_x[k] - s.pd_x[k])),
            1e3 * (s.pd_y[k] + gain * (s.p_y[k] - s.pd_y[k])),
            color="C3" if label == "PD" else "C0",
            lw=1,
            label=f"actual (error x{gain:g})",
        )
        m = run.summary
        ax.set_title(f"{label}: RMS {m.rms_error_mm:.3f} mm, max {m.max_error_mm:.3f} mm")
        ax.set_xlabel("x (mm)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("y (mm)")
    fig.suptitle("The paper's circle (Fig. 6 and 7): 0.1 m at 0.3142 m/s, 400 Hz, default rig")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


def error_and_torque(runs, path: Path) -> None:
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for label, run in runs.items():
        s = run.series
        color = "C3" if label == "PD" else "C0"
        axes[0].plot(s.t, 1e3 * s.error, color=color, lw=0.8, label=label)
        axes[1].plot(s.t, s.tau1, color=color, lw=0.8, label=label)
        axes[2].plot(s.t, s.tau3, color=color, lw=0.8, label=label)
    t0, t1 = runs["PD"].summary.window
    for ax in axes:
        ax.axvspan(t0, t1, color="0.9", zorder=0)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("tracking error (mm)")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("torque at A (N m)")
    axes[2].set_ylabel("torque at C (N m)")
    axes[2].set_xlabel("time (s); shaded: scored window")
    fig.suptitle("Tracking error and motor torques against time")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
