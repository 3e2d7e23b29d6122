"""FiveBar, paths, controllers and scenarios pickle, copy and compare equal after a round
trip, so sweeps can be spread over processes."""

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import fivebar
from conftest import asymmetric_rig


def objects():
    fb = fivebar.FiveBar.default()
    asym = asymmetric_rig()
    circle = fivebar.Circle((0.01, 0.24), 0.08, 0.2, 3.0, start_phase=0.3, ramp=0.25)
    line = fivebar.PointToPoint((-0.05, 0.22), (0.05, 0.28), 1.5)
    return {
        "rig": fb,
        "asymmetric rig": asym,
        "circle": circle,
        "line": line,
        "joint trajectory": fivebar.JointTrajectory(fb, circle, (1, -1), margin=0.04, step=2e-3),
        "pd": fivebar.Pd((300.0, 250.0), 3.0, ki=2.0, limit=(1.0, 0.9), dt=0.002),
        "computed torque": fivebar.ComputedTorque(asym, 1600.0, (80.0, 70.0), limit=0.8, guard=0.05),
        "encoder": fivebar.Encoder(4096),
        "excitation": fivebar.excitation(fb, 8.0, torque_limit=0.8, mode=(1, -1), seed=2),
        "impedance": fivebar.Impedance(
            asym, [[1500.0, 300.0], [300.0, 900.0]], (12.0, 8.0), limit=(0.8, 0.9),
            assembly=-1, compensate="dynamics", guard=0.04,
        ),
        "adaptive": fivebar.AdaptiveComputedTorque(
            asym, kp=(1600.0, 2000.0), kd=80.0, limit=0.9, dt=0.002, friction=True
        ),
        "pd gains": fivebar.PdGains(200.0, 2.0, 1.0),
        "ct gains": fivebar.ComputedTorqueGains(60.0, 0.9),
        "scenario": fivebar.Scenario.paper(),
        "mismatch scenario": fivebar.Scenario(
            plant=fb.replace(payload=0.2),
            model=fb,
            trajectory=line,
            controller=fivebar.PdGains(),
            velocity="exact",
            encoder_counts=0,
            control_rate=500.0,
            substeps=8,
            duration=2.0,
            score=(0.5, 2.0),
        ),
    }


@pytest.mark.parametrize("name", list(objects()))
@pytest.mark.parametrize("protocol", [2, pickle.HIGHEST_PROTOCOL])
def test_round_trip(name, protocol):
    obj = objects()[name]
    back = pickle.loads(pickle.dumps(obj, protocol=protocol))
    assert type(back) is type(obj)
    assert back == obj
    assert repr(back) == repr(obj)
    assert copy.deepcopy(obj) == obj and copy.copy(obj) == obj


def test_equality_and_hashing():
    fb = fivebar.FiveBar.default()
    assert fb == fivebar.FiveBar(**fb.as_dict())
    assert hash(fb) == hash(fivebar.FiveBar(**fb.as_dict()))
    assert fb != fb.replace(payload=0.1)
    assert fb != "rig" and fb is not None
    assert len({fb, fivebar.FiveBar.default(), fb.replace(l1=0.21)}) == 2
    assert fb.replace(gravity=(-0.0, 0.0)) == fb.replace(gravity=(0.0, 0.0))
    assert hash(fb.replace(gravity=(-0.0, 0.0))) == hash(fb.replace(gravity=(0.0, 0.0)))
    sc = fivebar.Scenario.paper()
    assert sc == fivebar.Scenario(**sc.as_dict())
    assert sc != sc.replace(torque_limit=0.5)


def test_pickled_rig_computes_the_same():
    fb = asymmetric_rig()
    back = pickle.loads(pickle.dumps(fb))
    p = np.array([[0.0, 0.25], [0.03, 0.22]])
    np.testing.assert_array_equal(back.inverse_kinematics(p), fb.inverse_kinematics(p))
    th = fb.inverse_kinematics(p)
    np.testing.assert_array_equal(
        back.inverse_dynamics(th, [1, 2], [3, 4]), fb.inverse_dynamics(th, [1, 2], [3, 4])
    )


def _workspace_share(rig):
    xs, ys = np.meshgrid(np.linspace(-0.4, 0.4, 41), np.linspace(-0.2, 0.5, 36))
    return float(rig.reachable(np.column_stack([xs.ravel(), ys.ravel()])).mean())


def test_sweep_over_processes():
    rigs = [fivebar.FiveBar.default().replace(l2=l) for l in (0.22, 0.25, 0.28)]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        shares = list(pool.map(_workspace_share, rigs))
    assert shares == [_workspace_share(r) for r in rigs]
    assert shares[0] < shares[1] < shares[2]


SETTINGS = ["rig", "asymmetric rig", "circle", "line", "joint trajectory", "pd",
            "computed torque", "encoder", "pd gains", "ct gains", "impedance", "adaptive", "scenario",
            "mismatch scenario"]


@pytest.mark.parametrize("name", SETTINGS)
def test_the_repr_is_the_constructor_call_that_rebuilds_the_object(name):
    obj = objects()[name]
    back = eval(repr(obj), vars(fivebar))
    assert type(back) is type(obj) and back == obj
    assert obj != object() and not (obj == "settings")
    if type(obj).__hash__ is not None:
        assert hash(back) == hash(obj)


def test_settings_differing_in_one_argument_differ():
    circle = objects()["circle"]
    assert circle != circle.__class__(circle.center, circle.diameter, circle.speed, 2.0,
                                      start_phase=circle.start_phase, ramp=circle.ramp)
    assert fivebar.PdGains(200.0, 2.0, 1.0) != fivebar.PdGains(200.0, 2.0, 1.5)
    assert fivebar.ComputedTorqueGains(60.0, 0.9) != fivebar.ComputedTorqueGains(
        60.0, 0.9, law="integral")
    assert fivebar.Encoder(4096) != fivebar.Encoder(4095)
    assert len({fivebar.Encoder(4096), fivebar.Encoder(4096), fivebar.Encoder(1000)}) == 2
    # Controllers with state compare by their settings only, and are not hashable.
    pd = objects()["pd"]
    with pytest.raises(TypeError):
        hash(pd)
    stepped = objects()["pd"]
    stepped.step((0.1, 0.2), (0.0, 0.0), (0.0, 0.0))
    assert stepped == pd


@pytest.mark.parametrize(
    "obj, bad",
    [
        (fivebar.FiveBar.default(), {"l1": -1.0}),
        (fivebar.Scenario.circle(), {"torque_limit": float("nan")}),
    ],
)
def test_unpickling_runs_the_constructors_checks(obj, bad):
    # The pickle rebuilds the object through its constructor: a tampered argument is refused
    # as the constructor refuses it, not restored as given.
    rebuild, args = obj.__reduce__()
    cls, positional, kwargs = args
    assert cls is type(obj) and positional == () and kwargs == obj.as_dict()
    assert rebuild(*args) == obj
    with pytest.raises(fivebar.FiveBarError) as tampered:
        rebuild(cls, (), {**kwargs, **bad})
    with pytest.raises(type(tampered.value)):
        cls(**{**kwargs, **bad})
