"""Cross-compilation check of the emitted C for a Cortex-M4F (`make cross`).

For every shipped model and both precisions: compile with arm-none-eabi-gcc, strict warnings
(plus -Wdouble-promotion for float), report the code size (arm-none-eabi-size), the stack frame of
every function (-fstack-usage) and the worst-case stack of each entry point along its call graph
(-fcallgraph-info=su, library functions excluded), and the undefined symbols (nm -u), which must
be libm only.  ``-fno-tree-loop-distribute-patterns`` keeps gcc from turning copy loops into
memmove/memset calls, so the object needs nothing but libm.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ARM = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fno-tree-loop-distribute-patterns"]
LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "fabs", "exp", "log", "pow", "sinh",
        "cosh", "tanh", "sincos"}
LIBM |= {f + "f" for f in LIBM}
# double arithmetic on the single-precision FPU of a Cortex-M4F calls libgcc's soft-float helpers
# (compiler runtime: no allocation, no I/O); the float build needs none of them.
SOFT_FLOAT = re.compile(r"^__aeabi_(d[a-z0-9]+|[a-z0-9]*2d|d2[a-z0-9]+)$")


def allowed(symbol: str, real: str) -> bool:
    return symbol in LIBM or (real == "double" and bool(SOFT_FLOAT.match(symbol)))
ROOT = Path(__file__).resolve().parents[1]


def toolchain() -> str | None:
    return shutil.which("arm-none-eabi-gcc")


def flags(real: str) -> list[str]:
    return ARM + STRICT + (["-Wdouble-promotion"] if real == "float" else [])


def stack_report(ci_text: str, su_text: str) -> dict:
    """Frame of each function and worst-case stack of each along its calls (library calls excluded)."""
    frames = {}
    for line in su_text.splitlines():
        parts = line.split("\t")
        if len(parts) >= 2:
            frames[parts[0].split(":")[-1]] = int(parts[1])
    edges: dict[str, set] = {}
    for m in re.finditer(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"', ci_text):
        src, dst = (x.split(":")[-1] for x in m.groups())
        edges.setdefault(src, set()).add(dst)
    memo = {}

    def worst(f, depth=0):
        if f in memo:
            return memo[f]
        if depth > 50:
            raise RuntimeError("recursion in the call graph")
        memo[f] = frames.get(f, 0) + max((worst(g, depth + 1) for g in edges.get(f, ()) if g in frames), default=0)
        return memo[f]

    return {f: {"frame": frames[f], "worst": worst(f)} for f in sorted(frames)}


def cross_build(c_file: Path, real: str, work: Path) -> dict:
    cc = toolchain()
    if cc is None:
        raise RuntimeError("arm-none-eabi-gcc not found (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")
    obj = work / (c_file.stem + f"_{real}.o")
    res = subprocess.run([cc, *flags(real), "-fstack-usage", "-fcallgraph-info=su", "-c", str(c_file), "-o", str(obj)],
                         capture_output=True, text=True, cwd=work)
    if res.returncode != 0 or res.stderr.strip():
        raise RuntimeError(f"{c_file.name} ({real}): {res.stderr.strip()}")
    size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(v) for v in size.splitlines()[1].split()[:3])
    undefined = sorted(l.split()[-1] for l in subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True,
                                                               text=True, check=True).stdout.splitlines() if l.strip())
    su, ci = obj.with_suffix(".su"), obj.with_suffix(".ci")
    stack = stack_report(ci.read_text() if ci.exists() else "", su.read_text())
    return {"text": text, "data": data, "bss": bss, "undefined": undefined,
            "not_allowed": [u for u in undefined if not allowed(u, real)], "stack": stack}


def main(argv=None):
    from mmsgen import api
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for path in sorted((ROOT / "models").glob("*.yaml")):
            model = api.load(path)
            for real in ("float", "double"):
                gen = api.generate(model, out_dir=work / f"{model.name}_{real}", real=real)
                rep = cross_build(gen.source, real, work / f"{model.name}_{real}")
                out[f"{model.name}/{real}"] = rep
                entry = {k: v for k, v in rep["stack"].items() if not k.endswith(("_normalise", "_solve_small", "_rotate_body"))}
                print(f"{model.name:20s} {real:6s} text {rep['text']:6d} B  data {rep['data']} B  bss {rep['bss']} B  "
                      f"undefined: {' '.join(rep['undefined'])}")
                for f, s in entry.items():
                    print(f"    {f:45s} frame {s['frame']:5d} B   worst with callees {s['worst']:5d} B")
                if rep["not_allowed"]:
                    print(f"    neither libm nor soft-float runtime: {rep['not_allowed']}")
                    sys.exit(1)
    (ROOT / "bench" / "cross.json").write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print("wrote bench/cross.json")


if __name__ == "__main__":
    main()
