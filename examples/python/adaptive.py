"""Adaptive computed torque learning a heavier rig on the paper's circle.

The plant is the default rig with a 0.15 kg payload at P and distal links 20 % heavier,
integrated in numpy with RK4 on the core's closed-chain forward dynamics
(``FiveBar.forward_dynamics``), the torque held over each 400 Hz control period. Its angles
are read exactly, and then through a 32,000-count encoder and a 100 Hz tracking observer,
as on the rig. The adaptive law starts from the nominal default rig; computed torque on
the nominal and on the true rig are run alongside for reference. Saves the base-parameter
estimates (relative to the plant's true values) and the tracking error against time, one
column per sensing.

    python examples/python/adaptive.py [--out docs/img] [--duration 20] [--counts 32000]
"""

import argparse
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import fivebar  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
RATE = fivebar.Scenario.paper().control_rate  # the paper's control rate, Hz
SUBSTEPS = 4  # RK4 steps per control period


def heavier(rig: fivebar.FiveBar) -> fivebar.FiveBar:
    """The plant: 0.15 kg at P, links 2 and 4 with 20 % more mass and inertia."""
    m, J = list(rig.m), list(rig.J)
    for i in (1, 3):
        m[i] *= 1.2
        J[i] *= 1.2
    return rig.replace(payload=0.15, m=m, J=J)


def run(plant, law, traj, duration, counts, on_step=None):
    """Closed loop on the RK4 plant; returns times, tracking errors of P (m) and, if
    ``on_step`` is given, what it returns each tick."""
    dt = 1.0 / RATE
    h = dt / SUBSTEPS
    asm = traj.assembly
    encoder = fivebar.Encoder(counts) if counts > 0 else None
    observer = fivebar.TrackingObserver(dt, 100.0)
    theta, _, _ = traj.sample(0.0)
    x = np.concatenate([theta, np.zeros(2)])

    def f(x, tau):
        return np.concatenate([x[2:], plant.forward_dynamics(x[:2], x[2:], tau, asm)])

    steps = int(round(duration * RATE))
    t = np.arange(steps) * dt
    err = np.empty(steps)
    extra = []
    for k in range(steps):
        measured = encoder.angle(encoder.counts(x[:2])) if encoder else x[:2].copy()
        if k == 0:
            observer.reset_to(measured, np.zeros(2))
            omega = np.zeros(2)
        else:
            _, omega = observer.update(measured)
        th_d, om_d, _ = traj.sample(t[k])
        # The feed-forward half a period ahead, as the simulator's default.
        _, _, al_d = traj.sample(min(t[k] + 0.5 * dt, traj.duration))
        tau = law.step(measured, omega, th_d, om_d, al_d).torque
        p, _ = plant.forward_kinematics(x[:2], asm)
        p_d, _, _ = traj.task(t[k])
        err[k] = np.linalg.norm(p_d - p)
        if on_step is not None:
            extra.append(on_step(law))
        for _ in range(SUBSTEPS):
            k1 = f(x, tau)
            k2 = f(x + 0.5 * h * k1, tau)
            k3 = f(x + 0.5 * h * k2, tau)
            k4 = f(x + h * k3, tau)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return t, err, np.array(extra)


def per_second_rms(t, e):
    secs = np.floor(t).astype(int)
    return np.array([np.sqrt(np.mean(e[secs == s] ** 2)) for s in range(secs.max() + 1)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="where the PNG goes")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated time, s")
    ap.add_argument(
        "--counts",
        type=int,
        default=fivebar.Encoder().counts_per_rev,
        help="encoder counts/rev of the second column (0: none; default the paper's)",
    )
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    nominal = fivebar.FiveBar.default()
    plant = heavier(nominal)
    traj = fivebar.JointTrajectory(nominal, fivebar.Circle.paper(args.duration), margin=0.05, step=1e-3)
    # The plant's true base parameters: the prior of a law built on the plant itself.
    truth = fivebar.AdaptiveComputedTorque(plant).prior_parameters

    cases = [("exact angles", 0)]
    if args.counts:
        cases.append((f"{args.counts:,} counts/rev", args.counts))
    fig, axes = plt.subplots(2, len(cases), figsize=(6 * len(cases), 7), sharex=True, squeeze=False)
    for col, (label, counts) in enumerate(cases):
        adaptive = fivebar.AdaptiveComputedTorque(nominal, dt=1.0 / RATE)
        t, e_ad, est = run(
            plant, adaptive, traj, args.duration, counts, lambda law: law.base_parameters
        )
        _, e_nom, _ = run(plant, fivebar.ComputedTorque(nominal), traj, args.duration, counts)
        _, e_ex, _ = run(plant, fivebar.ComputedTorque(plant), traj, args.duration, counts)

        names = adaptive.base_names
        print(f"{label}:")
        print(f"  {'base parameter':<15} {'prior':>11} {'final':>11} {'true':>11} {'final error':>12}")
        for i, n in enumerate(names):
            print(
                f"  {n:<15} {adaptive.prior_parameters[i]:11.4e} {est[-1, i]:11.4e} {truth[i]:11.4e}"
                f" {100 * (est[-1, i] - truth[i]) / truth[i]:+11.2f} %"
            )
        rms = {
            "CT, nominal model": per_second_rms(t, e_nom) * 1e3,
            "adaptive CT": per_second_rms(t, e_ad) * 1e3,
            "CT, exact model": per_second_rms(t, e_ex) * 1e3,
        }
        print("  RMS error of P per second (mm):")
        for k, v in rms.items():
            print(f"    {k:<18}", " ".join(f"{x:.4f}" for x in v))

        ax1, ax2 = axes[0, col], axes[1, col]
        for i, n in enumerate(names):
            ax1.plot(t, est[:, i] / truth[i], label=n)
        ax1.axhline(1.0, color="k", lw=0.8, ls="--")
        ax1.set_ylabel("estimate / true value")
        ax1.set_title(f"Adaptive CT, default-rig prior; {label}")
        ax1.legend(ncol=5, fontsize=7, loc="lower right")
        secs = np.arange(len(rms["adaptive CT"])) + 0.5
        for (k, v), style in zip(rms.items(), ("C3-", "C0-o", "C2-")):
            ax2.semilogy(secs, v, style, ms=3, label=k)
        ax2.set_xlabel("t (s)")
        ax2.set_ylabel("RMS error of P per second (mm)")
        ax2.legend(fontsize=8)
        ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(
        "The paper's circle on a plant with +0.15 kg at P and distal links +20 % "
        "(RK4 on the core's dynamics)"
    )
    fig.tight_layout()
    path = args.out / "adaptive.png"
    fig.savefig(path, dpi=110)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
