#!/usr/bin/env python3
"""OpenTURNS's SubsetSampling on the analytic limit states of the rare-event seed study
(examples/rare_seed_study.rs): the reference for "work for equal accuracy".

Same p0 = 0.1 and N = 1000 points per level, the same limit states over SEEDS seeds:
linear y = beta - (u1 + u2 + u3)/sqrt(3) < 0 at beta = 3, 4, 4.75, and Ishigami
sin x1 + 7 sin^2 x2 + 0.1 x3^4 sin x1 > 30 on standard-normal x (two failure modes,
x3 -> +inf and -inf). Prints one CSV line per case: truth, mean estimate, real CoV over
seeds, mean reported CoV, coverage of the reported 95 % interval, mean evaluations and the
work for equal accuracy (evaluations x real CoV^2).

  python3 -m venv /tmp/ot && /tmp/ot/bin/pip install openturns
  /tmp/ot/bin/python scripts/rare-openturns-reference.py [SEEDS] > ot.csv
"""
import math
import sys

import openturns as ot

ot.Log.Show(ot.Log.NONE)
SEEDS = int(sys.argv[1]) if len(sys.argv) > 1 else 200
N, P0 = 1000, 0.1


def phi_minus(b):
    return 0.5 * math.erfc(b / math.sqrt(2.0))


# P(ishigami(x) > 30), x ~ N(0, I3): for sin x1 > 0 the event is |x3| > r(x1, x2) with
# r^4 = (30 - sin x1 - 7 sin^2 x2) / (0.1 sin x1); integrated over x1, x2 by the midpoint rule.
def ishigami_truth(t=30.0, n=1600, lim=8.0):
    h = 2 * lim / n
    pdf = [math.exp(-0.5 * (-lim + (i + 0.5) * h) ** 2) / math.sqrt(2 * math.pi) for i in range(n)]
    xs = [-lim + (i + 0.5) * h for i in range(n)]
    total = 0.0
    for i, x1 in enumerate(xs):
        s1 = math.sin(x1)
        if s1 <= 0:
            continue
        for j, x2 in enumerate(xs):
            r4 = (t - s1 - 7 * math.sin(x2) ** 2) / (0.1 * s1)
            tail = 2 * phi_minus(r4 ** 0.25) if r4 > 0 else 1.0
            total += pdf[i] * pdf[j] * h * h * tail
    return total


def cases():
    lin = "{b} - (u1 + u2 + u3) / sqrt(3)"
    for b in (3.0, 4.0, 4.75):
        yield f"linear beta={b}", lin.format(b=b), ot.Less(), 0.0, phi_minus(b)
    ish = "sin(u1) + 7 * sin(u2)^2 + 0.1 * u3^4 * sin(u1)"
    yield "ishigami>30 normal", ish, ot.Greater(), 30.0, ishigami_truth()


print("case,truth,mean_estimate,real_cov,mean_reported_cov,coverage_95,mean_evaluations,work_equal_accuracy,bias_in_standard_errors")
for name, formula, op, thr, truth in cases():
    ests, covs, evals, cover = [], [], [], 0
    for seed in range(SEEDS):
        ot.RandomGenerator.SetSeed(seed)
        f = ot.SymbolicFunction(["u1", "u2", "u3"], [formula])
        x = ot.RandomVector(ot.Normal(3))
        event = ot.ThresholdEvent(ot.CompositeRandomVector(f, x), op, thr)
        algo = ot.SubsetSampling(event)
        algo.setConditionalProbability(P0)
        algo.setMaximumOuterSampling(N)
        algo.setBlockSize(1)
        algo.run()
        r = algo.getResult()
        p, c = r.getProbabilityEstimate(), r.getCoefficientOfVariation()
        ests.append(p)
        covs.append(c)
        evals.append(f.getEvaluationCallsNumber())
        if abs(p - truth) <= 1.96 * c * p:
            cover += 1
    m = sum(ests) / SEEDS
    sd = math.sqrt(sum((e - m) ** 2 for e in ests) / (SEEDS - 1))
    # Real scatter: the root-mean-square error about the truth (bias included), / truth.
    real = math.sqrt(sum((e - truth) ** 2 for e in ests) / SEEDS) / truth
    ev = sum(evals) / SEEDS
    bias_se = (m - truth) / (sd / math.sqrt(SEEDS))
    print(f"{name},{truth:.6e},{m:.6e},{real:.4f},{sum(covs) / SEEDS:.4f},{cover / SEEDS:.3f},{ev:.0f},{ev * real * real:.1f},{bias_se:.2f}")
    sys.stdout.flush()
