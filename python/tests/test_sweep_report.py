"""cablesweep.sweep and cablesweep.report: the commands in process."""

import json

import pytest

import cablesweep

SWEEP = """
samples = 4
seed = 5
[base]
path = "{base}"
[[parameter]]
path = "environment.wind.speed_mps"
distribution = "uniform"
min = 0.0
max = 30.0
[reliability]
strength_n = [2.0, 5.0]
"""


def test_sweep_then_report(short_base, tmp_path):
    f = tmp_path / "s.sweep.toml"
    f.write_text(SWEEP.format(base=short_base))
    s = cablesweep.sweep(f, tmp_path / "out", threads=2)
    assert s.manifest["rows_done"] == 4 and s.manifest["complete"]
    assert list(s.results["sample"]) == [0, 1, 2, 3]
    assert (s.results["status"] == "ok").all()
    r = cablesweep.report(tmp_path / "out")
    assert r == json.loads((tmp_path / "out" / "report.json").read_text())
    assert s.report(strength=[3.0]) == json.loads((tmp_path / "out" / "report.json").read_text())


def test_sweep_errors_name_the_field(short_base, tmp_path):
    f = tmp_path / "bad.sweep.toml"
    f.write_text(SWEEP.format(base=short_base) + "colour = 1\n")
    with pytest.raises(ValueError, match="colour"):
        cablesweep.sweep(f, tmp_path / "out")
    with pytest.raises(ValueError, match="threads"):
        cablesweep.sweep(f, tmp_path / "out", threads=0)
