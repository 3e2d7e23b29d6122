"""Batch throughput of the Python module and the cost of one call.

Prints points per second for forward kinematics, inverse kinematics and inverse dynamics on
batches of N points (one call, looped in Rust with the GIL released), and the time of a
single inverse_dynamics call with tuples and with numpy arrays, the per-call overhead being
that time minus the per-point cost of the batch. Best of several repeats.

    python examples/python/throughput.py [--n 1000000]
"""

import argparse
import timeit

import numpy as np

import fivebar


def best(stmt, number, repeat=7):
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="points per batch")
    args = ap.parse_args()
    n = args.n

    fb = fivebar.FiveBar.default()
    rng = np.random.default_rng(1)
    phase = rng.uniform(0, 2 * np.pi, n)
    radius = rng.uniform(0, 0.05, n)
    p = np.column_stack([radius * np.cos(phase), 0.25 + radius * np.sin(phase)])
    theta = fb.inverse_kinematics(p)
    w = rng.uniform(-3, 3, (n, 2))
    a = rng.uniform(-20, 20, (n, 2))

    print(f"batches of {n} points on the default rig (around the paper's circle)")
    rates = {}
    for name, call in (
        ("forward_kinematics", lambda: fb.forward_kinematics(theta)),
        ("inverse_kinematics", lambda: fb.inverse_kinematics(p)),
        ("inverse_dynamics", lambda: fb.inverse_dynamics(theta, w, a)),
    ):
        t = best(call, number=1, repeat=5)
        rates[name] = n / t
        print(f"  {name:<20} {n / t / 1e6:8.2f} M points/s  ({1e9 * t / n:6.1f} ns/point)")

    th1, w1, a1 = tuple(theta[0]), tuple(w[0]), tuple(a[0])
    th1a, w1a, a1a = theta[0].copy(), w[0].copy(), a[0].copy()
    single_tuple = best(lambda: fb.inverse_dynamics(th1, w1, a1), number=20_000)
    single_array = best(lambda: fb.inverse_dynamics(th1a, w1a, a1a), number=20_000)
    per_point = 1.0 / rates["inverse_dynamics"]
    print("single inverse_dynamics call")
    print(f"  tuples in:       {1e6 * single_tuple:6.2f} us/call "
          f"(overhead {1e6 * (single_tuple - per_point):5.2f} us over the {1e9 * per_point:.0f} ns of maths)")
    print(f"  numpy arrays in: {1e6 * single_array:6.2f} us/call "
          f"(overhead {1e6 * (single_array - per_point):5.2f} us)")


if __name__ == "__main__":
    main()
