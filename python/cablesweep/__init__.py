"""cablesweep from Python: the engine that simulates an optical fibre deployed from two moving
platforms (the paper's order-n three-pass recursion), as functions of numpy arrays and pandas
tables.

- :func:`run` — one deployment with everything recorded (``cablesweep run``).
- :func:`evaluate` — a batch of deployments at given parameter values, one row each, in
  parallel with the GIL released: the rows a sweep computes, bit for bit.
- :func:`sweep`, :func:`report` — the ``cablesweep sweep`` and ``cablesweep report`` commands.
- :mod:`cablesweep.openturns` — the engine as a batched ``openturns.Function``.

Every computation is the Rust library's; this module converts arguments and results.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from io import StringIO
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _engine

__all__ = [
    "Run",
    "SweepResult",
    "run",
    "evaluate",
    "sweep",
    "report",
    "metric_names",
    "read_results",
    "PAPER_EXAMPLE_TOML",
]

__version__ = _engine.__version__

#: The embedded paper example (T̄ = 4 N), the scenario used when none is given.
PAPER_EXAMPLE_TOML: str = _engine.PAPER_EXAMPLE_TOML

PathLike = Union[str, "os.PathLike[str]"]


def metric_names() -> list[str]:
    """The metric names :func:`evaluate` accepts: a sweep's summary columns, in column order."""
    return list(_engine.metric_names())


@dataclass
class Run:
    """One deployment: ``summary`` is ``summary.json``'s content; ``timeseries``, ``events``
    and ``links`` are ``timeseries.csv``, ``events.csv`` and ``links.csv`` as DataFrames."""

    summary: dict
    timeseries: pd.DataFrame
    events: pd.DataFrame
    links: pd.DataFrame


def _toml_literal(value: Any, where: str) -> str:
    """A Python value as a TOML literal (for ``set``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            raise ValueError(f"`{where}`: NaN is not a value")
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_literal(v, where) for v in value) + "]"
    if isinstance(value, Mapping):
        return (
            "{"
            + ", ".join(f"{json.dumps(str(k))} = {_toml_literal(v, where)}" for k, v in value.items())
            + "}"
        )
    raise ValueError(f"`{where}`: {type(value).__name__} is not a TOML value")


def _sets(set: Union[None, Mapping[str, Any], Sequence[str]]) -> list[tuple[str, str]]:
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [(str(k), _toml_literal(v, str(k))) for k, v in set.items()]
    if isinstance(set, str):
        set = [set]
    out = []
    for s in set:
        key, eq, value = str(s).partition("=")
        if not eq or not key.strip():
            raise ValueError(f"`set`: `{s}` is not dotted.key=value")
        out.append((key.strip(), value.strip()))
    return out


def _scenario_text(scenario: Union[None, PathLike, Mapping[str, Any]]) -> tuple[Optional[str], str]:
    if scenario is None:
        return None, "embedded paper example"
    if isinstance(scenario, Mapping):
        return _engine.toml_of_json(json.dumps(scenario)), "scenario dict"
    path = Path(scenario)
    try:
        return path.read_text(), str(path)
    except OSError as e:
        raise ValueError(f"`scenario`: cannot read {path}: {e}") from e


# Every float exactly the engine's (the files print the shortest round trip): pandas < 3 needs
# the round-trip parser for it, pandas 3 parses so by default (and deprecates the option).
_EXACT = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def _csv(text: str) -> pd.DataFrame:
    return pd.read_csv(StringIO(text), **_EXACT)


def run(
    scenario: Union[None, PathLike, Mapping[str, Any]] = None,
    set: Union[None, Mapping[str, Any], Sequence[str]] = None,
    backend: str = "cpu",
) -> Run:
    """Simulates one deployment with everything recorded, as ``cablesweep run`` does.

    ``scenario`` is a scenario file, a dict in the TOML schema, or None for the embedded
    paper example; ``set`` overrides fields, as ``--set``: a dict ``{"dotted.path": value}``
    or strings ``"dotted.path=TOML value"``. ``backend`` is ``"cpu"`` (the f64 reference),
    ``"gpu"`` or ``"auto"``.

    An invalid scenario raises ValueError naming the field; a deployment that fails
    numerically is returned (``summary["status"] == "failed"`` with its ``reason``).
    """
    text, source = _scenario_text(scenario)
    summary, timeseries, events, links = _engine.run(text, source, _sets(set), backend)
    return Run(
        summary=json.loads(summary),
        timeseries=_csv(timeseries),
        events=_csv(events),
        links=_csv(links),
    )


def evaluate(
    base: Optional[PathLike],
    paths: Sequence[str],
    X: Any,
    metrics: Union[str, Sequence[str]],
    backend: str = "cpu",
    threads: Optional[int] = None,
    *,
    seeds: Optional[Sequence[int]] = None,
) -> pd.DataFrame:
    """Runs one deployment per row of ``X`` and returns their metrics, one row each, in order.

    ``base``: a scenario file, or None for the embedded paper example. ``paths``: dotted
    scenario paths, as in ``--set`` and a sweep's ``[[parameter]] path``. ``X``: a 2-D array,
    n × len(paths), row i giving the values of deployment i. ``metrics``: names of a sweep's
    summary columns (:func:`metric_names`), e.g. ``"max_tension_n"``.

    Returns a DataFrame with the ``paths`` columns (the values), then the ``metrics``, then
    ``status`` (``ok``, ``failed``, or ``invalid`` for values that make no valid scenario) and
    ``reason``. Numeric and boolean metrics are float64 (booleans as 0/1), NaN where the row
    is not ``ok``; a failed deployment is such a row, never an exception.

    The deployments run in parallel on ``threads`` rayon workers (None: all cores; or the GPU
    with ``backend="gpu"``) with the GIL released; Ctrl-C stops them (KeyboardInterrupt once
    the deployments in flight end). A row is bit for bit the row a sweep computes for the same
    values; ``seeds`` (a sweep's ``seed`` column) also draws each row's turbulence seed as that
    sweep did (without it, the scenario's ``wind.turbulence.seed`` is kept, so a row is a
    function of its values alone).

    Raises ValueError, naming the field, for an unknown path, an unknown metric, a NaN or
    infinite value, or an X of the wrong shape.
    """
    if isinstance(paths, str):
        paths = [paths]
    paths = [str(p) for p in paths]
    if isinstance(metrics, str):
        metrics = [metrics]
    metrics = [str(m) for m in metrics]
    known = set(metric_names())
    for m in metrics:
        if m not in known:
            raise ValueError(f"`{m}`: unknown metric (see cablesweep.metric_names())")
    try:
        x = np.asarray(X, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"`X`: not an array of numbers: {e}") from e
    if x.ndim != 2 or x.shape[1] != len(paths):
        raise ValueError(
            f"`X`: shape {x.shape}, expected (n, {len(paths)}): one row per deployment, "
            f"one column per path"
        )
    if threads is not None and int(threads) < 1:
        raise ValueError("`threads`: must be ≥ 1")
    if seeds is not None:
        seeds = [int(s) for s in seeds]
        if len(seeds) != x.shape[0]:
            raise ValueError(f"`seeds`: {len(seeds)} seeds for {x.shape[0]} rows")
    status, reason, columns = _engine.evaluate(
        None if base is None else os.fspath(base),
        paths,
        np.ascontiguousarray(x).ravel().tolist(),
        metrics,
        seeds,
        backend,
        None if threads is None else int(threads),
    )
    data: dict[str, Any] = {p: x[:, j] for j, p in enumerate(paths)}
    for m, c in zip(metrics, columns):
        data[m] = np.asarray(c, dtype=np.float64) if _is_numeric(c) else np.asarray(c, dtype=object)
    data["status"] = np.asarray(status, dtype=object)
    data["reason"] = np.asarray(reason, dtype=object)
    return pd.DataFrame(data, index=pd.RangeIndex(x.shape[0]))


def _is_numeric(column: list) -> bool:
    return all(isinstance(v, float) for v in column)


@dataclass
class SweepResult:
    """A sweep's directory, its ``manifest.json`` and its ``results.csv`` as a DataFrame."""

    dir: Path
    manifest: dict
    results: pd.DataFrame = field(repr=False)

    def report(self, **kwargs: Any) -> dict:
        """:func:`report` of this directory."""
        return report(self.dir, **kwargs)


def sweep(
    sweep: PathLike,
    out: PathLike,
    *,
    samples: Optional[int] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    solver: Optional[str] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    target_cov: Optional[float] = None,
    target: Optional[str] = None,
    quiet: bool = True,
) -> SweepResult:
    """Runs ``cablesweep sweep SWEEP --out OUT`` (in this process, the GIL released) and
    returns the directory with its manifest and results. The keywords are the command's
    options (``samples`` is ``--samples``, ``target="max_tension_n>8"`` with ``target_cov``
    …). A bad sweep file or argument raises ValueError naming the field."""
    args = ["sweep", os.fspath(sweep), "--out", os.fspath(out), "--backend", backend]
    for flag, value in [
        ("--samples", samples),
        ("--precision", precision),
        ("--solver", solver),
        ("--threads", threads),
        ("--shard", shard),
        ("--target-cov", target_cov),
        ("--target", target),
    ]:
        if value is not None:
            args += [flag, str(value)]
    if resume:
        args.append("--resume")
    if quiet:
        args.append("--quiet")
    _engine.command(args)
    d = Path(out)
    manifest = json.loads((d / "manifest.json").read_text())
    return SweepResult(dir=d, manifest=manifest, results=read_results(d / "results.csv"))


def read_results(path: PathLike) -> pd.DataFrame:
    """A ``results.csv`` as a DataFrame: floats exactly as written (round trip), empty cells
    of numeric columns NaN, empty text cells ''."""
    df = pd.read_csv(path, **_EXACT)
    for c in df.columns:
        if df[c].dtype == object or pd.api.types.is_string_dtype(df[c].dtype):
            df[c] = df[c].fillna("")
    return df


def report(
    dir: PathLike,
    *,
    strength: Optional[Sequence[float]] = None,
    weibull: Optional[Union[str, Mapping[str, float]]] = None,
) -> dict:
    """Runs ``cablesweep report DIR`` and returns ``report.json`` (every figure of the report)
    as a dict. ``strength``: strengths to tabulate, N; ``weibull``: the strength model, a dict
    ``{"scale_n": …, "modulus": …, "reference_length_m": …}`` or the option's text."""
    args = ["report", os.fspath(dir)]
    if strength is not None:
        args += ["--strength", ",".join(repr(float(s)) for s in strength)]
    if weibull is not None:
        if isinstance(weibull, Mapping):
            weibull = ",".join(f"{k}={float(v)!r}" for k, v in weibull.items())
        args += ["--weibull", str(weibull)]
    _engine.command(args)
    return json.loads((Path(dir) / "report.json").read_text())
