"""`mmsgen sweep`: the same table serial or on a 2-worker LocalCluster, also when a worker is killed
mid-sweep; the benchmark's point of the grid against Meijaard's published stability boundaries;
the batch entry points against the single calls; one-line errors for bad specs."""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from mmsgen.model import specs
from mmsgen.analysis import sweep as sw
from mmsgen.api import UsageError

from .conftest import MODELS, ROOT

BIKE = MODELS / "bicycle_benchmark.yaml"
SPEEDS = "0:9.8:0.2"                                   # 50 speeds
TIMEOUT = 240.0          # s: a distributed run that hangs fails its test instead of the suite


def study_6x6():
    # c = 0.04 + 2 * 0.02 and lambda = pi/10 are the benchmark's own values, exactly
    return sw.Study(grid=[specs.grid_axis("c=0.04:0.14:0.02"), specs.grid_axis("lambda=pi/10-0.1:pi/10+0.15:0.05")],
                    speeds=specs.value_range(SPEEDS, "--speed"))


@pytest.fixture(scope="module")
def spec(bike):
    return sw.ModelSpec.of(bike)


@pytest.fixture(scope="module")
def serial(spec):
    study = study_6x6()
    return study, sw.run_serial(spec, study)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                                       silence_logs=50)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_the_local_cluster_takes_no_stranger_and_serves_no_dashboard(spec):
    """Issue 33, item 11: Dask's default LocalCluster took connections from any local user without
    authentication and served a dashboard on 127.0.0.1:8787. The scheduler speaks TLS on the
    loopback with a key pair of its own: a plain client and a TLS client without that certificate
    are both refused; its HTTP listener (Dask always opens one) is on no fixed port and has no route."""
    import urllib.error
    import urllib.request
    from distributed import Client
    client = sw.connect(workers=1)          # the cluster `mmsgen sweep` makes, of its own here
    try:
        study = sw.Study(grid=[specs.grid_axis("c=0.06:0.08:0.02")], speeds=[5.0])
        out = sw.run_dask(spec, study, client, timeout=TIMEOUT)       # it works for its owner
        assert [r["index"] for r in out.results] == [0, 1] and not any(r["error"] for r in out.results)
        _refuses_strangers(client, Client, urllib)
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


def _refuses_strangers(client, Client, urllib):
    address = client.scheduler.address
    assert address.startswith("tls://127.0.0.1:"), address
    for stranger in (address.replace("tls://", "tcp://"), address):
        with pytest.raises(Exception):
            Client(stranger, timeout="3s", set_as_default=False)
    port = client.scheduler_info()["services"].get("dashboard")
    assert port != 8787
    if port:
        for route in ("/status", "/metrics", "/info/main/workers.html", "/json/identity.json"):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(f"http://127.0.0.1:{port}{route}", timeout=5)
            assert err.value.code == 404, route


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_the_streamed_table_is_the_table(serial, spec, bike, tmp_path, fmt):
    """mmsgen sweep writes the results batch by batch as they come (TableStream: bounded memory); the
    file holds exactly the table built in memory from the same results, and the run holds none."""
    study, ref = serial
    meta = sw.metadata(bike, study)
    stream = sw.TableStream(study, tmp_path / f"s.{fmt}", meta)
    out = sw.run_serial(spec, study, batch_size=5, sink=stream.add)
    assert out.results == []
    path, rows, value = stream.finish()
    back, m = sw.read_table(path)
    cols = sw.table(study, ref)
    assert rows == len(cols["point"]) and list(back) == list(cols) and m["model_sha256"] == meta["model_sha256"]
    for k in cols:
        assert all(a == b or (a is None and b is None) or (a != a and b != b) or (a == "" and b is None)
                   or (a is None and b == "") for a, b in zip(cols[k], back[k])), k
    points, widths = sw.per_point(cols, study)
    assert [value[pt] for pt in points] == [widths[pt] for pt in points]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([f"s.{fmt}"] + (["s.json"] if fmt == "csv" else []))


def test_a_study_is_made_point_by_point_as_the_grid_says():
    study = sw.Study(grid=[("a", [1.0, 2.0, 3.0]), ("b", [10.0, 20.0])], params={"c": 5.0},
                     init=[specs.distribution("roll=normal(0,1)")], samples=2)
    import itertools                    # the grid's order written out independently: the last axis fastest
    expected = [(i, {"c": 5.0, "a": a, "b": b}, k)
                for i, (a, b) in enumerate(itertools.product([1.0, 2.0, 3.0], [10.0, 20.0])) for k in range(2)]
    assert study.n_tasks() == 12 and [study.task(j) for j in range(12)] == expected
    assert study.points() == [(i, pars) for i, pars, k in expected if k == 0]


def same_table(a: dict, b: dict):
    assert list(a) == list(b)
    for k in a:
        assert a[k] == b[k] or all((x == y) or (x != x and y != y) for x, y in zip(a[k], b[k])), k


def test_grid_has_36_points_and_50_speeds(serial):
    study, out = serial
    cols = sw.table(study, out)
    assert len(study.points()) == 36 and len(study.speeds) == 50
    assert len(cols["point"]) == 36 * 50 and set(cols["point"]) == set(range(36))
    assert not any(cols["error"])


def test_benchmark_point_has_meijaards_stability_boundaries(serial, meijaard):
    """The grid point at the benchmark's own trail and tilt: weave and capsize speeds as published."""
    study, out = serial
    weave = meijaard["speeds_published"]["weave_speed_vw"]["value"]
    capsize = meijaard["speeds_published"]["capsize_speed_vc"]["value"]
    idx = next(i for i, pars in study.points() if pars["c"] == 0.08 and pars["lambda"] == np.pi / 10)
    r = next(r for r in out.results if r["index"] == idx)
    assert r["ranges"] and abs(r["ranges"][0][0] - weave) < 1e-9 and abs(r["ranges"][0][1] - capsize) < 1e-9


def test_distributed_equals_serial(serial, spec, client):
    study, ref = serial
    out = sw.run_dask(spec, study, client, timeout=TIMEOUT)
    assert out.workers == 2
    same_table(sw.table(study, out), sw.table(study, ref))
    # one module per worker process, however many tasks it ran
    builds = client.run(lambda: __import__("mmsgen.analysis.sweep", fromlist=["BUILDS"]).BUILDS["count"])
    assert len(builds) == 2 and all(n == 1 for n in builds.values()), builds


def test_killed_worker_loses_nothing(serial, spec, client):
    """Kill one worker after the first task finishes: Dask reruns what it held; the table is
    still complete, without duplicates, and identical."""
    study, ref = serial
    pids = client.run(os.getpid)
    victim = sorted(pids.items())[0][1]
    killed = []

    def progress(done, total):
        if not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(done)
    out = sw.run_dask(spec, study, client, batch_size=1, progress=progress, timeout=TIMEOUT)
    assert killed and killed[0] < 36
    assert victim not in client.run(os.getpid).values()        # the nanny started a new process
    assert [r["index"] for r in out.results] == list(range(36))
    same_table(sw.table(study, out), sw.table(study, ref))


def test_samples_same_serial_and_distributed(spec, client):
    study = sw.Study(grid=[specs.grid_axis("c=0.04:0.08:0.04")], init=[specs.distribution("roll=normal(0,0.05)"),
                     specs.distribution("r1dot=uniform(-0.5,0.5)")], fixed={"V0y": 4.8}, samples=4, seed=7,
                     duration=1.0, step=0.01)
    a = sw.table(study, sw.run_serial(spec, study))
    b = sw.table(study, sw.run_dask(spec, study, client, batch_size=3, timeout=TIMEOUT))
    same_table(a, b)
    assert a["sample"] == [0, 1, 2, 3] * 2 and len(set(a["roll"])) == 8
    # the draws depend on (seed, point, sample) only
    assert a["roll"][0] == sw.draw(study, 0, 0)["roll"]


def test_sample_mode_detects_falls(spec):
    """At 1 m/s the benchmark bicycle is unstable (Meijaard: stable only for 4.29 < v < 6.02) and a
    0.05 rad lean grows past 0.5 rad within 4 s; at 5 m/s it stays below twice its start."""
    study = sw.Study(grid=[specs.grid_axis("c=0.08:0.08:1")], init=[specs.distribution("roll=uniform(0.04,0.05)")],
                     fixed={"V0y": 1.0}, samples=2, duration=4.0, step=0.005, bound=0.5)
    cols = sw.table(study, sw.run_serial(spec, study))
    assert cols["stayed_up"] == [False, False] and all(0 < t < 4 for t in cols["fall_time"])
    study.fixed, study.bound = {"V0y": 5.0}, 0.1
    cols = sw.table(study, sw.run_serial(spec, study))
    assert cols["stayed_up"] == [True, True] and all(m < 0.1 for m in cols["max_abs_roll"])


def test_rhs_batch_matches_single_calls(bike):
    p = bike.parameters()
    rng = np.random.default_rng(3)
    X = np.array([bike.initial_state({"V0y": 3 + rng.normal(), "roll": 0.1 * rng.normal(), "r1": 0.2 * rng.normal(),
                                      "r1dot": rng.normal()}, p) for _ in range(20)])
    U = rng.normal(size=(20, bike.nin))
    (xd,), st = bike.batch("rhs", [X, U], bike.workspace(p))
    assert not st.any()
    for k in range(20):
        assert np.array_equal(xd[k], bike.rhs(X[k], U[k], p))
    # a row with a NaN is reported in its own status; the other rows are untouched by it
    X[5, 0] = np.nan
    (xd2,), st = bike.batch("rhs", [X, U], bike.workspace(p))
    assert st[5] != 0 and np.count_nonzero(st) == 1
    assert np.array_equal(np.delete(xd2, 5, 0), np.delete(xd, 5, 0))
    # per-row parameter workspaces
    p2 = bike.parameters({"c": 0.1})
    PW = np.array([bike.workspace(p if k % 2 else p2) for k in range(20)])
    X[5, 0] = X[4, 0]
    (xd3,), st = bike.batch("rhs", [X, U], PW)
    assert not st.any() and np.array_equal(xd3[1], xd[1]) and np.array_equal(xd3[0], bike.rhs(X[0], U[0], p2))


def test_table_round_trip_with_metadata(serial, bike, tmp_path):
    study, out = serial
    cols = sw.table(study, out)
    meta = sw.metadata(bike, study)
    for name in ("t.parquet", "t.csv"):
        path = sw.write_table(cols, meta, tmp_path / name)
        back, m = sw.read_table(path)
        assert m["model_sha256"] == bike.meta["source_hash"] and m["mmsgen_version"] and m["generator"]
        assert back["point"] == cols["point"] and np.allclose(back["ev0_re"], cols["ev0_re"], rtol=1e-15)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", "sweep", str(BIKE), *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_cli_serial_sweep_writes_table_and_heatmap(tmp_path):
    res = run_cli("--grid", "c=0.06:0.1:0.02", "--grid", "lambda=0.3:0.34:0.02", "--speed", "3:7:0.5", "--serial",
                  "-o", tmp_path / "s.parquet", "--plot", tmp_path / "s.png")
    assert res.returncode == 0, res.stderr
    assert "9 points" in res.stderr and (tmp_path / "s.png").stat().st_size > 10000
    cols, meta = sw.read_table(tmp_path / "s.parquet")
    assert len(cols["point"]) == 9 * 9 and meta["model"] == "bicycle_benchmark"


@pytest.mark.parametrize("args, message", [
    (["--grid", "c=0.1:0.0:0.01", "--speed", "0:1:0.5"], "--grid c '0.1:0.0:0.01': need STEP > 0"),
    (["--grid", "c0.1:0.2:0.1", "--speed", "0:1:0.5"], "--grid 'c0.1:0.2:0.1' must be NAME=VALUE"),
    (["--grid", "nope=0:1:0.5", "--speed", "0:1:0.5"], "--grid: unknown parameter 'nope'"),
    (["--grid", "c=0:1:0.5", "--speed", "0:1"], "--speed '0:1' must be START:STOP:STEP"),
    (["--initial-dist", "roll=gauss(0,1)", "--samples", "3"], "must be normal(mu,sigma) or uniform(a,b)"),
    (["--initial-dist", "roll=normal(0,-1)", "--samples", "3"], "needs sigma > 0"),
    (["--initial-dist", "roll=uniform(1,0)", "--samples", "3"], "needs b > a"),
    (["--initial-dist", "lean=normal(0,1)", "--samples", "3"], "unknown initial value 'lean'"),
    (["--initial-dist", "roll=normal(0,1)"], "--samples must be at least 1"),
    (["--grid", "c=0:0.1:0.05"], "--speed is needed without --initial-dist"),
    (["--speed", "0:1:0.5", "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"],
     "--scheduler: cannot reach 'tcp://127.0.0.1:1'"),
    (["--speed", "0:1:0.5", "--scheduler", "nonsense"], "--scheduler: cannot reach 'nonsense'"),
])
def test_cli_bad_specs_one_line_exit_2(tmp_path, args, message):
    res = run_cli(*args, "-o", tmp_path / "x.parquet", "-q")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "x.parquet").exists()


def test_spec_parsers():
    assert specs.value_range("0:1:0.25", "x") == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert specs.grid_axis("lambda=pi/10:pi/10:1") == ("lambda", [np.pi / 10])
    name, d = specs.distribution("roll = normal(0, 2*0.01)")
    assert name == "roll" and d == specs.Distribution("normal", 0.0, 0.02)
    with pytest.raises(UsageError):
        specs.number("__import__('os')", "x")
    with pytest.raises(UsageError):
        specs.assignments(["a=1", "a=2"], "-p")
