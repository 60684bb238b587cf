"""Scaling benchmark: three families that grow one unit at a time (models/families.py).

- the benchmark bicycle towing N trailers (a ball hitch as three revolute joints, a drawbar on a
  wheel and a frictionless skid: four bodies, four joints and four contact rows a trailer, which
  stands on its own; 3 degrees of freedom at every N), N = 1 ... 64;
- a wheeled snake of N modules on yaw joints, each on a pair of wheels (three bodies a module;
  2 degrees of freedom from N = 2), N = 2 ... 50;
- a mobile manipulator, the two-wheeled robot carrying an arm of N free links (a body and a
  degree of freedom a link: k = N + 3), N = 4 ... 24, by the tree reduction at every N (REDUCTION):
  the cost in the degrees of freedom, where H^T M H goes from the sums over the bodies, O(n k^2),
  to passes over the tree, O(n k), at PASSES_FROM (mmsgen.derivation.tree_reduction). Its largest member is not sought: the loader's body limit
  is set by the families of few degrees of freedom, and an arm of 400 free links has 403.

Each member is generated from scratch in a process of its own (so that its peak memory is its
own), then compiled, integrated for 10 s (RK4 at 1 ms; the manipulator 1 s at 0.1 ms, RUN) and
compared with the numeric reference at random states; then the largest member of the first two
families that the loader accepts (MAX_BODIES) is generated alone, for its time and memory.
Reported: the generation time and its stages, the rhs and energy operations, the marginal cost
of one more unit between consecutive members (operations and seconds a unit, not a log-log fit
over all N, which would hide the growth behind the fixed part), the peak resident memory, the
energy drift and the constraint residuals. Writes bench/scaling.json.

    python bench/scaling.py            # every family
    python bench/scaling.py --family snake     # one family, the other's results kept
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

SIZES = {"trailers": (1, 2, 4, 8, 16, 32, 64), "snake": (2, 5, 10, 20, 30, 40, 50), "manipulator": (4, 8, 12, 16, 20, 24)}
NAMES = {"trailers": "bicycle_trailers_{}", "snake": "snake_{}", "manipulator": "manipulator_{}"}
TEXT = {"trailers": families.trailers, "snake": families.snake, "manipulator": families.manipulator}
LARGEST = ("trailers", "snake")      # the families whose largest accepted member is generated
# duration and step of the run (RK4): 10 s at 1 ms, but the manipulator falls and its light links
# whip round, where RK4's own error at 1 ms is 1e-4 of the energy: 1 s at 0.1 ms, the same steps
RUN = {"manipulator": (1.0, 1e-4)}
# the manipulator by the tree reduction at every N, for its cost in the degrees of freedom (auto
# would take the dense one below 16 velocities and derive both up to 31)
REDUCTION = {"manipulator": "tree"}
# the angles that leave every wheel on the ground (a trailer's drawbar pitch and roll are solved)
MOVED = re.compile(r"^(h\d+|w\d+|r2|r3|yaw\d+|w[LR]\d+|a\d+)$").match


STARTS = {   # tried in turn: the first whose 10 s stay on the wheels is the one reported
    # inside the self-stable speeds (mmsgen eig: 4.5-5.8 m/s with 1 to 4 trailers, stable at 4.8-5.4 with 16)
    "trailers": [{"V0y": 5.0, "Omega0y": 0.2, "h1": 0.05}],
    "snake": [{}],
    "manipulator": [{}],
}


START_TEXT = {"snake": "joints bent, wheels at 4 rad/s", "manipulator": "arm bent, every velocity 0.2"}


def start(family: str, cm, k: int):
    """A moving state: the bicycle forward, its first trailer's hitch bent (or a little roll rate):
    towing many trailers it is unstable at every speed, and the first start that stays on the
    wheels for 10 s is kept; the snake's independent wheels (its tail's, as the partition chooses
    them) at -4 rad/s, so that the tail leads, with its joints bent."""
    vals = dict(STARTS[family][k])
    if family == "snake":      # the driven tail module leads: pushed from behind, the chain buckles
        vals = {c: 0.3 * (-1) ** i for i, c in enumerate(c for c in cm.model.coordinates if c.startswith("yaw"))}
        vals.update({nm: -4.0 for nm in cm.meta["independent"]})
    if family == "manipulator":     # the arm bent to and fro, every joint and wheel turning
        vals = {c: 0.3 * (-1) ** i for i, c in enumerate(c for c in cm.model.coordinates if c.startswith("a"))}
        vals.update({nm: 0.2 for nm in cm.meta["independent"]})
    return cm.initial_state(vals)


def ten_seconds(family: str, cm):
    """(start index, energies, residual, the time it fell or None): the first start that integrates
    for 10 s (RK4 at 1 ms; RUN for a family that differs), else the one that stood longest, up to
    the step the C refused (towing many trailers the bicycle falls at every speed tried; the
    balance is reported while it stands)."""
    best = None
    for k in range(len(STARTS[family])):
        try:
            run = cm.simulate(start(family, cm, k), *RUN.get(family, (10.0, 1e-3)), "rk4")
        except api.RunFailed as exc:
            if best is None or len(exc.xs) > len(best[1]):
                best = (k, exc.xs, float(exc.t[-1]))
            continue
        residual = max(float(np.max(np.abs(run[nm]))) for nm in cm.meta["holonomic"] + cm.meta["velocity_rows"])
        return k, run["energy"], residual, None
    k, xs, fell = best
    p = cm.parameters()
    E = np.array([cm.energy(x, p)[2] for x in xs])
    hol, vel = zip(*(cm.residuals(x, p) for x in xs))
    return k, E, float(max(np.max(np.abs(hol)), np.max(np.abs(vel)))), fell


def reference_error(cm, count=5) -> float:
    """The worst relative difference of the rhs from mmsgen.analysis.reference at random states."""
    from mmsgen.analysis.reference import Reference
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


def generated(family: str, n: int, tmp: str):
    """Member n of a family generated from scratch in ``tmp``: (model, generation, seconds, stages,
    peak resident memory in MiB so far, Linux's ru_maxrss being in KiB)."""
    path = Path(tmp) / f"{NAMES[family].format(n)}.yaml"
    path.write_text(TEXT[family](n))
    model = api.load(path)
    stages = {}
    t0 = time.perf_counter()
    gen = api.generate(model, use_cache=False, progress=lambda s, d: stages.__setitem__(s, d),
                       reduction=REDUCTION.get(family, "auto"))
    total = time.perf_counter() - t0
    return model, gen, total, stages, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def largest(family: str) -> dict:
    """The largest member the loader accepts (at most MAX_BODIES bodies), generated from scratch:
    its time, stages and peak memory (not compiled: gcc takes minutes on it)."""
    import yaml
    from mmsgen.model.schemas import MAX_BODIES
    n = 1
    while len(yaml.safe_load(TEXT[family](n + 1))["bodies"]) <= MAX_BODIES:
        n += 1
    with tempfile.TemporaryDirectory() as tmp:
        model, gen, total, stages, peak = generated(family, n, tmp)
        return {"N": n, "bodies": len(model.bodies), "max_bodies": MAX_BODIES, "velocities": model.n_velocities,
                "generation_s": total, "stages_s": stages, "rhs_ops": gen.meta["ops"]["rhs"], "peak_mib": peak}


def one(family: str, n: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        model, gen, total, stages, peak = generated(family, n, tmp)
        t1 = time.perf_counter()
        cm = api.compile(gen, model)
        compile_s = time.perf_counter() - t1
        k, E, residual, fell = ten_seconds(family, cm)
        return {"N": n, "bodies": len(model.bodies), "velocities": model.n_velocities,
                "dof": len(cm.meta["independent"]), "rows_kept": len(cm.meta["dependent"]),
                "reduction": gen.meta["reduction"], "generation_s": total, "stages_s": stages,
                "rhs_ops": gen.meta["ops"]["rhs"], "energy_ops": gen.meta["ops"]["energy"],
                "rhs_ops_per_body_dof": gen.meta["ops"]["rhs"] / (len(model.bodies) * len(cm.meta["independent"])),
                "peak_mib": peak, "compile_s": compile_s, "start": STARTS[family][k] or START_TEXT[family],
                "energy_drift": float(np.max(np.abs(E - E[0])) / abs(E[0])), "max_residual": residual,
                "fell_at_s": fell,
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
    if len(sys.argv) == 3 and sys.argv[1] == "--largest":
        print(json.dumps(largest(sys.argv[2])))
        return
    out = ROOT / "bench" / "scaling.json"
    chosen = sys.argv[2:] if len(sys.argv) > 2 and sys.argv[1] == "--family" else list(SIZES)
    report = json.loads(out.read_text()) if chosen != list(SIZES) and out.exists() else {}
    for family in chosen:
        sizes = SIZES[family]
        rows = []
        for n in sizes:
            res = subprocess.run([sys.executable, __file__, "--one", family, str(n)], capture_output=True, text=True)
            if res.returncode != 0:
                last = (res.stderr.strip().splitlines() or ["no message"])[-1]
                print(f"{family} N = {n:2d}: failed: {last}", flush=True)
                rows.append({"N": n, "failed": last})
                continue
            r = json.loads(res.stdout.strip().splitlines()[-1])
            rows.append(r)
            st = r["stages_s"]
            print(f"{family} N = {n:2d}: {r['bodies']:3d} bodies, {r['reduction']}, generation {r['generation_s']:6.1f} s "
                  f"(reduction {st.get('reduction', 0):.1f}, cse+printing {st.get('cse+printing', 0):.1f}), "
                  f"rhs {r['rhs_ops']} ops ({r['rhs_ops_per_body_dof']:.0f} a body and freedom), peak {r['peak_mib']:.0f} MiB, drift {r['energy_drift']:.1e}, "
                  f"residual {r['max_residual']:.1e}, vs reference {r['reference_error']:.1e}"
                  + (f", fell at {r['fell_at_s']:.2f} s" if r["fell_at_s"] is not None
                     else f", {RUN.get(family, (10.0,))[0]:g} s"), flush=True)
        m = marginal([r for r in rows if "failed" not in r])
        for d in m:
            print(f"  {family} {d['from']} -> {d['to']}: {d['rhs_ops_per_unit']:.0f} rhs ops and "
                  f"{d['generation_s_per_unit']:.2f} s a unit", flush=True)
        if family not in LARGEST:
            report[family] = {"rows": rows, "marginal": m}
            continue
        res = subprocess.run([sys.executable, __file__, "--largest", family], capture_output=True, text=True)
        if res.returncode == 0:
            big = json.loads(res.stdout.strip().splitlines()[-1])
            print(f"  {family} largest accepted, N = {big['N']} ({big['bodies']} bodies): generation "
                  f"{big['generation_s']:.1f} s, rhs {big['rhs_ops']} ops, peak {big['peak_mib']:.0f} MiB", flush=True)
        else:
            big = {"failed": (res.stderr.strip().splitlines() or ["no message"])[-1]}
            print(f"  {family} largest accepted: failed: {big['failed']}", flush=True)
        report[family] = {"rows": rows, "marginal": m, "largest": big}
    out.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
