"""A tension exceedance of order 1e-4 on the engine by OpenTURNS: FORM (from several starts,
the limit state being only piecewise smooth), then importance sampling at the design point,
checked against the project's own subset simulation (`cablesweep sweep` with
`design = "subset"`) within their intervals.

The study of docs/sweeps.md ("On the engine"): the paper example shortened to t_end = 1 s,
wind speed ~ Weibull(20 m/s, 2), azimuth ~ U(0°, 360°), T̄ ~ N(4, 0.4) N; the failure is
max_tension_n > threshold, as the continuous margin g = threshold − max_tension_n < 0.

    python python/examples/form_importance.py --threshold 16 --is-blocks 40 --subset-n 500

Prints both estimates with their 95 % intervals; `--small` runs a few deployments (the CI).
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import openturns as ot

import cablesweep
import cablesweep.openturns

PATHS = ["environment.wind.speed_mps", "environment.wind.azimuth_deg", "platform_c.tension_limit_n"]


def base_text(t_end_s: float) -> str:
    text = cablesweep.PAPER_EXAMPLE_TOML.replace("t_end_s = 4.0", f"t_end_s = {t_end_s!r}")
    return text.replace("snapshot_times_s = [1.0, 2.0, 4.0]", "")


def inputs() -> ot.Distribution:
    d = ot.JointDistribution(
        [ot.WeibullMin(20.0, 2.0, 0.0), ot.Uniform(0.0, 360.0), ot.Normal(4.0, 0.4)]
    )
    d.setDescription(PATHS)
    return d


def form_then_importance_sampling(
    base: Path, threshold: float, starts: list[list[float]], is_block: int, is_blocks: int,
    target_cov: float, threads: int | None, seed: int,
) -> dict:
    """FORM by Cobyla (gradient-free: the peak tension has kinks where the winch starts or a
    link is released) from each start, the smallest reliability index kept; then importance
    sampling from a standard normal centred at its design point (OpenTURNS'
    PostAnalyticalImportanceSampling), `is_block` deployments per call."""
    ot.RandomGenerator.SetSeed(seed)
    model = cablesweep.openturns.function(base, PATHS, "max_tension_n", threads=threads)
    # failed deployments give NaN: counted as no exceedance (as the subset simulation does)
    margin = ot.ComposedFunction(
        ot.SymbolicFunction(["t"], [f"if(t == t, {threshold!r} - t, 1)"]), model
    )
    counter = model  # its calls are the deployments
    x = ot.RandomVector(inputs())
    event = ot.ThresholdEvent(ot.CompositeRandomVector(margin, x), ot.Less(), 0.0)

    t0 = time.perf_counter()
    best = None
    forms = []
    for start in starts:
        solver = ot.Cobyla()
        solver.setMaximumCallsNumber(150)
        solver.setMaximumConstraintError(1e-3 * threshold)
        solver.setMaximumAbsoluteError(1e-3)
        solver.setStartingPoint(start)  # in the physical space
        algo = ot.FORM(solver, event)
        n0 = counter.getEvaluationCallsNumber()
        try:
            algo.run()
        except (RuntimeError, TypeError) as e:  # no feasible point from this start (OpenTURNS raises TypeError)
            forms.append({"start": start, "error": str(e)})
            continue
        r = algo.getResult()
        beta = r.getHasoferReliabilityIndex()
        forms.append({
            "start": start,
            "beta": beta,
            "p_form": r.getEventProbability(),
            "design_point": list(r.getPhysicalSpaceDesignPoint()),
            "calls": counter.getEvaluationCallsNumber() - n0,
        })
        if best is None or beta < best.getHasoferReliabilityIndex():
            best = r
    form_calls = counter.getEvaluationCallsNumber()
    form_wall = time.perf_counter() - t0
    if best is None:
        raise RuntimeError(f"FORM found no design point from any start: {forms}")

    t1 = time.perf_counter()
    algo = ot.PostAnalyticalImportanceSampling(best)
    algo.setBlockSize(is_block)
    algo.setMaximumOuterSampling(is_blocks)
    algo.setMaximumCoefficientOfVariation(target_cov)
    algo.run()
    r = algo.getResult()
    p = r.getProbabilityEstimate()
    cov = r.getCoefficientOfVariation()
    half = r.getConfidenceLength(0.95) / 2.0
    return {
        "form": forms,
        "beta": best.getHasoferReliabilityIndex(),
        "p_form": best.getEventProbability(),
        "design_point": list(best.getPhysicalSpaceDesignPoint()),
        "form_deployments": form_calls,
        "form_wall_s": form_wall,
        "is_deployments": r.getOuterSampling() * r.getBlockSize(),
        "is_wall_s": time.perf_counter() - t1,
        "p": p,
        "cov": cov,
        "interval_95": [max(p - half, 0.0), p + half],
    }


def subset_simulation(base_toml: str, threshold: float, n: int, threads: int | None, seed: int,
                      out: Path) -> dict:
    """The project's subset simulation of the same exceedance (`cablesweep sweep`, then
    `cablesweep report`): its estimate, CoV and normal-approximation 95 % interval."""
    sweep = out / "subset.sweep.toml"
    sweep.write_text(
        f"""name = "tension exceedance, subset simulation"
seed = {seed}
design = "subset"
[base]
inline = '''
{base_toml}
'''
[[parameter]]
path = "environment.wind.speed_mps"
distribution = "weibull"
scale = 20.0
shape = 2.0
[[parameter]]
path = "environment.wind.azimuth_deg"
distribution = "uniform"
min = 0.0
max = 360.0
[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "normal"
mean = 4.0
std = 0.4
[subset]
metric = "max_tension_n"
threshold = {threshold!r}
level_probability = 0.1
samples_per_level = {n}
"""
    )
    t0 = time.perf_counter()
    s = cablesweep.sweep(sweep, out / "subset", threads=threads)
    report = s.report()
    wall = time.perf_counter() - t0
    e = report["estimate"]
    return {
        "p": e["p_f"],
        "cov": e["cov"],
        "interval_95": report["interval_95"],
        "levels": len(e["levels"]),
        "deployments": len(s.results),
        "wall_s": wall,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threshold", type=float, default=16.0, help="strength, N")
    ap.add_argument("--t-end", type=float, default=1.0, help="deployment length, s")
    ap.add_argument("--is-block", type=int, default=50, help="deployments per OpenTURNS call")
    ap.add_argument("--is-blocks", type=int, default=40, help="at most this many calls")
    ap.add_argument("--target-cov", type=float, default=0.1)
    ap.add_argument("--subset-n", type=int, default=500, help="subset samples per level (0: none)")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        text = base_text(a.t_end)
        base = tmp / "base.toml"
        base.write_text(text)
        # the mean, and high winds from four azimuths (the exceedance grows with the wind)
        starts = [[17.7, 180.0, 4.0]] + [[45.0, az, 4.0] for az in (45.0, 135.0, 225.0, 315.0)]
        fi = form_then_importance_sampling(
            base, a.threshold, starts, a.is_block, a.is_blocks, a.target_cov, a.threads, a.seed
        )
        print(json.dumps(fi, indent=1))
        result = {"threshold_n": a.threshold, "t_end_s": a.t_end, "importance": fi}
        if a.subset_n > 0:
            ss = subset_simulation(text, a.threshold, a.subset_n, a.threads, a.seed, tmp)
            print(json.dumps(ss, indent=1))
            result["subset"] = ss
            lo, hi = ss["interval_95"]
            ilo, ihi = fi["interval_95"]
            result["is_in_subset_interval"] = lo <= fi["p"] <= hi
            result["subset_in_is_interval"] = ilo <= ss["p"] <= ihi
            result["combined_z"] = (fi["p"] - ss["p"]) / math.hypot(fi["p"] * fi["cov"], ss["p"] * ss["cov"])
            print(
                f"importance sampling {fi['p']:.3e} [{ilo:.3e}, {ihi:.3e}] "
                f"({fi['form_deployments']} FORM + {fi['is_deployments']} IS deployments); "
                f"subset {ss['p']:.3e} [{lo:.3e}, {hi:.3e}] ({ss['deployments']} deployments); "
                f"difference {result['combined_z']:+.2f} combined standard deviations"
            )
        if a.json:
            a.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
