"""The property test of issue Trust, item 6: 200 random small vehicles (tests/random_vehicles.py:
trees of 1-5 bodies, 1-4 wheels, spheres, skates or point supports, random valid inertias), each
through `mmsgen info`, `generate`, `simulate`, `eig` and `linearize` as a user would run them.
Every command ends with success or a clean, located error (exit 2 or 3, one line, no traceback),
never an internal error (exit 70); most vehicles get through all of them, and their state
derivatives agree with the independent numeric reference.

The vehicles are built with MMSGEN_CFLAGS=-O0 (a quicker compile; the code is the same) in a pool
of processes, so the 200 cases take a few minutes of the suite."""
from __future__ import annotations

import multiprocessing
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .random_vehicles import chain_vehicle, run_cli, vehicle

CASES = 200
CHAINS = 24       # chain_vehicle: 2-10 links on a disc, a sphere, a sleigh's skate (8 of each)


def one_case(seed: int) -> dict:
    d = Path(tempfile.mkdtemp(prefix=f"mmsgen-random{seed}-"))
    os.environ["MMSGEN_CFLAGS"] = "-O0"
    os.environ["MMSGEN_CACHE"] = str(d / "cache")     # its own, removed with it: 200 vehicles leave nothing
    try:
        return _one_case(seed, d)
    finally:
        shutil.rmtree(d, ignore_errors=True)


def _one_case(seed: int, d: Path) -> dict:
    path = d / f"v{seed}.yaml"
    path.write_text(vehicle(seed) if seed < CASES else chain_vehicle(seed - CASES))
    codes, messages = [], []
    for args in (["info", path], ["generate", path, "-o", d / "gen", "-q"],
                 ["simulate", path, "--duration", "0.05", "--dt", "0.01", "-o", d / "run.csv", "-q"],
                 ["eig", path, "--speed", "0:0:1", "-q"], ["linearize", path, "--speed", "0", "-q"]):
        code, out = run_cli(args)
        codes.append(code)
        messages.append(out)
        if code == 2 and args[0] == "info":     # a vehicle the loader refuses (it cannot move, say)
            break
    agree = None
    if codes[:3] == [0, 0, 0]:
        from mmsgen import api
        from mmsgen.analysis.reference import Reference
        model = api.load(path)
        cm = api.compile(api.generate(model), model)
        p = cm.parameters()
        ref = Reference(model, independent=cm.meta["independent"])
        rng = np.random.default_rng(seed)
        x = cm.initial_state({nm: rng.normal() for nm in cm.meta["independent"]}, p)
        u = rng.normal(size=cm.nin)
        xd = cm.rhs(x, u, p)
        agree = float(np.abs(xd - ref.rhs(x, u)).max() / max(1.0, np.abs(xd).max()))
    return {"seed": seed, "codes": codes, "messages": messages, "agree": agree}


def run_cases() -> list:
    workers = max(2, min(8, os.cpu_count() or 2))
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        return pool.map(one_case, range(CASES + CHAINS), chunksize=4)


def test_random_vehicles_through_every_command():
    """One test, so that the 200 cases run once: as two tests sharing a module fixture, pytest-xdist
    may give them to both workers, and each computes the fixture (the suite ran them twice)."""
    results = run_cases()
    no_command_ends_in_an_internal_error(results)
    most_vehicles_go_all_the_way_and_agree_with_the_reference(results)


def no_command_ends_in_an_internal_error(results):
    assert len(results) == CASES + CHAINS
    for r in results:
        for code, out in zip(r["codes"], r["messages"]):
            assert code in (0, 2, 3), (r["seed"], code, out[-500:])
            assert "internal error" not in out and "Traceback" not in out, (r["seed"], out[-500:])
            if code != 0:
                errors = [line for line in out.strip().splitlines() if line.startswith("mmsgen:")]
                assert len(errors) == 1, (r["seed"], out)


def most_vehicles_go_all_the_way_and_agree_with_the_reference(results):
    complete = [r for r in results if r["codes"] == [0, 0, 0, 0, 0]]
    assert len(complete) >= CASES // 2, len(complete)
    chains = [r for r in results[CASES:] if r["codes"][:3] == [0, 0, 0]]
    assert len(chains) >= CHAINS // 2, [(r["seed"], r["codes"]) for r in results[CASES:]]
    worst = max(r["agree"] for r in results if r["agree"] is not None)
    assert worst < 1e-9, worst
