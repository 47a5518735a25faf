"""Shared fixtures: short deployments of the paper example (0.3 s: a few hundred steps)."""

import os
import shutil
from pathlib import Path

import pytest

import cablesweep

# 0.3 s of the paper example: cheap enough for every test on the test profile's build.
SHORT_BASE = cablesweep.PAPER_EXAMPLE_TOML.replace("t_end_s = 4.0", "t_end_s = 0.3").replace(
    "snapshot_times_s = [1.0, 2.0, 4.0]", ""
)
assert SHORT_BASE != cablesweep.PAPER_EXAMPLE_TOML


@pytest.fixture
def short_base(tmp_path: Path) -> Path:
    p = tmp_path / "short.toml"
    p.write_text(SHORT_BASE)
    return p


def cli_binary():
    """The command-line binary the Rust tests built (.ci/run sets CABLESWEEP_BIN), else one
    on PATH; None when there is none."""
    b = os.environ.get("CABLESWEEP_BIN")
    if b:
        assert Path(b).exists(), f"CABLESWEEP_BIN={b} does not exist"
        return b
    return shutil.which("cablesweep")
