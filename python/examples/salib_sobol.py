"""Sobol' indices of the reliability sweep's inputs (scenarios/reliability.sweep.toml) for the
peak tension, by SALib on the engine: SALib draws the Saltelli design in the unit cube, each
column is mapped to its input's distribution (the sweep file's), `cablesweep.evaluate` runs
the deployments in parallel, and SALib analyses the rows.

    python python/examples/salib_sobol.py --base-samples 64        # 64·(2·6+2) = 896 runs

`--t-end` shortens the deployments (the paper's 4 s by default); the CI runs it tiny.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample
from scipy import stats

import cablesweep

# The random inputs of scenarios/reliability.sweep.toml: (path, distribution of the value the
# scenario gets). Its `add`/`scale` perturbations are applied here to the base's values
# (amplitudes 35 m and 7 m, P's cruise speed 100 m/s), so each column is the value set.
INPUTS = [
    ("environment.wind.speed_mps", stats.weibull_min(c=2.0, scale=20.0)),
    ("environment.wind.azimuth_deg", stats.uniform(loc=0.0, scale=360.0)),
    ("platform_c.tension_limit_n", stats.norm(loc=4.0, scale=0.4)),
    ("platform_p.track.y_terms.0.amplitude_m", stats.norm(loc=35.0, scale=3.0)),
    ("platform_p.track.z_terms.0.amplitude_m", stats.norm(loc=7.0, scale=1.0)),
    ("platform_p.release_rate_mps.value.1", stats.lognorm(s=0.03, scale=100.0)),
]
# Its fixed parameters.
FIXED = [("cable.axial_stiffness_n", 900.0), ("simulation.max_links", 2048.0)]


def sobol_indices(base_samples: int, t_end_s: float | None, threads: int | None, seed: int = 1):
    problem = {
        "num_vars": len(INPUTS),
        "names": [p for p, _ in INPUTS],
        "bounds": [[0.0, 1.0]] * len(INPUTS),
    }
    u = sobol_sample.sample(problem, base_samples, calc_second_order=False, seed=seed)
    # SALib's points lie in [0, 1]; the open interval keeps every quantile finite
    u = np.clip(u, 1e-12, 1.0 - 1e-12)
    x = np.column_stack([d.ppf(u[:, j]) for j, (_, d) in enumerate(INPUTS)])
    paths = [p for p, _ in INPUTS] + [p for p, _ in FIXED]
    X = np.column_stack([x] + [np.full(len(x), v) for _, v in FIXED])
    if t_end_s is not None:
        paths.append("simulation.t_end_s")
        X = np.column_stack([X, np.full(len(X), t_end_s)])
    t0 = time.perf_counter()
    rows = cablesweep.evaluate(None, paths, X, ["max_tension_n"], threads=threads)
    wall = time.perf_counter() - t0
    ok = rows["status"] == "ok"
    if not ok.all():
        # Sobol' estimators need every row: a failed deployment is reported, not hidden
        raise RuntimeError(f"{(~ok).sum()} deployments failed: {rows.loc[~ok, 'reason'].tolist()}")
    si = sobol_analyze.analyze(
        problem, rows["max_tension_n"].to_numpy(), calc_second_order=False, seed=seed
    )
    return problem["names"], si, len(rows), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base-samples", type=int, default=64, help="SALib's N (a power of 2)")
    ap.add_argument("--t-end", type=float, default=None, help="shorten the deployments, s")
    ap.add_argument("--threads", type=int, default=None)
    a = ap.parse_args()
    names, si, n, wall = sobol_indices(a.base_samples, a.t_end, a.threads)
    print(f"{n} deployments in {wall:.1f} s")
    print(f"{'input':42s} {'S1':>8s} {'±95%':>8s} {'ST':>8s} {'±95%':>8s}")
    for j, name in enumerate(names):
        print(f"{name:42s} {si['S1'][j]:8.3f} {si['S1_conf'][j]:8.3f} {si['ST'][j]:8.3f} {si['ST_conf'][j]:8.3f}")


if __name__ == "__main__":
    main()
