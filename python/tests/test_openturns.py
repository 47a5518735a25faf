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


def test_salib_example_small():
    ex = load_example("salib_sobol")
    names, si, n, _ = ex.sobol_indices(base_samples=2, t_end_s=0.1, threads=2)
    assert n == 2 * (len(names) + 2)
    assert len(si["S1"]) == len(names) == 6
    assert np.isfinite(si["ST"]).all()
