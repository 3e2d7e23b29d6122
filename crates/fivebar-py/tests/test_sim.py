"""simulate + read_run: the log read back equals the returned series, also for a log cut
short; scenario settings and log paths fail clearly."""

import json
import pickle
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import fivebar


@pytest.fixture(scope="module")
def short_pd():
    return fivebar.Scenario.circle(fivebar.PdGains(), scored_turns=1)


@pytest.fixture(scope="module")
def logged(short_pd, tmp_path_factory):
    path = tmp_path_factory.mktemp("runs") / "pd.mcap"
    return fivebar.simulate(short_pd, log=path)


def test_simulate_returns_numpy_series_and_summary(logged, short_pd):
    s, m = logged.series, logged.summary
    assert len(s) == short_pd.steps == m.steps
    for name in fivebar.Series.names():
        a = getattr(s, name)
        assert isinstance(a, np.ndarray) and a.shape == (len(s),), name
        dtype = {n: d for n, _, _, d in fivebar.Series.columns()}[name]
        assert a.dtype == np.dtype(dtype), name
    np.testing.assert_allclose(np.diff(s.t), short_pd.control_period, rtol=1e-9)
    assert s.t[0] == 0.0
    np.testing.assert_allclose(s.error, np.hypot(s.pd_x - s.p_x, s.pd_y - s.p_y), rtol=1e-12)
    assert m.window == short_pd.score
    assert 0 < m.rms_error_mm <= m.max_error_mm
    assert np.all(np.abs(s.tau1) <= short_pd.torque_limit)
    in_window = (s.t >= m.window[0] - 1e-9) & (s.t <= m.window[1] + 1e-9)
    assert m.scored_steps == in_window.sum()
    np.testing.assert_allclose(m.rms_error_mm, 1e3 * np.sqrt(np.mean(s.error[in_window] ** 2)))
    assert logged.scenario == short_pd and logged.log.exists()


def test_series_follow_the_model(logged, short_pd):
    """The plant's angles are a configuration of the model: P from forward kinematics of
    the logged active angles is the logged P (to the plant's loop gap)."""
    s = logged.series
    fb = short_pd.plant
    p, theta_p = fb.forward_kinematics(np.column_stack([s.theta1, s.theta3]))
    np.testing.assert_allclose(p, np.column_stack([s.p_x, s.p_y]), atol=1e-5)
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (theta_p - np.column_stack([s.theta2, s.theta4])))), 0, atol=1e-3
    )


def test_read_run_equals_the_returned_series(logged, short_pd):
    log = fivebar.read_run(logged.log)
    assert log.complete
    assert log.series.equals(logged.series.as_logged())
    assert not log.series.equals(logged.series)
    steps = short_pd.steps
    every = round(short_pd.control_rate / short_pd.scene_rate)
    assert log.message_counts == {"/record": steps, "/scene": (steps - 1) // every + 1}
    assert log.format == 6
    assert log.scenario["controller"]["kind"] == "pd"
    assert log.scenario["controller"]["kp"] == short_pd.controller.kp
    assert log.scenario["control_rate"] == short_pd.control_rate
    assert log.scenario["plant"]["l1"] == short_pd.plant.l1
    assert "crate_version" in log.metadata


def test_read_run_of_a_truncated_log(logged, tmp_path):
    data = logged.log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    log = fivebar.read_run(cut)
    assert not log.complete
    n = len(log.series)
    # Chunks close every simulated second: at least the first one survives.
    assert 400 <= n < len(logged.series)
    full = logged.series.as_logged()
    for name in fivebar.Series.names():
        np.testing.assert_array_equal(getattr(log.series, name), getattr(full, name)[:n])


def test_read_run_of_a_killed_run(tmp_path):
    """A writer killed mid-run leaves its last chunk without a length; every complete chunk
    still reads back, and equals the same run done without interruption."""
    # A long run, killed early: plenty of time to catch it whatever the machine's speed.
    long = fivebar.Scenario.paper(fivebar.PdGains()).replace(trajectory=fivebar.Circle.paper(2000.0))
    path = tmp_path / "killed.mcap"
    scenario_file = tmp_path / "scenario.pickle"
    scenario_file.write_bytes(pickle.dumps(long))
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import pickle, fivebar
                sc = pickle.loads(open({str(scenario_file)!r}, "rb").read())
                fivebar.simulate(sc, log={str(path)!r})
                """
            ),
        ]
    )
    try:
        deadline = time.monotonic() + 120
        # Kill once the file holds several chunks (they close every simulated second, some
        # tens of kB each); only the size is polled, reading would be slower than the run.
        while time.monotonic() < deadline and child.poll() is None:
            if path.exists() and path.stat().st_size > 400_000:
                break
            time.sleep(0.002)
        assert child.poll() is None, "the run ended before it could be killed"
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait()
    log = fivebar.read_run(path)
    assert not log.complete
    n = len(log.series)
    assert n >= 400
    # The same rig, path and controller for 60 s: until its ramp down starts (59.5 s), every
    # tick is the long run's.
    short = long.replace(trajectory=fivebar.Circle.paper(60.0))
    assert n <= 59.5 * short.control_rate
    full = fivebar.simulate(short).series.as_logged()
    for name in fivebar.Series.names():
        np.testing.assert_array_equal(getattr(log.series, name), getattr(full, name)[:n])


def test_ctrl_c_stops_a_run_and_closes_its_log(tmp_path):
    path = tmp_path / "interrupted.mcap"
    code = textwrap.dedent(
        f"""
        import sys, fivebar
        sc = fivebar.Scenario.paper().replace(trajectory=fivebar.Circle.paper(2000.0))
        print("start", flush=True)
        try:
            fivebar.simulate(sc, log={str(path)!r})
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        print("finished", flush=True)
        """
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "start"
        deadline = time.monotonic() + 30
        while not path.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.1)
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=30)
    finally:
        child.kill()
        child.wait()
    assert out.strip() == "interrupted"
    assert child.returncode == 0
    log = fivebar.read_run(path)
    assert log.complete and len(log.series) > 0


def test_unwritable_log_path_fails_before_the_run(short_pd, tmp_path):
    missing = tmp_path / "no" / "such" / "dir" / "run.mcap"
    with pytest.raises(fivebar.SimulationError) as e:
        fivebar.simulate(short_pd, log=missing)
    assert "run.mcap" in str(e.value)
    assert not missing.exists()


def test_scenario_settings_are_checked():
    with pytest.raises(fivebar.InvalidParameterError, match="substeps") as e:
        fivebar.Scenario(control_rate=400.0, substeps=2)
    assert e.value.name == "substeps"
    with pytest.raises(fivebar.InvalidParameterError, match="torque_limit"):
        fivebar.Scenario(torque_limit=0.0)
    with pytest.raises(fivebar.InvalidParameterError, match="substeps"):
        fivebar.Scenario(substeps=-1)
    with pytest.raises(TypeError, match="substeps"):
        fivebar.Scenario(substeps=10.0)
    with pytest.raises(ValueError, match="encoder_counts"):
        fivebar.Scenario(encoder_counts=10**30)
    with pytest.raises(ValueError, match="velocity"):
        fivebar.Scenario(velocity="magic")
    with pytest.raises(TypeError, match="controller"):
        fivebar.Scenario(controller=3)
    with pytest.raises(ValueError, match="controller"):
        fivebar.Scenario(controller="lqr")
    with pytest.raises(TypeError, match="unknown setting"):
        fivebar.Scenario.paper().replace(gain=1.0)
    refused = fivebar.Scenario(trajectory=fivebar.PointToPoint((0.0, 0.25), (0.0, 0.6), 1.0))
    with pytest.raises(fivebar.PathRefusedError) as e:
        fivebar.simulate(refused)
    assert e.value.cause == "unreachable" and e.value.time > 0


def test_scenario_defaults_and_replace():
    sc = fivebar.Scenario()
    assert sc == fivebar.Scenario.paper()
    assert isinstance(sc.controller, fivebar.ComputedTorqueGains)
    assert sc.plant == sc.model == fivebar.FiveBar.default()
    pd = fivebar.Scenario.paper("pd")
    assert pd.controller == fivebar.PdGains()
    heavy = sc.replace(plant=sc.plant.replace(payload=0.2))
    assert heavy.model == sc.model and heavy.plant.payload == 0.2
    line = sc.replace(trajectory=fivebar.PointToPoint((-0.05, 0.25), (0.05, 0.25), 1.0))
    assert line.duration == 1.0 and line.score == (0.0, 1.0)
    move = fivebar.Scenario.point_to_point((-0.05, 0.25), (0.05, 0.25), 1.0, hold=0.5)
    assert move.duration == 1.5 and move.score == (0.0, 1.5)
    assert json.dumps(sc.as_dict(), default=repr)


@pytest.mark.parametrize("make, names", [
    (lambda v: fivebar.ComputedTorqueGains(law=v),
     {"computed_torque", "integral", "adaptive"}),
    (lambda v: fivebar.Scenario(velocity=v), {"observer", "difference", "exact"}),
    (lambda v: fivebar.Impedance(fivebar.FiveBar.default(), 1000.0, 10.0, compensate=v),
     {"none", "gravity_friction", "dynamics"}),
], ids=["law", "velocity", "compensate"])
def test_a_refused_name_lists_every_name_accepted(make, names):
    with pytest.raises(ValueError) as e:
        make("sliding")
    listed = set(re.findall(r'"([a-z_]+)"', str(e.value))) - {"sliding"}
    assert listed == names, str(e.value)
    for name in names:
        make(name)
