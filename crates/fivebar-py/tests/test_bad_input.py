"""Every public callable against NaN, infinities, huge values and wrong shapes, in one table.

The callables are found by introspecting the package (functions, constructors, and the
methods and static methods of every class), so a new name cannot be left out: a callable
with neither a row in ``TABLE`` nor a reason in ``EXCUSED`` fails ``test_every_callable_has_a_row``.
A row gives a valid call and the kind of each of its float or array arguments; every argument
is then fed, one at a time and with the others valid, NaN, +inf, -inf, 1e300 and -1e300 (in
one entry of a pair or a table, in one point of a batch) and arrays of the wrong shape. Each
must raise a ``ValueError`` (for a value, one of the module's ``FiveBarError`` classes) whose
message names the argument: never a crash, a NaN or infinity in a result, an
``OverflowError``, a ``TypeError`` for a float, or a huge value wrapped to the wrong sign.
Huge finite values have two documented exceptions, each with its reason: ``ACCEPTED`` lists
the arguments for which 1e300 is a meaningful input (a gain with no upper bound, a time past
the end of a path, a rate the laws saturate), whose result must then be finite everywhere and
whose constructor must keep the value exactly, sign included; ``UNNAMED`` lists those whose
error is about what the value causes (links that can never close, a fit swamped by an
outlier), which must still be a ``FiveBarError``. NaN, infinities and wrong shapes have no
exception.
"""

import inspect
import math
import re

import numpy as np
import pytest

import fivebar

FB = fivebar.FiveBar.default()
P = (0.01, 0.25)
THETA = tuple(FB.inverse_kinematics(P))
RATE = (0.4, -0.3)

VALUES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "huge": 1e300, "-huge": -1e300}
INTS = {"huge": 2**70, "-huge": -(2**70)}


class Kind:
    """How an argument is poisoned: `values(base, bad)` puts one bad float into a valid
    value (each form the argument takes), `shapes` are arrays of the wrong shape."""

    def __init__(self, name, values, shapes):
        self.name = name
        self.values = values
        self.shapes = shapes


def _entry0(base, bad):
    v = [float(x) for x in base]
    v[0] = bad
    return [v]


def _pair_forms(base, bad):
    one = np.array(base, dtype=float)
    one[1] = bad
    batch = np.tile(np.array(base, dtype=float), (3, 1))
    batch[1, 0] = bad
    return [one, batch]


def _scalar_forms(base, bad):
    batch = np.full(3, float(base))
    batch[2] = bad
    return [bad, batch]


def _table_forms(base, bad):
    t = np.array(base, dtype=float).copy()
    t.flat[t.size // 2] = bad
    return [t]


def _number_or_pair(base, bad):
    return [bad, [bad, 1.0]]


#: a plain float argument
FLOAT = Kind("float", lambda base, bad: [bad], [])
#: one point (2,) or a batch (N, 2)
PAIR = Kind("pair", _pair_forms, [(3,), (2, 2, 2), (4, 3)])
#: one state pair (2,) only (a control step)
STATE = Kind("state", lambda base, bad: _entry0(base, bad), [(3,), (2, 2, 2), (3, 2)])
#: a fixed-length sequence of numbers
SEQ = Kind("seq", _entry0, [(3,), (2, 2, 2)])
SEQ4 = Kind("seq4", _entry0, [(5,), (2, 2, 2)])
#: a number or a 1-D batch of them
SCALARS = Kind("scalars", _scalar_forms, [(2, 2), (2, 2, 2)])
#: a number for both joints or one per joint
NUMBER_OR_PAIR = Kind("number_or_pair", _number_or_pair, [(3,), (2, 2, 2)])
#: a gain: a number, a 2-vector or a (2, 2) matrix
GAIN = Kind("gain", lambda base, bad: [bad, [bad, 1.0], [[bad, 0.0], [0.0, 1.0]]], [(3,), (2, 2, 2)])
#: an (N, 2) table of samples
ROWS = Kind("rows", _table_forms, [(8, 3), (2, 2, 2)])
#: an (N,) column of samples
COLUMN = Kind("column", _table_forms, [(8, 2), (2, 2, 2)])
#: an integer (its float forms are a TypeError by the module's policy: not tested here)
INT = Kind("int", None, [])


class Row:
    """A valid call `make(**kwargs)` and the kinds of its float/array arguments."""

    def __init__(self, make, kinds, **kwargs):
        self.make = make
        self.kinds = kinds
        self.kwargs = kwargs
        missing = set(kinds) - set(kwargs)
        assert not missing, missing

    def call(self, **changes):
        return self.make(**{**self.kwargs, **changes})


def _samples():
    """A run's worth of consistent samples: a circle in joint space and its torques (4 s:
    identify's filters span 2.2 s)."""
    path = fivebar.JointTrajectory(FB, fivebar.Circle.paper(4.0))
    t = np.arange(0.0, 4.0, 0.0025)
    theta, omega, alpha = path.sample(t)
    return t, theta, FB.inverse_dynamics(theta, omega, alpha)


T_RUN, THETA_RUN, TAU_RUN = _samples()
CAL_THETA = FB.inverse_kinematics(
    np.array([[x, y] for x in (-0.04, 0.0, 0.04) for y in (0.2, 0.25, 0.3)])
)
CAL_P = FB.forward_kinematics(CAL_THETA)[0]
_EXCITATION = []


def excitation():
    """One designed excitation, made once (the design takes a while)."""
    if not _EXCITATION:
        _EXCITATION.append(fivebar.excitation(FB, 6.0))
    return _EXCITATION[0]


def rig_kwargs():
    return dict(
        l1=0.2, l2=0.3, l3=0.2, l4=0.3, d=0.1, m=(0.3, 0.2, 0.3, 0.2), c=(0.1, 0.15, 0.1, 0.15),
        J=(1e-3, 1e-3, 1e-3, 1e-3), rotor=(1e-4, 1e-4), payload=0.05, gravity=(0.0, -9.81),
        viscous=(0.01, 0.01), coulomb=(0.005, 0.005), margin=1e-6,
    )


RIG_KINDS = {
    **{k: FLOAT for k in ("l1", "l2", "l3", "l4", "d", "payload", "margin")},
    **{k: SEQ4 for k in ("m", "c", "J")},
    **{k: SEQ for k in ("rotor", "gravity", "viscous", "coulomb")},
}
STEP = dict(theta=THETA, omega=RATE, theta_d=THETA, omega_d=RATE, alpha_d=RATE)
STEP_KINDS = {k: STATE for k in STEP}


def _method(factory, name):
    return lambda **kw: getattr(factory(), name)(**kw)


def _fb(name):
    return _method(lambda: FB, name)


def _theta_row(name, **more):
    kinds = {"theta_a": PAIR, **{k: PAIR for k in more}}
    return Row(_fb(name), kinds, theta_a=THETA, **more)


def _p_row(name):
    return Row(_fb(name), {"p": PAIR}, p=P)


def _observer():
    return fivebar.TrackingObserver()


def _homing():
    return fivebar.Homing((0.5, -0.5), (1, -1), 0.3)


TABLE = {
    "FiveBar": Row(fivebar.FiveBar, RIG_KINDS, **rig_kwargs()),
    "FiveBar.replace": Row(_fb("replace"), {"l1": FLOAT, "m": SEQ4}, l1=0.2, m=(0.3, 0.2, 0.3, 0.2)),
    "FiveBar.forward_kinematics": _theta_row("forward_kinematics"),
    "FiveBar.inverse_kinematics": _p_row("inverse_kinematics"),
    "FiveBar.reachable": _p_row("reachable"),
    "FiveBar.jacobian": _theta_row("jacobian"),
    "FiveBar.inverse_jacobian": _theta_row("inverse_jacobian"),
    "FiveBar.passive_jacobian": _theta_row("passive_jacobian"),
    "FiveBar.w_matrix": _theta_row("w_matrix"),
    "FiveBar.w_bias": _theta_row("w_bias", dtheta_a=RATE),
    "FiveBar.jacobian_bias": _theta_row("jacobian_bias", dtheta_a=RATE),
    "FiveBar.inverse_dynamics": _theta_row("inverse_dynamics", dtheta_a=RATE, ddtheta_a=RATE),
    "FiveBar.forward_dynamics": _theta_row("forward_dynamics", dtheta_a=RATE, tau_a=(0.1, 0.1)),
    "FiveBar.estimate_force": _theta_row(
        "estimate_force", dtheta_a=RATE, ddtheta_a=RATE, tau_a=(0.1, 0.1)
    ),
    "FiveBar.reduced_model": _theta_row("reduced_model", dtheta_a=RATE),
    "FiveBar.friction": Row(_fb("friction"), {"dtheta_a": PAIR}, dtheta_a=RATE),
    "FiveBar.singularity": _theta_row("singularity"),
    "FiveBar.singularity_at": _p_row("singularity_at"),
    "FiveBar.assembly_at": _p_row("assembly_at"),
    "FiveBar.working_mode": _theta_row("working_mode"),
    "Circle": Row(
        fivebar.Circle,
        {"center": SEQ, **{k: FLOAT for k in ("diameter", "speed", "duration", "start_phase", "ramp")}},
        center=(0.0, 0.25), diameter=0.05, speed=0.1, duration=3.0, start_phase=0.0, ramp=0.5,
    ),
    "Circle.paper": Row(fivebar.Circle.paper, {"duration": FLOAT}, duration=3.0),
    "Circle.sample": Row(_method(lambda: fivebar.Circle.paper(3.0), "sample"), {"t": SCALARS}, t=1.0),
    "PointToPoint": Row(
        fivebar.PointToPoint, {"start": SEQ, "end": SEQ, "duration": FLOAT},
        start=(0.0, 0.22), end=(0.02, 0.27), duration=1.0,
    ),
    "PointToPoint.sample": Row(
        _method(lambda: fivebar.PointToPoint((0.0, 0.22), (0.02, 0.27), 1.0), "sample"),
        {"t": SCALARS}, t=0.5,
    ),
    "JointTrajectory": Row(
        fivebar.JointTrajectory, {"margin": FLOAT, "step": FLOAT},
        rig=FB, path=fivebar.PointToPoint((0.0, 0.22), (0.02, 0.27), 1.0), margin=0.05, step=1e-3,
    ),
    "JointTrajectory.sample": Row(
        _method(lambda: fivebar.JointTrajectory(FB, fivebar.Circle.paper(3.0)), "sample"),
        {"t": SCALARS}, t=1.0,
    ),
    "JointTrajectory.task": Row(
        _method(lambda: fivebar.JointTrajectory(FB, fivebar.Circle.paper(3.0)), "task"),
        {"t": SCALARS}, t=1.0,
    ),
    "Pd": Row(
        fivebar.Pd, {k: NUMBER_OR_PAIR for k in ("kp", "kd", "ki", "limit")} | {"dt": FLOAT},
        kp=2.0, kd=0.1, ki=0.5, limit=1.0, dt=0.0025,
    ),
    "Pd.step": Row(_method(lambda: fivebar.Pd(2.0, 0.1), "step"), STEP_KINDS, **STEP),
    "ComputedTorque": Row(
        fivebar.ComputedTorque,
        {k: NUMBER_OR_PAIR for k in ("kp", "kd", "limit")} | {"guard": FLOAT},
        model=FB, kp=2500.0, kd=100.0, limit=1.0, guard=0.02,
    ),
    "ComputedTorque.critically_damped": Row(
        fivebar.ComputedTorque.critically_damped,
        {k: FLOAT for k in ("natural_frequency", "damping", "limit", "guard")},
        model=FB, natural_frequency=50.0, damping=1.0, limit=1.0, guard=0.02,
    ),
    "ComputedTorque.step": Row(
        _method(lambda: fivebar.ComputedTorque(FB), "step"), STEP_KINDS, **STEP
    ),
    "Encoder": Row(fivebar.Encoder, {"counts_per_rev": INT}, counts_per_rev=4096),
    "Encoder.counts": Row(_method(fivebar.Encoder, "counts"), {"angle": SCALARS}, angle=0.3),
    "Encoder.angle": Row(_method(fivebar.Encoder, "angle"), {"counts": SCALARS}, counts=12.0),
    "TrackingObserver": Row(
        fivebar.TrackingObserver, {"dt": FLOAT, "bandwidth_hz": FLOAT}, dt=0.0025, bandwidth_hz=100.0
    ),
    "TrackingObserver.update": Row(_method(_observer, "update"), {"theta": STATE}, theta=THETA),
    "TrackingObserver.reset_to": Row(
        _method(_observer, "reset_to"), {"theta": STATE, "omega": STATE}, theta=THETA, omega=RATE
    ),
    "wrap_angle": Row(fivebar.wrap_angle, {"angle": SCALARS}, angle=4.0),
    "PdGains": Row(fivebar.PdGains, {k: FLOAT for k in ("kp", "kd", "ki")}, kp=2.0, kd=0.1, ki=0.0),
    "ComputedTorqueGains": Row(
        fivebar.ComputedTorqueGains, {"natural_frequency": FLOAT, "damping": FLOAT},
        natural_frequency=50.0, damping=1.0,
    ),
    "Scenario": Row(
        fivebar.Scenario,
        {
            **{
                k: FLOAT
                for k in (
                    "path_margin", "torque_limit", "control_rate", "observer_bandwidth_hz",
                    "feedforward_lead", "scene_rate", "duration",
                )
            },
            **{k: INT for k in ("substeps", "solver_iterations", "encoder_counts")},
            "score": SEQ,
        },
        path_margin=0.05, torque_limit=1.0, control_rate=400.0, observer_bandwidth_hz=100.0,
        feedforward_lead=0.5, scene_rate=30.0, duration=3.0, substeps=5, solver_iterations=2,
        encoder_counts=32000, score=(0.5, 2.5),
    ),
    "Scenario.paper": Row(fivebar.Scenario.paper, {}),
    "Scenario.circle": Row(fivebar.Scenario.circle, {"scored_turns": INT}, scored_turns=1),
    "Scenario.point_to_point": Row(
        fivebar.Scenario.point_to_point,
        {"start": SEQ, "end": SEQ, "move_time": FLOAT, "hold": FLOAT},
        start=(0.0, 0.22), end=(0.02, 0.27), move_time=1.0, hold=0.5,
    ),
    "Scenario.replace": Row(
        _method(fivebar.Scenario.paper, "replace"), {"duration": FLOAT, "torque_limit": FLOAT},
        duration=3.0, torque_limit=1.0,
    ),
    "Scenario.as_dict": Row(_method(fivebar.Scenario.paper, "as_dict"), {}),
    "FiveBar.default": Row(fivebar.FiveBar.default, {}),
    "FiveBar.as_dict": Row(_fb("as_dict"), {}),
    "identify": Row(
        fivebar.identify, {"t": COLUMN, "theta_a": ROWS, "tau": ROWS},
        t=T_RUN, theta_a=THETA_RUN, tau=TAU_RUN, model=FB,
    ),
    "calibrate": Row(
        fivebar.calibrate, {"theta_a": ROWS, "p": ROWS}, theta_a=CAL_THETA, p=CAL_P, model=FB,
        fit=["l1", "l2", "l3", "l4"],
    ),
    "plan_calibration_poses": Row(
        fivebar.plan_calibration_poses, {"n": INT, "margin": FLOAT, "noise": FLOAT},
        model=FB, n=8, margin=0.1, noise=1e-4, fit=["l1", "l2", "l3", "l4"],
    ),
    "excitation": Row(
        fivebar.excitation, {"duration": FLOAT, "torque_limit": FLOAT, "seed": INT},
        model=FB, duration=6.0, torque_limit=1.0, seed=0,
    ),
    "Excitation.sample": Row(_method(excitation, "sample"), {"t": SCALARS}, t=1.0),
    "Excitation.task": Row(_method(excitation, "task"), {"t": SCALARS}, t=1.0),
    "Impedance": Row(
        fivebar.Impedance,
        {"stiffness": GAIN, "damping": GAIN, "limit": NUMBER_OR_PAIR, "guard": FLOAT},
        model=FB, stiffness=200.0, damping=5.0, limit=1.0, guard=0.02,
    ),
    "Impedance.step": Row(
        _method(lambda: fivebar.Impedance(FB, 200.0, 5.0), "step"),
        {k: STATE for k in ("theta", "omega", "p_d", "v_d", "a_d", "force")},
        theta=THETA, omega=RATE, p_d=P, v_d=(0.01, 0.0), a_d=(0.0, 0.1), force=(0.5, 0.0),
    ),
    "AdaptiveComputedTorque": Row(
        fivebar.AdaptiveComputedTorque,
        {k: NUMBER_OR_PAIR for k in ("kp", "kd", "limit")} | {"dt": FLOAT},
        model=FB, kp=2500.0, kd=100.0, limit=1.0, dt=0.0025,
    ),
    "AdaptiveComputedTorque.step": Row(
        _method(lambda: fivebar.AdaptiveComputedTorque(FB), "step"), STEP_KINDS, **STEP
    ),
    "Homing": Row(
        fivebar.Homing,
        {
            "stop_angle": SEQ, "direction": SEQ, "stall_ticks": INT,
            **{
                k: FLOAT
                for k in (
                    "torque_bound", "speed", "kp", "kd", "still_tolerance", "backoff", "timeout",
                    "compliance",
                )
            },
        },
        stop_angle=(0.5, -0.5), direction=(1, -1), torque_bound=0.3, speed=0.3, kp=6.0, kd=0.075,
        stall_ticks=40, still_tolerance=4e-4, backoff=0.05, timeout=30.0, compliance=0.0,
    ),
    "Homing.step": Row(
        _method(_homing, "step"), {"reading": STATE, "dt": FLOAT}, reading=(0.1, -0.1), dt=0.0025
    ),
}

#: Callables with no float or array argument to poison, or that cannot be called at all.
NO_NUMBERS = "no float or array argument"
EXCUSED = {
    "Pd.reset": NO_NUMBERS,
    "ComputedTorque.reset": NO_NUMBERS,
    "AdaptiveComputedTorque.reset": NO_NUMBERS,
    "Impedance.reset": NO_NUMBERS,
    "identify_log": NO_NUMBERS + " (a log's path; its contents are identify's, in the table)",
    "read_run": NO_NUMBERS + " (a log's path)",
    "simulate": NO_NUMBERS + " (a Scenario, whose constructor is in the table)",
    "simulate_many": NO_NUMBERS + " (Scenarios, whose constructor is in the table)",
    "scenario_columns": NO_NUMBERS + " (a Scenario)",
    "default_executor": NO_NUMBERS,
    "study_engine": NO_NUMBERS + " (an engine's name and a worker count)",
    "RayExecutor": NO_NUMBERS + " (a worker count)",
    "RayExecutor.submit": NO_NUMBERS + " (a function to run)",
    "RayExecutor.shutdown": NO_NUMBERS,
    "Series": "a container of the simulator's own columns, not a computation on them",
    "Series.names": NO_NUMBERS,
    "Series.columns": NO_NUMBERS,
    "Series.logged_dtypes": NO_NUMBERS,
    "Series.logged_resolutions": NO_NUMBERS,
    "Series.as_logged": NO_NUMBERS,
    "Series.as_dict": NO_NUMBERS,
    "Series.equals": NO_NUMBERS + " (another Series)",
    "Summary": "a record of a run's figures made by simulate, not a computation",
    "Run": "a record of a run (series and summary) made by simulate",
    "RunLog": "a record of a log made by read_run",
    "ControlOutput": "no constructor: made by the controllers' step",
    "HomingOutput": "no constructor: made by Homing.step",
    "Identification": "a record of a fit's figures made by identify, not a computation",
    "Calibration": "a record of a fit's figures made by calibrate, not a computation",
    "PosePlan": "a record of poses made by plan_calibration_poses, not a computation",
    "Excitation": "no constructor: made by excitation (and by unpickling, checked again)",
}

#: Names a message may use for an argument: the model's name of the same quantity, keyed by
#: argument or by (callable, argument).
ALIASES = {
    "theta_d": "desired theta",
    "omega_d": "desired omega",
    "alpha_d": "desired alpha",
    "p_d": "desired p",
    "v_d": "desired v",
    "a_d": "desired a",
    "limit": "torque_limit",
    "noise": "noise_std",
    "observer_bandwidth_hz": "velocity.bandwidth_hz",
    ("identify", "theta_a"): "theta",
    ("Scenario.point_to_point", "move_time"): "duration",
    ("Scenario.point_to_point", "hold"): "duration",
    ("Scenario", "control_rate"): "duration",
}

#: (callable, argument) for which a huge finite value (+-1e300) is a meaningful input, with
#: the reason; the result must then be finite everywhere and a constructor must keep the
#: value exactly (sign included).
_KEPT = "a setting with no upper bound in the model: kept as given (the laws saturate)"
_SATURATES = "the law saturates: the torque stays within its limit"
_HOLDS = "a time past either end holds that end (documented)"
_PATH = "a path is only numbers until JointTrajectory checks it on a rig (unreachable there)"
_LINEAR = "the result is linear in it: as large and finite (an overflow is NonFiniteError)"
ACCEPTED = {
    **{("FiveBar", a): "a dynamic parameter: results that overflow with it are NonFiniteError"
       for a in ("payload", "m", "J", "rotor", "gravity", "viscous", "coulomb")},
    ("FiveBar.replace", "m"): "as FiveBar's m",
    ("FiveBar.reachable", "p"): "a mask: a point 1e300 m away is not reachable (False)",
    ("FiveBar.inverse_dynamics", "ddtheta_a"): _LINEAR,
    ("FiveBar.forward_dynamics", "tau_a"): _LINEAR,
    ("FiveBar.estimate_force", "ddtheta_a"): _LINEAR,
    ("FiveBar.estimate_force", "tau_a"): _LINEAR,
    ("FiveBar.friction", "dtheta_a"): _LINEAR,
    **{("Circle", a): _PATH for a in ("center", "diameter", "speed", "duration", "ramp")},
    ("Circle.paper", "duration"): _PATH,
    **{("PointToPoint", a): _PATH for a in ("start", "end", "duration")},
    **{(f, "t"): _HOLDS for f in (
        "Circle.sample", "PointToPoint.sample", "JointTrajectory.sample", "JointTrajectory.task",
        "Excitation.sample", "Excitation.task",
    )},
    ("JointTrajectory", "step"): "a step past the duration checks the two ends only",
    **{("Pd", a): _KEPT for a in ("kp", "kd", "ki", "limit", "dt")},
    **{("ComputedTorque", a): _KEPT for a in ("kp", "kd", "limit")},
    **{("ComputedTorque.critically_damped", a): _KEPT for a in ("damping", "limit")},
    **{("AdaptiveComputedTorque", a): _KEPT for a in ("kp", "limit", "dt")},
    **{("Impedance", a): _KEPT for a in ("stiffness", "damping", "limit")},
    **{("TrackingObserver", a): _KEPT for a in ("dt", "bandwidth_hz")},
    **{("PdGains", a): _KEPT for a in ("kp", "kd", "ki")},
    **{("ComputedTorqueGains", a): _KEPT for a in ("natural_frequency", "damping")},
    **{(f, a): _SATURATES for f in ("Pd.step", "ComputedTorque.step", "AdaptiveComputedTorque.step")
       for a in ("omega", "omega_d", "alpha_d")},
    **{("Impedance.step", a): _SATURATES for a in ("omega", "p_d", "v_d", "a_d", "force")},
    ("Impedance.step", "theta"): "its forward kinematics refuses it: the law degrades to zero",
    ("TrackingObserver.reset_to", "omega"): "a rate: the observer's state, kept as given",
    **{("Scenario", a): _KEPT for a in ("torque_limit", "observer_bandwidth_hz", "scene_rate")},
    ("Scenario.replace", "torque_limit"): _KEPT,
    **{("Scenario.point_to_point", a): _PATH for a in ("start", "end")},
    ("excitation", "torque_limit"): "a limit the design stays within: no limit at all",
    ("plan_calibration_poses", "noise"): "scales the expected spread only, which stays finite",
    **{("Homing", a): _KEPT for a in (
        "torque_bound", "speed", "kp", "kd", "still_tolerance", "backoff", "timeout", "compliance",
    )},
}

#: (callable, argument) whose huge values raise the model's error for what they cause, which
#: is not the argument alone; the error must still be a FiveBarError.
UNNAMED = {
    **{("FiveBar", a): "ImpossibleGeometryError: the links together can never close"
       for a in ("l1", "l2", "l3", "l4", "d")},
    ("FiveBar.replace", "l1"): "as FiveBar's l1",
    ("FiveBar", "c"): "NonFiniteError: the chains' mass properties overflow (m c^2)",
    ("AdaptiveComputedTorque", "kd"): "NonFiniteError: the law's adaptation gain (kd^2) overflows",
    ("ComputedTorque.critically_damped", "natural_frequency"): "its square kp overflows: kp",
    ("Homing.step", "dt"): "a tick longer than the timeout: HomingTimeout",
    ("identify", "tau"): "one 1e300 N m outlier swamps the fit: IdentificationError",
    ("calibrate", "p"): "one 1e300 m outlier: the fit does not converge (CalibrationError)",
}


def public_callables():
    """Every public callable of the package: functions, classes (their constructors) and
    the methods and static methods each class defines."""
    names = []
    for name in fivebar.__all__:
        obj = getattr(fivebar, name)
        if not callable(obj) or name.startswith("_"):
            continue
        if isinstance(obj, type) and issubclass(obj, BaseException):
            continue  # the error classes themselves: built from a message, by the module
        names.append(name)
        if isinstance(obj, type):
            for attr, raw in vars(obj).items():
                if attr.startswith("_"):
                    continue
                value = getattr(obj, attr)
                if isinstance(raw, (property, classmethod)) or not inspect.isroutine(value):
                    if not isinstance(raw, (staticmethod, classmethod)):
                        continue
                names.append(f"{name}.{attr}")
    return names


def test_every_callable_has_a_row():
    found = public_callables()
    missing = [n for n in found if n not in TABLE and n not in EXCUSED]
    assert not missing, f"callables with no row in TABLE nor a reason in EXCUSED: {missing}"
    stale = [n for n in list(TABLE) + list(EXCUSED) if n not in found]
    assert not stale, f"rows for callables the package does not have: {stale}"
    assert not set(TABLE) & set(EXCUSED)


def test_every_row_is_a_valid_call():
    for name, row in TABLE.items():
        row.call()


def _cases():
    for func, row in TABLE.items():
        for arg, kind in row.kinds.items():
            base = row.kwargs[arg]
            if kind is INT:
                for label, v in INTS.items():
                    yield pytest.param(func, arg, label, v, v, id=f"{func}-{arg}-{label}")
                continue
            for label, bad in VALUES.items():
                for k, v in enumerate(kind.values(base, bad)):
                    yield pytest.param(func, arg, label, bad, v, id=f"{func}-{arg}-{label}-{k}")
            for shape in kind.shapes:
                v = np.full(shape, 0.1)
                yield pytest.param(func, arg, "shape", None, v, id=f"{func}-{arg}-shape{shape}")


CASES = list(_cases())


def _names(message, func, arg):
    """Whether the message names the argument: itself, one of its entries (m1, rotor_A,
    gravity_x) or the model's name of the same quantity (ALIASES)."""
    names = [arg] + [a for a in (ALIASES.get((func, arg)), ALIASES.get(arg)) if a]
    return any(
        re.search(rf"(?<![A-Za-z0-9_.]){re.escape(n)}(?:[0-9]|_[ACxy])?(?![A-Za-z0-9_])", message)
        for n in names
    )


def _finite(x, depth=0):
    """No NaN or infinity anywhere in a result: arrays, tuples, numbers, and the public
    attributes of the module's objects."""
    if isinstance(x, np.ndarray):
        return x.dtype.kind not in "fc" or bool(np.all(np.isfinite(x)))
    if isinstance(x, (tuple, list)):
        return all(_finite(v, depth) for v in x)
    if isinstance(x, dict):
        return all(_finite(v, depth) for v in x.values())
    if isinstance(x, float):
        return math.isfinite(x)
    if x is None or isinstance(x, (int, str, bool)) or depth > 0:
        return True
    for name in dir(x):
        if name.startswith("_"):
            continue
        try:
            v = getattr(x, name)
        except ValueError:
            continue  # a property refusing to be computed, as Identification.model may
        if not callable(v) and not _finite(v, depth + 1):
            return False
    return True


def _holds(out, arg, bad):
    """A constructor that accepted a huge value keeps it exactly, sign included."""
    if not hasattr(out, arg) or callable(getattr(out, arg)):
        return True
    got = np.ravel(np.asarray(getattr(out, arg), dtype=float))
    return bool(np.any(got == bad))


@pytest.mark.parametrize("func,arg,label,bad,value", CASES)
def test_bad_input_is_refused_naming_the_argument(func, arg, label, bad, value):
    row = TABLE[func]
    try:
        out = row.call(**{arg: value})
    except ValueError as e:
        if label != "shape":
            assert isinstance(e, fivebar.FiveBarError), f"{type(e).__name__}: {e}"
        if (func, arg) in UNNAMED and label in ("huge", "-huge"):
            return
        assert _names(str(e), func, arg), f"the message does not name {arg}: {e}"
        return
    except BaseException as e:  # noqa: B036 - a PanicException is a BaseException
        pytest.fail(f"{type(e).__name__} instead of a ValueError: {e}")
    if (func, arg) in ACCEPTED and label in ("huge", "-huge"):
        assert _finite(out), f"{bad} accepted but the result is not finite: {out!r}"
        assert _holds(out, arg, bad), f"{bad} accepted but not kept: {getattr(out, arg)!r}"
        return
    pytest.fail(f"accepted {value!r}: returned {out!r}")


def test_the_table_is_large():
    # Every kind contributes its cases: a guard against a table that silently shrinks.
    assert len(CASES) > 1000, len(CASES)


def test_excuses_are_for_rows_of_the_table():
    for func, arg in list(ACCEPTED) + list(UNNAMED):
        assert arg in TABLE[func].kinds, (func, arg)
