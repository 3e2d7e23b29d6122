"""A PD gain sweep (Kp x Kd) on the paper's circle with fivebar.simulate_many.

Runs every pair of a Kp x Kd grid of the joint PD law on the default rig and prints the
table of RMS tracking errors, the best pair and one summary line (runs, engine, wall time,
runs per second). ``--engine`` picks where the runs go: "local" (a thread pool on this
machine), "dask" (a two-process distributed.LocalCluster on the loopback interface) or
"ray" (a local Ray). ``--check-serial`` runs the grid again one run after the other with
fivebar.simulate and exits with status 1 unless every summary is identical, and says how
many times the serial throughput the engine gave. ``--grid 20x10 --turns 10`` sets the grid
(Kp values x Kd values) and the scored turns per run; ``--small`` is a 2 x 2 grid of
one-turn runs (for tests).

    python examples/python/sweep.py [--engine local|dask|ray] [--check-serial] [--small]
        [--grid KPxKD] [--turns N]
"""

import argparse
import dataclasses
import sys
import time

import numpy as np

import fivebar


def grid_shape(text: str) -> tuple:
    """``--grid``: "KPxKD", two whole numbers of at least 1."""
    try:
        nkp, nkd = (int(n) for n in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not KPxKD (e.g. 20x10)") from None
    if nkp < 1 or nkd < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: each count must be at least 1")
    return nkp, nkd


def positive_int(text: str) -> int:
    """``--turns``: a whole number of at least 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: at least 1")
    return n


def grid(small: bool, shape: tuple, turns: int):
    if small:
        kps, kds, turns = [600.0, 900.0], [2.5, 3.5], 1
    else:
        nkp, nkd = shape
        kps, kds = list(np.linspace(300.0, 1500.0, nkp)), list(np.linspace(1.0, 6.0, nkd))
    return [
        fivebar.Scenario.circle(fivebar.PdGains(kp=float(kp), kd=float(kd)), turns)
        for kp in kps
        for kd in kds
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", choices=("local", "dask", "ray"), default="local")
    ap.add_argument("--check-serial", action="store_true", help="rerun serially and compare")
    ap.add_argument("--small", action="store_true", help="a 2 x 2 grid of one-turn runs")
    ap.add_argument("--grid", type=grid_shape, default=(7, 6), help="Kp values x Kd values (default 7x6)")
    ap.add_argument("--turns", type=positive_int, default=3, help="scored turns per run (default 3)")
    args = ap.parse_args()

    scenarios = grid(args.small, args.grid, args.turns)
    # Two workers on the cluster engines: the machine this runs on is small.
    with fivebar.study_engine(args.engine, workers=2) as executor:
        t0 = time.perf_counter()
        table = fivebar.simulate_many(scenarios, executor=executor)
        wall = time.perf_counter() - t0

    failed = table[table["error"].notna()]
    for _, row in failed.iterrows():
        print(f"Kp {row.controller_kp:g} Kd {row.controller_kd:g}: {row.error}")
    pivot = table.pivot(index="controller_kp", columns="controller_kd", values="rms_error_mm")
    print("RMS tracking error, mm (rows Kp N m/rad, columns Kd N m s/rad)")
    print(pivot.to_string(float_format=lambda v: f"{v:.4f}"))
    best = table.loc[table["rms_error_mm"].idxmin()]

    check = ""
    status = 0
    if args.check_serial:
        t0 = time.perf_counter()
        serial = [dataclasses.asdict(fivebar.simulate(s).summary) for s in scenarios]
        serial_wall = time.perf_counter() - t0
        differ = 0
        for (_, row), want in zip(table.iterrows(), serial):
            got = {
                **{k: row[k] for k in want if k != "window"},
                "window": (row["window_start"], row["window_end"]),
            }
            if row["error"] is not None or got != want:
                differ += 1
        check = (
            f"; serial check: {len(scenarios) - differ}/{len(scenarios)} identical, serial "
            f"{serial_wall:.2f} s, {args.engine} {serial_wall / wall:.2f}x the serial throughput"
        )
        status = 1 if differ else 0
    status = status or (1 if len(failed) else 0)
    print(
        f"sweep: {len(table)} runs on {args.engine} in {wall:.2f} s "
        f"({len(table) / wall:.1f} runs/s), {len(failed)} failed; best Kp {best.controller_kp:g} "
        f"Kd {best.controller_kd:g}: RMS {best.rms_error_mm:.4f} mm{check}"
    )
    return status


if __name__ == "__main__":
    sys.exit(main())
