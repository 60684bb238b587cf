"""Sweep throughput: the same eigenvalue study of the benchmark bicycle in this process (no Dask),
then on LocalClusters of 1 and 2 worker processes, each measured REPEATS times (median and spread);
then the trail x steer-axis-tilt sweep of the README, with its heat-map, by the command line.

Throughput is rhs evaluations per second (the rows of the linearisation stencils, see
mmsgen/analysis/linear.py); the scaling efficiency is rate(2 workers) / (2 rate(1 worker)).
Workers build their module in a warm-up study first, so the timed runs measure steady work.
Writes bench/sweep.json and docs/figures/sweep_trail_tilt.png.
"""
from __future__ import annotations

import json
import logging
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402
from mmsgen.model import specs  # noqa: E402
from mmsgen.analysis import sweep as sw  # noqa: E402

REPEATS = 3
GRID = ["c=0.04:0.11:0.01", "lambda=0.2:0.41:0.03"]                  # 8 x 8 points
SPEEDS = "0:9.8:0.2"                                                  # 50 speeds
FIGURE = ["--grid", "c=0:0.2:0.01", "--grid", "lambda=0:0.6:0.03", "--speed", "0:10:0.2"]


def study(grid=GRID):
    return sw.Study(grid=[specs.grid_axis(g) for g in grid], speeds=specs.value_range(SPEEDS, "--speed"))


def measure(run) -> dict:
    rates, secs = [], []
    for _ in range(REPEATS):
        out = run()
        rates.append(out.evaluations / out.seconds)
        secs.append(out.seconds)
    return {"rhs_evals_per_s": sorted(rates), "seconds": sorted(secs), "median_rate": statistics.median(rates),
            "points": len(out.results), "evaluations": out.evaluations}


def batch_rates(cm, rows=100000) -> dict:
    """<prefix>_rhs_batch over many rows in one call, against one Python call per row (medians)."""
    import numpy as np
    p = cm.parameters()
    pw = cm.workspace(p)
    x0 = cm.initial_state({"V0y": 4.0, "roll": 0.05}, p)
    X = np.tile(x0, (rows, 1))
    X[:, cm.states.index("V0y")] += np.linspace(0, 1, rows)
    u = np.zeros(cm.nin)
    batch, single = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        cm.batch("rhs", [X, u], pw)
        batch.append(rows / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        for x in X[:5000]:
            cm.rhs(x, u, p)
        single.append(5000 / (time.perf_counter() - t0))
    return {"rows": rows, "batch_rows_per_s": statistics.median(batch), "single_calls_per_s": statistics.median(single)}


def main():
    from distributed import Client, LocalCluster
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    cm = api.compile(api.generate(model), model)
    spec = sw.ModelSpec.of(cm)
    st = study()
    results = {"machine": {"cores": os.cpu_count(), "cpu": platform.processor() or platform.machine(),
                           "python": platform.python_version()},
               "study": {"grid": GRID, "speeds": SPEEDS, "points": len(st.points())}}
    results["rhs_batch"] = batch_rates(cm)
    print(f"rhs_batch: {results['rhs_batch']['batch_rows_per_s']:,.0f} rows/s in one C call of "
          f"{results['rhs_batch']['rows']:,} rows; {results['rhs_batch']['single_calls_per_s']:,.0f}/s by single calls "
          "from Python")
    print(f"sweep of {len(st.points())} grid points x {len(st.speeds)} speeds, {REPEATS} runs each")
    results["in_process"] = measure(lambda: sw.run_serial(spec, st))
    print(f"  in process        {results['in_process']['median_rate']:10,.0f} rhs evaluations/s")
    for n in (1, 2):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        try:
            sw.run_dask(spec, study(["c=0.08:0.08:1", "lambda=0.3:0.33:0.01"]), client, batch_size=1)  # warm-up
            results[f"workers_{n}"] = measure(lambda: sw.run_dask(spec, st, client))
        finally:
            client.close()
            cluster.close()
        print(f"  {n} worker(s)       {results[f'workers_{n}']['median_rate']:10,.0f} rhs evaluations/s")
    eff = results["workers_2"]["median_rate"] / (2 * results["workers_1"]["median_rate"])
    results["scaling_efficiency_2_workers"] = eff
    print(f"  scaling efficiency with 2 workers: {eff:.2f}")

    (ROOT / "out" / "sweep").mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "mmsgen.cli", "sweep", "models/bicycle_benchmark.yaml", *FIGURE,
           "--workers", "2", "-o", "out/sweep/trail_tilt.parquet", "--plot", "docs/figures/sweep_trail_tilt.png", "-q"]
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True)
    results["figure"] = {"command": "mmsgen sweep models/bicycle_benchmark.yaml " + " ".join(FIGURE)
                         + " --workers 2 -o out/sweep/trail_tilt.parquet --plot docs/figures/sweep_trail_tilt.png",
                         "seconds": time.perf_counter() - t0}
    cols, _ = sw.read_table(ROOT / "out" / "sweep" / "trail_tilt.parquet")
    results["figure"]["points"] = len(set(cols["point"]))
    results["figure"]["rows"] = len(cols["point"])
    print(f"  README sweep: {results['figure']['points']} points in {results['figure']['seconds']:.1f} s "
          "(docs/figures/sweep_trail_tilt.png)")
    (ROOT / "bench" / "sweep.json").write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
