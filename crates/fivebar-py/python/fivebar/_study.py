"""Studies: many scenarios at once, on this machine or a cluster (:func:`simulate_many`)."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import sys
from dataclasses import asdict, fields
from typing import (
    TYPE_CHECKING,
    Any,
    Callable,
    Dict,
    Iterable,
    Iterator,
    List,
    Optional,
    Tuple,
)

import numpy as np

from . import _native
from ._run import Series, Summary, simulate

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

# What a worker sends back: (summary, series arrays, error). Plain dicts and arrays, so that
# nothing depends on the library's exception classes pickling across processes.
_Outcome = Tuple[Optional[Dict[str, Any]], Optional[Dict[str, np.ndarray]], Optional[str]]


def _run_one(scenario: "_native.Scenario", want_series: bool) -> _Outcome:
    """Runs one scenario in a worker; a failure comes back as its message."""
    try:
        run = simulate(scenario)
    except Exception as e:  # noqa: BLE001 - every failure is reported, per scenario
        return None, None, f"{type(e).__name__}: {e}"
    return asdict(run.summary), (run.series.as_dict() if want_series else None), None


def _run_batch(scenarios: List["_native.Scenario"], want_series: bool) -> List[_Outcome]:
    """Runs a few scenarios in one task: a cluster's per-task cost (scheduling, pickling
    the call) is then paid once for the batch. Each run still fails on its own."""
    return [_run_one(s, want_series) for s in scenarios]


def _batch_size(n: int, executor: Optional[cf.Executor]) -> int:
    """Scenarios per task: one on the default thread pool (no per-task cost worth saving);
    elsewhere enough for about 16 tasks, at most 16 a task, so that the workers stay evenly
    loaded and the progress bar moves."""
    if executor is None or isinstance(executor, cf.ThreadPoolExecutor):
        return 1
    return max(1, min(16, n // 16))


def _flatten(prefix: str, value: Any, out: Dict[str, Any]) -> None:
    """Spreads a setting over columns: tuples as ``_1, _2...``, rigs and paths by their
    parameters (``plant_payload``, ``trajectory_diameter``...)."""
    if isinstance(value, _native.FiveBar):
        for k, v in value.as_dict().items():
            _flatten(f"{prefix}_{k}", v, out)
    elif isinstance(value, (_native.Circle, _native.PointToPoint)):
        out[prefix] = type(value).__name__
        for k in sorted(n for n in dir(value) if not n.startswith("_")):
            v = getattr(value, k)
            if not callable(v):
                _flatten(f"{prefix}_{k}", v, out)
    elif isinstance(value, (_native.PdGains, _native.ComputedTorqueGains)):
        out[prefix] = value.name
        for k in ("kp", "kd", "ki", "natural_frequency", "damping", "law"):
            if hasattr(value, k):
                out[f"{prefix}_{k}"] = getattr(value, k)
    elif isinstance(value, (tuple, list)):
        for i, v in enumerate(value, start=1):
            _flatten(f"{prefix}_{i}", v, out)
    else:
        out[prefix] = value


def scenario_columns(scenario: "_native.Scenario") -> Dict[str, Any]:
    """A scenario's settings as flat columns, the parameter part of :func:`simulate_many`'s
    table: ``controller`` (``"PD"``, ``"PID"``, ``"CT"``, ``"CT+I"``, ``"Adaptive CT"``,
    ``"impedance"``) and its gains (``controller_kp``, ``controller_natural_frequency``...),
    the plant's and the model's parameters (``plant_payload``, ``plant_m_1``..``plant_m_4``,
    ``plant_viscous_1``, ``model_J_2``...), the path (``trajectory``, ``trajectory_diameter``...)
    and every other setting of :meth:`Scenario.as_dict` (``encoder_counts``,
    ``control_rate``, ``mode_1``, ``score_1``...). Tuples are spread over ``_1, _2...`` in
    the constructor's order."""
    out: Dict[str, Any] = {}
    for k, v in scenario.as_dict().items():
        _flatten(k, v, out)
    return out


# The summary's figures, as its dataclass lists them (the window and counts spread below).
_SUMMARY_FLOATS = tuple(f.name for f in fields(Summary) if f.type == "float")


def _summary_columns(summary: Optional[Dict[str, Any]]) -> Dict[str, Any]:
    if summary is None:
        nan = float("nan")
        out: Dict[str, Any] = {k: nan for k in _SUMMARY_FLOATS}
        out.update(window_start=nan, window_end=nan, scored_steps=None, steps=None)
        return out
    out = {k: summary[k] for k in _SUMMARY_FLOATS}
    out["window_start"], out["window_end"] = summary["window"]
    out["scored_steps"] = summary["scored_steps"]
    out["steps"] = summary["steps"]
    return out


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            "fivebar.simulate_many returns a pandas DataFrame: install pandas "
            "(pip install 'fivebar[study]')"
        ) from e
    return pandas


def _bar(total: int, enabled: bool) -> Any:
    """A tqdm bar on a terminal's stderr, or None (no tqdm, not a terminal, or not asked)."""
    if not (enabled and sys.stderr.isatty()):
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="run", file=sys.stderr)


def default_executor() -> cf.Executor:
    """The executor :func:`simulate_many` uses when given none: a thread pool with one
    worker per CPU. A run releases the GIL for its whole simulation, so threads run in
    parallel without the start-up and pickling costs of processes."""
    return cf.ThreadPoolExecutor(max_workers=os.cpu_count() or 1)


def simulate_many(
    scenarios: Iterable["_native.Scenario"],
    *,
    executor: Optional[cf.Executor] = None,
    progress: bool = True,
    series: bool = False,
) -> "pd.DataFrame":
    """Runs many scenarios and returns one table row per scenario, in the order given.

    ``executor`` is anything with the ``concurrent.futures.Executor`` interface: a
    ``ProcessPoolExecutor``, a Dask ``Client.get_executor()``, a :class:`RayExecutor`...
    (default :func:`default_executor`, created and shut down here). Scenarios are pickled
    to the workers of a process or cluster executor; they pickle by their settings.

    The table (a pandas DataFrame, index 0..N-1 in the scenarios' order) has:

    - ``scenario``: the :class:`Scenario` itself;
    - its settings as flat columns (:func:`scenario_columns`);
    - the :class:`Summary` figures: ``rms_error_mm``, ``max_error_mm``, ``peak_torque``,
      ``rms_torque``, ``saturation_fraction``, ``degraded_fraction``, ``max_gap``,
      ``window_start``, ``window_end`` (s), ``scored_steps``, ``steps``;
    - ``error``: None, or ``"ExceptionType: message"`` for a run that failed (a path the
      model refuses, a plant that diverged, a worker lost...); its figures are then NaN.
      A failure never stops the other runs;
    - with ``series=True``, ``series``: each run's :class:`Series` (None where it failed).
      Series hold a few MB per simulated minute: leave them off for large studies.

    On an executor other than a thread pool the scenarios go a few to a task (up to 16, for
    about 16 tasks), which a cluster's per-task cost otherwise dominates for short runs;
    results and failures are still per scenario.

    ``progress`` shows a tqdm bar when stderr is a terminal and tqdm is installed.
    Needs pandas (the ``study`` extra); Ctrl-C cancels the runs not yet started.
    """
    pandas = _pandas()
    items: List[_native.Scenario] = list(scenarios)
    for i, s in enumerate(items):
        if not isinstance(s, _native.Scenario):
            raise TypeError(f"scenarios[{i}] is a {type(s).__name__}, not a fivebar.Scenario")
    outcomes: List[_Outcome] = [(None, None, "not run")] * len(items)
    own = executor is None
    ex = default_executor() if executor is None else executor
    bar = _bar(len(items), progress)
    size = _batch_size(len(items), executor)
    futures: Dict[cf.Future[List[_Outcome]], range] = {}
    try:
        for start in range(0, len(items), size):
            batch = range(start, min(start + size, len(items)))
            try:
                f = ex.submit(_run_batch, [items[i] for i in batch], series)
                futures[f] = batch
            except Exception as e:  # noqa: BLE001 - e.g. a scenario the executor cannot send
                for i in batch:
                    outcomes[i] = (None, None, f"{type(e).__name__}: {e}")
                if bar is not None:
                    bar.update(len(batch))
        for f in cf.as_completed(futures):
            batch = futures[f]
            try:
                for i, o in zip(batch, f.result()):
                    outcomes[i] = o
            except Exception as e:  # noqa: BLE001 - a worker lost, a result not returned
                for i in batch:
                    outcomes[i] = (None, None, f"{type(e).__name__}: {e}")
            if bar is not None:
                bar.update(len(batch))
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            ex.shutdown(wait=True, cancel_futures=True)
    rows = []
    for s, (summary, arrays, error) in zip(items, outcomes):
        row: Dict[str, Any] = {"scenario": s}
        row.update(scenario_columns(s))
        row.update(_summary_columns(summary))
        row["error"] = error
        if series:
            row["series"] = None if arrays is None else Series(**arrays)
        rows.append(row)
    table = pandas.DataFrame(rows, index=pandas.RangeIndex(len(rows)))
    # Object dtype keeps None for "no error" (a string dtype would turn it into NaN).
    table["error"] = pandas.Series([o[2] for o in outcomes], index=table.index, dtype=object)
    return table


class RayExecutor(cf.Executor):
    """A ``concurrent.futures.Executor`` on Ray, for :func:`simulate_many`.

    ``submit`` sends the call as a Ray task (``ray.remote``, one CPU each unless
    ``options`` say otherwise) and returns the task's ``ObjectRef.future()``. Connects with
    ``ray.init(address, **init)`` unless Ray is already initialised, and shuts Ray down on
    :meth:`shutdown` only if it connected. Raises ImportError without ``ray``.
    """

    def __init__(
        self, address: Optional[str] = None, *, options: Optional[Dict[str, Any]] = None, **init: Any
    ) -> None:
        try:
            import ray
        except ImportError as e:
            raise ImportError("RayExecutor needs ray (pip install ray)") from e
        self._ray = ray
        self._owns = not ray.is_initialized()
        if self._owns:
            ray.init(address=address, **init)
        self._options = {"num_cpus": 1, **(options or {})}
        self._remotes: Dict[Callable[..., Any], Any] = {}

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> "cf.Future[Any]":
        """Runs ``fn(*args, **kwargs)`` as a Ray task; its result comes back in the future."""
        remote = self._remotes.get(fn)
        if remote is None:
            remote = self._ray.remote(fn).options(**self._options)
            self._remotes[fn] = remote
        return remote.remote(*args, **kwargs).future()  # type: ignore[no-any-return]

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Shuts Ray down if this executor started it (tasks still running are dropped)."""
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()


@contextlib.contextmanager
def study_engine(name: str, workers: Optional[int] = None) -> Iterator[Optional[cf.Executor]]:
    """An executor for :func:`simulate_many` by name, shut down on leaving the block.

    - ``"local"``: None, i.e. :func:`default_executor`;
    - ``"dask"``: a ``distributed.LocalCluster`` of ``workers`` processes (default: one
      per CPU) with one thread each, on the loopback interface, no dashboard; yields its
      ``Client.get_executor()``;
    - ``"ray"``: a :class:`RayExecutor` on a local Ray started for the block.

    Raises ValueError for another name and ImportError when the engine's package is missing.
    """
    n = workers or os.cpu_count() or 1
    if name == "local":
        yield None
    elif name == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:
            raise ImportError("the dask engine needs dask and distributed") from e
        with LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster, Client(cluster) as client:
            yield client.get_executor()
    elif name == "ray":
        ex = RayExecutor(num_cpus=n, include_dashboard=False)
        try:
            yield ex
        finally:
            ex.shutdown()
    else:
        raise ValueError(f'engine must be "local", "dask" or "ray", got {name!r}')
