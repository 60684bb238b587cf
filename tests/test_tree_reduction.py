"""The reduction by recursions over the tree (mmsgen.derivation.tree_reduction), which a large model gets and a
small one gets when it is the cheaper: forced on the shipped models whose rows are all contacts,
and on small members of the two scaling families (models/families.py), each against the
independent numeric reference (dense Jacobians, SVD null space: mmsgen.analysis.reference), energy
conservation and the constraint residuals."""
from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from mmsgen.core.errors import ValidityWarning
from mmsgen import api

from .agreement import assert_agrees_with_reference

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("families", ROOT / "models" / "families.py")
families = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(families)

# one of each kind of row and tree: wheels on a steered fork, a redundant set on rigid axles, a
# skate, and the snakeboard's skates on turning platforms (the toroidal tyre and the suspended
# fork share the bicycle's code); the rolling disc is left to test_disc: its frame does
# not spin, so the reference's rates differ by the spin (that test corrects them), and auto
# already reduces it by the tree
CONTACT_ONLY = ["bicycle_benchmark", "cart4", "chaplygin_sleigh", "snakeboard"]
REDUNDANT = {"cart4", "snakeboard"}     # lambda not unique: C^T lambda compared


def tree_compiled(path):
    model = api.load(path)
    gen = api.generate(model, reduction="tree")
    assert gen.meta["reduction"] == "tree"
    return api.compile(gen, model)


@pytest.fixture(scope="module")
def family_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("families")
    (d / "bicycle_trailers_2.yaml").write_text(families.trailers(2))
    (d / "snake_3.yaml").write_text(families.snake(3))
    (d / "manipulator_4.yaml").write_text(families.manipulator(4))
    return d


def random_states(cm, rng, count, speed=2.0, moved=None):
    """Joint angles near nominal (those of ``moved``, a predicate, or all), random independent
    velocities and inputs."""
    model = cm.model
    for _ in range(count):
        vals = {"yaw": rng.uniform(-np.pi, np.pi), "x": rng.normal(), "y": rng.normal()}
        for c in model.coordinates:
            if moved is None or moved(c):
                vals[c] = model.nominal.get(c, 0.0) + rng.uniform(-0.4, 0.4)
        for nm in cm.meta["independent"]:
            vals[nm] = rng.normal() * speed
        yield cm.initial_state(vals), rng.normal(size=cm.nin)


@pytest.mark.parametrize("stem", CONTACT_ONLY)
def test_shipped_models_by_the_tree_agree_with_reference(stem):
    cm = tree_compiled(ROOT / "models" / f"{stem}.yaml")
    redundant = stem in REDUNDANT
    worst = assert_agrees_with_reference(cm, random_states(cm, np.random.default_rng(20), 60),
                                         multipliers=None if redundant else 1e-9,
                                         forces=1e-9 if redundant else None, rhs=1e-9)
    assert worst["states"] == 60


@pytest.mark.parametrize("name", ["bicycle_trailers_2", "snake_3"])
def test_family_members_agree_with_reference(family_dir, name):
    """The angles that leave every wheel on the ground as they are: the hitches' yaw and the wheels'
    (a trailer's drawbar pitch and roll follow the ground: the projection solves them), the snake's yaw
    joints and wheels."""
    cm = tree_compiled(family_dir / f"{name}.yaml")
    moved = re.compile(r"^(h\d+|w\d+|r2|r3|yaw\d+|w[LR]\d+)$").match
    worst = assert_agrees_with_reference(cm, random_states(cm, np.random.default_rng(7), 60, moved=moved),
                                         multipliers=None, forces=1e-9, rhs=1e-9)
    assert worst["states"] == 60


@pytest.mark.parametrize("name, start", [
    ("bicycle_trailers_2", {"V0y": 5.0, "Omega0y": 0.1, "r1dot": 0.2}),      # forward, self-stable
    ("snake_3", {"yaw1": 0.3, "yaw2": -0.2}),
])
def test_family_members_conserve_energy_and_hold_constraints(family_dir, name, start):
    """10 s of free motion, RK4 at 1 ms (issue #20's figure): relative energy drift below 1e-9,
    every holonomic and velocity residual below 1e-10."""
    cm = tree_compiled(family_dir / f"{name}.yaml")
    vals = dict(start)
    if name.startswith("snake"):
        vals.update({nm: 4.0 for nm in cm.meta["independent"]})    # the head's wheels roll forward
    x0 = cm.initial_state(vals)
    run = cm.simulate(x0, 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for nm in cm.meta["holonomic"] + cm.meta["velocity_rows"]:
        assert np.max(np.abs(run[nm])) < 1e-10, nm
    assert np.ptp(run["x"]) + np.ptp(run["y"]) > 1.0         # it went somewhere


def test_a_trailer_off_the_ground_is_put_back_by_its_own_hitch(family_dir):
    """The projection's chart on a tree that grows: each trailer's contacts are brought down by its
    own hitch (pitch b, roll l), never by the bicycle's lean, which the user set. Both trailers are
    tipped by 0.05 rad (the chart once chosen was singular, cond 1e12, and failed from 0.01); the
    state projected is on the ground by the independent reference's contact heights, and the
    bicycle's lean, steer and the hitches' yaw are as given."""
    from mmsgen.core.layout import joint_index
    from mmsgen.derivation.partition import perturb
    from mmsgen.analysis.reference import Reference
    cm = tree_compiled(family_dir / "bicycle_trailers_2.yaml")
    model, p, nq = cm.model, cm.parameters(), cm.meta["sizes"]["NQ"]
    assert cm.meta["free_coordinates"] == ["height", "pitch", "b1", "l1", "b2", "l2"]
    with pytest.raises(api.UsageError, match="'l2' keeps the contacts on the ground"):
        cm.initial_state({"l2": 0.1})          # solved, so not given: said in the user's terms
    x = cm.initial_state({"roll": 0.1, "r1": 0.2, "h1": 0.3, "h2": -0.2, "V0y": 5.0})
    moved = x.copy()
    for fc, step in (("l1", 0.05), ("b2", -0.05), ("l2", 0.05)):
        moved[:nq] = perturb(model, moved[:nq], fc, step)
    ref = Reference(model, independent=cm.meta["independent"])
    assert np.abs(ref.heights(moved)).max() > 1e-2
    back = cm.project(moved, p)
    assert np.abs(ref.heights(back)).max() < 1e-12
    named = dict(zip(cm.outputs, cm.named_outputs(back, p))), dict(zip(cm.outputs, cm.named_outputs(x, p)))
    assert abs(named[0]["roll"] - named[1]["roll"]) < 1e-12
    for c in ("r1", "h1", "h2"):
        assert back[joint_index(model.coordinates, c)] == x[joint_index(model.coordinates, c)], c



@pytest.mark.parametrize("name", ["snake_3", "manipulator_4"])
def test_reduced_inertia_by_passes_agrees_with_reference(name, family_dir, tmp_path, monkeypatch):
    """H^T M H by passes over the tree (mmsgen.derivation.tree_reduction.reduced_inertia_by_passes, the form
    taken from PASSES_FROM degrees of freedom on), forced here on a snake of three modules (rows
    on every module of a chain: without its constraint wrenches the rhs is off by 1e2) and on a
    mobile manipulator (k = 7): the rhs agrees with the independent reference at random states,
    and the constraint forces (the rigid axles' rows are redundant); it is another form than the
    sums over the bodies, the operations differ. On the manipulator a run conserves energy and
    holds the constraints."""
    import mmsgen.derivation.tree_reduction as TR
    path = family_dir / f"{name}.yaml"
    sums = api.generate(api.load(path), reduction="tree").meta["ops"]["rhs"]
    monkeypatch.setenv("MMSGEN_CACHE", str(tmp_path / "cache"))     # the forced form stays out of the shared cache
    monkeypatch.setattr(TR, "PASSES_FROM", 0)
    cm = tree_compiled(path)
    assert cm.meta["ops"]["rhs"] != sums
    moved = re.compile(r"^(yaw\d+|w[LR]\d+|a\d+)$").match
    worst = assert_agrees_with_reference(cm, random_states(cm, np.random.default_rng(11), 30, moved=moved),
                                         multipliers=None, forces=1e-9, rhs=1e-9)
    assert worst["states"] == 30
    if name != "manipulator_4":
        return
    assert len(cm.meta["independent"]) == 7
    vals = {c: 0.3 * (-1) ** i for i, c in enumerate(c for c in cm.model.coordinates if c.startswith("a"))}
    # the robot falls and its light links whip round: 1 s at 0.1 ms for RK4's error to be below the check
    with pytest.warns(ValidityWarning, match='stops being physics'):   # a falling robot may leave its contacts' validity
        run = cm.simulate(cm.initial_state(vals | {nm: 0.2 for nm in cm.meta["independent"]}), 1.0, 1e-4, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for nm in cm.meta["holonomic"] + cm.meta["velocity_rows"]:
        assert np.max(np.abs(run[nm])) < 1e-10, nm


def test_operations_grow_by_the_same_amount_per_unit(family_dir, tmp_path):
    """The rhs of the tree reduction is linear in the bodies: one more trailer, or one more snake
    module, adds the same number of operations each time (issue #20)."""
    def ops(text, name):
        path = tmp_path / f"{name}.yaml"
        path.write_text(text)
        return api.generate(api.load(path), reduction="tree").meta["ops"]["rhs"]
    t = [ops(families.trailers(n), f"bicycle_trailers_{n}") for n in (1, 2, 3)]
    s = [ops(families.snake(n), f"snake_{n}") for n in (4, 5, 6)]    # from 4 on: the 2-module one differs
    assert t[1] - t[0] > 0 and abs((t[2] - t[1]) - (t[1] - t[0])) <= 0.01 * (t[1] - t[0])
    assert abs((s[2] - s[1]) - (s[1] - s[0])) <= 0.02 * (s[1] - s[0])


def test_reduction_is_named_and_checked(bike):
    """auto keeps the dense reduction for a handful of bodies (the bicycle's 884 operations), the
    metadata says which one a file was made with, and an unknown one is refused."""
    assert bike.meta["reduction"] == "dense"
    with pytest.raises(api.UsageError):
        api.generate(bike.model, reduction="sparse")


def test_a_vanishing_pivot_without_fallback_is_named_as_such(bike):
    """Above 64 velocities the tree alone reduces a model, with no solve of (9)-(10) to fall back
    on: MMS_ERR_SINGULAR then says that the chart failed, not that the mechanics is singular, and
    what to do; a model with the fallback keeps the status's own text."""
    from mmsgen.core.interface import STATUS, Interface
    singular = STATUS["MMS_ERR_SINGULAR"]
    assert api.status_text(singular, bike.meta) == api.status_text(singular) == api.status_text(singular, bike.interface)
    assert bike.interface.has_chart_fallback
    tree_only = {**bike.meta, "functions": [f for f in bike.meta["functions"] if f["name"] != "motion_terms"]}
    text = api.status_text(singular, tree_only)
    assert not Interface.from_json(tree_only).has_chart_fallback and api.status_text(singular, Interface.from_json(tree_only)) == text
    assert "V0y, Omega0y, r1dot do not determine the others" in text and "--reduction dense" in text
    assert "the mechanics is singular" not in text


def test_the_tree_alone_as_above_64_velocities(family_dir, monkeypatch):
    """What a model above 64 velocities gets, on two trailers (the threshold lowered, the cache
    left alone): no Jacobians, no assembled M, no solve of (9)-(10), and the heights' Jacobian by
    central differences in the C. That Jacobian agrees with differences taken here from the
    residuals and mmsgen.derivation.partition.perturb (the projection's own moves, written in Python); the
    projection brings a displaced state back onto the ground; 2 s conserve energy."""
    from mmsgen.derivation import tree_reduction
    from mmsgen.derivation.partition import perturb
    monkeypatch.setattr(tree_reduction, "TREE_ONLY_ABOVE", 8)
    model = api.load(family_dir / "bicycle_trailers_2.yaml")
    gen = api.generate(model, use_cache=False)
    names = {f["name"] for f in gen.meta["functions"]}
    assert gen.meta["reduction"] == "tree" and "motion_terms" not in names and not gen.interface.has_chart_fallback
    assert "by central differences" in gen.source.read_text()
    cm = api.compile(gen, model)
    p = cm.parameters()
    x = cm.initial_state({"V0y": 5.0, "Omega0y": 0.1, "h1": 0.2, "h2": -0.3})
    free, nq = cm.meta["free_coordinates"], cm.meta["sizes"]["NQ"]
    assert {"b1", "l1", "l2"} <= set(free)       # joint coordinates among them: the trailers touch down
    h, J = cm.holonomic_jacobian(x, p)
    ref = np.zeros_like(J)
    for k, fc in enumerate(free):
        hs = []
        for step in (1e-6, -1e-6):
            z = x.copy()
            z[:nq] = perturb(model, x[:nq], fc, step)
            hs.append(cm.residuals(z, p)[0])
        ref[:, k] = (hs[0] - hs[1]) / 2e-6
    assert np.abs(J - ref).max() < 1e-8 * max(1.0, np.abs(ref).max())
    moved = x.copy()
    moved[:nq] = perturb(model, x[:nq], "l2", 1e-3)           # the second trailer rolled off the ground
    assert np.abs(cm.residuals(moved, p)[0]).max() > 1e-4
    assert np.abs(cm.residuals(cm.project(moved, p), p)[0]).max() < 1e-12
    E = cm.simulate(x, 2.0, 1e-3, "rk4")["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
