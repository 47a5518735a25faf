"""The engine as an OpenTURNS model: :func:`function` returns a batched ``ot.Function`` of
the given scenario paths, whose outputs are the given metrics. OpenTURNS hands it whole
samples (FORM's gradients, Monte Carlo and importance-sampling blocks), which
:func:`cablesweep.evaluate` runs in parallel with the GIL released."""

from __future__ import annotations

import os
from typing import Optional, Sequence, Union

import numpy as np
import openturns as ot

from . import _engine, metric_names

__all__ = ["function"]


def function(
    base: Optional[Union[str, "os.PathLike[str]"]],
    paths: Sequence[str],
    metrics: Union[str, Sequence[str]],
    backend: str = "cpu",
    threads: Optional[int] = None,
) -> ot.Function:
    """An ``ot.Function`` from len(paths) inputs (the values at the dotted scenario
    ``paths`` of ``base``, a scenario file or None for the paper example) to len(metrics)
    outputs (a sweep's summary columns). It evaluates whole samples at once, one deployment
    per point, in parallel. A deployment that fails gives NaN outputs for its point (the
    reason is in :func:`cablesweep.evaluate`'s rows). Raises ValueError, naming the field,
    for an unknown path or metric."""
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
    base_path = None if base is None else os.fspath(base)
    _engine.check(base_path, paths)  # unknown paths raise here, not at the first evaluation
    d, p = len(paths), len(metrics)

    def evaluate_sample(sample):
        x = np.asarray(sample, dtype=np.float64).reshape(-1, d)
        _, _, columns = _engine.evaluate(
            base_path, paths, x.ravel().tolist(), metrics, None, backend, threads
        )
        out = np.empty((x.shape[0], p))
        for j, c in enumerate(columns):
            out[:, j] = np.asarray(
                [v if isinstance(v, float) else np.nan for v in c], dtype=np.float64
            )
        return out

    f = ot.PythonFunction(d, p, func_sample=evaluate_sample)
    f.setInputDescription(paths)
    f.setOutputDescription(metrics)
    return f
