"""Closed-loop runs as numpy arrays: :func:`simulate` and :func:`read_run`."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _native

PathLike = Union[str, "os.PathLike[str]"]

# Topics and schema names of the simulator's logs (fivebar-sim, module `log`).
JOINT_STATE = "/joint_state"
END_EFFECTOR = "/end_effector"
CONTROLLER_STATUS = "/controller_status"
SCENE = "/scene"
METADATA_NAME = "fivebar.run"


@dataclass(frozen=True, eq=False)
class Series:
    """One sample per control tick, taken at the tick before its torque is applied.

    Angles in rad, rates in rad/s, torques in N m, positions and errors in m. Joints are
    numbered as in the paper: 1 and 3 active (at A and C), 2 and 4 passive.
    Every field is a 1-D numpy array of the same length (float64, or bool for flags).
    """

    t: np.ndarray
    """Simulated time, s."""
    theta1: np.ndarray
    """theta1 (active, at A), unwrapped."""
    theta3: np.ndarray
    """theta3 (active, at C), unwrapped."""
    theta2: np.ndarray
    """theta2 (passive, relative to link 1), wrapped to (-pi, pi]."""
    theta4: np.ndarray
    """theta4 (passive, relative to link 3), wrapped to (-pi, pi]."""
    omega1: np.ndarray
    """True rate of theta1."""
    omega3: np.ndarray
    """True rate of theta3."""
    omega1_est: np.ndarray
    """Rate of theta1 as the controller estimated it."""
    omega3_est: np.ndarray
    """Rate of theta3 as the controller estimated it."""
    tau1_cmd: np.ndarray
    """Torque the law asked for at A, before saturation."""
    tau3_cmd: np.ndarray
    """Torque the law asked for at C, before saturation."""
    tau1: np.ndarray
    """Torque applied at A (saturated), held until the next tick."""
    tau3: np.ndarray
    """Torque applied at C (saturated), held until the next tick."""
    pd_x: np.ndarray
    """Desired P, x."""
    pd_y: np.ndarray
    """Desired P, y."""
    p_x: np.ndarray
    """Actual P, x."""
    p_y: np.ndarray
    """Actual P, y."""
    error: np.ndarray
    """Tracking error |P_d - P|, m."""
    degraded: np.ndarray
    """The computed-torque law used its degraded form (bool)."""
    saturated1: np.ndarray
    """The motor at A saturated (bool)."""
    saturated3: np.ndarray
    """The motor at C saturated (bool)."""
    gap: np.ndarray
    """Loop-closure gap at P, m."""

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @classmethod
    def names(cls) -> Tuple[str, ...]:
        """The field names, in order."""
        return tuple(f.name for f in fields(cls))

    def as_dict(self) -> Dict[str, np.ndarray]:
        """The series as a dict of arrays."""
        return {n: getattr(self, n) for n in self.names()}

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
    """The series rebuilt from the log (as many ticks as all three data channels hold)."""
    metadata: Dict[str, str]
    """The ``fivebar.run`` metadata record (empty if the log was cut before it)."""
    scenario: Optional[Dict[str, Any]]
    """The scenario as the log recorded it (parsed JSON), if the metadata was reached."""
    message_counts: Dict[str, int]
    """Messages read per topic."""
    complete: bool
    """Whether the file ended with its footer (False for a run cut short)."""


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


def _point(v: Dict[str, Any]) -> Tuple[float, float]:
    return float(v["x"]), float(v["y"])


def read_run(path: PathLike) -> RunLog:
    """Loads a run's MCAP log (as :func:`simulate` writes it) into numpy arrays.

    Reads the file front to back, so a log cut short (a run killed, or stopped by an error)
    still gives every message of its complete chunks; ``complete`` is then False. A file
    that is not an MCAP at all raises ``mcap.exceptions.McapError``.
    """
    from mcap.records import Channel, Footer, Message, Metadata
    from mcap.stream_reader import StreamReader

    channels: Dict[int, str] = {}
    raw: Dict[str, list] = {JOINT_STATE: [], END_EFFECTOR: [], CONTROLLER_STATUS: []}
    counts: Dict[str, int] = {}
    metadata: Dict[str, str] = {}
    complete = False
    with open(os.fspath(path), "rb") as f:
        records = StreamReader(f).records
        # The magic and header must read: anything else is not a log at all.
        next(records)
        try:
            for record in records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    topic = channels.get(record.channel_id, "")
                    counts[topic] = counts.get(topic, 0) + 1
                    if topic in raw:
                        raw[topic].append(record.data)
                elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                    metadata = dict(record.metadata)
                elif isinstance(record, Footer):
                    complete = True
        except Exception:  # noqa: BLE001
            # A torn end, whatever the reader makes of it: a chunk whose length was never
            # written (the placeholder exceeds any limit), a record cut mid-way (short
            # reads), a compressed chunk cut short. Everything before it is kept.
            complete = False
    rows = {topic: [json.loads(d) for d in data] for topic, data in raw.items()}

    joint = rows[JOINT_STATE]
    ee = rows[END_EFFECTOR]
    status = rows[CONTROLLER_STATUS]
    n = min(len(joint), len(ee), len(status))
    joint, ee, status = joint[:n], ee[:n], status[:n]

    def col(values: list, dtype: Any = np.float64) -> np.ndarray:
        return np.asarray(values, dtype=dtype).reshape(n)

    theta = np.asarray([j["theta"] for j in joint], dtype=np.float64).reshape(n, 4)
    omega = np.asarray([j["omega"] for j in joint], dtype=np.float64).reshape(n, 2)
    omega_est = np.asarray([j["omega_estimate"] for j in joint], dtype=np.float64).reshape(
        n, 2
    )
    tau_cmd = np.asarray([j["torque_commanded"] for j in joint], dtype=np.float64).reshape(
        n, 2
    )
    tau = np.asarray([j["torque_applied"] for j in joint], dtype=np.float64).reshape(n, 2)
    pd = np.asarray([_point(e["desired"]) for e in ee], dtype=np.float64).reshape(n, 2)
    p = np.asarray([_point(e["actual"]) for e in ee], dtype=np.float64).reshape(n, 2)
    sat = np.asarray([s["saturated"] for s in status], dtype=bool).reshape(n, 2)
    series = Series(
        t=col([j["t"] for j in joint]),
        theta1=theta[:, 0].copy(),
        theta3=theta[:, 1].copy(),
        theta2=theta[:, 2].copy(),
        theta4=theta[:, 3].copy(),
        omega1=omega[:, 0].copy(),
        omega3=omega[:, 1].copy(),
        omega1_est=omega_est[:, 0].copy(),
        omega3_est=omega_est[:, 1].copy(),
        tau1_cmd=tau_cmd[:, 0].copy(),
        tau3_cmd=tau_cmd[:, 1].copy(),
        tau1=tau[:, 0].copy(),
        tau3=tau[:, 1].copy(),
        pd_x=pd[:, 0].copy(),
        pd_y=pd[:, 1].copy(),
        p_x=p[:, 0].copy(),
        p_y=p[:, 1].copy(),
        error=col([e["error"] for e in ee]),
        degraded=col([s["degraded"] for s in status], bool),
        saturated1=sat[:, 0].copy(),
        saturated3=sat[:, 1].copy(),
        gap=col([s["loop_gap"] for s in status]),
    )
    scenario = json.loads(metadata["scenario"]) if "scenario" in metadata else None
    return RunLog(
        series=series,
        metadata=metadata,
        scenario=scenario,
        message_counts=counts,
        complete=complete,
    )
