"""Meijaard et al. (2007): the benchmark's published eigenvalues and self-stable speed range."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from mmsgen.analysis import linear
from mmsgen.cli import main

from .conftest import MODELS


def published(row):
    return np.sort_complex(np.array([complex(a, b) for a, b in row["eigenvalues_published"]]))


def nonzero(ev, tol=1e-8):
    return np.sort_complex(ev[np.abs(ev) > tol])


def test_reduced_block_is_lean_and_steer(bike):
    lin = linear.analyse(bike, 5.0)
    assert lin.reduced_names == ["rot_y", "r1", "Omega0y", "r1dot"]   # roll about n0, steer, rates
    assert set(lin.removed) == {"pos_y", "pos_z", "r2", "r3", "V0y", "rot_x"}
    assert set(lin.dependent) == {"rot_z", "pos_x"}                    # pitch and height


def test_eigenvalues_match_published_table(bike, meijaard):
    for row in meijaard["eigenvalue_table"]:
        ev = nonzero(linear.eigenvalues(bike, row["v"]))
        pub = published(row)
        assert len(ev) == len(pub) == 4
        assert np.max(np.abs(ev - pub)) <= 1e-10, row["v"]


@pytest.mark.parametrize("speed", [0.5, 3.0, 7.0])
def test_difference_step_does_not_matter(bike, speed):
    """The 8th-order differences are converged: halving or doubling the step changes nothing
    above 1e-11, so the comparison above measures the model, not the linearisation."""
    base = linear.eigenvalues(bike, speed)
    for h in (5e-3, 2e-2):
        x0 = linear.steady_state(bike, speed)
        A, H = linear.linearise(bike, x0, step=h)
        red, *_ = linear.reduce(A, H, linear.chart_names(bike), 6 + 3)
        ev = np.linalg.eigvals(red)
        assert np.max(np.abs(np.sort_complex(ev) - np.sort_complex(base))) < 1e-11


def test_stable_range_matches_published_speeds(bike, meijaard):
    speeds = list(np.arange(0.0, 10.0001, 0.5))
    _, bounds, ranges, _ = linear.stability(bike, speeds)
    vw = meijaard["speeds_published"]["weave_speed_vw"]["value"]
    vc = meijaard["speeds_published"]["capsize_speed_vc"]["value"]
    assert [b["kind"] for b in bounds] == ["oscillatory", "real"]
    assert len(ranges) == 1
    assert abs(ranges[0][0] - vw) < 1e-10
    assert abs(ranges[0][1] - vc) < 1e-10


def eig_json(args, capsys):
    try:
        main(args)
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    assert code in (0, None), out.err
    return json.loads(out.out)


def test_cli_eig_json(meijaard, capsys):
    data = eig_json([ "eig", str(MODELS / "bicycle_benchmark.yaml"), "--speed", "0:10:1", "--json"], capsys)
    assert data["speeds"] == [float(v) for v in range(11)]
    for row, ev in zip(meijaard["eigenvalue_table"], data["eigenvalues"]):
        got = nonzero(np.array([complex(a, b) for a, b in ev]))
        assert np.max(np.abs(got - published(row))) <= 1e-10
    assert [b["kind"] for b in data["stability_boundaries"]] == ["oscillatory", "real"]
    (a, b), = data["stable_ranges"]
    assert abs(a - 4.29238253634111) < 1e-10 and abs(b - 6.02426201538837) < 1e-10


def test_parameters_are_runtime_inputs(tmp_path, meijaard, capsys):
    """A copy of the model with other defaults, given the benchmark values through -p, gives the
    benchmark's eigenvalues: the generated C takes its parameters at run time."""
    text = (MODELS / "bicycle_benchmark.yaml").read_text()
    changed = re.sub(r"(\{value: )(-?[0-9.]+)", lambda m: m.group(1) + repr(float(m.group(2)) * 1.1), text)
    changed = changed.replace("name: bicycle_benchmark", "name: bicycle_other")
    assert changed != text
    copy = tmp_path / "bicycle_other.yaml"
    copy.write_text(changed)
    other = eig_json(["eig", str(copy), "--speed", "0:10:1", "--json", "-q"], capsys)
    values = [f"{k}={v['value']!r}" for k, v in meijaard["parameters"].items()]
    args = ["eig", str(copy), "--speed", "0:10:1", "--json"]
    for v in values:
        args += ["-p", v]
    data = eig_json(args, capsys)
    first = nonzero(np.array([complex(a, b) for a, b in other["eigenvalues"][3]]))
    assert np.max(np.abs(first - published(meijaard["eigenvalue_table"][3]))) > 1e-3   # defaults differ
    for row, ev in zip(meijaard["eigenvalue_table"], data["eigenvalues"]):
        got = nonzero(np.array([complex(a, b) for a, b in ev]))
        assert np.max(np.abs(got - published(row))) <= 1e-10
    (a, b), = data["stable_ranges"]
    assert abs(a - 4.29238253634111) < 1e-10 and abs(b - 6.02426201538837) < 1e-10
