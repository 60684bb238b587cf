"""Shared fixtures: every shipped model is derived and compiled once per session (and cached on
disk by content hash, so a second run reuses it)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mmsgen import api

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
DATA = ROOT / "tests" / "data"               # everything the tests read is in the repository
REFERENCE = DATA / "meijaard2007.json"


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than a few seconds")


@pytest.fixture(scope="session")
def meijaard():
    return json.loads(REFERENCE.read_text())


_compiled = {}


def compiled(stem):
    if stem not in _compiled:
        model = api.load(MODELS / f"{stem}.yaml")
        _compiled[stem] = api.compile(api.generate(model), model)
    return _compiled[stem]


@pytest.fixture(scope="session")
def bike():
    return compiled("bicycle_benchmark")


@pytest.fixture(scope="session")
def paper_bike():
    return compiled("bicycle_paper")


def mmsgen_info(path) -> str:
    """What `mmsgen info` prints for a model file (it must succeed)."""
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "info", str(path)], capture_output=True, text=True,
                         cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return res.stdout
