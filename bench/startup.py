"""Start-up time of the command line (issue 36, item 11): wall-clock medians of commands that need
no derivation, against the bare interpreter measured in the same run.

``python bench/startup.py`` prints the table; ``bench/run.py`` (``make bench``) includes it in
bench/results.json. Each command runs in a fresh process, as a user's shell starts it; the cached
simulate has its model generated and compiled once before it is timed.
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEAT = 7


def _wall(argv, cwd) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, argv))}: {res.stderr.strip()[-300:]}")
    return elapsed


def commands(work: Path) -> dict:
    """name -> argv: the commands of the issue, on the shipped disc (a small model)."""
    model = ROOT / "models" / "rolling_disc.yaml"
    csv = work / "run.csv"
    mm = [sys.executable, "-m", "mmsgen.cli"]
    return {
        "python -c pass (baseline)": [sys.executable, "-c", "pass"],
        "mmsgen --version": mm + ["--version"],
        "mmsgen --help": mm + ["--help"],
        "mmsgen simulate --help": mm + ["simulate", "--help"],
        "mmsgen simulate (cached, 0.1 s)": mm + ["simulate", str(model), "--duration", "0.1", "--dt", "0.01",
                                                 "-i", "Omega0z=20", "-o", str(csv), "-q", "--force"],
        "mmsgen view": mm + ["view", str(csv), "-o", str(work / "run.html"), "-q", "--force"],
        "mmsgen plot": mm + ["plot", str(csv), "-o", str(work / "figures")],
    }


def measure() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        cmds = commands(work)
        _wall(cmds["mmsgen simulate (cached, 0.1 s)"], ROOT)       # the cache filled, the CSV written
        out = {}
        for _ in range(REPEAT):                                    # rounds alternate the commands
            for name, argv in cmds.items():
                out.setdefault(name, []).append(_wall(argv, ROOT))
    base = statistics.median(out["python -c pass (baseline)"])
    return {name: {"median_s": statistics.median(v), "min_s": min(v), "max_s": max(v),
                   "over_interpreter": statistics.median(v) / base} for name, v in out.items()}


def report(results: dict) -> None:
    print(f"start-up, medians of {REPEAT} rounds (wall clock, a fresh process each):")
    for name, r in results.items():
        print(f"    {name:34s} {r['median_s']:6.3f} s  ({r['over_interpreter']:5.1f} x the interpreter's start)")


if __name__ == "__main__":
    report(measure())
