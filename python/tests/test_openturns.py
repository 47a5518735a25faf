"""cablesweep.openturns.function and the two examples, on small sizes."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import openturns as ot
import pytest

import cablesweep
import cablesweep.openturns


EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
WIND = ["environment.wind.speed_mps", "environment.wind.azimuth_deg"]


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_function_is_the_engine_on_whole_samples(short_base):
    f = cablesweep.openturns.function(short_base, WIND, ["max_tension_n", "payout_c_m"])
    assert (f.getInputDimension(), f.getOutputDimension()) == (2, 2)
    assert list(f.getInputDescription()) == WIND
    assert list(f.getOutputDescription()) == ["max_tension_n", "payout_c_m"]
    x = ot.Sample([[5.0, 0.0], [15.0, 45.0], [25.0, 90.0]])
    y = np.asarray(f(x))
    rows = cablesweep.evaluate(short_base, WIND, np.asarray(x), ["max_tension_n", "payout_c_m"])
    np.testing.assert_array_equal(y, rows[["max_tension_n", "payout_c_m"]].to_numpy())
    assert f.getEvaluationCallsNumber() == 3
    # one point alone is the same deployment
    assert f([15.0, 45.0])[0] == y[1, 0]


def test_function_errors_name_the_field(short_base):
    with pytest.raises(ValueError, match="`cable.nope`"):
        cablesweep.openturns.function(short_base, ["cable.nope"], "max_tension_n")
    with pytest.raises(ValueError, match="`tension`"):
        cablesweep.openturns.function(short_base, WIND, "tension")


def test_form_then_importance_sampling_example_small(tmp_path):
    ex = load_example("form_importance")
    base = tmp_path / "base.toml"
    text = ex.base_text(0.3)
    base.write_text(text)
    # 0.3 s deployments, whose peak tension passes 1 N for winds above ≈ 35 m/s: an
    # exceedance of a few per cent, found fast
    fi = ex.form_then_importance_sampling(
        base, 1.0, [[17.7, 180.0, 4.0], [40.0, 45.0, 4.0]], is_block=8, is_blocks=2,
        target_cov=0.0, threads=2, seed=1,
    )
    assert 0.0 < fi["beta"] < 8.0 and math.isfinite(fi["p_form"])
    assert fi["is_deployments"] == 16
    assert 0.0 <= fi["interval_95"][0] <= fi["p"] <= fi["interval_95"][1] <= 1.0
    ss = ex.subset_simulation(text, 1.0, 20, 2, 1, tmp_path)
    assert 0.0 < ss["p"] <= 1.0 and ss["deployments"] >= 20
    assert ss["interval_95"][0] <= ss["p"] <= ss["interval_95"][1]


def test_design_points_keep_one_per_mode():
    ex = load_example("form_importance")
    forms = [
        {"start": [0], "error": "no feasible point"},
        {"beta": 3.3, "standard_point": [0.0, 3.3]},
        {"beta": 3.2, "standard_point": [3.2, 0.0]},
        {"beta": 3.21, "standard_point": [3.21, 0.05]},  # the first mode again (0.05 away)
        {"beta": 4.5, "standard_point": [-4.5, 0.0]},  # 1.3 above the smallest β: left out
    ]
    kept = ex.design_points(forms)
    assert [k["beta"] for k in kept] == [3.2, 3.3]


def two_mode_event():
    """|x1| > 3 for X ~ N(0, I₂): two failure modes, design points (±3, 0), P = 2Φ(−3)."""
    x = ot.RandomVector(ot.Normal(2))
    g = ot.SymbolicFunction(["x1", "x2"], ["3 - abs(x1)"])
    return ot.ThresholdEvent(ot.CompositeRandomVector(g, x), ot.Less(), 0.0)


def test_the_mixture_covers_both_failure_modes_where_one_normal_does_not():
    ex = load_example("form_importance")
    truth = 2.0 * ot.Normal().computeCDF(-3.0)  # 2.70e-3
    modes = [
        {"beta": 3.0, "standard_point": [3.0, 0.0]},
        {"beta": 3.0, "standard_point": [-3.0, 0.0]},
    ]
    ot.RandomGenerator.SetSeed(5)
    p, cov, (lo, hi), n, weights = ex.importance_sampling(two_mode_event(), modes, 100, 20, 0.0)
    assert n == 2000 and weights == [0.5, 0.5]
    # unbiased for the union: within 4 of its standard errors (a false failure 6e-5 of the
    # time; the seed is fixed anyway), and its interval holds the truth
    assert abs(p - truth) < 4.0 * cov * p, (p, cov, truth)
    assert lo <= truth <= hi
    # one normal at one design point never reaches the other mode (6σ away): it finds half
    # the probability, and its narrow interval excludes the truth — the reason for the mixture
    ot.RandomGenerator.SetSeed(5)
    p1, cov1, (lo1, hi1), _, _ = ex.importance_sampling(two_mode_event(), modes[:1], 100, 20, 0.0)
    assert abs(p1 / truth - 0.5) < 0.1 and hi1 < truth, (p1, cov1, truth)


def test_salib_example_small():
    ex = load_example("salib_sobol")
    names, si, n, _ = ex.sobol_indices(base_samples=2, t_end_s=0.1, threads=2)
    assert n == 2 * (len(names) + 2)
    assert len(si["S1"]) == len(names) == 6
    assert np.isfinite(si["ST"]).all()
