"""Closed-loop runs as numpy arrays: :func:`simulate` and :func:`read_run`."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


class Series:
    """One sample per control tick, taken at the tick before its torque is applied.

    Angles in rad, rates in rad/s, torques in N m, positions and errors in m, forces in N.
    Joints are numbered as in the paper: 1 and 3 active (at A and C), 2 and 4 passive.
    Every column is a 1-D numpy array of the same length (float64, or bool for flags),
    read as an attribute (``series.theta1``). The columns, their units and meanings are
    :meth:`columns`: the simulator's record, defined once in ``fivebar_sim::record``.
    """

    __slots__ = ("_arrays",)

    def __init__(self, **arrays: np.ndarray) -> None:
        names = self.names()
        if set(arrays) != set(names):
            missing = sorted(set(names) - set(arrays))
            extra = sorted(set(arrays) - set(names))
            raise ValueError(f"Series: missing columns {missing}, unknown columns {extra}")
        object.__setattr__(self, "_arrays", {n: arrays[n] for n in names})

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self._arrays[name]  # type: ignore[no-any-return]
        except KeyError:
            raise AttributeError(f"Series has no column {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Series is immutable")

    def __len__(self) -> int:
        return int(self._arrays["t"].shape[0])

    def __repr__(self) -> str:
        return f"Series({len(self)} ticks, columns {', '.join(self.names())})"

    @staticmethod
    def names() -> Tuple[str, ...]:
        """The column names, in order."""
        return tuple(c[0] for c in _native.SERIES_COLUMNS)

    @staticmethod
    def columns() -> Tuple[Tuple[str, str, str, str], ...]:
        """Each column as (name, unit, meaning, dtype)."""
        return tuple(c[:4] for c in _native.SERIES_COLUMNS)

    @staticmethod
    def logged_dtypes() -> Dict[str, str]:
        """How an MCAP log stores each column: ``counts`` (the encoder readings, as whole
        counts in a field ``<name>_count``: exact), ``float64`` (every other value, rounded
        to its :meth:`logged_resolutions`; the time exactly, which the message's log time
        carries) or ``bool`` (flags)."""
        return {c[0]: c[4] for c in _native.SERIES_COLUMNS}

    @staticmethod
    def logged_resolutions() -> Dict[str, float]:
        """The step each rounded column is stored to in an MCAP log (a power of two: 2**-20
        rad for angles, 2**-18 N m for torques, ...); the columns not named are exact."""
        return {c[0]: c[5] for c in _native.SERIES_COLUMNS if c[5] is not None}

    def as_logged(self) -> "Series":
        """The series as its MCAP log stores it (and :func:`read_run` gives it back): each
        value column rounded to the nearest multiple of its :meth:`logged_resolutions`
        (halves to even), still as float64."""
        steps = self.logged_resolutions()
        return Series(
            **{n: _native._as_logged(n, a) if n in steps else a for n, a in self._arrays.items()}
        )

    def as_dict(self) -> Dict[str, np.ndarray]:
        """The series as a dict of arrays."""
        return dict(self._arrays)

    def equals(self, other: "Series") -> bool:
        """Whether every array equals the other's exactly (same length, same values)."""
        return all(
            np.array_equal(getattr(self, n), getattr(other, n)) for n in self.names()
        )


@dataclass(frozen=True)
class Summary:
    """The figures of a run, over its scoring window (``max_gap`` and ``steps``: all of it)."""

    rms_error_mm: float
    """RMS tracking error of P, mm."""
    max_error_mm: float
    """Largest tracking error of P, mm."""
    peak_torque: float
    """Largest applied torque magnitude on either motor, N m."""
    rms_torque: float
    """RMS of the applied torques over both motors, N m."""
    saturation_fraction: float
    """Fraction of scored ticks with either motor saturated."""
    degraded_fraction: float
    """Fraction of scored ticks in degraded mode."""
    max_gap: float
    """Largest loop-closure gap at P over the run, m."""
    window: Tuple[float, float]
    """The scoring window (start, end), s."""
    scored_steps: int
    """Ticks inside the scoring window."""
    steps: int
    """Ticks in the run."""


@dataclass(frozen=True, eq=False)
class Run:
    """What :func:`simulate` returns."""

    scenario: "_native.Scenario"
    """The scenario that was run."""
    series: Series
    """One sample per control tick."""
    summary: Summary
    """The figures."""
    log: Optional[Path]
    """The MCAP log written, if any."""


@dataclass(frozen=True, eq=False)
class RunLog:
    """What :func:`read_run` found in a log."""

    series: Series
    """The series rebuilt from the log's record channel."""
    metadata: Dict[str, str]
    """The ``fivebar.run`` metadata record (empty if the log was cut before it)."""
    scenario: Optional[Dict[str, Any]]
    """The scenario as the log recorded it (parsed JSON), if the metadata was reached."""
    message_counts: Dict[str, int]
    """Messages read per topic."""
    complete: bool
    """Whether the file ended with its footer (False for a run cut short)."""
    format: int
    """The log's format (4 today, the record as protobuf with the time as the log time; 3
    for logs whose record held the time, 2 for logs whose record was JSON, 1 for logs with
    three data channels)."""


def _series(arrays: Dict[str, np.ndarray]) -> Series:
    return Series(**{n: arrays[n] for n in Series.names()})


def simulate(
    scenario: Optional["_native.Scenario"] = None,
    log: Optional[PathLike] = None,
) -> Run:
    """Runs a scenario on the rapier plant and returns its series and summary.

    The run releases the GIL (other threads keep going) and stops on Ctrl-C with
    KeyboardInterrupt. Given ``log``, it writes the run's MCAP there as it goes; a path
    that cannot be written is a :class:`fivebar.SimulationError` before the run starts.

    Errors: :class:`fivebar.InvalidParameterError` for a bad setting,
    :class:`fivebar.PathRefusedError` for a path the model refuses,
    :class:`fivebar.SimulationError` for a log failure or a plant that diverged.
    """
    if scenario is None:
        scenario = _native.Scenario.paper()
    path = None if log is None else Path(os.fspath(log))
    arrays, summary = _native._simulate(scenario, path)
    return Run(
        scenario=scenario,
        series=_series(arrays),
        summary=Summary(**summary),
        log=path,
    )


def read_run(path: PathLike) -> RunLog:
    """Loads a run's MCAP log (as :func:`simulate` writes it) into numpy arrays.

    Reads the file front to back with the simulator's own reader, so a log cut short (a run
    killed, or stopped by an error) still gives every message of its complete chunks;
    ``complete`` is then False. The values are as the log stores them
    (:meth:`Series.as_logged`: each value to its column's resolution). Logs of the earlier
    formats read too. A file that is not an MCAP log of this library, or one damaged before
    its end (a chunk failing its CRC), raises :class:`fivebar.SimulationError` (a
    ValueError; the message says "corrupt" for damage); a missing file,
    ``FileNotFoundError``.
    """
    arrays, counts, metadata, complete, fmt = _native._read_log(Path(os.fspath(path)))
    scenario = json.loads(metadata["scenario"]) if "scenario" in metadata else None
    return RunLog(
        series=_series(arrays),
        metadata=metadata,
        scenario=scenario,
        message_counts=counts,
        complete=complete,
        format=fmt,
    )
