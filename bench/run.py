"""`make bench`: generation time by stage, operation counts, and C timings of every shipped model.

Timings are medians over repeated runs with [min, median, max] kept in bench/results.json; they
are measured, never asserted in tests (machines here are shared and noisy).
"""
from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402
from mmsgen.codegen.emit import c_identifier_upper  # noqa: E402

sys.path.insert(0, str(ROOT / "bench"))
import startup  # noqa: E402  (bench/startup.py: the command line's start-up time)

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


def build_harness(gen, exe):
    cmd = [CC, "-O2", "-std=c99", f"-DMODEL={gen.prefix}", f"-DPFX={c_identifier_upper(gen.prefix)}",
           f"-I{gen.directory}", str(ROOT / "bench" / "harness.c"), str(gen.source), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True)


def run_harness(exe, args):
    return json.loads(subprocess.run([str(exe), *[repr(float(v)) for v in args]], check=True,
                                     capture_output=True, text=True).stdout)


def time_c(gen, x0):
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "harness"
        build_harness(gen, exe)
        return run_harness(exe, x0)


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
    # 4.6 m/s forward (the speed velocity scaled, whatever its sign), which every shipped bicycle
    # but the rider with arms rides stably through the harness's 5 s runs; that one, unstable at
    # every speed, is timed from its equilibrium at rest
    x0 = cm.initial_state({speed: 4.6 / cm.speed_scale()} if speed else {})
    start = "4.6 m/s" if speed else "rest"
    try:
        timing = time_c(gen, x0)
    except subprocess.CalledProcessError:
        x0, start = cm.initial_state({}), "rest (it falls from 4.6 m/s within the 5 s runs)"
        timing = time_c(gen, x0)
    timing["start"] = start
    return {"model": model.name, "generation_s": t_gen, "generation_and_compile_s": t_gen + t_cc,
            "stages_s": stages, "ops_after_cse": gen.meta["ops"], "ops_before_cse": gen.meta["ops_before_cse"],
            "rhs_ops_by_section": gen.meta["section_ops"]["rhs"],
            "c": timing, "generated": gen}


def peer_state(cm, x):
    """The peer's (q1, q2, q4, q5, u1..u6) for our state x, and our steer and roll accelerations.

    Moore's coordinates (SymPy's test): q1 = -yaw, q2 = roll, q4 = -pitch, q5 = steer (Meijaard's
    angles, z up in the peer), u = q' for those, u3/u6 the wheel rates relative to frame/fork."""
    import numpy as np
    p = cm.parameters()
    u0 = np.zeros(cm.nin)
    f = cm.rhs(x, u0, p)
    iy = {n: cm.outputs.index(n) for n in ("yaw", "roll", "pitch", "steer", "r2dot", "r3dot")}

    def y(z):
        return cm.named_outputs(z, p)

    def d4(fun, z, direction, eps):   # 4th-order central difference along a direction
        return (-fun(z + 2 * eps * direction) + 8 * fun(z + eps * direction) - 8 * fun(z - eps * direction)
                + fun(z - 2 * eps * direction)) / (12 * eps)

    def ydot(z):
        return d4(y, z, cm.rhs(z, u0, p), 1e-4)

    y0, yd = y(x), ydot(x)
    ydd = d4(ydot, x, f, 1e-3)
    q = [-y0[iy["yaw"]], y0[iy["roll"]], -y0[iy["pitch"]], y0[iy["steer"]]]
    u = [-yd[iy["yaw"]], yd[iy["roll"]], y0[iy["r3dot"]], -yd[iy["pitch"]], yd[iy["steer"]], y0[iy["r2dot"]]]
    return q + u, {"steer_acc": ydd[iy["steer"]], "roll_acc": ydd[iy["roll"]]}


COMMON_STATE = {"V0y": 4.6, "Omega0y": 0.5, "roll": 0.1, "r1": 0.1, "r1dot": 0.2}   # both bicycles, side by side


ROUNDS = 5   # the two bicycles are timed in turn, so that a change of load on the machine hits both


def bench_peer(bike_cm, bike_gen):
    sys.path.insert(0, str(ROOT / "bench"))
    import peer_kane
    bench = json.loads((ROOT / "tests" / "data" / "meijaard2007.json").read_text())["parameters"]
    with tempfile.TemporaryDirectory() as tmp:
        c = Path(tmp) / "peer.c"
        t0 = time.perf_counter()
        info = peer_kane.generate(c)
        t_gen = time.perf_counter() - t0
        exe = Path(tmp) / "peer"
        t0 = time.perf_counter()
        subprocess.run([CC, "-O2", "-std=c99", "-c", str(c), "-o", str(Path(tmp) / "peer.o")], check=True)
        info["timings_s"]["compile (gcc -O2)"] = time.perf_counter() - t0
        subprocess.run([CC, "-O2", "-std=c99", str(ROOT / "bench" / "peer_harness.c"), str(Path(tmp) / "peer.o"),
                        "-lm", "-o", str(exe)], check=True)
        values = peer_kane.benchmark_values(bench)
        x = bike_cm.initial_state(COMMON_STATE)
        xp, ours = peer_state(bike_cm, x)
        args = list(xp) + [values[n] for n in info["params"]]
        ours_exe = Path(tmp) / "ours"
        build_harness(bike_gen, ours_exe)
        rounds = []
        for _ in range(ROUNDS):
            rounds.append({"mmsgen": run_harness(ours_exe, x), "peer": run_harness(exe, args)})
    timing = rounds[len(rounds) // 2]["peer"]
    xdot = timing.pop("xdot")
    for r in rounds:
        r["peer"].pop("xdot", None)
    agreement = {"state": {"roll": COMMON_STATE["roll"], "steer": -COMMON_STATE["r1"],   # Meijaard's sign
                           **{k: COMMON_STATE[k] for k in ("V0y", "Omega0y", "r1dot")}},
                 "steer_acc_mmsgen": ours["steer_acc"], "steer_acc_peer": xdot[8],
                 "roll_acc_mmsgen": ours["roll_acc"], "roll_acc_peer": xdot[5],
                 "note": "mmsgen's accelerations of Meijaard's angles by 4th-order differences along the motion "
                         "(accurate to about 1e-9); the peer's u5' and u2' from its C directly"}
    agreement["max_abs_diff"] = max(abs(agreement["steer_acc_mmsgen"] - agreement["steer_acc_peer"]),
                                    abs(agreement["roll_acc_mmsgen"] - agreement["roll_acc_peer"]))
    info["generation_s"] = t_gen
    info["generation_and_compile_s"] = t_gen + info["timings_s"]["compile (gcc -O2)"]
    info["c"] = timing
    info["rhs_agreement"] = agreement
    info["side_by_side_rounds"] = rounds
    return info


def side_by_side(rounds):
    """Medians over the rounds of each figure, and of the per-round ratios mmsgen / peer."""
    def med(values):
        return float(np.median(values))
    ours = {k: med([r["mmsgen"][k][1] for r in rounds]) for k in
            ("rhs_ns", "rk4_step_ns", "sim5s_rk4_plain_ms", "sim5s_rk4_ms", "sim5s_abm_ms")}
    peer = {k: med([r["peer"][k][1] for r in rounds]) for k in ("rhs_ns", "rk4_step_ns", "sim5s_rk4_ms")}
    def ratio(a, b):
        values = [r["mmsgen"][a][1] / r["peer"][b][1] for r in rounds]
        return {"median": med(values), "min": min(values), "max": max(values)}
    ratios = {"rhs_ns": ratio("rhs_ns", "rhs_ns"), "rk4_step_ns": ratio("rk4_step_ns", "rk4_step_ns"),
              "sim5s_rk4_same_loop": ratio("sim5s_rk4_plain_ms", "sim5s_rk4_ms"),
              "sim5s_rk4_projected": ratio("sim5s_rk4_ms", "sim5s_rk4_ms"),
              "sim5s_abm_projected_against_peer_rk4": ratio("sim5s_abm_ms", "sim5s_rk4_ms")}
    return ours, peer, ratios


BASELINE = ROOT / "bench" / "baseline"     # the benchmark bicycle's C before issue 34 (its README)


def lines_of(directory: Path) -> int:
    return sum(len(p.read_text().splitlines()) for p in directory.glob("*.c"))


def bench_baseline(bike_cm, bike_gen):
    """The benchmark bicycle's rhs before issue 34 (its own body, next to a dynamics body nine
    tenths the same) against the current one (a wrapper of the dynamics with lambda NULL), in
    alternating rounds of the same run: its operations and time, and the C's lines before and after."""
    x = bike_cm.initial_state({"V0y": 4.6})
    rounds = []
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        new = Path(tmp) / "new"
        before = api.Generated(BASELINE, "bicycle_benchmark", bike_gen.meta)
        build_harness(before, old)
        build_harness(bike_gen, new)
        for _ in range(ROUNDS):
            rounds.append({"before": run_harness(old, x)["rhs_ns"][1], "after": run_harness(new, x)["rhs_ns"][1]})
    ratio = [r["after"] / r["before"] for r in rounds]
    ops_before = int(re.search(r"reduced dynamics and reconstruction\.\n \* Implements [^\n]*\n \* Operations: \d+ before "
                               r"CSE, (\d+) after", (BASELINE / "bicycle_benchmark.c").read_text()).group(1))
    return {"rhs_ns_before": float(np.median([r["before"] for r in rounds])),
            "rhs_ns_after": float(np.median([r["after"] for r in rounds])),
            "rhs_ns_after_over_before": {"median": float(np.median(ratio)), "min": min(ratio), "max": max(ratio)},
            "rhs_ops_before": ops_before, "rhs_ops_after": bike_gen.meta["ops"]["rhs"],
            "c_lines_before": lines_of(BASELINE), "c_lines_after": len(bike_gen.source.read_text().splitlines()),
            "rounds": rounds}


def bench_casadi(bike_cm, bike_gen):
    """CasADi's own code generator on the same rhs (the export of `mmsgen casadi`, issue 35): its C
    compiled with the same flags, timed against mmsgen's rhs in alternating rounds of the same run,
    with the parameters an input (as the export has them: their subexpressions are computed on each
    call) and fixed at the defaults (CasADi folds them into constants); both checked to give
    mmsgen's xdot first."""
    import casadi as ca
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    p = bike_cm.parameters()
    x = bike_cm.initial_state({"V0y": 4.6})
    rounds, ops, agree = [], {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        mod = api.load_casadi(api.export_casadi(model, tmp / "bike_casadi.py").path)
        t_export = time.perf_counter() - t0
        xs, us = ca.SX.sym("x", mod.NX), ca.SX.sym("u", mod.NIN)
        fixed = ca.Function("bike_rhs_fixed", [xs, us], [mod.FUNCTIONS["rhs"](xs, us, ca.DM(p))])
        exes = {}
        for key, fn, with_p in (("p_input", mod.FUNCTIONS["rhs"], 1), ("p_fixed", fixed, 0)):
            t0 = time.perf_counter()
            fn.generate(f"{fn.name()}.c", {"with_header": False})
            os.replace(f"{fn.name()}.c", tmp / f"{fn.name()}.c")
            exe = tmp / f"casadi_{key}"
            subprocess.run([CC, "-O2", "-std=c99", f"-DFN={fn.name()}", f"-DNX={mod.NX}", f"-DNIN={mod.NIN}",
                            f"-DNP={mod.NP}", f"-DWITH_P={with_p}", f"-I{ROOT / 'bench'}",
                            str(ROOT / "bench" / "casadi_harness.c"), str(tmp / f"{fn.name()}.c"), "-lm", "-o", str(exe)],
                           check=True)
            exes[key] = (exe, list(x) + (list(p) if with_p else []), time.perf_counter() - t0)
            ops[key] = int(fn.n_instructions())
        ours = tmp / "mmsgen"
        build_harness(bike_gen, ours)
        for _ in range(ROUNDS):
            row = {"mmsgen": run_harness(ours, x)["rhs_ns"][1]}
            for key, (exe, args, _) in exes.items():
                out = run_harness(exe, args)
                row[key] = out["rhs_ns"][1]
                agree[key] = float(np.abs(np.array(out["xdot"]) - bike_cm.rhs(x, np.zeros(bike_cm.nin), p)).max())
            rounds.append(row)
    med = {k: float(np.median([r[k] for r in rounds])) for k in rounds[0]}
    ratio = {k: [r[k] / r["mmsgen"] for r in rounds] for k in exes}
    return {"export_s": t_export, "codegen_and_compile_s": {k: v[2] for k, v in exes.items()},
            "casadi_instructions": ops, "mmsgen_rhs_ops": bike_gen.meta["ops"]["rhs"],
            "rhs_ns_median": med, "max_abs_xdot_difference": agree,
            "casadi_over_mmsgen": {k: {"median": float(np.median(v)), "min": min(v), "max": max(v)}
                                   for k, v in ratio.items()},
            "rounds": rounds}


def main():
    models = sorted((ROOT / "models").glob("*.yaml"))
    results = {"machine": machine(), "models": [bench_model(m) for m in models]}
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    bike_gen = api.generate(model)
    bike = api.compile(bike_gen, model)
    results["peer"] = bench_peer(bike, bike_gen)
    results["before_issue_34"] = bench_baseline(bike, bike_gen)
    results["casadi"] = bench_casadi(bike, bike_gen)
    results["startup"] = startup.measure()
    print(f"machine: {results['machine']['cpu']} ({results['machine']['cores']} cores), {results['machine']['cc']}")
    print(f"{'model':22s} {'gen+cc s':>9s} {'rhs ops':>8s} {'rhs ns':>8s} {'rk4 ns':>8s} {'5 s abm ms':>11s} {'5 s rk4 ms':>11s}")
    for r in results["models"]:
        c = r["c"]
        print(f"{r['model']:22s} {r['generation_and_compile_s']:9.2f} {r['ops_after_cse']['rhs']:8d} "
              f"{c['rhs_ns'][1]:8.1f} {c['rk4_step_ns'][1]:8.1f} {c['sim5s_abm_ms'][1]:11.3f} {c['sim5s_rk4_ms'][1]:11.3f}")
        print("    stages: " + ", ".join(f"{k} {v:.2f} s" for k, v in r["stages_s"].items()))
        print("    ops after CSE: " + ", ".join(f"{k} {v}" for k, v in r["ops_after_cse"].items()))
    peer = results["peer"]
    ours = next(r for r in results["models"] if r["model"] == "bicycle_benchmark")
    # the side-by-side timings start both bicycles from the same state, in alternating rounds
    side, peer_side, timed = side_by_side(peer.pop("side_by_side_rounds"))
    results["side_by_side"] = {"state": COMMON_STATE, "rounds": ROUNDS, "mmsgen": side, "peer": peer_side,
                               "ratios_mmsgen_over_peer": timed}
    for r in results["models"]:
        r.pop("generated")
    print("\nbicycle_benchmark rhs, operations after CSE by section of the derivation:")
    for name, n in sorted(ours["rhs_ops_by_section"].items(), key=lambda kv: (-kv[1], kv[0])):
        print(f"  {n:5d}  {name}")
    ratios = {
        "rhs_ops_mmsgen_over_peer": ours["ops_after_cse"]["rhs"] / peer["ops_rhs"],
        "rhs_ns_mmsgen_over_peer": timed["rhs_ns"]["median"],
        "rk4_step_ns_mmsgen_over_peer": timed["rk4_step_ns"]["median"],
        "sim5s_rk4_same_loop_mmsgen_over_peer": timed["sim5s_rk4_same_loop"]["median"],
        "sim5s_rk4_projected_mmsgen_over_peer": timed["sim5s_rk4_projected"]["median"],
        "sim5s_abm_projected_mmsgen_over_peer_rk4": timed["sim5s_abm_projected_against_peer_rk4"]["median"],
        "generation_and_compile_mmsgen_over_peer": ours["generation_and_compile_s"] / peer["generation_and_compile_s"],
    }
    results["ratios"] = ratios
    print()
    print("peer (Kane's method, sympy.physics.mechanics, SymPy's test bicycle), same run:")
    print("    stages: " + ", ".join(f"{k} {v:.2f} s" for k, v in peer["timings_s"].items()))
    print(f"    M and forcing after CSE {peer['ops_mass_forcing_after_cse']} ops ({peer['temporaries']} temporaries), "
          f"rhs with the LU {peer['ops_rhs']} ops")
    print(f"    one round: rhs {peer['c']['rhs_ns'][1]:.1f} ns, RK4 step {peer['c']['rk4_step_ns'][1]:.1f} ns, "
          f"5 s RK4 at 5 ms {peer['c']['sim5s_rk4_ms'][1]:.3f} ms")
    print(f"side by side from the same state, medians of {ROUNDS} alternating rounds: peer rhs "
          f"{peer_side['rhs_ns']:.1f} ns, RK4 step {peer_side['rk4_step_ns']:.1f} ns, 5 s RK4 {peer_side['sim5s_rk4_ms']:.3f} ms;")
    print(f"    mmsgen rhs {side['rhs_ns']:.1f} ns, RK4 step (projected) {side['rk4_step_ns']:.1f} ns, 5 s at 5 ms: "
          f"RK4 in the peer's loop {side['sim5s_rk4_plain_ms']:.3f} ms, projected RK4 {side['sim5s_rk4_ms']:.3f} ms, "
          f"projected predictor-corrector {side['sim5s_abm_ms']:.3f} ms")
    for k, v in timed.items():
        print(f"    {k}: mmsgen / peer {v['median']:.3f} (rounds {v['min']:.3f} to {v['max']:.3f})")
    a = peer["rhs_agreement"]
    print(f"    agreement at a common state: steer acc {a['steer_acc_mmsgen']:.9f} vs {a['steer_acc_peer']:.9f}, "
          f"roll acc {a['roll_acc_mmsgen']:.9f} vs {a['roll_acc_peer']:.9f}")
    print("benchmark bicycle, mmsgen / peer: " + ", ".join(f"{k} {v:.3f}" for k, v in ratios.items()))
    b = results["before_issue_34"]
    print(f"benchmark bicycle's rhs before issue 34 (bench/baseline/) and now, {ROUNDS} alternating rounds: "
          f"{b['rhs_ops_before']} and {b['rhs_ops_after']} operations, {b['rhs_ns_before']:.1f} and "
          f"{b['rhs_ns_after']:.1f} ns (now / before {b['rhs_ns_after_over_before']['median']:.3f}, rounds "
          f"{b['rhs_ns_after_over_before']['min']:.3f} to {b['rhs_ns_after_over_before']['max']:.3f}); "
          f"the C {b['c_lines_before']} and {b['c_lines_after']} lines")
    c = results["casadi"]
    print(f"benchmark bicycle's rhs by CasADi's code generator on the export, {ROUNDS} alternating rounds: "
          f"mmsgen {c['rhs_ns_median']['mmsgen']:.1f} ns ({c['mmsgen_rhs_ops']} operations); CasADi with p an input "
          f"{c['rhs_ns_median']['p_input']:.1f} ns ({c['casadi_instructions']['p_input']} instructions, "
          f"{c['casadi_over_mmsgen']['p_input']['median']:.2f} of mmsgen's time), with p fixed "
          f"{c['rhs_ns_median']['p_fixed']:.1f} ns ({c['casadi_instructions']['p_fixed']} instructions, "
          f"{c['casadi_over_mmsgen']['p_fixed']['median']:.2f}); xdot agrees to "
          f"{max(c['max_abs_xdot_difference'].values()):.1e}")
    startup.report(results["startup"])
    out = ROOT / "bench" / "results.json"
    out.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
