"""Homing against hard stops, on two motors simulated here: inertia, viscous friction and
a stiff spring where each link meets its stop. The offsets found are the ones the readings
were made with."""

import numpy as np
import pytest

import fivebar

DT = 1.0 / 400.0
STOP = np.array([1.0, -1.0])  # true angles of the stops
DIRECTION = np.array([1.0, -1.0])  # A turns up to its stop, C down to its stop
K_STOP = 500.0  # N m/rad


def home(h, offsets, stops=True, max_time=30.0, substeps=10):
    """Runs the homing on the simulated motors; returns the phases seen and the last output."""
    true = np.zeros(2)
    rate = np.zeros(2)
    phases = []
    out = None
    for _ in range(int(max_time / DT)):
        out = h.step(true - offsets, DT)
        if not phases or phases[-1] != out.phase:
            phases.append(out.phase)
        if out.phase == "done":
            break
        for _ in range(substeps):
            past = (true - STOP) * DIRECTION
            stop = np.where(stops & (past > 0), -K_STOP * (true - STOP) - 2.0 * rate, 0.0)
            acc = (out.torque + stop - 0.01 * rate) / 1e-3
            rate = rate + acc * DT / substeps
            true = true + rate * DT / substeps
    return phases, out


def test_homing_finds_the_offsets():
    offsets = np.array([0.3, -0.2])
    h = fivebar.Homing(STOP, DIRECTION, 0.05, compliance=1.0 / K_STOP)
    assert h.phase == "approach_A" and h.offsets is None
    assert h.direction == (1, -1) and h.stop_angle == (1.0, -1.0) and h.speed == 0.3
    phases, out = home(h, offsets)
    assert phases == ["approach_A", "back_off_A", "approach_C", "back_off_C", "done"]
    assert np.all(np.abs(out.torque) <= 0.05 + 1e-12)
    err = np.abs(h.offsets - offsets).max()
    print(f"[property] homing: offsets {h.offsets} for {offsets}, worst error {err:.1e} rad")
    assert err < 5e-5
    np.testing.assert_array_equal(out.offsets, h.offsets)


def test_homing_times_out_without_stops():
    h = fivebar.Homing(STOP, DIRECTION, 0.05, timeout=0.5)
    with pytest.raises(fivebar.FiveBarError, match="homing timed out") as e:
        home(h, np.zeros(2), stops=False, max_time=2.0)
    assert e.value.motor == "A" and e.value.elapsed >= 0.5
    # Every later step returns the error too.
    with pytest.raises(fivebar.FiveBarError, match="homing timed out"):
        h.step([0.0, 0.0], DT)


def test_homing_errors():
    with pytest.raises(fivebar.InvalidParameterError, match="torque_bound") as e:
        fivebar.Homing(STOP, DIRECTION, 0.0, kp=1.0)
    assert e.value.name == "torque_bound"
    # kp defaults to 20 torque_bound: a zero bound is refused through it first.
    with pytest.raises(fivebar.InvalidParameterError, match="kp"):
        fivebar.Homing(STOP, DIRECTION, 0.0)
    with pytest.raises(fivebar.InvalidParameterError, match="speed"):
        fivebar.Homing(STOP, DIRECTION, 0.05, speed=-1.0)
    with pytest.raises(fivebar.InvalidParameterError) as e:
        fivebar.Homing(STOP, (1, 0), 0.05)
    # As the core words an invalid parameter, naming the motor at C (the second).
    assert str(e.value).startswith("Homing: parameter direction = (1, 0) is invalid: expected")
    assert str(e.value).endswith("got 0 for motor C") and e.value.name == "direction"
    h = fivebar.Homing(STOP, DIRECTION, 0.05)
    with pytest.raises(fivebar.InvalidParameterError, match="dt"):
        h.step([0.0, 0.0], 0.0)
    with pytest.raises(fivebar.NonFiniteError):
        h.step([np.nan, 0.0], DT)
