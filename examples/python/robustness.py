"""Robustness of the control laws to an uncertain plant, with fivebar.simulate_many.

Draws ``--cases`` random plants around the default rig (seeded numpy generator): a payload
of 0-0.3 kg at P, every link mass, link inertia and rotor inertia scaled by a factor in
[0.8, 1.2], viscous friction 0-0.01 N m s/rad and Coulomb friction 0-0.02 N m at each motor,
and encoders of 8192, 16384 or 32000 counts per revolution. Each plant runs the paper's
circle under PD, PID, computed torque (CT), CT with integral action (CT+I) and adaptive
CT, every law with its tuned gains and the nominal rig as its model (the adaptive law's
prior). Prints the median and 95th percentile RMS tracking error per law, the failures and
the wall time, and draws the cumulative distributions to ``--out``/robustness.png.

    python examples/python/robustness.py [--cases 1000] [--engine local|dask|ray] [--out docs/img]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import fivebar

LAWS = {
    "PD": "pd",
    "PID": "pid",
    "CT": "computed_torque",
    "CT+I": "computed_torque_integral",
    "Adaptive CT": "adaptive",
}
ENCODERS = (8192, 16384, 32000)
OUT = Path(__file__).resolve().parents[2] / "docs" / "img"


def random_plant(rng: np.random.Generator, nominal: fivebar.FiveBar) -> fivebar.FiveBar:
    def scaled(values):
        return tuple(float(v) * rng.uniform(0.8, 1.2) for v in values)

    return nominal.replace(
        payload=rng.uniform(0.0, 0.3),
        m=scaled(nominal.m),
        J=scaled(nominal.J),
        rotor=scaled(nominal.rotor),
        viscous=tuple(rng.uniform(0.0, 0.01, 2)),
        coulomb=tuple(rng.uniform(0.0, 0.02, 2)),
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000, help="random plants")
    ap.add_argument("--engine", choices=("local", "dask", "ray"), default="local")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--out", type=Path, default=OUT, help="directory of robustness.png")
    args = ap.parse_args()

    rng = np.random.default_rng(args.seed)
    nominal = fivebar.FiveBar.default()
    base = {name: fivebar.Scenario.paper(kind) for name, kind in LAWS.items()}
    scenarios, labels = [], []
    for _ in range(args.cases):
        plant = random_plant(rng, nominal)
        counts = int(rng.choice(ENCODERS))
        for name, s in base.items():
            scenarios.append(s.replace(plant=plant, encoder_counts=counts))
            labels.append(name)

    with fivebar.study_engine(args.engine) as executor:
        t0 = time.perf_counter()
        table = fivebar.simulate_many(scenarios, executor=executor)
        wall = time.perf_counter() - t0
    table["law"] = labels

    print(f"{args.cases} random plants x {len(LAWS)} laws on the paper's circle ({args.engine})")
    print(f"{'law':<12} {'median RMS mm':>14} {'p95 RMS mm':>11} {'max RMS mm':>11} {'failed':>7}")
    for name in LAWS:
        rows = table[table["law"] == name]
        ok = rows["rms_error_mm"][rows["error"].isna()].to_numpy()
        med, p95, worst = (np.percentile(ok, q) for q in (50, 95, 100)) if len(ok) else (np.nan,) * 3
        print(f"{name:<12} {med:>14.4f} {p95:>11.4f} {worst:>11.4f} {len(rows) - len(ok):>7}")
    for err in sorted(set(table["error"].dropna()))[:5]:
        print("failure:", err)
    print(f"wall time {wall:.1f} s for {len(table)} runs ({len(table) / wall:.1f} runs/s)")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name in LAWS:
        rows = table[(table["law"] == name) & table["error"].isna()]
        v = np.sort(rows["rms_error_mm"].to_numpy())
        ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=name)
    ax.set_xscale("log")
    ax.set_xlabel("RMS tracking error of P over the scored turns, mm")
    ax.set_ylabel("fraction of plants")
    ax.set_title(f"{args.cases} random plants (payload, masses, inertias, friction, encoders)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "robustness.png", dpi=120)
    print(f"wrote {args.out / 'robustness.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
