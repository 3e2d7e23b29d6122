"""simulate_many: the same figures as simulate, in order, failures per row; the engines."""

import concurrent.futures as cf
import dataclasses
import importlib.util
import math
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fivebar

pd = pytest.importorskip("pandas", reason="simulate_many needs pandas (the study extra)")

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "python"


def short_grid():
    """Four short runs with different laws and gains (one turn of the paper's circle)."""
    return [
        fivebar.Scenario.circle(fivebar.PdGains(kp=600.0), 1),
        fivebar.Scenario.circle(fivebar.ComputedTorqueGains(natural_frequency=30.0), 1),
        fivebar.Scenario.circle("computed_torque_integral", 1),
        fivebar.Scenario.circle("adaptive", 1).replace(
            plant=fivebar.FiveBar.default().replace(payload=0.1)
        ),
    ]


def assert_row_is(row, summary):
    for k, v in dataclasses.asdict(summary).items():
        if k == "window":
            assert (row["window_start"], row["window_end"]) == v
        else:
            assert row[k] == v, k


def test_local_executor_gives_the_serial_summaries_in_order():
    scenarios = short_grid()
    # Reversed too, so that a table sorted by anything but the given order would fail.
    scenarios = scenarios + scenarios[::-1]
    table = fivebar.simulate_many(scenarios, progress=False)
    assert list(table.index) == list(range(len(scenarios)))
    for (_, row), s in zip(table.iterrows(), scenarios):
        assert row["scenario"] == s
        assert row["error"] is None
        assert_row_is(row, fivebar.simulate(s).summary)


def test_process_pool_and_series():
    scenarios = short_grid()[:2]
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        table = fivebar.simulate_many(scenarios, executor=ex, progress=False, series=True)
    for (_, row), s in zip(table.iterrows(), scenarios):
        run = fivebar.simulate(s)
        assert_row_is(row, run.summary)
        assert row["series"].equals(run.series)


def test_columns_carry_the_scenario_settings():
    plant = fivebar.FiveBar.default().replace(payload=0.2, viscous=(0.01, 0.02))
    s = fivebar.Scenario.circle(fivebar.PdGains(kp=700.0, kd=3.0, ki=5.0), 1).replace(
        plant=plant, encoder_counts=8192, control_rate=500.0
    )
    row = fivebar.simulate_many([s], progress=False).iloc[0]
    assert row["controller"] == "PID"
    assert (row["controller_kp"], row["controller_kd"], row["controller_ki"]) == (700.0, 3.0, 5.0)
    assert row["plant_payload"] == 0.2 and row["model_payload"] == 0.0
    assert (row["plant_viscous_1"], row["plant_viscous_2"]) == (0.01, 0.02)
    assert row["plant_m_3"] == plant.m[2]
    assert row["encoder_counts"] == 8192 and row["control_rate"] == 500.0
    assert row["trajectory"] == "Circle" and row["trajectory_diameter"] == s.trajectory.diameter


def test_a_failing_scenario_reports_its_error_and_the_others_run():
    good = fivebar.Scenario.circle("pd", 1)
    # A move out of the workspace: the path is refused before the run starts.
    bad = good.replace(trajectory=fivebar.PointToPoint((0.0, 0.25), (0.0, 0.6), 1.0))
    with pytest.raises(fivebar.PathRefusedError) as refused:
        fivebar.simulate(bad)
    table = fivebar.simulate_many([good, bad, good], progress=False)
    assert table["error"][0] is None and table["error"][2] is None
    assert table["error"][1] == f"{type(refused.value).__name__}: {refused.value}"
    assert math.isnan(table["rms_error_mm"][1])
    assert_row_is(table.iloc[2], fivebar.simulate(good).summary)


def test_rejects_what_is_not_a_scenario():
    with pytest.raises(TypeError, match=r"scenarios\[1\]"):
        fivebar.simulate_many([fivebar.Scenario.circle("pd", 1), "pd"], progress=False)


@pytest.mark.parametrize(
    "kind,name",
    [
        ("pid", "PID"),
        ("computed_torque_integral", "CT+I"),
        ("adaptive", "Adaptive CT"),
        (fivebar.ComputedTorqueGains(40.0, 0.8, law="integral"), "CT+I"),
    ],
)
def test_new_controller_kinds_round_trip(kind, name):
    s = fivebar.Scenario.circle(kind, 1)
    assert s.controller.name == name
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.controller == s.controller
    assert fivebar.Scenario(**s.as_dict()) == s
    # Different laws with equal gains are different controllers.
    assert s != s.replace(controller=fivebar.ComputedTorqueGains(40.0, 0.8))


def test_integral_gains_are_its_poles():
    # The string kind and the gains object's defaults are the same tuned law.
    g = fivebar.Scenario.circle("computed_torque_integral", 1).controller
    assert g == fivebar.ComputedTorqueGains(law="integral")
    assert g.law == "integral" and g.damping < 1.0
    # Its gains put the roots of s^3 + kd s^2 + kp s + ki at -wn and at the pair of wn, zeta.
    wn, z = g.natural_frequency, g.damping
    ki = wn**3
    roots = np.roots([1.0, g.kd, g.kp, ki])
    pair = np.roots([1.0, 2.0 * z * wn, wn * wn])
    want = np.sort_complex(np.concatenate([[-wn], pair]))
    np.testing.assert_allclose(np.sort_complex(roots), want, rtol=1e-9)
    plain = fivebar.ComputedTorqueGains(wn, z)
    assert (plain.kp, plain.kd) == (wn * wn, 2.0 * z * wn)


def test_impedance_kind_round_trips():
    s = fivebar.Scenario.circle("impedance", 1)
    assert s.controller == "impedance"
    assert pickle.loads(pickle.dumps(s)) == s


def test_unknown_law_is_refused():
    with pytest.raises(ValueError, match="law"):
        fivebar.ComputedTorqueGains(law="sliding")


def have(*modules):
    return all(importlib.util.find_spec(m) is not None for m in modules)


@pytest.mark.skipif(not have("dask", "distributed"), reason="dask and distributed not installed")
def test_sweep_on_dask_matches_serial():
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "sweep.py"), "--engine", "dask", "--check-serial", "--small"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "serial check: 4/4 identical" in result.stdout


@pytest.mark.skipif(not have("ray"), reason="ray not installed")
def test_ray_executor_gives_the_serial_summaries():
    scenarios = short_grid()[:2]
    with fivebar.study_engine("ray", workers=2) as ex:
        table = fivebar.simulate_many(scenarios, executor=ex, progress=False)
    for (_, row), s in zip(table.iterrows(), scenarios):
        assert_row_is(row, fivebar.simulate(s).summary)


@pytest.mark.skipif(not have("matplotlib"), reason="matplotlib not installed")
def test_robustness_script_runs_every_law(tmp_path):
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "robustness.py"), "--cases", "2", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for law in ("PD", "PID", "CT", "CT+I", "Adaptive CT"):
        assert any(line.startswith(law + " ") for line in result.stdout.splitlines()), law
    assert (tmp_path / "robustness.png").stat().st_size > 10_000
