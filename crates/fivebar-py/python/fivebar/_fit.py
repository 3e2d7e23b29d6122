"""What the model from data returns: :class:`Identification` (:func:`identify`),
:class:`Calibration` (:func:`calibrate`) and :class:`PosePlan`
(:func:`plan_calibration_poses`).

Plain immutable records, filled in by the compiled functions: they pickle, so a study's
workers (:func:`simulate_many`'s Dask or Ray) can send a fit back. Their arrays are
read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Dict, List, Tuple, Union

import numpy as np

from . import _native


def _freeze(record: object) -> None:
    # The arrays are the record's own: read-only, as the record is immutable.
    for f in fields(record):  # type: ignore[arg-type]
        value = getattr(record, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False


@dataclass(frozen=True, eq=False, repr=False)
class Identification:
    """The result of :func:`identify`: the base parameters of the closed chain's dynamics
    (``tau_a = Y_b phi_b``), their spread, and a rig that has them. Immutable."""

    base_names: List[str]
    """Names of the K base parameters, e.g. ``["ZZ1R", "MX2R", ..., "FS3"]``: ``ZZ*R``
    inertias (kg m^2), ``MX*R`` first moments (kg m, with gravity only), ``FV1, FV3``
    viscous (N m s/rad) and ``FS1, FS3`` Coulomb friction (N m) when asked for."""
    base_parameters: np.ndarray
    """The K base parameters, shape (K,), SI units."""
    std: np.ndarray
    """Their standard deviations, shape (K,) (white-residual lower bounds)."""
    relative_residual: float
    """``||tau - Y phi|| / ||tau||`` over the rows used (torques filtered)."""
    residual_std: np.ndarray
    """Residual standard deviation per motor (A, C), N m, shape (2,)."""
    condition: float
    """Condition number of the column-scaled regressor (>= 1; below ~100 is a
    well-exciting run)."""
    samples_used: int
    """Number of sample instants that gave equations (2 rows each)."""
    friction: bool
    """Whether the friction terms were identified."""
    _model: Union[_native.FiveBar, _native.FiveBarError]
    """:attr:`model`, or the error it raises."""

    def __post_init__(self) -> None:
        _freeze(self)

    @property
    def model(self) -> _native.FiveBar:
        """The model's geometry with a physically consistent set of mass properties and
        friction having the identified base parameters. Raises the model's error (a
        :class:`FiveBarError` naming the base parameter) when no such rig exists."""
        if isinstance(self._model, BaseException):
            raise self._model.with_traceback(None)
        return self._model

    def __repr__(self) -> str:
        named = dict(zip(self.base_names, self.base_parameters.tolist()))
        return (
            f"Identification(base_parameters={named!r}, relative_residual="
            f"{self.relative_residual!r}, condition={self.condition!r}, "
            f"samples_used={self.samples_used!r})"
        )


@dataclass(frozen=True, eq=False)
class Calibration:
    """The result of :func:`calibrate`. Immutable."""

    model: _native.FiveBar = field(repr=False)
    """The rig with the fitted lengths and d (every other parameter the nominal's)."""
    offsets: np.ndarray
    """Encoder offsets (A, C), rad, shape (2,): true theta_a = reading + offsets (zero
    when not fitted)."""
    frame: Tuple[float, float, float]
    """The outside frame ``(x0, y0, phi)`` (m, m, rad):
    ``p_robot = R(phi) @ p_outside + (x0, y0)`` (the identity when not fitted)."""
    residual_rms: float
    """Residual RMS per coordinate after the fit, m."""
    std: Dict[str, float] = field(repr=False)
    """Standard deviation (m or rad) of each fitted quantity by name: ``"l1"``,
    ``"l2"``, ``"l3"``, ``"l4"``, ``"d"``, ``"offset_A"``, ``"offset_C"`` (the
    ``"offsets"`` of ``fit``), ``"frame_x"``, ``"frame_y"``, ``"frame_phi"`` (x0, y0,
    phi of ``frame``)."""
    fitted: List[str]
    """Names of the fitted quantities (the keys of :attr:`std`), in the model's order."""
    condition: float
    """Condition number of the column-scaled Jacobian at the solution."""
    iterations: int
    """Levenberg-Marquardt iterations used."""

    def __post_init__(self) -> None:
        _freeze(self)


@dataclass(frozen=True, eq=False, repr=False)
class PosePlan:
    """Calibration poses planned by :func:`plan_calibration_poses`. Immutable."""

    theta_a: np.ndarray
    """Motor angles of each pose on the nominal rig, (N, 2) rad."""
    p: np.ndarray
    """P at each pose on the nominal rig, (N, 2) m, robot frame."""
    expected_std: Dict[str, float]
    """Expected standard deviation of each fitted quantity by name (as
    :attr:`Calibration.std`) for the noise given, from the Jacobian at the nominal."""
    fitted: List[str]
    """Names of the quantities the plan was made for."""
    condition: float
    """Condition number of the column-scaled Jacobian of the plan."""

    def __post_init__(self) -> None:
        _freeze(self)

    def __len__(self) -> int:
        return len(self.theta_a)

    def __repr__(self) -> str:
        return f"PosePlan(poses={len(self)}, condition={self.condition!r}, fitted={self.fitted!r})"
