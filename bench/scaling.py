"""Scaling benchmark: the benchmark bicycle towing N trailers, N = 1, 2, 4, 8, 16.

Each trailer is a hitch (revolute about the vertical), a drawbar (revolute about the lateral axis,
so the trailer can pitch to keep its wheel on the ground) and a wheel on a single disc: three
joints and three contact rows, so the degrees of freedom stay those of the bicycle (3) while the
tree grows by three bodies per trailer.  Reports generation time and operation counts against N
and the fitted growth exponents (log-log least squares).
"""
from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402

SIZES = (1, 2, 4, 8, 16)


def trailer_model(n: int) -> str:
    text = (ROOT / "models" / "bicycle_benchmark.yaml").read_text()
    text = text.replace("name: bicycle_benchmark", f"name: bicycle_trailers_{n}")
    bodies, contacts, parent, offset = [], [], "frame", "-0.5"
    for k in range(1, n + 1):
        bodies.append(f"""  - name: hitch{k}
    parent: {parent}
    joint: {{type: revolute, coordinate: h{k}, origin: [0, {offset}, 0], axis: x}}
    mass: 0.5
    inertia: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
  - name: bar{k}
    parent: hitch{k}
    joint: {{type: revolute, coordinate: b{k}, axis: z}}
    mass: 10
    com: [0, -0.5, 0]
    inertia: [[0.6, 0, 0], [0, 0.3, 0], [0, 0, 0.6]]
  - name: wheel{k}
    parent: bar{k}
    joint: {{type: revolute, coordinate: w{k}, origin: [0, -1.0, 0], axis: z}}
    mass: mR
    inertia: [[IRxx, 0, 0], [0, IRxx, 0], [0, 0, IRyy]]
""")
        contacts.append(f"  - {{name: trailer{k}, type: disc_wheel, body: wheel{k}, radius: rR}}\n")
        parent, offset = f"bar{k}", "-1.3"
    text = text.replace("\ncontacts:", "".join(bodies) + "\ncontacts:", 1)
    text = text.replace("angle_name: psi3}\n", "angle_name: psi3}\n" + "".join(contacts), 1)
    return text


def fit(xs, ys):
    a, _ = np.polyfit(np.log(xs), np.log(ys), 1)
    return float(a)


def main():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in SIZES:
            path = Path(tmp) / f"bicycle_trailers_{n}.yaml"
            path.write_text(trailer_model(n))
            model = api.load(path)
            stages = {}
            t0 = time.perf_counter()
            gen = api.generate(model, use_cache=False, progress=lambda s, d: stages.__setitem__(s, d))
            total = time.perf_counter() - t0
            ops = gen.meta["ops"]
            rows.append({"N": n, "bodies": len(model.bodies), "constraints": 3 * len(model.contacts),
                         "generation_s": total, "stages_s": stages, "rhs_ops": ops["rhs"],
                         "ops_before_cse": gen.meta["ops_before_cse"]["rhs"], "energy_ops": ops["energy"]})
            r = rows[-1]
            print(f"N = {n:2d}: {r['bodies']:2d} bodies, {r['constraints']:2d} constraint rows, generation "
                  f"{total:7.1f} s (recursions {stages.get('recursions', 0):.1f}, constraints {stages.get('constraints', 0):.1f}, "
                  f"reduction {stages.get('reduction', 0):.1f}, cse+printing {stages.get('cse+printing', 0):.1f}), "
                  f"rhs {r['rhs_ops']} ops, energy {r['energy_ops']} ops", flush=True)
    Ns = [r["N"] for r in rows]
    exps = {"rhs_ops": fit(Ns, [r["rhs_ops"] for r in rows]),
            "energy_ops": fit(Ns, [r["energy_ops"] for r in rows]),
            "generation_s": fit(Ns, [r["generation_s"] for r in rows]),
            "recursions_s": fit(Ns, [max(r["stages_s"].get("recursions", 1e-3), 1e-3) for r in rows]),
            "reduction_s": fit(Ns, [max(r["stages_s"].get("reduction", 1e-3), 1e-3) for r in rows])}
    print("growth exponents (log-log fit over N): " + ", ".join(f"{k} {v:.2f}" for k, v in exps.items()))
    out = ROOT / "bench" / "scaling.json"
    out.write_text(json.dumps({"rows": rows, "exponents": exps}, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
