#!/usr/bin/env python3
"""The turbulence study of docs/sweeps.md: two sweep directories of the same design (the same
seed, parameters and --samples), one without and one with turbulence, compared sample by
sample at equal mean wind.

    python3 scripts/compare-turbulence.py out/rel out/rel-turb

Prints P(container empties) with Wilson 95 % intervals, the quantiles of the tension metrics
with distribution-free 95 % intervals (order statistics: the ranks whose binomial coverage is
≥ 95 %), and the paired changes (samples whose emptying flips; the median of the paired
tension ratio with its order-statistic interval). Standard library only.
"""
import csv
import math
import sys

SAMPLED = [
    "seed",
    "environment.wind.speed_mps",
    "environment.wind.azimuth_deg",
    "platform_c.tension_limit_n",
    "platform_p.track.y_terms.0.amplitude_m",
    "platform_p.track.z_terms.0.amplitude_m",
    "platform_p.release_rate_mps.value.1",
]
METRICS = ["max_tension_n", "max_tension_before_empty_n", "max_tension_after_empty_n"]
Z = 1.959963984540054


def rows(d):
    with open(f"{d}/results.csv", newline="") as f:
        return {int(r["sample"]): r for r in csv.DictReader(f)}


def wilson(k, n):
    p = k / n
    c = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    h = Z / (1 + Z * Z / n) * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n))
    return p, c - h, c + h


def binom_cdf(k, n, p):
    return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


def quantile_ci(xs, q):
    """The q-quantile (type 7) and a distribution-free ≥ 95 % interval [x_(l), x_(u)]
    (1-based ranks, B ~ Bin(n, q): P(B ≤ l − 1) ≤ 2.5 %, P(B ≤ u − 1) ≥ 97.5 %); a bound
    beyond the sample is None (the sample is too small to bound it)."""
    xs = sorted(xs)
    n = len(xs)
    h = (n - 1) * q
    lo_i = math.floor(h)
    est = xs[lo_i] + (h - lo_i) * (xs[min(lo_i + 1, n - 1)] - xs[lo_i])
    cdf = [binom_cdf(k, n, q) for k in range(n + 1)]
    ls = [r for r in range(1, n + 1) if cdf[r - 1] <= 0.025]
    us = [r for r in range(1, n + 1) if cdf[r - 1] >= 0.975]
    lo = xs[max(ls) - 1] if ls else None
    hi = xs[min(us) - 1] if us else None
    return est, lo, hi


def show(x, digits=2):
    return "—" if x is None else f"{x:.{digits}f}"


def fnum(x):
    return float(x) if x not in ("", None) else None


def main(plain_dir, turb_dir):
    a, b = rows(plain_dir), rows(turb_dir)
    both = sorted(set(a) & set(b))
    for s in both:
        for c in SAMPLED:
            if a[s][c] != b[s][c]:
                sys.exit(f"sample {s}: {c} differs ({a[s][c]} vs {b[s][c]}): not the same design")
    ok = [s for s in both if a[s]["status"] == "ok" and b[s]["status"] == "ok"]
    print(f"paired samples: {len(both)}, ok in both: {len(ok)}")
    print(f"failed: plain {sum(a[s]['status'] != 'ok' for s in both)}, turbulent {sum(b[s]['status'] != 'ok' for s in both)}")
    print()
    print("| | P(container empties) | Wilson 95 % |")
    print("|---|---|---|")
    emp = {}
    for name, r in [("constant wind", a), ("turbulence", b)]:
        e = [r[s]["container_emptied"] == "true" for s in ok]
        emp[name] = e
        p, lo, hi = wilson(sum(e), len(e))
        print(f"| {name} | {p:.3f} ({sum(e)}/{len(e)}) | [{lo:.3f}, {hi:.3f}] |")
    e0, e1 = emp["constant wind"], emp["turbulence"]
    only1 = sum(1 for x, y in zip(e0, e1) if y and not x)
    only0 = sum(1 for x, y in zip(e0, e1) if x and not y)
    # exact two-sided McNemar (binomial on the discordant pairs)
    d = only0 + only1
    pval = min(1.0, 2 * binom_cdf(min(only0, only1), d, 0.5)) if d else 1.0
    print()
    print(f"emptying flips: {only1} empty only in turbulence, {only0} only in constant wind (McNemar exact p = {pval:.3g})")
    print()
    for m in METRICS:
        print(f"`{m}`:")
        print()
        print("| | n | 50 % [95 %] | 90 % [95 %] | 95 % [95 %] | 99 % [95 %] |")
        print("|---|---|---|---|---|---|")
        for name, r in [("constant wind", a), ("turbulence", b)]:
            xs = [fnum(r[s][m]) for s in ok]
            xs = [x for x in xs if x is not None]
            cells = []
            for q in (0.5, 0.9, 0.95, 0.99):
                est, lo, hi = quantile_ci(xs, q)
                cells.append(f"{est:.2f} [{show(lo)}, {show(hi)}]")
            print(f"| {name} | {len(xs)} | " + " | ".join(cells) + " |")
        pairs = [(fnum(a[s][m]), fnum(b[s][m])) for s in ok]
        ratios = [y / x for x, y in pairs if x and y]
        if ratios:
            est, lo, hi = quantile_ci(ratios, 0.5)
            up = sum(1 for r in ratios if r > 1)
            q05, q95 = quantile_ci(ratios, 0.05)[0], quantile_ci(ratios, 0.95)[0]
            print()
            print(f"paired ratio turbulence/constant: median {est:.3f} [{show(lo, 3)}, {show(hi, 3)}] (95 %), 5–95 % of the samples {q05:.3f}–{q95:.3f}, higher in {up} of {len(ratios)}")
        print()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
