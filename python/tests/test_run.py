"""cablesweep.run: the summary equals summary.json's content, the tables equal the CSV files
of `cablesweep run`; a scenario given as a dict or a path, overrides as a dict or strings."""

import json
import subprocess
import tomllib

import pandas as pd
import pytest

import cablesweep
from conftest import SHORT_BASE, cli_binary


def without_wall(summary: dict) -> dict:
    # wall_s is the run's wall-clock time: the one field two runs do not share
    return {k: v for k, v in summary.items() if k != "wall_s"}


def test_run_equals_the_commands_files(short_base, tmp_path):
    binary = cli_binary()
    if binary is None:
        pytest.skip("no cablesweep binary (set CABLESWEEP_BIN; .ci/run does)")
    r = cablesweep.run(short_base)
    out = tmp_path / "out"
    subprocess.run([binary, "run", str(short_base), "--out", str(out), "--quiet"], check=True)
    summary = json.loads((out / "summary.json").read_text())
    assert without_wall(r.summary) == without_wall(summary)
    assert r.summary["status"] == "ok"
    for name, table in [("timeseries", r.timeseries), ("events", r.events), ("links", r.links)]:
        expected = pd.read_csv(out / f"{name}.csv", **cablesweep._EXACT)
        pd.testing.assert_frame_equal(table, expected, check_exact=True, obj=name)
    assert len(r.timeseries) > 10 and len(r.links) >= 1


def test_dict_scenario_and_overrides(short_base):
    by_path = cablesweep.run(short_base, set={"environment.wind.vector_mps": [5.0, 0.0, 0.0]})
    as_dict = tomllib.loads(SHORT_BASE)
    by_dict = cablesweep.run(as_dict, set=["environment.wind.vector_mps=[5.0, 0.0, 0.0]"])
    assert without_wall(by_path.summary) == without_wall(by_dict.summary)
    pd.testing.assert_frame_equal(by_path.timeseries, by_dict.timeseries, check_exact=True)
    plain = cablesweep.run(short_base)
    # a 5 m/s wind instead of the base's (20, 0, 20) m/s: another deployment
    assert plain.summary["max_tension_n"] != by_path.summary["max_tension_n"]


def test_run_errors_name_the_field(short_base):
    with pytest.raises(ValueError, match="cable.no_such_field"):
        cablesweep.run(short_base, set={"cable.no_such_field": 1.0})
    with pytest.raises(ValueError, match="backend"):
        cablesweep.run(short_base, backend="quantum")
