"""cablesweep.evaluate: column order, rows in order, failed rows inside a batch, the input
errors, bit-for-bit equality with the sweep command's rows, the GIL released, Ctrl-C, and the
per-row overhead."""

import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import cablesweep
from conftest import SHORT_BASE

WIND = ["environment.wind.speed_mps", "environment.wind.azimuth_deg"]


def test_columns_rows_and_a_failed_row_in_the_batch(short_base):
    paths = WIND + ["simulation.max_steps"]
    # the middle row gets 20 integration steps: the engine stops it (step limit), a failed row
    X = np.array([[10.0, 0.0, 1e6], [12.0, 30.0, 20.0], [14.0, 60.0, 1e6]])
    df = cablesweep.evaluate(short_base, paths, X, ["max_tension_n", "links_p", "compression"])
    assert list(df.columns) == paths + ["max_tension_n", "links_p", "compression", "status", "reason"]
    assert list(df["status"]) == ["ok", "failed", "ok"], df["reason"].tolist()
    assert "step" in df["reason"][1] and df["reason"][0] == ""
    assert np.isnan(df.loc[1, ["max_tension_n", "links_p", "compression"]].astype(float)).all()
    assert (df.loc[[0, 2], "max_tension_n"] > 0).all()
    np.testing.assert_array_equal(df[paths].to_numpy(), X)
    # rows in order: each row alone gives the same numbers
    alone = cablesweep.evaluate(short_base, paths, X[2:], ["max_tension_n"])
    assert alone["max_tension_n"][0] == df["max_tension_n"][2]


def test_an_invalid_row_is_a_row(short_base):
    # a negative container is no valid scenario: status invalid with the reason, NaN metrics
    df = cablesweep.evaluate(short_base, ["platform_c.container_m"], [[60.0], [-5.0]], "payout_c_m")
    assert list(df["status"]) == ["ok", "invalid"]
    assert "container_m" in df["reason"][1]
    assert np.isnan(df["payout_c_m"][1])


@pytest.mark.parametrize(
    "paths, X, metrics, field",
    [
        (["environment.wind.speed_mps", "cable.no_such_field"], [[1.0, 2.0]], ["max_tension_n"], "cable.no_such_field"),
        (WIND, [[1.0, float("nan")]], ["max_tension_n"], "environment.wind.azimuth_deg"),
        (WIND, [[1.0, 2.0, 3.0]], ["max_tension_n"], "X"),
        (WIND, [1.0, 2.0], ["max_tension_n"], "X"),
        (WIND, [[1.0, 2.0]], ["max_tension"], "max_tension"),
    ],
)
def test_input_errors_name_the_field(short_base, paths, X, metrics, field):
    with pytest.raises(ValueError, match=f"`{field}`"):
        cablesweep.evaluate(short_base, paths, X, metrics)


def test_rows_equal_the_sweep_commands_rows_bit_for_bit(short_base, tmp_path):
    sweep_file = tmp_path / "s.sweep.toml"
    sweep_file.write_text(
        textwrap.dedent(
            f"""
            samples = 5
            seed = 3
            [base]
            path = "{short_base}"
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
            path = "simulation.max_steps"
            distribution = "choice"
            values = [1000000, 20]
            weights = [4.0, 1.0]
            """
        )
    )
    s = cablesweep.sweep(sweep_file, tmp_path / "out", threads=2)
    rows = s.results
    assert s.manifest["complete"] and len(rows) == 5
    paths = WIND + ["simulation.max_steps"]
    metrics = [m for m in cablesweep.metric_names() if m not in ("fail_kind", "health_note")]
    df = cablesweep.evaluate(
        short_base, paths, rows[paths].to_numpy(dtype=float), metrics, seeds=rows["seed"], threads=2
    )
    assert list(df["status"]) == list(rows["status"])
    assert list(df["reason"]) == list(rows["reason"])
    ok = rows["status"] == "ok"
    assert ok.sum() >= 1
    for m in metrics:
        ours = df.loc[ok, m].to_numpy(dtype=np.float64)
        theirs = rows.loc[ok, m].to_numpy(dtype=np.float64)
        # the same bits (NaN-safe), not merely close
        assert ours.view(np.uint64).tolist() == theirs.view(np.uint64).tolist(), m
        assert np.isnan(df.loc[~ok, m]).all(), m


def test_the_gil_is_released_while_it_runs(short_base):
    # one call must run long enough for the ticks to tell (≥ 0.3 s): its size is calibrated
    # on this machine (a quiet one does 40 short deployments in ~35 ms)
    probe = np.column_stack([np.linspace(5, 25, 40), np.zeros(40)])
    t_probe = time.perf_counter()
    cablesweep.evaluate(short_base, WIND, probe, "max_tension_n", threads=1)
    per_row = (time.perf_counter() - t_probe) / 40
    n = min(20000, max(40, int(np.ceil(0.3 / per_row))))
    X = np.column_stack([np.linspace(5, 25, n), np.zeros(n)])
    done = threading.Event()
    ticks = 0

    def work():
        cablesweep.evaluate(short_base, WIND, X, "max_tension_n", threads=1)
        done.set()

    t = threading.Thread(target=work)
    t0 = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1  # runs only while the evaluation does not hold the GIL
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - t0
    # with the GIL held for the whole evaluation this loop could not run during it (a tick
    # or two around it); released, it ticks about once a millisecond (one per 20 ms allows
    # for a loaded machine)
    assert elapsed > 0.1 and ticks >= max(10, elapsed / 0.020), (ticks, elapsed)


CHILD = r"""
import sys, time, numpy as np, cablesweep
base = sys.argv[1]
X = np.column_stack([np.linspace(0.0, 30.0, 20000), np.zeros(20000)])
print("started", flush=True)
t0 = time.perf_counter()
try:
    cablesweep.evaluate(base, ["environment.wind.speed_mps", "environment.wind.azimuth_deg"], X,
                        "max_tension_n", threads=1)
    print("finished", flush=True)
except KeyboardInterrupt:
    print(f"interrupted {time.perf_counter() - t0:.3f}", flush=True)
"""


def test_ctrl_c_stops_a_long_evaluation(short_base):
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(short_base)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdout.readline().strip() == "started"
    time.sleep(1.0)  # inside the evaluation of 20 000 short deployments (≈ 20 s on a quiet core)
    t_sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    latency = time.perf_counter() - t_sent
    assert out.startswith("interrupted"), out
    # it stops once the deployment in flight ends (a short one: well under a second here)
    assert latency < 10.0, latency


def test_per_row_overhead_is_below_one_percent_of_a_paper_deployment(tmp_path):
    # A deployment of one output interval: the row's cost is then almost all overhead (the
    # scenario built from the base, the binding, the DataFrame), an upper bound of it.
    base = tmp_path / "tiny.toml"
    base.write_text(SHORT_BASE.replace("t_end_s = 0.3", "t_end_s = 0.005"))
    n = 400
    X = np.column_stack([np.linspace(5, 25, n), np.zeros(n)])
    cablesweep.evaluate(base, WIND, X[:8], "max_tension_n", threads=1)  # warm
    t0 = time.process_time()
    df = cablesweep.evaluate(base, WIND, X, "max_tension_n", threads=1)
    per_row = (time.process_time() - t0) / n
    assert (df["status"] == "ok").all()
    # a paper deployment is ≈ 0.2 CPU-s (README): 1 % of it is 2 ms
    print(f"per-row CPU time of a 5 ms deployment: {per_row * 1e3:.3f} ms")
    assert per_row < 2e-3, per_row
