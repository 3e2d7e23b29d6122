"""Long calls release the GIL: another Python thread keeps running during them.

Measured loosely: a ticker thread records the time of each of its iterations; during a
call that holds the GIL it cannot record anything, during one that releases it, it records
every few milliseconds. No other timing is asserted.
"""

import threading
import time

import numpy as np

import fivebar


def ticks_during(call):
    stamps = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    time.sleep(0.02)
    start = time.perf_counter()
    call()
    end = time.perf_counter()
    stop.set()
    th.join()
    # Ignore the edges, where the thread may still be handing over.
    margin = 0.2 * (end - start)
    inside = [s for s in stamps if start + margin < s < end - margin]
    return len(inside), end - start


def test_batches_release_the_gil(rig):
    p = np.tile([0.01, 0.25], (20_000, 1))
    t0 = time.perf_counter()
    rig.inverse_kinematics(p)
    per_point = (time.perf_counter() - t0) / len(p)
    # About half a second of work, whatever the machine's speed.
    n = int(min(max(0.5 / max(per_point, 1e-9), 100_000), 5_000_000))
    big = np.tile([0.01, 0.25], (n, 1))
    theta = rig.inverse_kinematics(big)
    ticks, elapsed = ticks_during(lambda: rig.inverse_dynamics(theta, [1.0, 0.5], [2.0, 1.0]))
    assert elapsed > 0.05
    assert ticks >= 3, f"the other thread ran {ticks} times in {elapsed:.3f} s"


def test_simulation_releases_the_gil():
    sc = fivebar.Scenario.circle(fivebar.PdGains(), scored_turns=10)
    ticks, elapsed = ticks_during(lambda: fivebar.simulate(sc))
    assert ticks >= 3, f"the other thread ran {ticks} times in {elapsed:.3f} s"


def test_identification_releases_the_gil(rig):
    fb = rig.replace(gravity=(0.0, -9.81), viscous=(0.01, 0.01), coulomb=(0.003, 0.003))
    n = 200_000
    t = np.arange(n) / 400.0
    c = fb.inverse_kinematics([0.0, 0.25])
    theta = c + 0.1 * np.column_stack(
        [np.sin(2.1 * t) + 0.3 * np.sin(5.3 * t), np.sin(1.7 * t + 1) + 0.3 * np.cos(4.1 * t)]
    )
    tau = np.random.default_rng(0).normal(0.0, 0.1, (n, 2))
    ticks, elapsed = ticks_during(lambda: fivebar.identify(t, theta, tau, fb))
    assert ticks >= 3, f"the other thread ran {ticks} times in {elapsed:.3f} s"


def test_excitation_design_releases_the_gil(rig):
    ticks, elapsed = ticks_during(lambda: fivebar.excitation(rig, 10.0, seed=5))
    assert ticks >= 3, f"the other thread ran {ticks} times in {elapsed:.3f} s"


def test_a_forked_child_runs_parallel_batches_after_its_parent():
    """Batches large enough to be split over threads work in a child forked after the parent
    ran one (multiprocessing's and Dask's process workers fork): a thread pool kept by the
    parent would leave the child waiting on threads it does not have."""
    import multiprocessing as mp

    fb = fivebar.FiveBar.default()
    n = 1 << 16
    theta = np.tile(fb.inverse_kinematics([0.0, 0.25]), (n, 1))
    zeros = np.zeros_like(theta)
    parent = fb.inverse_dynamics(theta, zeros, zeros)
    ctx = mp.get_context("fork")
    with ctx.Pool(1) as pool:
        child = pool.apply_async(fb.inverse_dynamics, (theta, zeros, zeros)).get(timeout=60)
    np.testing.assert_array_equal(child, parent)
