"""A tension exceedance of order 1e-4 on the engine by OpenTURNS: FORM (from several starts,
the limit state being only piecewise smooth), then importance sampling around the design
points, checked against the project's own subset simulation (`cablesweep sweep` with
`design = "subset"`) within their intervals.

The exceedance has two design points (a strong wind from either side of the track: azimuths
near 56° and 299°), so one FORM start finds one of them and a normal proposal around it alone
samples the other failure mode rarely: its estimate runs low, and its CoV does not show it.
The starts' distinct design points (within one unit of the smallest β) therefore each get a
component of a Gaussian mixture in the standard space, weighted by Φ(−β): the proposal then
covers the union of the failure modes, and the estimate is unbiased for the whole event.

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


#: Two FORM design points closer than this in the standard space are one (the same mode).
SAME_POINT = 0.5
#: Design points whose β exceeds the smallest by more than this are left out of the mixture:
#: Φ(−β) of such a mode is under 1/15 of the main one's at β ≈ 3 (less further out).
BETA_MARGIN = 1.0


def design_points(forms: list[dict]) -> list[dict]:
    """The distinct design points among the FORM results (those with a β), smallest β first:
    one per failure mode (points within :data:`SAME_POINT` of a kept one are that mode
    again), those within :data:`BETA_MARGIN` of the smallest β."""
    found = sorted((f for f in forms if "beta" in f), key=lambda f: f["beta"])
    if not found:
        return []
    kept: list[dict] = []
    for f in found:
        if f["beta"] > found[0]["beta"] + BETA_MARGIN:
            break
        u = ot.Point(f["standard_point"])
        if all((u - ot.Point(k["standard_point"])).norm() > SAME_POINT for k in kept):
            kept.append(f)
    return kept


def importance_sampling(
    event: ot.ThresholdEvent, points: list[dict], block: int, blocks: int, target_cov: float
) -> tuple[float, float, list[float], int, list[float]]:
    """P(event) by importance sampling in the standard space from a mixture of unit normals
    centred at `points` (each with its "standard_point" and "beta"), weighted by Φ(−β): the
    proposal covers every failure mode found, so the estimate is unbiased for their union.
    Returns (estimate, CoV, 95 % interval, evaluations, the normalised weights)."""
    d = event.getAntecedent().getDimension()
    components = [
        ot.Normal(ot.Point(q["standard_point"]), ot.Point([1.0] * d), ot.CorrelationMatrix(d))
        for q in points
    ]
    weights = [ot.Normal().computeCDF(-q["beta"]) for q in points]
    total = sum(weights)
    weights = [w / total for w in weights]
    proposal = components[0] if len(components) == 1 else ot.Mixture(components, weights)
    algo = ot.ProbabilitySimulationAlgorithm(
        ot.StandardEvent(event), ot.ImportanceSamplingExperiment(proposal)
    )
    algo.setBlockSize(block)
    algo.setMaximumOuterSampling(blocks)
    algo.setMaximumCoefficientOfVariation(target_cov)
    algo.run()
    r = algo.getResult()
    p = r.getProbabilityEstimate()
    # the normal-approximation interval (getConfidenceLength's, which OpenTURNS 1.28 deprecates)
    half = ot.Normal().computeQuantile(0.975)[0] * r.getStandardDeviation()
    return (
        p,
        r.getCoefficientOfVariation(),
        [max(p - half, 0.0), p + half],
        r.getOuterSampling() * r.getBlockSize(),
        weights,
    )


def form_then_importance_sampling(
    base: Path, threshold: float, starts: list[list[float]], is_block: int, is_blocks: int,
    target_cov: float, threads: int | None, seed: int,
) -> dict:
    """FORM by Cobyla (gradient-free: the peak tension has kinks where the winch starts or a
    link is released) from each start; then importance sampling in the standard space from a
    mixture of unit normals centred at the distinct design points (:func:`design_points`),
    weighted by Φ(−β) — one shifted normal when there is one point — `is_block` deployments
    per call of the engine."""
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
            forms.append({"start": start, "error": str(e), "calls": counter.getEvaluationCallsNumber() - n0})
            continue
        r = algo.getResult()
        forms.append({
            "start": start,
            "beta": r.getHasoferReliabilityIndex(),
            "p_form": r.getEventProbability(),
            "design_point": list(r.getPhysicalSpaceDesignPoint()),
            "standard_point": list(r.getStandardSpaceDesignPoint()),
            "calls": counter.getEvaluationCallsNumber() - n0,
        })
    form_calls = counter.getEvaluationCallsNumber()
    form_wall = time.perf_counter() - t0
    points = design_points(forms)
    if not points:
        raise RuntimeError(f"FORM found no design point from any start: {forms}")

    t1 = time.perf_counter()
    p, cov, interval, deployments, weights = importance_sampling(
        event, points, is_block, is_blocks, target_cov
    )
    return {
        "form": forms,
        "beta": points[0]["beta"],
        "p_form": points[0]["p_form"],
        "design_point": points[0]["design_point"],
        "design_points": [
            {"beta": q["beta"], "design_point": q["design_point"], "weight": w}
            for q, w in zip(points, weights)
        ],
        "form_deployments": form_calls,
        "form_wall_s": form_wall,
        "is_deployments": deployments,
        "is_wall_s": time.perf_counter() - t1,
        "p": p,
        "cov": cov,
        "interval_95": interval,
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
