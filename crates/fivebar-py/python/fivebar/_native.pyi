"""Type stubs and documentation of the compiled module ``fivebar._native``.

Everything here is re-exported by ``fivebar``; import it from there. These docstrings are
the module's own: the build gives the compiled module the same text (``help()`` shows it).
Units are SI (m, rad, kg, s, N m). Frames, angles and modes follow the project's
``docs/conventions.md``.

Batch convention: an argument documented as ``_Vec2`` takes one point (shape (2,), e.g. a
tuple or a list of two numbers) or a batch (shape (N, 2)); when any argument is a batch, the
others of shape (2,) are broadcast and every output gains a leading N axis. Batches run in
Rust with the GIL released. The first failing point stops the call: its exception names the
point in the message and in its ``index`` attribute (``None`` for a single call).
"""

from os import PathLike
from typing import Any, Dict, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

from ._fit import Calibration, Identification, PosePlan

__version__: str
"""Version of the library."""

SERIES_COLUMNS: Tuple[Tuple[str, str, str, str, str, Optional[float]], ...]
"""The run record's columns as (name, unit, meaning, dtype, stored, resolution), in order: the
one list :class:`fivebar.Series`, the simulator's series and its logs are made from."""

SINGULARITY_KINDS: Tuple[str, str, str]
"""The core's names of the singularity kinds, in the column order of
:meth:`FiveBar.singularity`."""

WORKING_MODES: Tuple[Tuple[int, int], Tuple[int, int], Tuple[int, int], Tuple[int, int]]
"""The core's four working modes as pairs (right, left), in the paper's order (Mode 1..4)."""

__all__ = [
    "FiveBarError",
    "NonFiniteError",
    "InvalidParameterError",
    "ImpossibleGeometryError",
    "UnreachableError",
    "SingularError",
    "PathRefusedError",
    "SimulationError",
    "IdentificationError",
    "CalibrationError",
    "FiveBar",
    "Circle",
    "PointToPoint",
    "JointTrajectory",
    "Pd",
    "ComputedTorque",
    "ControlOutput",
    "Encoder",
    "TrackingObserver",
    "Scenario",
    "PdGains",
    "ComputedTorqueGains",
    "_simulate",
    "_read_log",
    "_as_logged",
    "SERIES_COLUMNS",
    "SINGULARITY_KINDS",
    "WORKING_MODES",
    "wrap_angle",
    "identify",
    "identify_log",
    "calibrate",
    "plan_calibration_poses",
    "Excitation",
    "excitation",
    "_excitation_from_parts",
    "Impedance",
    "AdaptiveComputedTorque",
    "Homing",
    "HomingOutput",
    "__version__",
]

_ArrayLike = npt.ArrayLike
_Vec2 = npt.ArrayLike
"""One pair, shape (2,), or a batch of pairs, shape (N, 2)."""
_Mode = Tuple[int, int]
"""A working mode: the elbow signs (right, left), each -1 or +1."""
_Pair = Union[float, Tuple[float, float], Sequence[float]]
"""A number for both joints, or one per joint (A, C)."""
_FloatArray = npt.NDArray[np.float64]

# ----------------------------------------------------------------------------- errors

class FiveBarError(ValueError):
    """Base class of every error of the 5-bar model (a ``ValueError``).

    Attributes common to all: ``index`` (the failing point of a batch, or ``None``).
    """

    index: Optional[int]

class NonFiniteError(FiveBarError):
    """An input (angle, rate, point, torque, time) was NaN or infinite.

    ``what`` names the input, e.g. ``"theta_a"``.
    """

    what: str

class InvalidParameterError(FiveBarError):
    """A parameter or setting is outside its valid range.

    ``name`` is the parameter (e.g. ``"l1"``, ``"m3"``, ``"margin"``), ``expected`` its valid
    range (e.g. ``"a finite value > 0"``) and ``value`` the value given.
    """

    name: str
    expected: str
    value: float

class ImpossibleGeometryError(InvalidParameterError):
    """The link lengths can never close the loop, whatever the motor angles."""

class UnreachableError(FiveBarError):
    """The point is outside the workspace of the working mode (inverse kinematics), or the
    two chains cannot meet for these motor angles (forward kinematics)."""

class SingularError(FiveBarError):
    """The configuration is closer to a singularity than the margin allows.

    ``kind`` is ``"type1_right"`` (|sin theta2|), ``"type1_left"`` (|sin theta4|) or
    ``"type2"`` (|sin(phi4 - phi2)|, links 2 and 4 aligned); ``measure`` is the measure and
    ``margin`` the limit it fell below.
    """

    kind: str
    measure: float
    margin: float

class PathRefusedError(FiveBarError):
    """A trajectory was refused before it started.

    ``time`` is the first offending time (s from the start); ``cause`` is
    ``"unreachable"``, ``"singular"`` (then ``kind``, ``measure``, ``margin`` are set;
    otherwise they are ``None``), ``"assembly_change"`` (the path would cross a type II
    singularity), ``"mode_change"``, ``"non_finite"`` or ``"torque_limit"`` (then ``motor``,
    ``"A"`` or ``"C"``, needs ``torque`` N m where ``allowed`` is allowed).
    """

    time: float
    cause: str
    kind: Optional[str]
    measure: Optional[float]
    margin: Optional[float]

class SimulationError(FiveBarError):
    """A simulation could not be set up or run: the MCAP log could not be written (``path``
    is set; raised before the run starts when the file cannot be created), or the plant
    diverged (``time`` and ``gap`` are set)."""

class IdentificationError(FiveBarError):
    """The data cannot identify the base parameters (:func:`identify`, :func:`identify_log`).

    ``cause`` says why, with the variant's fields as attributes:

    - ``"too_few_samples"``: ``got`` samples given, ``need`` at least.
    - ``"length_mismatch"``: input ``what`` has ``len`` rows, ``expected`` expected.
    - ``"non_uniform_time"``: the step ``t[index + 1] - t[index]`` is ``step`` s,
      ``expected`` the first step.
    - ``"non_finite"``: input ``what`` holds NaN or an infinity, first at row ``index``.
    - ``"not_excited"``: the data do not excite base parameter ``name`` (its direction has
      relative singular value ``relative_singular_value``).

    A sample the model refuses (unreachable angles, a singular configuration) raises the
    model's own class (:class:`SingularError`...) with ``index`` the row.
    """

    cause: str

class CalibrationError(FiveBarError):
    """The measurements cannot calibrate the geometry (:func:`calibrate`,
    :func:`plan_calibration_poses`).

    ``cause`` says why, with the variant's fields as attributes:

    - ``"too_few_points"``: ``given`` rows (or poses), ``needed`` for ``fitted`` quantities.
    - ``"length_mismatch"``: ``theta_a`` and ``p`` rows differ.
    - ``"non_finite"``: input ``what`` holds NaN or an infinity, first at row ``index``.
    - ``"nothing_to_fit"``: the fit set is empty.
    - ``"unknown_quantity"``: ``name`` is not one of the ``fit`` names.
    - ``"unidentifiable"``: the poses cannot pin down quantity ``name`` (reciprocal
      condition ``rcond``).
    - ``"not_converged"``: no convergence in ``iterations`` (residual RMS ``rms``, m).
    - ``"wrong_mode"``: row ``index`` is not in the working mode given.
    - ``"not_enough_poses"``: ``requested`` poses, only ``available`` candidates.

    Bad arguments (a margin outside [0, 1), a negative noise) raise
    :class:`InvalidParameterError`; the model's refusals (forward kinematics at a row, a
    fitted geometry that is no rig) raise the model's own class with ``index`` the row.
    """

    cause: str

# ----------------------------------------------------------------------------- the rig

@final
class FiveBar:
    """The rig: geometry and dynamic parameters, validated on construction.

    Immutable, hashable, picklable; two rigs compare equal when all parameters are equal.

    Parameters (docs/conventions.md, "Dynamic parameters"):

    - ``l1, l2, l3, l4``: link lengths, m (> 0): A-B, B-P, C-D, D-P.
    - ``d``: distance between the motor axes A and C, m (>= 0; 0 is coaxial motors).
    - ``m``: masses of links 1..4, kg (> 0).
    - ``c``: centre-of-mass distance of each link from its proximal joint, m (any finite
      value; negative is a counterweight). Default: mid-link, ``l_i / 2``.
    - ``J``: inertia of each link about its centre of mass, kg m^2 (>= 0). Default: slender
      bars, ``m_i l_i^2 / 12``.
    - ``rotor``: rotor inertia of the motors at A and C, kg m^2 (>= 0). Default (0, 0), as
      for ``gravity``, ``viscous`` and ``coulomb``.
    - ``payload``: point mass at P, kg (>= 0).
    - ``gravity``: in-plane gravity acceleration, m/s^2, e.g. ``(0, -9.81)`` upright.
    - ``viscous``, ``coulomb``: friction at A and C, N m s/rad and N m (>= 0).
    - ``margin``: singularity margin in (0, 1); functions that blow up at a singularity
      refuse configurations whose measure is below it.

    Raises :class:`InvalidParameterError` naming the first bad parameter,
    :class:`ImpossibleGeometryError` for lengths that can never close the loop,
    ``ValueError`` for a tuple of the wrong length, ``TypeError`` for non-numbers.
    """

    def __new__(
        cls,
        l1: float,
        l2: float,
        l3: float,
        l4: float,
        d: float,
        *,
        m: Sequence[float],
        c: Optional[Sequence[float]] = None,
        J: Optional[Sequence[float]] = None,
        rotor: Optional[Sequence[float]] = None,
        payload: float = 0.0,
        gravity: Optional[Sequence[float]] = None,
        viscous: Optional[Sequence[float]] = None,
        coulomb: Optional[Sequence[float]] = None,
        margin: float = 1e-6,
    ) -> "FiveBar": ...
    @staticmethod
    def default() -> "FiveBar":
        """The project's default rig: d = 0.15 m, l = (0.20, 0.25, 0.20, 0.25) m, links of
        0.3/0.2 kg with the centre of mass mid-link and J = m l^2 / 12, rotor inertia
        1e-4 kg m^2, horizontal, frictionless, margin 1e-6."""
    def replace(self, **changes: Any) -> "FiveBar":
        """A copy with some constructor arguments changed, e.g. ``fb.replace(payload=0.2)``.

        The others keep their values: ``c`` and ``J`` are not recomputed from a new ``m`` or
        length. Unknown names raise ``TypeError``.
        """
    def as_dict(self) -> Dict[str, Any]:
        """The constructor's keyword arguments for this rig (``FiveBar(**fb.as_dict())``
        rebuilds it)."""
    @property
    def l1(self) -> float:
        """Length of link 1 (A to B), m."""
    @property
    def l2(self) -> float:
        """Length of link 2 (B to P), m."""
    @property
    def l3(self) -> float:
        """Length of link 3 (C to D), m."""
    @property
    def l4(self) -> float:
        """Length of link 4 (D to P), m."""
    @property
    def d(self) -> float:
        """Distance between the motor axes, m."""
    @property
    def m(self) -> Tuple[float, float, float, float]:
        """Link masses, kg."""
    @property
    def c(self) -> Tuple[float, float, float, float]:
        """Centre-of-mass distances from the proximal joints, m."""
    @property
    def J(self) -> Tuple[float, float, float, float]:
        """Link inertias about their centres of mass, kg m^2."""
    @property
    def rotor(self) -> Tuple[float, float]:
        """Rotor inertias at A and C, kg m^2."""
    @property
    def payload(self) -> float:
        """Point mass at P, kg."""
    @property
    def gravity(self) -> Tuple[float, float]:
        """In-plane gravity, m/s^2."""
    @property
    def viscous(self) -> Tuple[float, float]:
        """Viscous friction at A and C, N m s/rad."""
    @property
    def coulomb(self) -> Tuple[float, float]:
        """Coulomb friction at A and C, N m."""
    @property
    def margin(self) -> float:
        """Singularity margin (dimensionless)."""
    @property
    def a(self) -> Tuple[float, float]:
        """Motor axis A = (d/2, 0), m."""
    @property
    def C(self) -> Tuple[float, float]:
        """Motor axis C = (-d/2, 0), m."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def forward_kinematics(
        self, theta_a: _Vec2, assembly: int = -1
    ) -> Tuple[_FloatArray, _FloatArray]:
        """Forward kinematics: ``(p, theta_p)`` for active angles ``theta_a = [theta1, theta3]``
        (rad) in the assembly mode (-1 or +1).

        ``p`` is P (m) and ``theta_p = [theta2, theta4]`` the passive angles (rad, wrapped to
        (-pi, pi]); shapes (2,), (2,), or (N, 2), (N, 2) for a batch.
        Raises :class:`UnreachableError` when the chains cannot meet, :class:`NonFiniteError`.
        """
    def inverse_kinematics(self, p: _Vec2, mode: _Mode = (1, -1)) -> _FloatArray:
        """Inverse kinematics: the active angles ``[theta1, theta3]`` (rad, wrapped to
        (-pi, pi]) that put P at ``p`` (m) in the working mode ``(right, left)``.

        Shape (2,) or (N, 2). Raises :class:`UnreachableError` for a point out of reach,
        :class:`NonFiniteError`.
        """
    def reachable(
        self, p: _Vec2, mode: _Mode = (1, -1)
    ) -> Union[bool, npt.NDArray[np.bool_]]:
        """Whether P can reach ``p`` in the working mode: a bool, or a bool mask of shape
        (N,) for a batch. The one mask-style query: unreachable points are ``False``, not
        errors (non-finite points still raise :class:`NonFiniteError`)."""
    def jacobian(self, theta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """The Jacobian J (2x2, m/rad) by the paper's orthogonality method (eqs. 8-10):
        ``pdot = J @ theta_a_dot``. Shape (2, 2) or (N, 2, 2).
        Raises :class:`SingularError` (type II) below the margin, :class:`UnreachableError`.
        """
    def inverse_jacobian(self, theta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """The inverse Jacobian (rad/m): ``theta_a_dot = inverse_jacobian @ pdot``.
        Shape (2, 2) or (N, 2, 2). Raises :class:`SingularError` (type I) below the margin.
        """
    def passive_jacobian(self, theta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """The passive Jacobian ``G = d theta_p / d theta_a`` (2x2).
        Shape (2, 2) or (N, 2, 2). Raises :class:`SingularError` (type II) below the margin.
        """
    def w_matrix(self, theta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """``W = [I; G]`` (4x2, eq. 12): ``theta_dot = W @ theta_a_dot`` in the joint order
        ``[theta1, theta3, theta2, theta4]``. Shape (4, 2) or (N, 4, 2).
        Raises :class:`SingularError` (type II) below the margin.
        """
    def w_bias(self, theta_a: _Vec2, dtheta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """The bias term ``Wdot @ theta_a_dot`` (rad/s^2, first two entries zero), so that
        ``theta_ddot = W @ ddtheta_a + w_bias``. Shape (4,) or (N, 4)."""
    def jacobian_bias(self, theta_a: _Vec2, dtheta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """``Jdot @ theta_a_dot``: the acceleration of P (m/s^2) when ``ddtheta_a = 0``.
        Shape (2,) or (N, 2)."""
    def inverse_dynamics(
        self, theta_a: _Vec2, dtheta_a: _Vec2, ddtheta_a: _Vec2, assembly: int = -1
    ) -> _FloatArray:
        """Closed-chain inverse dynamics: the motor torques (N m) for active angles, rates
        and accelerations, ``tau_a = W^T (M0 theta_ddot + V0 + G0) + friction``, rotor and
        payload included. Shape (2,) or (N, 2).
        Raises :class:`SingularError` (type II) below the margin, :class:`NonFiniteError`.
        """
    def forward_dynamics(
        self, theta_a: _Vec2, dtheta_a: _Vec2, tau_a: _Vec2, assembly: int = -1
    ) -> _FloatArray:
        """Closed-chain forward dynamics from the reduced model: the active accelerations
        (rad/s^2) under motor torques ``tau_a``, ``M_a^-1 (tau_a - h_a - friction)``.
        Shape (2,) or (N, 2). Raises :class:`SingularError` (type II) below the margin.
        """
    def estimate_force(
        self,
        theta_a: _Vec2,
        dtheta_a: _Vec2,
        ddtheta_a: _Vec2,
        tau_a: _Vec2,
        assembly: int = -1,
    ) -> _FloatArray:
        """The external force on P (N, world frame: the force applied on the rig from
        outside) from the motor torques ``tau_a`` (N m) and the motion:
        ``F = J^-T (inverse_dynamics(theta_a, dtheta_a, ddtheta_a) - tau_a)``, since
        ``M_a ddtheta_a + h_a + friction = tau_a + J^T F``. Shape (2,) or (N, 2).
        Raises :class:`SingularError` below the margin for type II (unbounded dynamics) and
        type I (a force along a stretched chain makes no torque and cannot be seen)."""
    def reduced_model(
        self, theta_a: _Vec2, dtheta_a: _Vec2, assembly: int = -1
    ) -> Tuple[_FloatArray, _FloatArray]:
        """The reduced model ``(M_a, h_a)``: ``M_a = W^T M0 W`` (2x2, kg m^2, symmetric
        positive definite) and ``h_a = W^T (M0 Wdot theta_a_dot + V0 + G0)`` (N m), so that
        ``M_a @ ddtheta_a + h_a + friction = tau_a``. Shapes (2, 2), (2,) or batched."""
    def friction(self, dtheta_a: _Vec2) -> _FloatArray:
        """Friction torque at the active joints, ``viscous * omega + coulomb * sign(omega)``
        (N m). Shape (2,) or (N, 2)."""
    def singularity(self, theta_a: _Vec2, assembly: int = -1) -> _FloatArray:
        """The singularity measures ``[type1_right, type1_left, type2]`` =
        ``[|sin theta2|, |sin theta4|, |sin(phi4 - phi2)|]`` (each in [0, 1]) of the
        configuration at ``theta_a``. Shape (3,) or (N, 3)."""
    def singularity_at(self, p: _Vec2, mode: _Mode = (1, -1)) -> _FloatArray:
        """The singularity measures (as :meth:`singularity`) of the configuration that puts
        P at ``p`` in the working mode. Shape (3,) or (N, 3).
        Raises :class:`UnreachableError`."""
    def assembly_at(self, p: _Vec2, mode: _Mode = (1, -1)) -> Union[int, npt.NDArray[np.int64]]:
        """The assembly mode (-1 or +1) of the configuration that puts P at ``p`` in the
        working mode: an int, or an int64 array (N,). With it, forward kinematics of the
        inverse kinematics gives ``p`` back."""
    def working_mode(
        self, theta_a: _Vec2, assembly: int = -1
    ) -> Union[_Mode, npt.NDArray[np.int64]]:
        """The working mode ``(right, left)`` of the configuration at ``theta_a``: a tuple,
        or an int64 array (N, 2)."""

# ----------------------------------------------------------------------------- trajectories

@final
class Circle:
    """The paper's circle: centre (m), diameter (m), tangential speed once ramped up (m/s),
    total duration (s), phase of the start point from +x (rad; counter-clockwise travel;
    default -pi/2, the bottom)
    and the time to ramp the speed up from rest and down at the end (s; quintic, so the
    acceleration has no step). Immutable, hashable, picklable.

    Raises :class:`InvalidParameterError` for a non-positive diameter or duration, a
    negative ramp, or non-finite values.
    """

    def __new__(
        cls,
        center: Sequence[float],
        diameter: float,
        speed: float,
        duration: float,
        start_phase: Optional[float] = None,
        ramp: float = 0.5,
    ) -> "Circle": ...
    @staticmethod
    def paper(duration: float) -> "Circle":
        """The paper's experiment on the default rig: 0.1 m circle about (0, 0.25) m at
        0.3142 m/s (one turn a second), starting at the bottom, 0.5 s ramps."""
    @property
    def center(self) -> Tuple[float, float]:
        """Centre, m."""
    @property
    def diameter(self) -> float:
        """Diameter, m."""
    @property
    def speed(self) -> float:
        """Tangential speed once ramped up, m/s."""
    @property
    def duration(self) -> float:
        """Total time, ramps included, s."""
    @property
    def start_phase(self) -> float:
        """Phase of the start point from +x, rad."""
    @property
    def ramp(self) -> float:
        """Ramp time, s."""
    @property
    def rate(self) -> float:
        """Angular rate of the phase once ramped up, rad/s."""
    def sample(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2) of P at time ``t`` (s):
        shapes (2,) each, or (N, 2) for an array of N times. Times outside
        [0, duration] hold the end points."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class PointToPoint:
    """A straight move of P from ``start`` to ``end`` (m) in ``duration`` seconds with
    quintic time scaling: at rest at both ends. Immutable, hashable, picklable."""

    def __new__(cls, start: Sequence[float], end: Sequence[float], duration: float) -> "PointToPoint": ...
    @property
    def start(self) -> Tuple[float, float]:
        """Start point, m."""
    @property
    def end(self) -> Tuple[float, float]:
        """End point, m."""
    @property
    def duration(self) -> float:
        """Duration, s."""
    def sample(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Position, velocity and acceleration of P at time(s) ``t`` (as :meth:`Circle.sample`)."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class JointTrajectory:
    """A task path checked on a rig and turned into joint space for one working mode.

    The constructor walks the whole path every ``step`` seconds and refuses it with
    :class:`PathRefusedError` (first offending time and cause) if it leaves the workspace,
    comes closer to a singularity than ``margin`` (dimensionless; the rig's own margin is
    the floor), or would need another assembly mode than at its start: an accepted path
    never jumps between branches. Picklable; equal when rig, path, mode, margin and step are.
    """

    def __new__(
        cls,
        rig: FiveBar,
        path: Union[Circle, PointToPoint],
        mode: _Mode = (1, -1),
        margin: float = 0.05,
        step: float = 1e-3,
    ) -> "JointTrajectory": ...
    def sample(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Desired active angles (rad), rates (rad/s) and accelerations (rad/s^2) at time(s)
        ``t`` (s), through inverse kinematics, ``J^-1`` and its derivative: shapes (2,) each,
        or (N, 2) for N times. ``ctrl.step(theta, omega, *traj.sample(t))`` feeds a
        controller."""
    def task(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """The task-space point (p, v, a) at time(s) ``t``."""
    @property
    def duration(self) -> float:
        """The path's duration, s."""
    @property
    def mode(self) -> _Mode:
        """The working mode the path keeps."""
    @property
    def assembly(self) -> int:
        """The assembly mode the path keeps (that of its start), -1 or +1."""
    @property
    def rig(self) -> FiveBar:
        """The rig it was checked on."""
    @property
    def path(self) -> Union[Circle, PointToPoint]:
        """The task-space path."""
    @property
    def margin(self) -> float:
        """The singularity margin the path was checked against."""
    @property
    def step(self) -> float:
        """The check's time step, s."""
    def __eq__(self, other: object, /) -> bool: ...

# ----------------------------------------------------------------------------- control

@final
class ControlOutput:
    """What a control step returns."""

    @property
    def torque(self) -> _FloatArray:
        """Torques to apply at A and C, N m, within the limits (2,)."""
    @property
    def demanded(self) -> _FloatArray:
        """The law's torques before saturation, N m (2,)."""
    @property
    def saturated(self) -> Tuple[bool, bool]:
        """Whether each motor hit its limit."""
    @property
    def degraded(self) -> bool:
        """The law could not use its full model here (too close to a singularity) and fell
        back to a safe degraded form. Always False for PD."""

@final
class Pd:
    """Joint-independent PD with an optional integral term:
    ``tau = kp (theta_d - theta) + kd (omega_d - omega) + ki * integral``, saturated at
    ``limit``. The integrator only runs while neither motor saturates.

    _Gains and limits are a number (both joints) or a pair (A, C): ``kp`` N m/rad, ``kd``
    N m s/rad, ``ki`` N m/(rad s) (default 0), ``limit`` N m (default 1), ``dt`` the control
    period in s (default 1/400). Raises :class:`InvalidParameterError` for negative gains, a
    non-positive limit or period.

    Pickling and equality cover the settings; the integrator state starts from zero in a
    copy.
    """

    def __new__(
        cls,
        kp: _Pair,
        kd: _Pair,
        ki: Optional[_Pair] = None,
        limit: Optional[_Pair] = None,
        dt: float = 0.0025,
    ) -> "Pd": ...
    @property
    def kp(self) -> Tuple[float, float]:
        """Stiffness per joint, N m/rad."""
    @property
    def kd(self) -> Tuple[float, float]:
        """Damping per joint, N m s/rad."""
    @property
    def ki(self) -> Tuple[float, float]:
        """Integral gain per joint, N m/(rad s)."""
    @property
    def limit(self) -> Tuple[float, float]:
        """Torque limit per motor, N m."""
    @property
    def dt(self) -> float:
        """Control period, s."""
    def step(
        self,
        theta: _ArrayLike,
        omega: _ArrayLike,
        theta_d: _ArrayLike,
        omega_d: Optional[_ArrayLike] = None,
        alpha_d: Optional[_ArrayLike] = None,
    ) -> ControlOutput:
        """One control step: measured active angles (rad) and rates (rad/s), desired angles,
        rates and accelerations (shape (2,) each; omitted rates and accelerations are zero)
        in, saturated torques out. Never returns NaN or a torque past the limit.
        Raises :class:`NonFiniteError`; ``ValueError`` for a batch."""
    def reset(self) -> None:
        """Clears the integrator."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class ComputedTorque:
    """The paper's computed-torque law through W (eqs. 16-19):
    ``u = alpha_d + kd (omega_d - omega) + kp (theta_d - theta)`` lifted through W and fed
    through the model, ``tau = M_a u + h_a + friction``, saturated at ``limit``.

    ``model`` is the controller's model of the rig (it may differ from the real one);
    ``kp`` (1/s^2) and ``kd`` (1/s) a number or a pair (defaults 2500 and 100: critically
    damped at 50 rad/s); ``limit`` N m (default 1); ``assembly`` the mode the rig runs in;
    ``guard`` the singularity measure below which the law degrades (default 0.02): it then
    evaluates the model at the desired configuration, or scales the outer loop by an inertia
    bound, and reports ``degraded``. Picklable; equal when all settings are.
    """

    def __new__(
        cls,
        model: FiveBar,
        kp: Optional[_Pair] = None,
        kd: Optional[_Pair] = None,
        limit: Optional[_Pair] = None,
        assembly: int = -1,
        guard: float = 0.02,
    ) -> "ComputedTorque": ...
    @staticmethod
    def critically_damped(
        model: FiveBar,
        natural_frequency: float,
        damping: float = 1.0,
        limit: float = 1.0,
        assembly: int = -1,
        guard: float = 0.02,
    ) -> "ComputedTorque":
        """An outer loop with ``kp = wn^2`` and ``kd = 2 damping wn`` (critically damped for
        ``damping = 1``), ``wn`` = ``natural_frequency`` in rad/s."""
    @property
    def model(self) -> FiveBar:
        """The controller's model of the rig."""
    @property
    def kp(self) -> Tuple[float, float]:
        """Outer-loop stiffness per joint, 1/s^2."""
    @property
    def kd(self) -> Tuple[float, float]:
        """Outer-loop damping per joint, 1/s."""
    @property
    def limit(self) -> Tuple[float, float]:
        """Torque limit per motor, N m."""
    @property
    def assembly(self) -> int:
        """Assembly mode the rig runs in."""
    @property
    def guard(self) -> float:
        """Singularity measure below which the law degrades."""
    def step(
        self,
        theta: _ArrayLike,
        omega: _ArrayLike,
        theta_d: _ArrayLike,
        omega_d: Optional[_ArrayLike] = None,
        alpha_d: Optional[_ArrayLike] = None,
    ) -> ControlOutput:
        """One control step (as :meth:`Pd.step`). Near a singularity the torque stays finite
        and within the limits and ``degraded`` is set."""
    def reset(self) -> None:
        """Clears internal state (the law keeps none)."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class Encoder:
    """An incremental encoder: angles quantized to the nearest of ``counts_per_rev`` counts
    a turn (default None: 32,000, the paper's motors). Immutable, hashable, picklable."""

    def __new__(cls, counts_per_rev: Optional[int] = None) -> "Encoder": ...
    @property
    def counts_per_rev(self) -> int:
        """Counts per revolution."""
    @property
    def resolution(self) -> float:
        """One count, rad."""
    def counts(self, angle: Union[float, _ArrayLike]) -> Union[int, npt.NDArray[np.int64]]:
        """The count an angle (rad) reads as: an int, or an int64 array for an array."""
    def angle(self, counts: Union[int, _ArrayLike]) -> Union[float, _FloatArray]:
        """The angle (rad) a count stands for: a float, or an array for an array."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class TrackingObserver:
    """An alpha-beta-gamma tracking observer per joint (constant-acceleration model, triple
    pole at ``bandwidth_hz``) sampled every ``dt`` seconds: angle and rate estimates from
    quantized angles, with no steady-state lag on ramps and parabolas."""

    def __new__(cls, dt: float = 0.0025, bandwidth_hz: float = 100.0) -> "TrackingObserver": ...
    def update(self, theta: _ArrayLike) -> Tuple[_FloatArray, _FloatArray]:
        """Feeds one measured angle pair (rad, unwrapped) and returns the filtered
        ``(theta, omega)``. The first call starts the observer at rest there."""
    def reset_to(self, theta: _ArrayLike, omega: _ArrayLike) -> None:
        """Starts the observer at a known state."""
    @property
    def acceleration(self) -> _FloatArray:
        """The current acceleration estimate, rad/s^2."""

def wrap_angle(angle: Union[float, _ArrayLike]) -> Union[float, _FloatArray]:
    """Wraps angle(s) to (-pi, pi]."""

# ----------------------------------------------------------------------------- simulation

@final
class PdGains:
    """PD gains for a :class:`Scenario`, equal on both joints: ``kp`` N m/rad, ``kd``
    N m s/rad, ``ki`` N m/(rad s). Defaults: the simulator's gains tuned for the paper's
    circle on the default rig."""

    def __new__(
        cls, kp: Optional[float] = None, kd: Optional[float] = None, ki: Optional[float] = None
    ) -> "PdGains": ...
    @property
    def kp(self) -> float:
        """Stiffness, N m/rad."""
    @property
    def kd(self) -> float:
        """Damping, N m s/rad."""
    @property
    def ki(self) -> float:
        """Integral gain, N m/(rad s)."""
    @property
    def name(self) -> str:
        """``"PD"``, or ``"PID"`` with an integral gain."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class ComputedTorqueGains:
    """Computed-torque gains for a :class:`Scenario`: outer-loop natural frequency (rad/s)
    and damping ratio, ``kp = wn^2``, ``kd = 2 damping wn``. Defaults: the simulator's
    tuned values for the law (50 rad/s and 1; 90 rad/s and 0.5 for ``"integral"``).
    ``law`` picks the law they drive: ``"computed_torque"`` (default), ``"integral"``
    (outer-loop integral action with anti-windup, a real pole at ``-wn`` and the pair
    ``s^2 + 2 damping wn s + wn^2``: ``kp = (1 + 2 damping) wn^2``, ``kd = (1 + 2 damping)
    wn``, ``ki = wn^3``) or ``"adaptive"`` (adaptive computed torque, the scenario's model
    as its prior)."""

    def __new__(
        cls,
        natural_frequency: Optional[float] = None,
        damping: Optional[float] = None,
        law: str = "computed_torque",
    ) -> "ComputedTorqueGains": ...
    @property
    def natural_frequency(self) -> float:
        """Natural frequency, rad/s."""
    @property
    def damping(self) -> float:
        """Damping ratio."""
    @property
    def kp(self) -> float:
        """``natural_frequency**2`` (``(1 + 2 damping) natural_frequency**2`` for
        ``"integral"``), 1/s^2."""
    @property
    def kd(self) -> float:
        """``2 * damping * natural_frequency`` (``(1 + 2 damping) natural_frequency`` for
        ``"integral"``), 1/s."""
    @property
    def law(self) -> str:
        """``"computed_torque"``, ``"integral"`` or ``"adaptive"``."""
    @property
    def name(self) -> str:
        """``"CT"``, ``"CT+I"`` or ``"Adaptive CT"``."""
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

_Gains = Union[PdGains, ComputedTorqueGains, str]

@final
class Scenario:
    """A closed-loop run on the rapier plant: everything it needs, in SI units.

    Every argument is optional; the defaults are the paper's experiment on the default rig
    with an exact model and computed torque (:meth:`paper`):

    - ``plant``: the real rig the physics engine simulates (``FiveBar``).
    - ``model``: the controller's model (default: the plant, an exact model); give another
      rig to study mismatch.
    - ``trajectory``: a :class:`Circle` or :class:`PointToPoint`.
    - ``mode``: working mode; ``path_margin``: smallest singularity measure the path may
      reach.
    - ``controller``: :class:`PdGains`, :class:`ComputedTorqueGains`, or one of ``"pd"``,
      ``"pid"``, ``"computed_torque"``, ``"computed_torque_integral"``, ``"adaptive"``,
      ``"impedance"`` for the simulator's tuned gains (impedance: K = 1500 N/m,
      D = 15 N s/m at P, gravity and friction compensated; it reads back as the string).
    - ``torque_limit`` (N m), ``control_rate`` (Hz), ``substeps`` (physics steps a tick;
      the physics rate must be at least 2 kHz), ``solver_iterations``.
    - ``encoder_counts`` (0: exact angles), ``velocity`` (``"observer"``,
      ``"difference"`` or ``"exact"``), ``observer_bandwidth_hz``.
    - ``feedforward_lead``: fraction of a period the feed-forward is taken ahead.
    - ``scene_rate``: rate of the log's ``/scene`` channel, Hz (default 30; 0: none).
    - ``duration`` (s; default the trajectory's) and ``score``: the window (start, end)
      of the summary figures (default: for a circle, after one settling turn to the ramp
      down; for a move, the whole run).

    Raises :class:`InvalidParameterError` naming a bad setting. Immutable, picklable,
    equal when every setting is (not hashable).
    """

    def __new__(
        cls,
        *,
        plant: Optional[FiveBar] = None,
        model: Optional[FiveBar] = None,
        trajectory: Optional[Union[Circle, PointToPoint]] = None,
        mode: Optional[_Mode] = None,
        path_margin: Optional[float] = None,
        controller: Optional[_Gains] = None,
        torque_limit: Optional[float] = None,
        control_rate: Optional[float] = None,
        substeps: Optional[int] = None,
        solver_iterations: Optional[int] = None,
        encoder_counts: Optional[int] = None,
        velocity: Optional[str] = None,
        observer_bandwidth_hz: Optional[float] = None,
        feedforward_lead: Optional[float] = None,
        scene_rate: Optional[float] = None,
        duration: Optional[float] = None,
        score: Optional[Tuple[float, float]] = None,
    ) -> "Scenario": ...
    @staticmethod
    def paper(controller: Optional[_Gains] = None) -> "Scenario":
        """The paper's experiment: the 0.1 m circle at 0.3142 m/s on the default rig, 400 Hz
        control, 1 N m limit, 32,000-count encoders, three scored turns."""
    @staticmethod
    def circle(controller: Optional[_Gains] = None, scored_turns: Optional[int] = None) -> "Scenario":
        """As :meth:`paper` with ``scored_turns`` scored turns (default None: three)."""
    @staticmethod
    def point_to_point(
        start: Sequence[float],
        end: Sequence[float],
        move_time: float,
        hold: float = 0.5,
        controller: Optional[_Gains] = None,
    ) -> "Scenario":
        """A move of P from ``start`` to ``end`` (m) in ``move_time`` s on the default rig,
        then ``hold`` s at rest; the whole run is scored."""
    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some settings changed, e.g. ``sc.replace(plant=rig.replace(payload=0.2))``
        (the model stays: a mismatch study). A new trajectory without a new duration or score
        takes its own defaults for them."""
    def as_dict(self) -> Dict[str, Any]:
        """The constructor's keyword arguments for this scenario."""
    @property
    def plant(self) -> FiveBar:
        """The real rig the physics engine simulates."""
    @property
    def model(self) -> FiveBar:
        """The controller's model of the rig."""
    @property
    def trajectory(self) -> Union[Circle, PointToPoint]:
        """The path of P."""
    @property
    def mode(self) -> _Mode:
        """Working mode."""
    @property
    def path_margin(self) -> float:
        """Smallest singularity measure the path may reach."""
    @property
    def controller(self) -> Union[PdGains, ComputedTorqueGains, str]:
        """The control law and its gains (``"impedance"`` for the impedance law)."""
    @property
    def torque_limit(self) -> float:
        """Motor torque limit, N m."""
    @property
    def control_rate(self) -> float:
        """Control rate, Hz."""
    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
    @property
    def solver_iterations(self) -> int:
        """rapier solver iterations per physics step."""
    @property
    def encoder_counts(self) -> int:
        """Encoder counts per revolution (0: exact angles)."""
    @property
    def velocity(self) -> str:
        """``"observer"``, ``"difference"`` or ``"exact"``."""
    @property
    def observer_bandwidth_hz(self) -> Optional[float]:
        """Bandwidth of the tracking observer, Hz (None unless ``velocity`` is observer)."""
    @property
    def feedforward_lead(self) -> float:
        """Fraction of a control period the feed-forward is taken ahead."""
    @property
    def scene_rate(self) -> float:
        """Rate of the log's scene channel, Hz (0: no scene)."""
    @property
    def duration(self) -> float:
        """Simulated time, s."""
    @property
    def score(self) -> Tuple[float, float]:
        """Scoring window (start, end), s."""
    @property
    def control_period(self) -> float:
        """Control period, s."""
    @property
    def physics_step(self) -> float:
        """Physics step, s."""
    @property
    def steps(self) -> int:
        """Number of control ticks (samples of every series)."""
    def __eq__(self, other: object, /) -> bool: ...

def _simulate(
    scenario: Scenario, log: Optional[Union[str, PathLike[str]]] = None
) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
    """Runs a scenario; use :func:`fivebar.simulate`."""

def _read_log(
    path: Union[str, PathLike[str]],
) -> Tuple[Dict[str, np.ndarray], Dict[str, int], Dict[str, str], bool, int]:
    """Reads a run's MCAP log; use :func:`fivebar.read_run`."""

def _as_logged(name: str, values: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """A record column's values as its log stores them; use :meth:`fivebar.Series.as_logged`."""

# ----------------------------------------------------------------------------- model from data

def identify(
    t: _ArrayLike,
    theta_a: _ArrayLike,
    tau: _ArrayLike,
    model: FiveBar,
    *,
    assembly: int = -1,
    friction: bool = True,
) -> Identification:
    """Identifies the base parameters (inertias, first moments, payload, rotor inertia,
    friction) of ``model``'s geometry from a run as logged.

    ``t`` (N,) s, uniform (the control instants); ``theta_a`` (N, 2) rad as the encoders
    read them (unwrapped, quantized); ``tau`` (N, 2) N m the motors applied, ``tau[k]``
    held from ``t[k]`` to ``t[k+1]``. Rates and accelerations are estimated offline (a
    centred Savitzky-Golay fit, 0.05 s window) and the regressor and torques go through
    the same zero-phase 5 Hz low-pass filter, which spans 2.2 s: a run needs a few seconds
    more than that.
    ``model`` gives the geometry and gravity (and the friction, taken as known, when
    ``friction`` is False); ``assembly`` is the run's assembly mode. Runs with the GIL
    released.

    Raises :class:`IdentificationError` for too few samples, non-uniform ``t``, NaN/inf
    rows (naming the first), mismatched lengths, and data that do not excite some base
    parameter (naming it); ``ValueError`` for arrays of the wrong shape.
    """

def identify_log(
    path: Union[str, PathLike[str]],
    model: FiveBar,
    *,
    assembly: int = -1,
    friction: bool = True,
) -> Identification:
    """:func:`identify` on a run's MCAP log as :func:`fivebar.simulate` writes it (also one
    cut short): the record's ``t``, encoder readings ``theta1_meas``, ``theta3_meas`` and
    applied torques ``tau1``, ``tau3``; the plant's true states are not used.

    Raises :class:`IdentificationError` as :func:`identify`, :class:`SimulationError` for
    a file that is not such a log, ``OSError`` when it cannot be read.
    """

def calibrate(
    theta_a: _ArrayLike,
    p: _ArrayLike,
    model: FiveBar,
    *,
    mode: _Mode = (1, -1),
    assembly: int = -1,
    fit: Sequence[str] = ("l1", "l2", "l3", "l4", "d", "offsets", "frame"),
) -> Calibration:
    """Fits the link lengths, d, the encoder offsets and the frame of an outside
    instrument to encoder readings ``theta_a`` (N, 2) rad and points ``p`` (N, 2) m of P
    measured in that frame (camera, probe), by Levenberg-Marquardt from the nominal
    ``model`` (offsets zero, frame the identity). ``fit`` names the quantities to fit
    (``"offsets"`` both offsets, ``"frame"`` x0, y0 and phi); the others are held.
    ``mode`` is the working mode the rig runs in (every row is checked to lie in it),
    ``assembly`` the forward kinematics branch. Runs with the GIL released.

    Raises :class:`CalibrationError` (too few points, mismatched lengths, NaN rows naming
    the first, an unknown name, poses that cannot identify a quantity, no convergence, a
    row in another mode), the model's errors for a row whose forward kinematics fails.
    """

def plan_calibration_poses(
    model: FiveBar,
    n: int,
    *,
    margin: float,
    noise: float,
    mode: _Mode = (1, -1),
    assembly: int = -1,
    fit: Sequence[str] = ("l1", "l2", "l3", "l4", "d", "offsets", "frame"),
) -> PosePlan:
    """Plans ``n`` calibration poses on the nominal rig: grid candidates over the
    workspace of ``mode`` in ``assembly`` whose singularity measures are all at least
    ``margin`` (in [0, 1); the rig's own margin is the floor), then a greedy D-optimal
    choice for the quantities of ``fit``. ``noise`` is the standard deviation (m) of each
    measured coordinate, for :attr:`PosePlan.expected_std`. Runs with the GIL released.

    Raises :class:`InvalidParameterError` for a margin outside [0, 1) or a negative or
    non-finite noise, :class:`CalibrationError` for too few poses for the fit, fewer
    admissible candidates than ``n``, or a plan that cannot identify the set.
    """

@final
class Excitation:
    """An exciting joint trajectory (:func:`excitation`): a Fourier series per motor,
    ``theta = offset + sum_l sin_l sin(l w t) + cos_l cos(l w t)`` with ``w`` the base
    frequency (rad/s), faded in and out so that it starts and ends at rest at ``offset``,
    checked on the rig: assembled in its assembly and working modes, clear of every
    singularity by the margin, within a share of the torque limit. Immutable, picklable
    (unpickling checks the path again), equal when series, modes and check are."""

    def sample(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Desired motor angles (rad), rates (rad/s) and accelerations (rad/s^2) at time
        ``t`` (s): shapes (2,) each, or (N, 2) for N times. Times outside
        [0, duration] hold the ends."""
    def task(self, t: Union[float, _ArrayLike]) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2) of P at time ``t`` (s)."""
    @property
    def duration(self) -> float:
        """Length, s (fades included)."""
    @property
    def base_frequency(self) -> float:
        """Fundamental angular frequency of the series, rad/s."""
    @property
    def offset(self) -> _FloatArray:
        """The rest angles at start and end, rad, shape (2,)."""
    @property
    def sin(self) -> _FloatArray:
        """Sine coefficient of each harmonic, (H, 2) rad."""
    @property
    def cos(self) -> _FloatArray:
        """Cosine coefficient of each harmonic, (H, 2) rad."""
    @property
    def fade(self) -> float:
        """Fade in and out, s."""
    @property
    def mode(self) -> _Mode:
        """The working mode the path keeps."""
    @property
    def assembly(self) -> int:
        """The assembly mode the path keeps."""
    @property
    def rig(self) -> FiveBar:
        """The rig it was checked on."""
    def __eq__(self, other: object, /) -> bool: ...

def excitation(
    model: FiveBar,
    duration: float = 20.0,
    *,
    torque_limit: float = 1.0,
    mode: _Mode = (1, -1),
    assembly: int = -1,
    seed: int = 0,
) -> Excitation:
    """Designs an exciting joint trajectory for :func:`identify`: a seeded random search
    for the Fourier coefficients that make the stacked, column-scaled base regressor best
    conditioned, within the rig's limits (singularity margin 0.05, 60 % of
    ``torque_limit`` N m per motor, ``duration`` s with 2 s fades). Runs with the GIL
    released. Deterministic for a seed.

    Raises :class:`InvalidParameterError` for a bad duration or torque limit, the model's
    error when no rest point exists in the mode, :class:`PathRefusedError` (the last
    candidate's refusal) when no candidate fits the limits.
    """

def _excitation_from_parts(rig: FiveBar, parts: Tuple[Any, ...]) -> Excitation:
    """Rebuilds an excitation from its parts (used by pickle)."""

@final
class Impedance:
    """Task-space impedance control through ``J^T``: a spring ``stiffness`` (N/m) and a
    damper ``damping`` (N s/m) between P and a desired point, each a number (both axes),
    a 2-vector (along x and y) or a symmetric positive semi-definite (2, 2) matrix::

        F   = K (p_d - p) + D (v_d - J omega) + force
        tau = J^T F  (+ compensation)

    with ``p`` the forward kinematics of the measured angles on the model, ``J`` its
    Jacobian. ``compensate``: True (gravity and friction of the model are added), False
    (nothing), or ``"none"``, ``"gravity_friction"``, ``"dynamics"`` (the whole model:
    ``M_a J^-1 (a_d - Jdot omega) + h_a + friction``). ``limit`` N m per motor (a number
    or a pair). Near a type II singularity the force is tapered to nothing between
    ``2 guard`` and ``guard`` (default None: the law's 0.02) and the output is
    ``degraded``. Picklable; compares equal by settings.

    Raises :class:`InvalidParameterError` for negative, asymmetric or indefinite gains, a
    bad limit or guard, :class:`NonFiniteError` for NaN gains.
    """

    def __new__(
        cls,
        model: FiveBar,
        stiffness: Union[float, _ArrayLike],
        damping: Union[float, _ArrayLike],
        limit: _Pair = 1.0,
        assembly: int = -1,
        compensate: Union[bool, str] = True,
        guard: Optional[float] = None,
    ) -> "Impedance": ...
    def step(
        self,
        theta: _ArrayLike,
        omega: _ArrayLike,
        p_d: _ArrayLike,
        v_d: Optional[_ArrayLike] = None,
        a_d: Optional[_ArrayLike] = None,
        force: Optional[_ArrayLike] = None,
    ) -> ControlOutput:
        """One control step from the measured motor angles (rad) and rates (rad/s) and the
        desired point ``p_d`` (m), velocity ``v_d`` (m/s), acceleration ``a_d`` (m/s^2,
        used by ``"dynamics"`` only) and feedforward force (N, the force the rig is to
        exert at P); None is zero. Raises :class:`NonFiniteError` for NaN input; the
        torque is always finite and within the limits."""
    def reset(self) -> None:
        """Clears internal state (the law keeps none)."""
    @property
    def model(self) -> FiveBar:
        """The controller's model of the rig."""
    @property
    def stiffness(self) -> _FloatArray:
        """Stiffness K, (2, 2) N/m."""
    @property
    def damping(self) -> _FloatArray:
        """Damping D, (2, 2) N s/m."""
    @property
    def limit(self) -> Tuple[float, float]:
        """Torque limit per motor, N m."""
    @property
    def assembly(self) -> int:
        """Assembly mode the rig runs in."""
    @property
    def compensation(self) -> str:
        """``"none"``, ``"gravity_friction"`` or ``"dynamics"``."""
    @property
    def guard(self) -> float:
        """The singularity guard of the taper."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class AdaptiveComputedTorque:
    """Computed torque whose model adapts on line (Slotine-Li): the base parameters of
    ``model`` (the prior) are the initial estimate, updated every step from the tracking
    error, within a box about the prior, held while a motor saturates or the motion is
    still. Outer loop ``kp`` (1/s^2), ``kd`` (1/s) and ``limit`` (N m), numbers or pairs;
    ``dt`` the control period, s; ``friction`` whether friction is estimated too (else
    the prior's). Picklable with its current estimate: a learnt law resumes where it was.
    Compares equal, as :class:`Pd` does, to a law of the same settings, whatever either has
    learnt; its repr is the constructor call.

    Raises :class:`InvalidParameterError` for bad gains, limit or period.
    """

    def __new__(
        cls,
        model: FiveBar,
        kp: Optional[_Pair] = 2500.0,
        kd: Optional[_Pair] = 100.0,
        limit: Optional[_Pair] = 1.0,
        assembly: int = -1,
        dt: float = 0.0025,
        friction: bool = False,
    ) -> "AdaptiveComputedTorque": ...
    def step(
        self,
        theta: _ArrayLike,
        omega: _ArrayLike,
        theta_d: _ArrayLike,
        omega_d: Optional[_ArrayLike] = None,
        alpha_d: Optional[_ArrayLike] = None,
    ) -> ControlOutput:
        """One control step (as :meth:`ComputedTorque.step`), then one estimator step."""
    def reset(self) -> None:
        """Back to the prior's base parameters."""
    @property
    def base_parameters(self) -> _FloatArray:
        """The current estimate of the K base parameters (order :attr:`base_names`)."""
    @property
    def prior_parameters(self) -> _FloatArray:
        """The prior's base parameters, where :meth:`reset` returns."""
    @property
    def base_names(self) -> list[str]:
        """Names of the K base parameters (as :attr:`Identification.base_names`)."""
    @property
    def friction(self) -> bool:
        """Whether friction is estimated."""
    @property
    def model(self) -> FiveBar:
        """The prior rig."""
    @property
    def kp(self) -> Tuple[float, float]:
        """Outer-loop stiffness per joint, 1/s^2."""
    @property
    def kd(self) -> Tuple[float, float]:
        """Outer-loop damping per joint, 1/s."""
    @property
    def limit(self) -> Tuple[float, float]:
        """Torque limit per motor, N m."""
    @property
    def assembly(self) -> int:
        """Assembly mode the rig runs in."""
    @property
    def dt(self) -> float:
        """Control period, s."""
    def __setstate__(self, state: Sequence[float], /) -> None:
        """Restores an estimate of the K base parameters (what pickling saved).

        Raises ValueError for a wrong length, :class:`NonFiniteError` for a non-finite
        value and :class:`InvalidParameterError` for one outside the law's box."""
    def __eq__(self, other: object, /) -> bool: ...

# ----------------------------------------------------------------------------- homing

@final
class HomingOutput:
    """What one :meth:`Homing.step` returns. Immutable."""

    @property
    def torque(self) -> _FloatArray:
        """Torques to apply at A and C, N m, within the torque bound."""
    @property
    def phase(self) -> str:
        """The phase after this step: ``"approach_A"``, ``"back_off_A"``, ``"approach_C"``,
        ``"back_off_C"``, ``"done"`` or ``"failed"``."""
    @property
    def offsets(self) -> Optional[_FloatArray]:
        """The offsets (A, C), rad (true angle = reading + offset), once both are found."""

@final
class Homing:
    """Homing against hard stops, a state machine stepped once a control tick: one motor
    at a time (A, then C) follows a reference moving at ``speed`` toward its stop under a
    PD loop bounded by ``torque_bound`` N m, the other holds; a stall (the torque at its
    bound, the reading still within ``still_tolerance`` rad for ``stall_ticks`` ticks)
    gives the offset ``stop_angle + direction * torque_bound * compliance - reading``;
    then the motor backs off by ``backoff`` rad and the next one homes.

    ``stop_angle``: true angles of the stops (A, C), rad; ``direction``: the direction
    (-1/+1) each motor turns to reach its stop. The keyword settings left at None take
    the core's typical values: speed 0.3 rad/s, ``kp = 20 torque_bound`` N m/rad,
    ``kd = torque_bound / 4`` N m s/rad, 40 still ticks within 4e-4 rad, 0.05 rad back-off,
    30 s timeout, rigid stops (``compliance`` 0 rad per N m).

    Raises :class:`InvalidParameterError` naming the first bad setting.
    """

    def __new__(
        cls,
        stop_angle: Sequence[float],
        direction: Sequence[int],
        torque_bound: float,
        *,
        speed: Optional[float] = None,
        kp: Optional[float] = None,
        kd: Optional[float] = None,
        stall_ticks: Optional[int] = None,
        still_tolerance: Optional[float] = None,
        backoff: Optional[float] = None,
        timeout: Optional[float] = None,
        compliance: Optional[float] = None,
    ) -> "Homing": ...
    def step(self, reading: _ArrayLike, dt: float) -> HomingOutput:
        """One tick: the raw encoder readings (A, C), rad (unwrapped), and the time since
        the last tick, s. Raises :class:`NonFiniteError` for NaN readings,
        :class:`InvalidParameterError` for a bad ``dt``, and :class:`FiveBarError` (with
        ``motor`` ``"A"``/``"C"`` and ``elapsed``) when a motor finds no stop within the
        timeout, then on every later step."""
    @property
    def phase(self) -> str:
        """The phase the run is in (as :attr:`HomingOutput.phase`)."""
    @property
    def offsets(self) -> Optional[_FloatArray]:
        """The offsets (A, C), rad, once both are found."""
    @property
    def stop_angle(self) -> Tuple[float, float]:
        """True angles of the stops (A, C), rad."""
    @property
    def direction(self) -> Tuple[int, int]:
        """Direction of approach of each motor."""
    @property
    def torque_bound(self) -> float:
        """Torque bound while homing, N m."""
    @property
    def speed(self) -> float:
        """Approach and back-off speed, rad/s."""
    @property
    def stall_ticks(self) -> int:
        """Ticks of stillness at the bound that make a stall."""
    @property
    def timeout(self) -> float:
        """Longest approach of one motor, s."""
