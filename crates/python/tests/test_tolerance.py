"""Tolerance studies from Python: sharded runs merge to the unsharded summary, which is the
CLI's byte for byte, and a Dask local cluster of two worker processes gives it too."""

import json
import os
import pathlib
import subprocess

import pytest

import wheelspeed as ws
from wheelspeed import tolerance

ROOT = pathlib.Path(__file__).resolve().parents[3]
SPEC = ROOT / "data" / "tolerances" / "a4-tdi-quattro-10pct.ron"
SAMPLES, SEED = 12, 7
GEARS = [3, 4]
RPMS = [1200.0, 1600.0, 2000.0, 2400.0, 2800.0]


@pytest.fixture(scope="module")
def car():
    return ws.Car.preset("a4-tdi-quattro")


@pytest.fixture(scope="module")
def whole(car):
    return tolerance.run(car, SPEC, SAMPLES, seed=SEED, gears=GEARS, rpms=RPMS)


def test_shards_merge_to_the_whole_run(car, whole):
    parts = [tolerance.run_shard(car, SPEC, SAMPLES, SEED, (i, 3), gears=GEARS, rpms=RPMS) for i in (3, 1, 2)]
    assert tolerance.merge(parts) == whole
    assert tolerance.run(car, SPEC, SAMPLES, seed=SEED, gears=GEARS, rpms=RPMS, shards=5) == whole
    with pytest.raises(ws.WheelspeedError, match="missing"):
        tolerance.merge(parts[:2])


def test_equals_the_cli_whole_and_sharded(cli, whole, tmp_path):
    binary = os.environ.get("WHEELSPEED_BIN")
    common = ["tolerance", "a4-tdi-quattro", "--spec", str(SPEC), "--samples", str(SAMPLES), "--seed", str(SEED),
              "--gears", "3-4", "--rpm", "1200:2800:400"]
    out = subprocess.run([binary, *common, "--json"], check=True, capture_output=True, text=True).stdout
    assert out == whole.json
    for i in (1, 2, 3):
        subprocess.run([binary, *common, "--shard", f"{i}/3", "--out", str(tmp_path)], check=True, capture_output=True)
    merged = subprocess.run([binary, "tolerance-merge", str(tmp_path), "--json"], check=True, capture_output=True,
                            text=True).stdout
    assert merged == whole.json


def test_summary_content(whole):
    d = whole.to_dict()
    assert d["samples"] == SAMPLES and d["quantiles"] == [0.05, 0.5, 0.95]
    mode = whole.mode_near(4, 46.0)
    lo, mid, hi = mode["percentiles_hz"]
    assert lo <= mid <= hi and abs(mode["nominal_hz"] - 45.894) < 1e-3
    assert len(whole.free_probability(3)) == len(RPMS)
    assert all(0.0 <= p <= 1.0 for p in whole.free_probability(4))


def test_dask_local_cluster_equals_the_single_process_run(car, whole):
    import distributed  # installed by `cargo xtask python-test` (xtask/src/python.rs)

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            on_cluster = tolerance.run(car, SPEC, SAMPLES, seed=SEED, gears=GEARS, rpms=RPMS, shards=4, client=client)
    assert on_cluster == whole
    assert json.loads(on_cluster.json) == whole.to_dict()
