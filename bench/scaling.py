"""Scaling benchmark: two families that grow one unit at a time (models/families.py).

- the benchmark bicycle towing N trailers (hitch, drawbar, wheel: three bodies, three joints and
  three contact rows a trailer; 3 degrees of freedom at every N), N = 1 ... 64;
- a wheeled snake of N modules on yaw joints, each on a pair of wheels (three bodies a module;
  2 degrees of freedom from N = 2), N = 2 ... 50.

Each member is generated from scratch in a process of its own (so that its peak memory is its
own), then compiled, integrated for 10 s (RK4 at 1 ms) and compared with the numeric reference at
random states. Reported: the generation time and its stages, the rhs and energy operations, the
marginal cost of one more unit between consecutive members (operations and seconds a unit, not a
log-log fit over all N, which would hide the growth behind the fixed part), the peak resident
memory, the energy drift and the constraint residuals. Writes bench/scaling.json.

    python bench/scaling.py            # both families
    python bench/scaling.py --one trailers 8   # one member, as JSON on stdout
"""
from __future__ import annotations

import importlib.util
import json
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402

_spec = importlib.util.spec_from_file_location("families", ROOT / "models" / "families.py")
families = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(families)

SIZES = {"trailers": (1, 2, 4, 8, 16, 32, 64), "snake": (2, 5, 10, 20, 30, 40, 50)}
NAMES = {"trailers": "bicycle_trailers_{}", "snake": "snake_{}"}
TEXT = {"trailers": families.trailers, "snake": families.snake}
# the angles that leave every wheel on the ground (a trailer's drawbar pitch is solved)
MOVED = re.compile(r"^(h\d+|w\d+|r2|r3|yaw\d+|w[LR]\d+)$").match


STARTS = {   # tried in turn: the first whose 10 s stay on the wheels is the one reported
    "trailers": [{"V0y": 9.0, "h1": 0.05}, {"V0y": 9.0, "Omega0y": 1e-3}, {"V0y": 5.0, "Omega0y": 1e-3}],
    "snake": [{}],
}


def start(family: str, cm, k: int):
    """A moving state: the bicycle forward, its first trailer's hitch bent (or a little roll rate):
    towing many trailers it is unstable at every speed, and the first start that stays on the
    wheels for 10 s is kept; the snake's independent wheels at 4 rad/s with its joints bent."""
    vals = dict(STARTS[family][k])
    if family == "snake":
        vals = {c: 0.3 * (-1) ** i for i, c in enumerate(c for c in cm.model.coordinates if c.startswith("yaw"))}
        vals.update({nm: 4.0 for nm in cm.meta["independent"]})
    return cm.initial_state(vals)


def ten_seconds(family: str, cm):
    """(start index, run) of the first start that integrates for 10 s (RK4 at 1 ms)."""
    for k in range(len(STARTS[family])):
        try:
            return k, cm.simulate(start(family, cm, k), 10.0, 1e-3, "rk4")
        except api.RunFailed as exc:
            last = exc
    raise last


def reference_error(cm, count=5) -> float:
    """The worst relative difference of the rhs from mmsgen.reference at random states."""
    from mmsgen.reference import Reference
    ref = Reference(cm.model, independent=cm.meta["independent"])
    p = cm.parameters()
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(count):
        vals = {c: rng.uniform(-0.4, 0.4) for c in cm.model.coordinates if MOVED(c)}
        vals.update({nm: rng.normal() * 2 for nm in cm.meta["independent"]})
        x, u = cm.initial_state(vals), rng.normal(size=cm.nin)
        a, b = cm.rhs(x, u, p), ref.rhs(x, u)
        worst = max(worst, float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))))
    return worst


def one(family: str, n: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{NAMES[family].format(n)}.yaml"
        path.write_text(TEXT[family](n))
        model = api.load(path)
        stages = {}
        t0 = time.perf_counter()
        gen = api.generate(model, use_cache=False, progress=lambda s, d: stages.__setitem__(s, d))
        total = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0      # MiB (Linux: KiB)
        t1 = time.perf_counter()
        cm = api.compile(gen, model)
        compile_s = time.perf_counter() - t1
        k, run = ten_seconds(family, cm)
        E = run["energy"]
        residual = max(float(np.max(np.abs(run[nm]))) for nm in cm.meta["holonomic"] + cm.meta["velocity_rows"])
        return {"N": n, "bodies": len(model.bodies), "velocities": model.n_velocities,
                "dof": len(cm.meta["independent"]), "rows_kept": len(cm.meta["dependent"]),
                "reduction": gen.meta["reduction"], "generation_s": total, "stages_s": stages,
                "rhs_ops": gen.meta["ops"]["rhs"], "energy_ops": gen.meta["ops"]["energy"],
                "peak_mib": peak, "compile_s": compile_s, "start": STARTS[family][k] or "joints bent, wheels at 4 rad/s",
                "energy_drift": float(np.max(np.abs(E - E[0])) / abs(E[0])), "max_residual": residual,
                "reference_error": reference_error(cm)}


def marginal(rows: list) -> list:
    """Per added unit between consecutive members: operations, generation seconds."""
    out = []
    for a, b in zip(rows, rows[1:]):
        dn = b["N"] - a["N"]
        out.append({"from": a["N"], "to": b["N"], "rhs_ops_per_unit": (b["rhs_ops"] - a["rhs_ops"]) / dn,
                    "energy_ops_per_unit": (b["energy_ops"] - a["energy_ops"]) / dn,
                    "generation_s_per_unit": (b["generation_s"] - a["generation_s"]) / dn})
    return out


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        print(json.dumps(one(sys.argv[2], int(sys.argv[3]))))
        return
    report = {}
    for family, sizes in SIZES.items():
        rows = []
        for n in sizes:
            res = subprocess.run([sys.executable, __file__, "--one", family, str(n)], capture_output=True, text=True,
                                 check=True)
            r = json.loads(res.stdout.strip().splitlines()[-1])
            rows.append(r)
            st = r["stages_s"]
            print(f"{family} N = {n:2d}: {r['bodies']:3d} bodies, {r['reduction']}, generation {r['generation_s']:6.1f} s "
                  f"(reduction {st.get('reduction', 0):.1f}, cse+printing {st.get('cse+printing', 0):.1f}), "
                  f"rhs {r['rhs_ops']} ops, peak {r['peak_mib']:.0f} MiB, drift {r['energy_drift']:.1e}, "
                  f"residual {r['max_residual']:.1e}, vs reference {r['reference_error']:.1e}", flush=True)
        m = marginal(rows)
        for d in m:
            print(f"  {family} {d['from']} -> {d['to']}: {d['rhs_ops_per_unit']:.0f} rhs ops and "
                  f"{d['generation_s_per_unit']:.2f} s a unit", flush=True)
        report[family] = {"rows": rows, "marginal": m}
    out = ROOT / "bench" / "scaling.json"
    out.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
