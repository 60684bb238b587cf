"""`make bench`: generation time by stage, operation counts, and C timings of every shipped model.

Timings are medians over repeated runs with [min, median, max] kept in bench/results.json; they
are measured, never asserted in tests (machines here are shared and noisy).
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402
from mmsgen.codegen.emit import c_identifier_upper  # noqa: E402

CC = os.environ.get("CC", "gcc")


def machine():
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = subprocess.run([CC, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "cc": cc}


def time_c(gen, x0):
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "harness"
        cmd = [CC, "-O2", "-std=c99", f"-DMODEL={gen.prefix}", f"-DPFX={c_identifier_upper(gen.prefix)}",
               f"-I{gen.directory}", str(ROOT / "bench" / "harness.c"), str(gen.source), "-lm", "-o", str(exe)]
        subprocess.run(cmd, check=True)
        out = subprocess.run([str(exe), *[repr(float(v)) for v in x0]], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)


def bench_model(path):
    t0 = time.perf_counter()
    model = api.load(path)
    stages = {"yaml": time.perf_counter() - t0}
    gen = api.generate(model, use_cache=False, progress=lambda s, d: stages.__setitem__(s, d))
    t_gen = time.perf_counter() - t0
    t1 = time.perf_counter()
    saved = os.environ.get("MMSGEN_CACHE")
    with tempfile.TemporaryDirectory() as tmp:   # force a real compile
        os.environ["MMSGEN_CACHE"] = tmp
        try:
            cm = api.compile(gen, model)
        finally:
            if saved is None:
                os.environ.pop("MMSGEN_CACHE")
            else:
                os.environ["MMSGEN_CACHE"] = saved
    t_cc = time.perf_counter() - t1
    stages["compile (cffi, -O2)"] = t_cc
    speed = model.speed
    x0 = cm.initial_state({speed: 4.6} if speed else {})
    timing = time_c(gen, x0)
    return {"model": model.name, "generation_s": t_gen, "generation_and_compile_s": t_gen + t_cc,
            "stages_s": stages, "ops_after_cse": gen.meta["ops"], "ops_before_cse": gen.meta["ops_before_cse"],
            "c": timing}


def main():
    models = sorted((ROOT / "models").glob("*.yaml"))
    results = {"machine": machine(), "models": [bench_model(m) for m in models]}
    print(f"machine: {results['machine']['cpu']} ({results['machine']['cores']} cores), {results['machine']['cc']}")
    print(f"{'model':22s} {'gen+cc s':>9s} {'rhs ops':>8s} {'rhs ns':>8s} {'rk4 ns':>8s} {'5 s abm ms':>11s} {'5 s rk4 ms':>11s}")
    for r in results["models"]:
        c = r["c"]
        print(f"{r['model']:22s} {r['generation_and_compile_s']:9.2f} {r['ops_after_cse']['rhs']:8d} "
              f"{c['rhs_ns'][1]:8.1f} {c['rk4_step_ns'][1]:8.1f} {c['sim5s_abm_ms'][1]:11.3f} {c['sim5s_rk4_ms'][1]:11.3f}")
        print("    stages: " + ", ".join(f"{k} {v:.2f} s" for k, v in r["stages_s"].items()))
        print("    ops after CSE: " + ", ".join(f"{k} {v}" for k, v in r["ops_after_cse"].items()))
    out = ROOT / "bench" / "results.json"
    out.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
