"""`make demo`: the benchmark bicycle from YAML to plots.

Generates the C of models/bicycle_benchmark.yaml, compiles it, finds the self-stable speed range,
simulates the free bicycle of the paper's §7.3 (V0y = 4.6 m/s, Omega0y = 0.5 rad/s, no torques),
prints a summary and writes plots to the given directory.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from . import api
from .analysis import linear

ROOT = Path(__file__).resolve().parents[1]


def plots(out: Path, run: dict, speeds, evs, ranges):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = run["t"]
    fig, ax = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    ax[0].plot(t, run["Omega0y"], label="Omega0y")
    ax[0].set_ylabel("roll rate Omega0y (rad/s)")
    ax[1].plot(t, run["V0y"], color="C1")
    ax[1].set_ylabel("forward speed V0y (m/s)")
    ax[2].plot(t, run["r1dot"], color="C2")
    ax[2].set_ylabel("steer rate r1dot (rad/s)")
    ax[2].set_xlabel("time t (s)")
    fig.suptitle("Free benchmark bicycle (paper Fig. 5)")
    fig.tight_layout()
    fig.savefig(out / "free_bicycle_rates.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(run["x"], run["y"])
    ax.set_xlabel("x: forward at t = 0 (m)")
    ax.set_ylabel("y: left (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Free benchmark bicycle: top view of O0 (paper Fig. 4)")
    fig.tight_layout()
    fig.savefig(out / "free_bicycle_top_view.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    E = np.array([[e for e in ev] for ev in evs])
    for k in range(E.shape[1]):
        ax.plot(speeds, E[:, k].real, "k.", ms=3)
        ax.plot(speeds, np.abs(E[:, k].imag), ".", color="C0", ms=3)
    for a, b in ranges:
        ax.axvspan(a, b, color="C2", alpha=0.2, label=f"self-stable {a:.3f} < v < {b:.3f} m/s")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_ylim(-10, 10)
    ax.set_xlabel("forward speed V0y (m/s)")
    ax.set_ylabel("eigenvalues: real (black), |imaginary| (blue) (1/s)")
    ax.legend(loc="lower left")
    ax.set_title("Benchmark bicycle: eigenvalues against speed (Meijaard et al. 2007, Fig. 3)")
    fig.tight_layout()
    fig.savefig(out / "eigenvalues.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "out/demo")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    gen = api.generate(model, out_dir=out / "c", progress=lambda s, d: print(f"  {s:<14s} {d:7.2f} s"))
    t_gen = time.perf_counter() - t0
    t1 = time.perf_counter()
    cm = api.compile(gen, model)
    t_cc = time.perf_counter() - t1
    speeds = list(np.arange(0.0, 10.0001, 0.05))
    evs, bounds, ranges = linear.stability(cm, speeds)
    x0 = cm.initial_state({"V0y": 4.6, "Omega0y": 0.5})
    t2 = time.perf_counter()
    raw = cm.simulate(x0, 10.0, 1e-3, "rk4", record=False)
    t_sim = time.perf_counter() - t2
    run = cm.record(raw["t"][::10], raw["x"][::10], np.zeros(cm.nin), cm.parameters())
    api.write_csv(out / "free_bicycle.csv", run)
    plots(out, run, speeds, evs, ranges)
    E = run["energy"]
    hol = max(np.max(np.abs(run[h])) for h in cm.meta["holonomic"])
    print()
    print(f"mmsgen demo: {model.name}")
    print(f"  generated C in {t_gen:.2f} s (rhs {gen.meta['ops']['rhs']} operations after CSE), "
          f"compiled in {t_cc:.2f} s -> {gen.source}")
    for b in bounds:
        print(f"  stability boundary at V0y = {b['speed']:.12f} m/s ({b['kind']})")
    print("  published (Meijaard et al. 2007): weave 4.29238253634111, capsize 6.02426201538837")
    print(f"  free bicycle, 10 s of RK4 at 1 ms in {t_sim:.3f} s: V0y {run['V0y'][0]:.4f} -> {run['V0y'][-1]:.4f} m/s, "
          f"roll rate {run['Omega0y'][0]:.3f} -> {run['Omega0y'][-1]:.2e} rad/s")
    print(f"  relative energy drift {(E.max() - E.min()) / E[0]:.1e}; max contact height residual {hol:.1e} m")
    print(f"  plots and CSV in {out}/")


if __name__ == "__main__":
    main()
