"""The two worked examples of docs/control.md (issue 35, item 4), run as written, each judged by
something it did not compute itself: the LQR by the eigenvalues identified from the C's closed-loop
run, the lane change by the C's own stepper replaying the plan."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from .conftest import ROOT


def example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", ROOT / "examples" / "control" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_an_lqr_keeps_the_bicycle_upright_at_2_m_s(tmp_path):
    r = example("lqr_upright").main(tmp_path)
    assert max(np.real(r["open_loop"])) > 1.0               # it falls without control ...
    assert r["roll_free_end"] > 0.1 and r["free_status"] == 0
    assert max(np.real(r["closed_loop"])) < -1.0            # ... and the design says it does not with it
    assert r["mismatch"] < 1e-3                             # the C's run decays as the design says
    assert r["roll_peak_controlled"] < 2e-3 and r["roll_end_controlled"] < 1e-6
    assert (tmp_path / "lqr_upright.yaml").exists()


def test_a_lane_change_planned_on_the_casadi_export_is_flown_by_the_c(tmp_path):
    pytest.importorskip("casadi")
    r = example("lane_change").main(tmp_path)
    assert r["final_gap"] < 1e-4 and r["node_gap"] < 1e-4
    assert abs(r["lateral"] - 1.0) < 1e-4 and abs(r["yaw"]) < 1e-4
    assert r["lost"] == [] and r["residual"] < 1e-9
    assert 0.1 < r["torque_max"] < 10.0
