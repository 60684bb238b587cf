"""`make demo`: the benchmark bicycle from YAML to plots.

Generates the C of models/bicycle_benchmark.yaml, compiles it, finds the self-stable speed range,
simulates the free bicycle of the paper's §7.3 (V0y = 4.6 m/s, Omega0y = 0.5 rad/s, no torques),
runs the paper's two scenarios with their 3D views (mmsgen.export.view),
prints a summary and writes plots to the given directory.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from mmsgen import api
from mmsgen.analysis import linear
from mmsgen.analysis import plots
from mmsgen.export.view import write_view
from mmsgen.runtime import run as run_pipeline
from mmsgen.runtime.events import report

ROOT = Path(__file__).resolve().parents[1]


def stage_printer(stage: str, seconds: float) -> None:
    """A generation stage and its time; nothing on a cache hit (no stage ran)."""
    if stage != "cached":
        print(f"  {stage:<14s} {seconds:7.2f} s")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "out/demo")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    gen = api.generate(model, out_dir=out / "c", progress=stage_printer)
    t_gen = time.perf_counter() - t0
    t1 = time.perf_counter()
    cm = api.compile(gen, model)
    t_cc = time.perf_counter() - t1
    speeds = list(np.arange(0.0, 10.0001, 0.05))
    evs, bounds, ranges, _ = linear.stability(cm, speeds)
    x0 = cm.initial_state({"V0y": 4.6, "Omega0y": 0.5})
    t2 = time.perf_counter()
    p, u = cm.parameters(), np.zeros(cm.nin)
    t, xs = run_pipeline.integrated(cm, x0, 10.0, 1e-3, "rk4", u, p)
    t_sim = time.perf_counter() - t2
    run, lost, flags = run_pipeline.recorded(cm, t, xs, u, p, rows=range(0, len(t), 10))
    if lost:
        print(f"  warning: free bicycle: {report(lost, flags, 'samples')}")
    plots.eigen_figure(speeds, evs, ranges, out / "eigenvalues.png", speed_name="forward speed V0y",
                       title="Benchmark bicycle: eigenvalues against speed (Meijaard et al. 2007, Fig. 3)")
    E = run["energy"]
    hol = max(np.max(np.abs(run[h])) for h in cm.interface.holonomic)
    print()
    print(f"mmsgen demo: {model.name}")
    print(f"  generated C in {t_gen:.2f} s (rhs {gen.interface.ops['rhs']} operations after CSE), "
          f"compiled in {t_cc:.2f} s -> {gen.source}")
    for b in bounds:
        print(f"  stability boundary at V0y = {b['speed']:.12f} m/s ({b['kind']})")
    print("  published (Meijaard et al. 2007): weave 4.29238253634111, capsize 6.02426201538837")
    print(f"  free bicycle, 10 s of RK4 at 1 ms in {t_sim:.3f} s: V0y {run['V0y'][0]:.4f} -> {run['V0y'][-1]:.4f} m/s, "
          f"roll rate {run['Omega0y'][0]:.3f} -> {run['Omega0y'][-1]:.2e} rad/s")
    print(f"  relative energy drift {(E.max() - E.min()) / E[0]:.1e}; max contact height residual {hol:.1e} m")
    print(f"  eigenvalues against speed in {out}/eigenvalues.png")
    paper_table(out)


def turn_figures(cols, t1=0.0, t4=2.0):
    """The turn's curvature while the handlebar is turned (signed mean over [t1, t4] of the rear
    contact's path: the brief countersteer at the start curves the other way) and the largest
    forward migration of the front contact angle (psi2 decreasing moves the point forward)."""
    t, x, y = cols["t"], cols["rear_x"], cols["rear_y"]
    dx, dy = np.gradient(x, t), np.gradient(y, t)
    ddx, ddy = np.gradient(dx, t), np.gradient(dy, t)
    k = (dx * ddy - dy * ddx) / (dx ** 2 + dy ** 2) ** 1.5
    m = (t >= t1) & (t <= t4)
    return float(abs(np.mean(k[m]))), float(cols["psi2"][0] - cols["psi2"].min())


def paper_table(out: Path):
    """Run the paper's two experiments (scenarios/) in C and print them beside the paper's numbers."""
    from mmsgen.model.scenario import load_scenario
    rows = {}
    for name in ("free_bicycle", "turn"):
        sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        model = api.load(sc.model_path)
        cm = api.compile(api.generate(model, scenario=sc), model)
        p = cm.parameters(sc.parameters)
        x0 = cm.initial_state(sc.initial, p)
        t0 = time.perf_counter()
        cm.run_scenario(x0, 5.0, 0.005, "abm", p)
        t5 = time.perf_counter() - t0
        cols, lost, flags, _ = run_pipeline.scenario_run(cm, sc, p)
        if lost:
            print(f"  warning: {name}: {report(lost, flags, 'rows')}")
        description = run_pipeline.written(out / name / f"{name}.csv", cm, p, cols, force=True)
        write_view(out / name / f"{name}.csv", out / name / f"{name}.html", force=True)
        plots.run_figures(cols, out / name, title=name, paper=True, standing={k: float(cols[k][0]) for k in cols if k.startswith("psi")},
                          rates=description["velocities"], units=description["units"], labels=description["labels"])
        rows[name] = (cols, t5)
    free, t5 = rows["free_bicycle"]
    turn, _ = rows["turn"]
    kappa, migration = turn_figures(turn)
    lam = api.load(ROOT / "models" / "bicycle_benchmark.yaml").defaults()["lambda"]
    print()
    print("  the paper's section 7.3 beside mmsgen (scenarios/free_bicycle.yaml, scenarios/turn.yaml):")
    print(f"    free bicycle, final forward speed V0y : paper ~4.625 m/s      mmsgen {free['V0y'][-1]:.4f} m/s")
    print(f"    standing contact angles psi2, psi3     : paper pi + theta, pi  mmsgen {free['psi2'][0]:.6f} "
          f"(pi + lambda = {np.pi + lam:.6f}), {free['psi3'][0]:.6f}")
    print(f"    turn curvature, handlebar turned        : paper ~0.067 1/m      mmsgen {kappa:.4f} 1/m (mean over 0-2 s)")
    print(f"    forward migration of psi2 in the turn   : paper ~0.13 rad       mmsgen {migration:.4f} rad")
    print(f"    5 s of simulation at dt = 5 ms          : paper 2.6 s (Matlab)  mmsgen {t5 * 1e3:.2f} ms (C, predictor-corrector)")
    print(f"  runs, figures and 3D views (open {out}/free_bicycle/free_bicycle.html in a browser) "
          f"in {out}/free_bicycle/ and {out}/turn/")


if __name__ == "__main__":
    main()
