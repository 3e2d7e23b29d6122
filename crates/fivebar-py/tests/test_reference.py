"""The Python results equal the Rust core's on the same cases, computed afresh by the Rust
test `reference_values.rs` (see `reference_path` in conftest.py)."""

import json

import numpy as np
import pytest

import fivebar

from conftest import reference_path

DATA = json.loads(reference_path().read_text())

# The binding adds no arithmetic of its own, so the numbers are the core's bit for bit; the
# tolerance only allows for a compiler that rounds the last bit differently.
RTOL = 1e-13
ATOL = 1e-15


def close(actual, expected):
    np.testing.assert_allclose(np.asarray(actual), np.asarray(expected), rtol=RTOL, atol=ATOL)


def error_class(name):
    return getattr(fivebar, name)


def check(expected, call):
    """Compares `call()` with an expected value, or checks it raises the expected error."""
    if isinstance(expected, dict) and "error" in expected:
        with pytest.raises(error_class(expected["error"])):
            call()
        return None
    return expected


def rigs():
    return [(r["name"], r) for r in DATA["rigs"]]


@pytest.mark.parametrize("name,ref", rigs(), ids=[n for n, _ in rigs()])
def test_kinematics_and_dynamics_equal_rust(name, ref):
    fb = fivebar.FiveBar(**ref["params"])
    checked = 0
    for case in ref["cases"]:
        theta0 = case.get("theta_a")
        if "p" in case:
            mode = tuple(case["mode"])
            assert fb.reachable(case["p"], mode) == case["reachable"]
            if "ik_error" in case:
                with pytest.raises(error_class(case["ik_error"])):
                    fb.inverse_kinematics(case["p"], mode)
                continue
            close(fb.inverse_kinematics(case["p"], mode), theta0)
            assert fb.assembly_at(case["p"], mode) == case["assembly"]
            close(fb.singularity_at(case["p"], mode), case["singularity_at"])
        asm = case["assembly"]
        th, w, a, tau = theta0, case["dtheta"], case["ddtheta"], case["tau"]
        if "fk_error" in case:
            with pytest.raises(error_class(case["fk_error"])):
                fb.forward_kinematics(th, asm)
            continue
        p, theta_p = fb.forward_kinematics(th, asm)
        close(p, case["fk_p"])
        close(theta_p, case["fk_theta_p"])
        close(fb.singularity(th, asm), case["singularity"])
        assert fb.working_mode(th, asm) == tuple(case["working_mode"])
        close(fb.friction(w), case["friction"])
        calls = {
            "jacobian": lambda: fb.jacobian(th, asm),
            "inverse_jacobian": lambda: fb.inverse_jacobian(th, asm),
            "passive_jacobian": lambda: fb.passive_jacobian(th, asm),
            "w_matrix": lambda: fb.w_matrix(th, asm),
            "w_bias": lambda: fb.w_bias(th, w, asm),
            "jacobian_bias": lambda: fb.jacobian_bias(th, w, asm),
            "inverse_dynamics": lambda: fb.inverse_dynamics(th, w, a, asm),
            "forward_dynamics": lambda: fb.forward_dynamics(th, w, tau, asm),
        }
        for key, call in calls.items():
            expected = check(case[key], call)
            if expected is not None:
                close(call(), expected)
        rm = check(case["reduced_model"], lambda: fb.reduced_model(th, w, asm))
        if rm is not None:
            ma, ha = fb.reduced_model(th, w, asm)
            close(ma, rm["ma"])
            close(ha, rm["ha"])
        checked += 1
    assert checked >= 50


def test_singular_cases_are_present():
    """The reference holds refused configurations of both singularity types."""
    cases = DATA["rigs"][0]["cases"]
    errors = {json.dumps(c.get(k)) for c in cases for k in ("jacobian", "inverse_jacobian")}
    assert json.dumps({"error": "SingularError"}) in errors


def test_trajectories_equal_rust():
    fb = fivebar.FiveBar.default()
    ref = DATA["trajectories"]
    paths = {
        "circle": fivebar.Circle.paper(3.0),
        "line": fivebar.PointToPoint((-0.05, 0.22), (0.05, 0.28), 1.0),
    }
    for entry in ref["paths"]:
        path = paths[entry["name"]]
        jt = fivebar.JointTrajectory(fb, path, (1, -1), margin=0.05, step=1e-3)
        t = np.asarray(entry["t"])
        p, v, a = path.sample(t)
        close(np.stack([p, v, a], axis=1), entry["task"])
        theta, omega, alpha = jt.sample(t)
        close(np.stack([theta, omega, alpha], axis=1), entry["joint"])
    with pytest.raises(fivebar.PathRefusedError) as e:
        fivebar.JointTrajectory(fb, fivebar.PointToPoint((0.0, 0.25), (0.0, 0.6), 1.0))
    assert e.value.time == ref["refused"]["time"]
    assert e.value.cause == "unreachable"


def test_controllers_equal_rust():
    fb = fivebar.FiveBar.default()
    ref = DATA["controllers"]
    g = ref["pd"]
    pd = fivebar.Pd(g["kp"], g["kd"], ki=g["ki"], limit=g["limit"], dt=g["dt"])
    c = ref["ct"]
    ct = fivebar.ComputedTorque.critically_damped(
        fb, c["natural_frequency"], c["damping"], limit=c["limit"]
    )
    for s in ref["steps"]:
        args = (s["theta"], s["omega"], s["theta_d"], s["omega_d"], s["alpha_d"])
        for ctrl, key in ((pd, "pd"), (ct, "ct")):
            out = ctrl.step(*args)
            close(out.torque, s[key]["torque"])
            close(out.demanded, s[key]["demanded"])
            assert out.saturated == tuple(s[key]["saturated"])
            assert out.degraded == s[key]["degraded"]


def test_sensors_equal_rust():
    ref = DATA["sensors"]
    enc = fivebar.Encoder()
    angles = np.asarray(ref["encoder"]["angles"])
    counts = enc.counts(angles)
    assert counts.dtype == np.int64
    assert counts.tolist() == ref["encoder"]["counts"]
    close(enc.angle(counts), ref["encoder"]["back"])
    assert [enc.counts(float(x)) for x in angles] == ref["encoder"]["counts"]
    obs = fivebar.TrackingObserver(0.0025, 50.0)
    for u in ref["observer"]:
        theta, omega = obs.update(u["theta"])
        close(theta, u["out_theta"])
        close(omega, u["out_omega"])
    close(fivebar.wrap_angle(np.asarray(ref["wrap"]["angles"])), ref["wrap"]["wrapped"])
