"""`mmsgen fmu`: the FMI 2.0 FMU, checked by a client nobody here wrote (FMPy, from the Python
registry): its validation of the archive and description, and its own simulation loops for Model
Exchange (FMPy's CVode) and Co-Simulation, against `mmsgen simulate`'s CSV."""
from __future__ import annotations

import subprocess
import sys
import zipfile

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from mmsgen import api  # noqa: E402
from mmsgen.export import fmu as F  # noqa: E402

from .conftest import MODELS, ROOT  # noqa: E402

SHIPPED = sorted(p.stem for p in MODELS.glob("*.yaml"))
FREE = {"V0y": 4.6, "Omega0y": 0.5}            # scenarios/free_bicycle.yaml
START = {f"initial.{k}": v for k, v in FREE.items()}


def mmsgen(*args):
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    made = {}
    root = tmp_path_factory.mktemp("fmu")

    def get(stem):
        if stem not in made:
            path = root / f"{stem}.fmu"
            r = mmsgen("fmu", str(MODELS / f"{stem}.yaml"), "-o", str(path), "-q")
            assert r.returncode == 0, r.stderr
            made[stem] = path
        return made[stem]
    return get


def read_csv(path):
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(names)}


@pytest.fixture(scope="session")
def bike_model():
    return api.load(MODELS / "bicycle_benchmark.yaml")


@pytest.mark.parametrize("stem", SHIPPED)
def test_fmpy_validates_the_fmu_of_every_shipped_model(fmus, stem):
    path = fmus(stem)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    model = api.load(MODELS / f"{stem}.yaml")
    by_name = {v.name: v for v in md.modelVariables}
    for p in model.parameters:                  # every parameter, with its default and unit
        v = by_name[p.name]
        assert v.causality == "parameter" and float(v.start) == pytest.approx(p.default, rel=1e-15)
        assert (v.unit or "") == (p.unit or "")
    gen = api.generate(model)
    for n in gen.meta["inputs"]:
        assert by_name[n].causality == "input"
    for n in gen.meta["outputs"] + gen.meta["lambdas"] + [f"normal_{c.name}" for c in model.contacts]:
        assert by_name[n].causality == "output"
    states = [v for v in md.modelVariables if v.name.startswith("state.")]
    assert [v.name for v in states] == [f"state.{n}" for n in gen.meta["states"]]
    assert len(md.derivatives) == len(states)
    # issue 36, item 18: structured names, so no scalar is also a record (the output x and x.pos_x)
    records = {v.name.removeprefix("der(").split(".")[0] for v in md.modelVariables if "." in v.name}
    assert not records & set(by_name), records & set(by_name)
    # item 19: the model's own descriptions and units, and the multipliers' units
    for o in model.outputs:
        assert by_name[o.name].description == o.description and (by_name[o.name].unit or "") == (o.unit or "")
    assert all(by_name[n].description for n in gen.meta["outputs"])
    for n, doc in zip(gen.meta["lambdas"], gen.meta["lambda_doc"]):
        unit = by_name[n].unit or ""
        assert unit == ("" if "coupling" in doc else "N m" if doc.startswith("moment") else "N"), (n, unit, doc)
    assert md.modelExchange is not None and md.coSimulation is not None
    # both interfaces run in FMPy's own loops
    for kind in ("ModelExchange", "CoSimulation"):
        r = simulate_fmu(str(path), fmi_type=kind, stop_time=0.05, output_interval=0.01)
        assert np.unique(r["time"]).size == 6       # Model Exchange: also a row each side of an event


def run_csv(tmp_path, *extra):
    out = tmp_path / "run.csv"
    r = mmsgen("simulate", str(MODELS / "bicycle_benchmark.yaml"), "--duration", "10", "--dt", "0.005",
               "-i", "V0y=4.6", "-i", "Omega0y=0.5", "-o", str(out), "-q", *extra)
    assert r.returncode == 0, r.stderr
    return read_csv(out)


def states_of(result, names):
    return np.column_stack([result[f"state.{n}"] for n in names])


@pytest.mark.slow
@pytest.mark.parametrize("stepper,code,tol", [("abm", 1, 1e-9), ("rk4", 0, 1e-9)])
def test_cosimulation_follows_mmsgen_simulate_on_the_free_bicycle(fmus, bike_model, tmp_path, stepper, code, tol):
    names = api.generate(bike_model).meta["states"]
    csv = run_csv(tmp_path, "--stepper", stepper)
    r = simulate_fmu(str(fmus("bicycle_benchmark")), fmi_type="CoSimulation", stop_time=10.0, output_interval=0.005,
                     start_values={**START, "solver.stepper": code}, output=[f"state.{n}" for n in names])
    assert np.allclose(r["time"], csv["t"], rtol=0, atol=1e-12)
    diff = np.max(np.abs(states_of(r, names) - np.column_stack([csv[n] for n in names])))
    assert diff < tol, diff


@pytest.mark.slow
def test_both_interfaces_agree_with_error_controlled_mmsgen_and_a_parameter_changed_in_fmpy(fmus, bike_model,
                                                                                               tmp_path):
    names = api.generate(bike_model).meta["states"]
    csv = run_csv(tmp_path, "--rtol", "1e-12", "-p", "mR=3")
    ref = np.column_stack([csv[n] for n in names])
    outputs = [f"state.{n}" for n in names] + ["energy", "normal_rear", "normal_front", "roll"]
    me = simulate_fmu(str(fmus("bicycle_benchmark")), fmi_type="ModelExchange", stop_time=10.0,
                      output_interval=0.005, relative_tolerance=1e-12, start_values={**START, "mR": 3.0},
                      output=outputs)
    cs = simulate_fmu(str(fmus("bicycle_benchmark")), fmi_type="CoSimulation", stop_time=10.0, output_interval=0.005,
                      start_values={**START, "mR": 3.0, "solver.stepper": 2, "solver.rtol": 1e-12,
                                    "solver.atol": 1e-12}, output=outputs)
    default = run_csv(tmp_path, "--rtol", "1e-12")
    assert np.max(np.abs(np.column_stack([default[n] for n in names]) - ref)) > 1e-2   # mR matters
    for r in (me, cs):
        assert np.max(np.abs(states_of(r, names) - ref)) < 1e-9
        for col in ("energy", "normal_rear", "normal_front", "roll"):
            assert np.max(np.abs(r[col] - csv[col])) < 1e-9 * np.max(np.abs(csv[col])), col


@pytest.mark.slow
def test_the_fmus_outputs_are_the_csvs_columns_at_the_same_states(fmus, bike_model, tmp_path):
    """The normal forces are computed in the FMU's C (lambda . up with up from the quaternion) and
    in Python (mmsgen.runtime.events.contact_forces): two codes, the same numbers."""
    gen = api.generate(bike_model)
    csv = run_csv(tmp_path, "--stepper", "abm")
    cols = gen.meta["outputs"] + gen.meta["lambdas"] + ["normal_rear", "normal_front", "energy", "kinetic",
                                                         "potential"]
    r = simulate_fmu(str(fmus("bicycle_benchmark")), fmi_type="CoSimulation", stop_time=10.0, output_interval=0.005,
                     start_values={**START, "solver.stepper": 1}, output=cols)
    for c in cols:
        scale = max(np.max(np.abs(csv[c])), 1.0)
        assert np.max(np.abs(r[c] - csv[c])) < 1e-11 * scale, c


def test_a_failure_is_an_fmi_error_with_its_cause_and_nothing_silent(fmus):
    path = str(fmus("bicycle_benchmark"))
    said = []

    def logger(env, name, status, category, message):
        said.append((status, category.decode(), message.decode()))
    with pytest.raises(Exception):
        simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.1, start_values={"mR": -1.0}, logger=logger)
    assert any("the parameters" in m and "not physical" in m for _, _, m in said), said
    said.clear()
    # the bicycle at 0.5 m/s falls: the step where a contact starts pulling on the ground is a
    # warning naming lift-off and its time, as `mmsgen simulate` warns (at 1.9596 s there), in
    # both interfaces
    for kind in ("CoSimulation", "ModelExchange"):
        said.clear()
        r = simulate_fmu(path, fmi_type=kind, stop_time=3.0, output_interval=0.01, logger=logger,
                         start_values={"initial.V0y": 0.5, "initial.Omega0y": 0.05, "solver.stepper": 2},
                         output=["normal_rear", "normal_front"], relative_tolerance=1e-10)
        warned = [m for status, _, m in said if status == 1 and "lift-off" in m]
        assert len(warned) == 1, (kind, said)
        k = int(np.argmax((r["normal_rear"] < 0) | (r["normal_front"] < 0)))
        assert f"to {r['time'][k]:.10g} s" in warned[0], (kind, warned, r["time"][k])


def test_a_redundant_set_is_said_not_judged_rather_than_warned(fmus):
    """The four-bar cart's wheels are a redundant set: the reported normal forces are one sharing
    among many (one of them below zero at rest, while `mmsgen simulate` finds a sharing where all
    push), so the FMU says once that it does not judge lift-off there, and warns nothing."""
    said = []

    def logger(env, name, status, category, message):
        said.append((status, category.decode(), message.decode()))
    r = simulate_fmu(str(fmus("fourbar_cart")), fmi_type="CoSimulation", stop_time=0.05, output_interval=0.01,
                     logger=logger, debug_logging=True, output=["normal_rl"])
    assert np.min(r["normal_rl"]) < 0                       # the sharing reported: not a lift-off
    assert not [m for status, _, m in said if status != 0], said
    assert sum("lift-off is not judged for the contacts rl, rr, fl, fr" in m for _, _, m in said) == 1, said


def test_the_archive_is_the_same_on_every_build_but_for_the_binary(bike_model):
    gen = api.generate(bike_model)
    a = F.fmu_entries(gen, bike_model, binary=False)
    b = F.fmu_entries(gen, bike_model, binary=False)
    assert a == b
    assert F.archive(a) == F.archive(b)
    assert set(a) == {"modelDescription.xml", "sources/bicycle_benchmark.c", "sources/bicycle_benchmark.h",
                      "sources/bicycle_benchmark_fmi2.c"}
    c = F.fmu_entries(gen, bike_model, start={"mR": 3.0}, binary=False)
    assert c["modelDescription.xml"] != a["modelDescription.xml"]       # another FMU: another GUID too
    guid = [line for line in a["modelDescription.xml"].decode().splitlines() if "guid=" in line]
    assert guid and guid[0] not in c["modelDescription.xml"].decode()


def test_the_sources_in_the_fmu_build_by_themselves(fmus, tmp_path):
    """A user with the FMU alone rebuilds its binary from sources/ with strict warnings."""
    with zipfile.ZipFile(fmus("rolling_disc")) as z:
        z.extractall(tmp_path)
    src = tmp_path / "sources"
    r = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fPIC", "-shared",
                        *map(str, sorted(src.glob("*.c"))), "-lm", "-o", str(tmp_path / "again.so")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_fmu_command_errors_are_one_line_and_exit_2(tmp_path):
    foreign = tmp_path / "mine.fmu"
    foreign.write_text("not an FMU")
    r = mmsgen("fmu", str(MODELS / "rolling_disc.yaml"), "-o", str(foreign))
    assert r.returncode == 2 and "not an FMU written by mmsgen" in r.stderr and "Traceback" not in r.stderr
    assert foreign.read_text() == "not an FMU"
    r = mmsgen("fmu", str(MODELS / "rolling_disc.yaml"), "-o", str(tmp_path / "d.fmu"), "-p", "m=-1")
    assert r.returncode == 2 and "mass must be positive" in r.stderr
    r = mmsgen("fmu", str(MODELS / "rolling_disc.yaml"), "-o", str(tmp_path / "d.fmu"), "-p", "nope=1")
    assert r.returncode == 2 and "unknown parameter" in r.stderr


LOGGED: list = []


def module_logger(env, name, status, category, message):
    """A logger that lives as long as the module: FMPy's C logger proxy keeps the last logger given
    in one static, so a logger that is garbage after its run (a lambda) is called by the next run
    that logs, with FMPy's default callbacks, and the process crashes (FMPy's, not the FMU's)."""
    LOGGED.append(message.decode() if isinstance(message, bytes) else str(message))


@pytest.mark.parametrize("step, words", [(1e-9, "more than 1000000"), (1e-12, "more than 1000000"),
                                         (float("inf"), "solver.step in [0, 1e6]")])
def test_a_sub_step_too_small_is_an_error_at_once_never_a_hang_or_a_coarse_step(fmus, step, words):
    """solver.step = 1e-9 with a 1 s communication step hung the host for minutes; below 5e-10 the
    count overflowed an int (undefined behaviour) and one coarse step was taken with OK."""
    import time
    LOGGED.clear()
    t0 = time.perf_counter()
    with pytest.raises(Exception, match="fmi2|Error|error"):
        simulate_fmu(str(fmus("rolling_disc")), stop_time=1.0, output_interval=1.0, fmi_type="CoSimulation",
                     start_values={"solver.step": step, "initial.Omega0z": 20.0}, logger=module_logger)
    assert time.perf_counter() - t0 < 20
    assert any(words in m for m in LOGGED), LOGGED


def test_an_fmu_refuses_a_parameter_beyond_the_loaders_bound(fmus):
    """m = 1e300 initialised: prepare refuses it (the loader's |value| <= 1e6), an error, not a run;
    likewise an initial value of 1e299."""
    for start, words in (({"m": 1e300}, "not physical"), ({"initial.x": 1e299}, "the initial state")):
        LOGGED.clear()
        with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
            simulate_fmu(str(fmus("rolling_disc")), stop_time=0.1, output_interval=0.05,
                         start_values={**start, "initial.Omega0z": 20.0}, logger=module_logger)
        assert any(words in m for m in LOGGED), LOGGED


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "two_wheeled_robot"])
def test_directional_derivatives_of_an_fmu_with_jacobians(stem, tmp_path):
    """`mmsgen fmu --jacobians`: providesDirectionalDerivative, and FMPy's fmi2GetDirectionalDerivative
    of every state derivative and output along random directions of the states and inputs agrees
    with central differences of the FMU's own fmi2GetDerivatives and fmi2GetReal (1e-8 of their scale); without
    --jacobians the FMU does not offer them."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model
    path = tmp_path / f"{stem}.fmu"
    r = mmsgen("fmu", str(MODELS / f"{stem}.yaml"), "-o", str(path), "--jacobians", "-q")
    assert r.returncode == 0, r.stderr
    md = read_model_description(str(path))
    assert md.modelExchange.providesDirectionalDerivative
    assert validate_fmu(str(path)) == []
    vr = {v.name: v.valueReference for v in md.modelVariables}
    states = [v.valueReference for v in md.modelVariables if v.name.startswith("state.")]
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    ders = [v.valueReference for v in md.modelVariables if v.name.startswith("der(")]
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.modelExchange.modelIdentifier,
                    instanceName="d")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    start = {n: v for n, v in (("initial.V0y", 4.0), ("initial.Omega0y", 0.3)) if n in vr}
    if start:
        fmu.setReal([vr[n] for n in start], list(start.values()))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    import ctypes
    n = len(states)
    buf = (ctypes.c_double * n)()
    fmu.getContinuousStates(buf, n)
    x0 = np.array(buf[:])
    rng = np.random.default_rng(7)
    u0 = 0.2 * rng.standard_normal(len(inputs))
    if inputs:
        fmu.setReal(inputs, list(u0))

    def values(x, u):
        fmu.setContinuousStates((ctypes.c_double * n)(*x), n)
        if inputs:
            fmu.setReal(inputs, list(u))
        fmu.getDerivatives(buf, n)
        return np.concatenate([np.array(buf[:]), np.array(fmu.getReal(outputs))])
    for _ in range(3):
        dx, du = rng.standard_normal(len(states)), rng.standard_normal(len(inputs))
        values(x0, u0)
        got = np.array(fmu.getDirectionalDerivative(ders + outputs, states + inputs, list(dx) + list(du)))
        eps = 1e-6
        fd = (values(x0 + eps * dx, u0 + eps * du) - values(x0 - eps * dx, u0 - eps * du)) / (2 * eps)
        assert np.abs(got - fd).max() < 1e-8 * (1 + np.abs(fd).max()), np.abs(got - fd).max()
    fmu.terminate()
    fmu.freeInstance()
    r = mmsgen("fmu", str(MODELS / f"{stem}.yaml"), "-o", str(tmp_path / "plain.fmu"), "-q")
    assert r.returncode == 0 and not read_model_description(str(tmp_path / "plain.fmu")).modelExchange.providesDirectionalDerivative


def test_the_default_experiment_carries_the_tolerance_a_master_should_use(fmus, bike_model, tmp_path):
    """FMPy's Model Exchange run with nothing but the FMU's own DefaultExperiment (issue 36, item
    20): its tolerance, 1e-10, keeps the free bicycle's roll on the error-controlled C's to 1e-6
    over 10 s (FMPy's own default, 1e-5, was 1.2e-3 rad off)."""
    path = str(fmus("bicycle_benchmark"))
    assert read_model_description(path).defaultExperiment.tolerance == "1e-10"
    csv = run_csv(tmp_path, "--rtol", "1e-12")
    me = simulate_fmu(path, fmi_type="ModelExchange", output_interval=0.005, start_values=START, output=["roll"])
    roll = np.interp(csv["t"], me["time"], me["roll"])      # FMPy adds a row at each event
    assert np.max(np.abs(roll - csv["roll"])) < 1e-6
