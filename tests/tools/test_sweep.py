"""`owmr sweep`: the job grid, SIL runs on local processes and on a Dask cluster, the table.

A row's RMS is checked against the RMS computed here from the job's kept LCM log with
numpy's own formula, the Dask path against the local one, and bad input against its
error line and exit status.
"""

import csv
import subprocess
import sys

import numpy as np
import pytest

from owmr import paths, sweep
from owmr.errors import UsageError
from owmr.lcmlog import read_states

P2P = paths.scenario("point_to_point.yaml")
CIRCLE = paths.scenario("circle.yaml")
MAP = paths.scenario("warehouse_static.yaml")


def owmr(*args):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True, timeout=600)


def rms_of_log(path):
    s = read_states(path)
    d2 = (np.asarray(s["target_x"]) - s["x"]) ** 2 + (np.asarray(s["target_y"]) - s["y"]) ** 2
    return float(np.sqrt(d2.sum() / len(d2)))


# ---- the grid ------------------------------------------------------------------------------

@pytest.mark.parametrize("text, seeds", [("3", [3]), ("1-4", [1, 2, 3, 4]), ("1-3,7,2", [1, 2, 3, 7]),
                                         (" 5 , 6 ", [5, 6])])
def test_seeds(text, seeds):
    assert sweep.parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a", "5-2", "1-", "-3", "1,,2", "1.5"])
def test_bad_seeds(text):
    with pytest.raises(UsageError, match="--seeds"):
        sweep.parse_seeds(text)


def test_set_values_are_yaml_and_brackets_keep_commas():
    assert sweep.parse_set("controller=bls,pid") == ("controller", ["bls", "pid"])
    assert sweep.parse_set("circle.speed=0.5,1") == ("circle.speed", [0.5, 1])
    assert sweep.parse_set("start=[0,0,0],[1,2,0]") == ("start", [[0, 0, 0], [1, 2, 0]])


@pytest.mark.parametrize("text", ["controller", "=bls", "controller=", "a..b=1", "x=1,,2", "1x=2"])
def test_bad_set(text):
    with pytest.raises(UsageError, match="--set"):
        sweep.parse_set(text)


def test_grid_is_the_product_and_jobs_number_in_order():
    params = sweep.grid([("controller", ["bls", "pid"]), ("localisation_noise", [0.0, 0.03, 0.1])])
    assert len(params) == 6 and {"controller": "pid", "localisation_noise": 0.1} in params
    jobs = sweep.make_jobs([P2P, CIRCLE], [1, 2], params)
    assert len(jobs) == 2 * 6 * 2
    assert [j["job"] for j in jobs] == list(range(24))
    assert jobs[0]["scenario"] == P2P and jobs[-1]["scenario"] == CIRCLE
    assert len({(j["scenario"], j["seed"], tuple(sorted(j["params"].items()))) for j in jobs}) == 24
    with pytest.raises(UsageError, match="twice"):
        sweep.grid([("seed", [1]), ("seed", [2])])


def test_dotted_key_reaches_the_scenario_and_bad_ones_are_refused():
    sc = sweep.job_scenario({"job": 0, "scenario": CIRCLE, "seed": 4, "params": {"circle.speed": 0.8}})
    assert sc["circle"]["speed"] == 0.8 and sc["seed"] == 4
    with pytest.raises(UsageError, match="circle.speed"):
        sweep.job_scenario({"job": 0, "scenario": CIRCLE, "seed": 1, "params": {"circle.speed": -1}})
    with pytest.raises(UsageError, match="not a block"):
        sweep.job_scenario({"job": 0, "scenario": CIRCLE, "seed": 1, "params": {"controller.x": 1}})
    with pytest.raises(UsageError, match="map"):
        sweep.job_scenario({"job": 0, "scenario": MAP, "seed": 1, "params": {}})


# ---- running -------------------------------------------------------------------------------

def test_local_rows_in_job_order_with_the_logs_rms(tmp_path):
    jobs = sweep.make_jobs([CIRCLE], [1, 2, 1], [{"controller": "bls"}, {"controller": "pid"}])
    # seed 1 twice: the third job of each controller repeats its first
    rows = sweep.run(jobs, workers=2, keep=str(tmp_path / "keep"), quiet=True)
    assert [r["job"] for r in rows] == list(range(len(jobs)))
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["rms_m"] == pytest.approx(rms_of_log(r["log"]), rel=1e-12)
        assert r["steps"] == len(read_states(r["log"])["t"])
    assert rows[0]["rms_m"] == rows[2]["rms_m"] and rows[0]["log"] != rows[2]["log"]  # same seed, same run
    by = {(r["controller"], r["seed"]): r["rms_m"] for r in rows}
    assert by[("bls", 1)] != by[("bls", 2)]          # the seed changes the noise
    assert by[("bls", 1)] != by[("pid", 1)]          # the parameter reaches the run


def test_a_failed_job_is_a_row_not_a_crash(tmp_path):
    jobs = sweep.make_jobs([P2P], [1], [{}])
    rows = sweep.run(jobs, workers=1, binary=str(tmp_path / "no-such-sil"), quiet=True)
    assert rows[0]["status"] == "error" and "no-such-sil" in rows[0]["error"]
    assert rows[0].get("rms_m") is None


def test_bad_job_is_refused_before_any_runs():
    jobs = sweep.make_jobs([P2P, CIRCLE], [1], [{"circle.radius": 0}])
    with pytest.raises(UsageError):
        sweep.run(jobs, workers=1, quiet=True)


def test_dask_local_cluster_gives_the_local_rows():
    distributed = pytest.importorskip("distributed")
    jobs = sweep.make_jobs([CIRCLE, P2P], [1, 3], [{"controller": "pid"}])
    local = sweep.run(jobs, workers=2, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        remote = sweep.run(jobs, scheduler=cluster.scheduler_address, quiet=True)
    assert [r["job"] for r in remote] == [r["job"] for r in local]
    for a, b in zip(local, remote):
        assert b["status"] == "ok"
        assert (a["rms_m"], a["max_m"], a["steps"]) == (b["rms_m"], b["max_m"], b["steps"])


def test_unreachable_scheduler_is_a_clear_error():
    jobs = sweep.make_jobs([P2P], [1], [{}])
    with pytest.raises(Exception, match="cannot reach the Dask scheduler|Timed out"):
        sweep.run(jobs, scheduler="tcp://127.0.0.1:9", quiet=True)


# ---- the command ---------------------------------------------------------------------------

def test_cli_writes_the_table(tmp_path):
    out = tmp_path / "t.csv"
    proc = owmr("sweep", P2P, CIRCLE, "--seeds", "1-2", "--set", "controller=bls,pid", "--workers", "2",
                "--out", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    assert "8 runs, 0 failed" in proc.stdout
    with open(out, newline="") as f:
        recs = list(csv.DictReader(f))
    assert len(recs) == 8
    assert list(recs[0])[:4] == ["job", "scenario", "seed", "controller"]
    p2p = [r for r in recs if r["scenario"] == P2P]
    assert all(r["settling_s"] != "" for r in p2p)            # a p2p run has a settling time
    assert all(r["settling_s"] == "" for r in recs if r["scenario"] == CIRCLE)
    rows = sweep.read_csv(str(out))
    assert rows[0]["rms_m"] == float(recs[0]["rms_m"]) and isinstance(rows[0]["seed"], int)


@pytest.mark.parametrize("args, message", [
    (["--seeds", "x"], "--seeds"),
    (["--set", "nope"], "--set"),
    (["--set", "controller=xyz"], "controller"),
    (["--workers", "0"], "--workers"),
    (["--out", "t.parquet"], ".csv"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], "--workers"),
])
def test_cli_bad_input(tmp_path, args, message):
    proc = owmr("sweep", P2P, "--out", str(tmp_path / "t.csv"), *args)
    if "--out" in args:
        proc = owmr("sweep", P2P, *args)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error:") and message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_missing_scenario_and_map_scenario(tmp_path):
    proc = owmr("sweep", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "t.csv"))
    assert proc.returncode == 2 and "no such scenario" in proc.stderr
    proc = owmr("sweep", MAP, "--out", str(tmp_path / "t.csv"))
    assert proc.returncode == 2 and "map" in proc.stderr
