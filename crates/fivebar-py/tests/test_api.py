"""The binding surface of docs/python-api.md, exactly, and stubs that match the module."""

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

import fivebar
import fivebar._native as native

STUB = Path(fivebar.__file__).with_name("_native.pyi")


def test_python_api_md_surface():
    fb = fivebar.FiveBar.default()
    fb = fivebar.FiveBar(
        0.2,
        0.25,
        0.2,
        0.25,
        0.15,
        m=(0.3, 0.2, 0.3, 0.2),
        c=(0.1, 0.125, 0.1, 0.125),
        J=(1e-3, 1.04e-3, 1e-3, 1.04e-3),
        rotor=(0.0, 0.0),
        payload=0.0,
        gravity=(0.0, 0.0),
        viscous=(0.0, 0.0),
        coulomb=(0.0, 0.0),
        margin=1e-6,
    )
    theta_a = fb.inverse_kinematics(np.array([0.02, 0.25]), mode=(1, -1))
    assert theta_a.shape == (2,) and theta_a.dtype == np.float64
    p, theta_p = fb.forward_kinematics(theta_a, assembly=-1)
    assert p.shape == (2,) and theta_p.shape == (2,)
    np.testing.assert_allclose(p, [0.02, 0.25], atol=1e-12)
    J = fb.jacobian(theta_a, assembly=-1)
    W = fb.w_matrix(theta_a, assembly=-1)
    assert J.shape == (2, 2) and W.shape == (4, 2)
    dtheta_a = np.array([0.3, -0.2])
    np.testing.assert_allclose(J @ dtheta_a, fb.jacobian(theta_a) @ dtheta_a)
    tau_a = fb.inverse_dynamics(theta_a, dtheta_a, np.array([1.0, 2.0]), assembly=-1)
    ddtheta_a = fb.forward_dynamics(theta_a, dtheta_a, tau_a, assembly=-1)
    assert tau_a.shape == ddtheta_a.shape == (2,)
    np.testing.assert_allclose(ddtheta_a, [1.0, 2.0], rtol=1e-9)
    # Batches: (N, 2) in, (N, ...) out.
    n = 5
    th = np.tile(theta_a, (n, 1))
    assert fb.forward_kinematics(th)[0].shape == (n, 2)
    assert fb.inverse_kinematics(np.tile([0.02, 0.25], (n, 1))).shape == (n, 2)
    assert fb.jacobian(th).shape == (n, 2, 2)
    assert fb.w_matrix(th).shape == (n, 4, 2)
    assert fb.inverse_dynamics(th, th, th).shape == (n, 2)
    assert fb.forward_dynamics(th, th * 0, th * 0).shape == (n, 2)


@pytest.mark.parametrize(
    "method,params",
    [
        ("forward_kinematics", ["theta_a", "assembly"]),
        ("inverse_kinematics", ["p", "mode"]),
        ("jacobian", ["theta_a", "assembly"]),
        ("w_matrix", ["theta_a", "assembly"]),
        ("inverse_dynamics", ["theta_a", "dtheta_a", "ddtheta_a", "assembly"]),
        ("forward_dynamics", ["theta_a", "dtheta_a", "tau_a", "assembly"]),
    ],
)
def test_spec_signatures(method, params):
    sig = inspect.signature(getattr(fivebar.FiveBar, method))
    names = [p for p in sig.parameters if p != "self"]
    assert names == params


def class_signature(cls):
    """inspect.signature of a compiled class (the stable ABI gives classes their text
    signature from Python 3.10, the module's oldest)."""
    return inspect.signature(cls)


def test_constructor_keywords_are_keyword_only():
    sig = class_signature(fivebar.FiveBar)
    kinds = {n: p.kind for n, p in sig.parameters.items()}
    for name in ["l1", "l2", "l3", "l4", "d"]:
        assert kinds[name] == inspect.Parameter.POSITIONAL_OR_KEYWORD
    for name in ["m", "c", "J", "rotor", "payload", "gravity", "viscous", "coulomb", "margin"]:
        assert kinds[name] == inspect.Parameter.KEYWORD_ONLY, name
    with pytest.raises(TypeError):
        fivebar.FiveBar(0.2, 0.25, 0.2, 0.25, 0.15, (0.3, 0.2, 0.3, 0.2))


def test_all_is_complete_and_documented():
    public = {n for n in dir(fivebar) if not n.startswith("_")} - {"annotations"}
    modules = {n for n in public if inspect.ismodule(getattr(fivebar, n))}
    assert set(fivebar.__all__) - {"__version__"} == public - modules
    for name in fivebar.__all__:
        obj = getattr(fivebar, name)
        if callable(obj):
            assert obj.__doc__, name


def _stub_tree():
    return ast.parse(STUB.read_text())


def _documented(node):
    return ast.get_docstring(node) is not None


def test_stubs_match_the_module_and_carry_docstrings():
    tree = _stub_tree()
    stub_classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    stub_functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    runtime = {
        n: getattr(native, n)
        for n in dir(native)
        if not n.startswith("__") and (inspect.isclass(getattr(native, n)) or callable(getattr(native, n)))
    }
    assert set(stub_classes) | set(stub_functions) == set(runtime)
    for name, node in stub_classes.items():
        assert _documented(node), name
        cls = runtime[name]
        stub_members = {
            m.name
            for m in node.body
            if isinstance(m, ast.FunctionDef) and not m.name.startswith("_")
        } | {
            m.target.id
            for m in node.body
            if isinstance(m, ast.AnnAssign) and isinstance(m.target, ast.Name)
        }
        if issubclass(cls, BaseException):
            continue
        run_members = {m for m in dir(cls) if not m.startswith("_")}
        assert stub_members == run_members, name
        for m in node.body:
            if isinstance(m, ast.FunctionDef) and not m.name.startswith("_"):
                assert _documented(m), f"{name}.{m.name}"
    for name, node in stub_functions.items():
        assert _documented(node), name


def test_stub_parameter_names_match_the_runtime():
    tree = _stub_tree()
    for node in tree.body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(native, node.name)
        if issubclass(cls, BaseException):
            continue
        for m in node.body:
            if not isinstance(m, ast.FunctionDef) or m.decorator_list and any(
                isinstance(d, ast.Name) and d.id == "property" for d in m.decorator_list
            ):
                continue
            if m.name.startswith("__") and m.name != "__new__":
                continue
            if m.name == "__new__":
                sig = class_signature(cls)
            else:
                sig = inspect.signature(getattr(cls, m.name))
            stub = [
                a.arg
                for a in m.args.posonlyargs + m.args.args + m.args.kwonlyargs
                if a.arg not in ("self", "cls")
            ]
            run = [p for p in sig.parameters if p not in ("self", "changes")]
            if m.name == "replace":
                continue
            assert stub == run, f"{node.name}.{m.name}: stub {stub}, runtime {run}"


def test_typed_package_files_are_installed():
    here = Path(fivebar.__file__).parent
    assert (here / "py.typed").exists()
    assert (here / "_native.pyi").exists()


def test_mode_constants():
    fb = fivebar.FiveBar.default()
    assert fivebar.OUTWARD == fivebar.PAPER_MODES[1] == (1, -1)
    assert len(set(fivebar.WORKING_MODES)) == 4
    p = (0.02, 0.25)
    for k, mode in fivebar.PAPER_MODES.items():
        theta = fb.inverse_kinematics(p, mode)
        assert fb.working_mode(theta, fb.assembly_at(p, mode)) == mode, k


def test_every_public_member_has_a_runtime_docstring():
    missing = []
    for name in fivebar.__all__:
        obj = getattr(fivebar, name)
        if not inspect.isclass(obj) or issubclass(obj, BaseException):
            continue
        assert obj.__doc__, name
        for m in dir(obj):
            if m.startswith("_"):
                continue
            attr = inspect.getattr_static(obj, m)
            if isinstance(attr, (staticmethod, classmethod)):
                attr = attr.__func__
            doc = getattr(attr, "__doc__", None)
            if not doc or doc == type(attr).__doc__:
                missing.append(f"{name}.{m}")
    assert not missing


def _defaults(sig):
    return {
        n: p.default
        for n, p in sig.parameters.items()
        if p.default is not inspect.Parameter.empty and p.kind != p.VAR_KEYWORD
    }


def _same(a, b):
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def test_signature_defaults_are_what_omitting_them_does():
    """Every default a signature shows (the text the stubs are checked against) is what the
    call does when the argument is left out: the same object, or the same results, with the
    shown values passed explicitly. A default changed in Rust but not in its signature text
    fails here."""
    fb = fivebar.FiveBar.default()
    theta_a = fb.inverse_kinematics((0.02, 0.25))
    known = {
        "theta_a": theta_a,
        "dtheta_a": np.array([0.3, -0.2]),
        "ddtheta_a": np.array([1.0, 2.0]),
        "tau_a": np.array([0.1, -0.1]),
        "p": np.array([0.02, 0.25]),
    }
    checked = 0
    for name in dir(fb):
        method = getattr(fb, name)
        if name.startswith("_") or not callable(method):
            continue
        sig = inspect.signature(method)
        defaults = _defaults(sig)
        required = [n for n in sig.parameters if n not in defaults]
        if not defaults or not set(required) <= set(known):
            continue
        args = {n: known[n] for n in required}
        assert _same(method(**args), method(**args, **defaults)), name
        checked += 1
    assert checked >= 15, checked

    # Constructors and functions: (callable, required arguments, the results to compare).
    circle = fivebar.Circle.paper(5.0)
    state = dict(theta=theta_a, omega=(0.1, 0.0), theta_d=theta_a)

    def observed(o):
        for k in range(5):
            o.update(theta_a + 1e-3 * k)
        return o.update(theta_a)

    cases = [
        (fivebar.Pd, dict(kp=900.0, kd=3.5), None),
        (fivebar.ComputedTorque, dict(model=fb), None),
        (fivebar.ComputedTorque.critically_damped, dict(model=fb, natural_frequency=50.0), None),
        (fivebar.AdaptiveComputedTorque, dict(model=fb), lambda c: c.step(**state).torque),
        (fivebar.TrackingObserver, {}, observed),
        (fivebar.Impedance, dict(model=fb, stiffness=500.0, damping=10.0), None),
        (fivebar.JointTrajectory, dict(rig=fb, path=circle), None),
        (fivebar.Circle, dict(center=(0.0, 0.25), diameter=0.1, speed=0.3142, duration=5.0), None),
        (fivebar.Encoder, {}, None),
        (fivebar.PdGains, {}, None),
        (fivebar.ComputedTorqueGains, {}, None),
        (fivebar.Scenario, {}, None),
        (fivebar.excitation, dict(model=fb), None),
        (
            fivebar.plan_calibration_poses,
            dict(model=fb, n=12, margin=0.1, noise=1e-4),
            lambda plan: (plan.theta_a, plan.fitted),
        ),
    ]
    for make, args, result in cases:
        sig = class_signature(make) if inspect.isclass(make) else inspect.signature(make)
        defaults = {k: v for k, v in _defaults(sig).items() if k not in args}
        assert defaults, make
        plain, explicit = make(**args), make(**args, **defaults)
        if result is not None:
            plain, explicit = result(plain), result(explicit)
        assert _same(plain, explicit), (make, defaults)
