"""Type stubs of `cablesweep` (docstrings in cablesweep/__init__.py)."""

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy.typing as npt
import pandas as pd

__version__: str
PAPER_EXAMPLE_TOML: str
_PathLike = Union[str, os.PathLike[str]]

@dataclass
class Run:
    summary: dict[str, Any]
    timeseries: pd.DataFrame
    events: pd.DataFrame
    links: pd.DataFrame

@dataclass
class SweepResult:
    dir: Path
    manifest: dict[str, Any]
    results: pd.DataFrame
    def report(self, **kwargs: Any) -> dict[str, Any]: ...

def metric_names() -> list[str]: ...
def run(
    scenario: Union[None, _PathLike, Mapping[str, Any]] = None,
    set: Union[None, Mapping[str, Any], Sequence[str]] = None,
    backend: str = "cpu",
) -> Run: ...
def evaluate(
    base: Optional[_PathLike],
    paths: Sequence[str],
    X: npt.ArrayLike,
    metrics: Union[str, Sequence[str]],
    backend: str = "cpu",
    threads: Optional[int] = None,
    *,
    seeds: Optional[Sequence[int]] = None,
) -> pd.DataFrame: ...
def sweep(
    sweep: _PathLike,
    out: _PathLike,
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
) -> SweepResult: ...
def read_results(path: _PathLike) -> pd.DataFrame: ...
def report(
    dir: _PathLike,
    *,
    strength: Optional[Sequence[float]] = None,
    weibull: Union[None, str, Mapping[str, float]] = None,
) -> dict[str, Any]: ...
