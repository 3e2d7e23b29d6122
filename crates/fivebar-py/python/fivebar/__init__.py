"""Kinematics, dynamics and control of the planar 2-DOF 5-bar parallel manipulator.

The Rust library ``fivebar`` with numpy in and out::

    import numpy as np
    import fivebar

    fb = fivebar.FiveBar.default()
    theta_a = fb.inverse_kinematics([0.02, 0.25])          # (2,), elbows outward
    p, theta_p = fb.forward_kinematics(theta_a)            # back to P
    pts = np.column_stack([np.linspace(-0.05, 0.05, 1000), np.full(1000, 0.25)])
    thetas = fb.inverse_kinematics(pts)                    # (1000, 2), looped in Rust

Conventions (frames, angles, modes, parameters) are those of the project's
``docs/conventions.md``: A = (d/2, 0) carries theta1, C = (-d/2, 0) carries theta3, theta2 and
theta4 are relative; a working mode is the pair ``(right, left)`` of elbow signs
(``(1, -1)`` = elbows outward), an assembly mode is -1 or +1 (-1 the usual one).

Batches: every kinematic and dynamic method takes arrays of shape (2,) for one point or
(N, 2) for N points (inputs of shape (2,) are broadcast against batched ones) and returns
arrays with a leading N axis. A batch is looped in Rust with the GIL released. Error policy:
the first point that fails stops the call with an exception whose message and ``index``
attribute name that point; nothing is returned for the batch, and NaN is never returned.
:meth:`FiveBar.reachable` is the one mask-style query, for exploring the workspace.

Errors: every failure of the model is a :class:`FiveBarError` (a ``ValueError``), through
its subclasses :class:`NonFiniteError`, :class:`InvalidParameterError`,
:class:`ImpossibleGeometryError`, :class:`UnreachableError`, :class:`SingularError`,
:class:`PathRefusedError`, :class:`SimulationError`, :class:`IdentificationError` and
:class:`CalibrationError`. Arrays of the wrong shape raise
``ValueError``; values that are not real numbers raise ``TypeError``.
"""

from ._native import SINGULARITY_KINDS as _SINGULARITY_KINDS
from ._native import WORKING_MODES as _WORKING_MODES
from ._native import (
    AdaptiveComputedTorque,
    CalibrationError,
    Circle,
    ComputedTorque,
    ComputedTorqueGains,
    ControlOutput,
    Encoder,
    Excitation,
    FiveBar,
    FiveBarError,
    Homing,
    HomingOutput,
    IdentificationError,
    Impedance,
    ImpossibleGeometryError,
    InvalidParameterError,
    JointTrajectory,
    NonFiniteError,
    PathRefusedError,
    Pd,
    PdGains,
    PointToPoint,
    Scenario,
    SimulationError,
    SingularError,
    TrackingObserver,
    UnreachableError,
    __version__,
    calibrate,
    excitation,
    identify,
    identify_log,
    plan_calibration_poses,
    wrap_angle,
)
from ._fit import Calibration, Identification, PosePlan
from ._run import Run, RunLog, Series, Summary, read_run, simulate
from ._study import (
    RayExecutor,
    default_executor,
    scenario_columns,
    simulate_many,
    study_engine,
)

WORKING_MODES = _WORKING_MODES
"""All four working modes as pairs (right, left), in the paper's order (its Table 1)."""

PAPER_MODES = dict(enumerate(WORKING_MODES, start=1))
"""The paper's Mode 1..4 (its Table 1) as working-mode pairs (right, left)."""

OUTWARD = PAPER_MODES[1]
"""Working mode with both elbows outward, (right, left) = (+1, -1): the paper's Mode 1."""

ASSEMBLY_MODES = (-1, 1)
"""Both assembly modes; -1 (P on the far side of the line B-D from the base) is the usual one."""

SINGULARITY_KINDS = _SINGULARITY_KINDS
"""Column order of :meth:`FiveBar.singularity` and the values of ``SingularError.kind``."""

__all__ = [
    "ASSEMBLY_MODES",
    "AdaptiveComputedTorque",
    "Calibration",
    "CalibrationError",
    "Circle",
    "ComputedTorque",
    "ComputedTorqueGains",
    "ControlOutput",
    "Encoder",
    "Excitation",
    "FiveBar",
    "FiveBarError",
    "Homing",
    "HomingOutput",
    "Identification",
    "IdentificationError",
    "Impedance",
    "ImpossibleGeometryError",
    "InvalidParameterError",
    "JointTrajectory",
    "NonFiniteError",
    "OUTWARD",
    "PAPER_MODES",
    "PathRefusedError",
    "Pd",
    "PdGains",
    "PointToPoint",
    "PosePlan",
    "RayExecutor",
    "Run",
    "RunLog",
    "SINGULARITY_KINDS",
    "Scenario",
    "Series",
    "SimulationError",
    "SingularError",
    "Summary",
    "TrackingObserver",
    "UnreachableError",
    "WORKING_MODES",
    "__version__",
    "calibrate",
    "default_executor",
    "excitation",
    "identify",
    "identify_log",
    "plan_calibration_poses",
    "read_run",
    "scenario_columns",
    "simulate",
    "simulate_many",
    "study_engine",
    "wrap_angle",
]
