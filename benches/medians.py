#!/usr/bin/env python3
"""Prints the median of every benchmark of the last `cargo bench --bench fivebar` run as a
Markdown table, from criterion's estimates under target/criterion (criterion's own report
prints the mean)."""

import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")


def fmt(ns: float) -> str:
    for unit, scale in (("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


print("| benchmark | median | 95 % CI of the median | real-time factor |")
print("|---|---|---|---|")
for est in sorted(root.glob("**/new/estimates.json")):
    bench = json.loads((est.parent / "benchmark.json").read_text())
    med = json.loads(est.read_text())["median"]
    ci = med["confidence_interval"]
    name = bench["full_id"]
    rtf = ""
    # Throughput is set only on the simulator's benches: one simulated second per run.
    if bench.get("throughput") and "Elements" in bench["throughput"]:
        rtf = f"{bench['throughput']['Elements'] * 1e9 / med['point_estimate']:.0f}x"
    print(
        f"| {name} | {fmt(med['point_estimate'])} "
        f"| {fmt(ci['lower_bound'])} - {fmt(ci['upper_bound'])} | {rtf} |"
    )
