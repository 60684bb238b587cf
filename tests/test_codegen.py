"""Generated code as a product: warning-free strict C99 (and C++), goldens that are never stale,
byte-identical output under any hash seed, no heap and no I/O."""
from __future__ import annotations

import difflib
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from mmsgen import api
from mmsgen.codegen.emit import c_identifier_upper

from .conftest import MODELS, ROOT

STEMS = sorted(p.stem for p in MODELS.glob("*.yaml"))
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2"]


@pytest.mark.parametrize("stem", STEMS)
def test_golden_files_are_current(stem):
    """generated/<model>/ is exactly what `mmsgen generate` emits now."""
    gen = api.generate(api.load(MODELS / f"{stem}.yaml"))
    for ext in ("h", "c"):
        golden = ROOT / "generated" / stem / f"{stem}.{ext}"
        fresh = (gen.directory / f"{stem}.{ext}").read_text()
        assert golden.exists(), f"missing {golden}: run `make generated`"
        old = golden.read_text()
        if old != fresh:
            diff = "".join(list(difflib.unified_diff(old.splitlines(True), fresh.splitlines(True),
                                                     str(golden), "mmsgen generate"))[:80])
            pytest.fail(f"{golden} is stale; update with `make generated`:\n{diff}")


@pytest.mark.parametrize("stem", STEMS)
def test_strict_compile(stem, tmp_path):
    cc = shutil.which("gcc") or shutil.which("cc")
    src = ROOT / "generated" / stem / f"{stem}.c"
    obj = tmp_path / f"{stem}.o"
    res = subprocess.run([cc, *STRICT, "-c", str(src), "-o", str(obj)], capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr, res.stderr
    gxx = shutil.which("g++")
    if gxx:  # the header is valid C++ too (extern "C"), and the source compiles as C++
        res = subprocess.run([gxx, "-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "-fsyntax-only",
                              str(src)], capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
    # only libm (and nothing that allocates or prints) is left undefined
    nm = shutil.which("nm")
    if nm:
        undefined = subprocess.run([nm, "-u", str(obj)], capture_output=True, text=True).stdout.split()
        names = {u for u in undefined if u not in ("U",)}
        allowed = {"sin", "cos", "tan", "atan2", "sqrt", "fabs", "asin", "acos", "atan", "exp", "log", "pow",
                   "sincos",                          # gcc fuses sin and cos of one angle (libm)
                   "memcpy", "memmove", "memset"}     # emitted by gcc for copy loops (even freestanding)
        assert names <= allowed, names - allowed


def test_generation_is_byte_identical_across_hash_seeds(tmp_path):
    outputs = []
    for seed in ("0", "1", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed, MMSGEN_CACHE=str(tmp_path / f"cache{seed}"))
        out = tmp_path / f"out{seed}"
        res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "generate", str(MODELS / "bicycle_benchmark.yaml"),
                              "-o", str(out), "-q"], env=env, capture_output=True, text=True, cwd=ROOT)
        assert res.returncode == 0, res.stderr
        outputs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outputs[0] == outputs[1] == outputs[2]
    assert set(outputs[0]) == {"bicycle_benchmark.c", "bicycle_benchmark.h", ".mmsgen-manifest.json"}


@pytest.mark.parametrize("core", ["Prescott", "Haswell"])
def test_generation_is_byte_identical_across_blas_kernels(core, tmp_path):
    """The derivation solves for its generic configuration numerically (BLAS and LAPACK, whose
    kernels round differently from one CPU to another): forced onto other kernels of the OpenBLAS
    numpy ships (OPENBLAS_CORETYPE), the C of models whose contacts are solved in different ways
    (two contacts, a rider's saddle, four wheels) is the committed C, byte for byte."""
    for stem in ("bicycle_rider_lean", "car_ackermann"):
        env = dict(os.environ, OPENBLAS_CORETYPE=core, MMSGEN_CACHE=str(tmp_path / "cache"))
        out = tmp_path / stem
        res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "generate", str(MODELS / f"{stem}.yaml"),
                              "-o", str(out), "-q"], env=env, capture_output=True, text=True, cwd=ROOT)
        assert res.returncode == 0, res.stderr
        assert (out / f"{stem}.c").read_bytes() == (ROOT / "generated" / stem / f"{stem}.c").read_bytes()


def test_header_documents_every_index():
    h = (ROOT / "generated" / "bicycle_benchmark" / "bicycle_benchmark.h").read_text()
    for name in ("BICYCLE_BENCHMARK_X_V0Y", "BICYCLE_BENCHMARK_P_LAMBDA", "BICYCLE_BENCHMARK_U_TAU_R1",
                 "BICYCLE_BENCHMARK_Y_STEER", "BICYCLE_BENCHMARK_Y_PSI2", "BICYCLE_BENCHMARK_NX 19", "BICYCLE_BENCHMARK_ND 6", "BICYCLE_BENCHMARK_X_R3DOT",
                 "BICYCLE_BENCHMARK_ERR_SINGULAR", "bicycle_benchmark_abm_state"):
        assert name in h, name
    assert "sha256: " in h and "generated by mmsgen" in h
    c = (ROOT / "generated" / "bicycle_benchmark" / "bicycle_benchmark.c").read_text()
    for forbidden in ("malloc", "printf", "time("):
        assert forbidden not in c
    # no hidden state: a static variable that is not const (static functions and tables are fine)
    assert not re.search(r"\bstatic\s+(?!const\b)(?:inline\s+)?(?:\w+_real|double|float|int|long)\s+\w+\s*(?:=|;|\[)", c)


def test_fold_parameters_matches_runtime_parameters(bike):
    """--fold-parameters bakes the defaults in; the dynamics are the same to rounding, and the rhs
    costs no more operations than with parameters at run time."""
    import numpy as np
    model = api.load(MODELS / "bicycle_benchmark.yaml")
    folded = api.compile(api.generate(model, fold_parameters=True, prefix="bike_folded"), model)
    src = folded.gen.source.read_text()
    rhs = src[src.index("int bike_folded_rhs("):src.index("int bike_folded_dynamics(")]
    assert "= pw[" not in rhs and "(void)pw;" in rhs      # the rhs reads no parameter at all
    # the values are printed where the workspace was read: folding never costs an operation
    assert folded.gen.meta["ops"]["rhs"] <= bike.gen.meta["ops"]["rhs"]
    rng = np.random.default_rng(5)
    for _ in range(50):
        x = bike.initial_state({"V0y": rng.normal() * 3, "Omega0y": rng.normal(), "roll": rng.uniform(-0.5, 0.5),
                                "r1": rng.uniform(-0.8, 0.8), "r1dot": rng.normal()})
        u = rng.normal(size=3)
        a, b = folded.rhs(x, u, folded.parameters()), bike.rhs(x, u, bike.parameters())
        assert np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))) < 1e-12


def test_static_choices_do_not_depend_on_rounding():
    """The LU pivots and the kept constraint rows are chosen from numbers at a sample
    configuration; equal candidates (symmetric supports, equivalent rows) must be decided by their
    index, not by the last bits, which differ between BLAS builds: perturbing every value by
    1e-13 relative changes nothing."""
    from mmsgen.derivation.partition import independent_rows, kinematics, sample_configuration
    from mmsgen.derivation.reduction import choose_pivots
    rng = np.random.default_rng(0)
    tie = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 1.0], [0.0, 1.0, 1.0]])
    base = choose_pivots(tie, tie != 0)
    for _ in range(20):
        assert choose_pivots(tie * (1 + 1e-13 * rng.normal(size=tie.shape)), tie != 0) == base
    for stem in ("cart4", "two_wheeled_robot", "snakeboard", "chaplygin_sleigh"):
        model = api.load(MODELS / f"{stem}.yaml")
        kin = kinematics(model)
        C = kin.rows_at(*sample_configuration(model, kin))
        kept = independent_rows(C)
        for _ in range(20):
            assert independent_rows(C * (1 + 1e-13 * rng.normal(size=C.shape))) == kept, stem


def test_operations_by_section_add_up(bike):
    """make bench's per-section count of the rhs covers every emitted operation once."""
    meta = bike.meta
    for fn, sections in meta["section_ops"].items():
        assert sum(sections.values()) == meta["ops"][fn], fn
    assert any(k.startswith("body wrenches") and v > 0 for k, v in meta["section_ops"]["rhs"].items())


def test_collected_factors_keep_the_value_and_never_cost_more():
    """The factor collection after CSE rewrites sums of products; at random points the rewritten
    expressions equal the originals, and their operation count is never higher."""
    import sympy as sp
    from mmsgen.derivation.cse import _factored, _ops
    rng = np.random.default_rng(7)
    syms = sp.symbols("a b c d e f", real=True)
    for _ in range(200):
        terms = []
        for _ in range(int(rng.integers(2, 7))):
            k = int(rng.integers(1, 4))
            factors = [syms[int(i)] for i in rng.integers(0, len(syms), k)]
            terms.append(float(rng.choice([-2.0, -1.0, 1.0, 0.5])) * sp.Mul(*factors))
        e = sp.Add(*terms)
        f = _factored(e)
        assert _ops(f) <= _ops(e)
        point = {s: float(v) for s, v in zip(syms, rng.normal(size=len(syms)))}
        assert abs(float(f.subs(point)) - float(e.subs(point))) <= 1e-12 * (1 + abs(float(e.subs(point))))


def test_lu_keeps_exact_cancellations_exact():
    """Two rows that share a factor (a wheel's Omega_z + rdot): after eliminating the first, the
    second row's entry in that factor's other column is exactly zero, and the symbolic solve equals
    numpy's at random values."""
    import sympy as sp
    from mmsgen.derivation import reduction as red
    from mmsgen.derivation.symbolic import Scope
    px, py, q, r_, s_ = sp.symbols("px py q r s", real=True)
    # unknowns (x0, x1, x2); rows: px (x1 + x2) + q x0, -py (x1 + x2) + x0, r x0 + s x1 + x2
    C = [[q, px, px], [1, -py, -py], [r_, s_, 1]]
    scope = Scope()
    lu = red.lu_factor(scope, C, [0, 1, 2], [2, 0, 1])   # x2 first, through px
    assert lu.U[1][2] == 0                                # -py - (-py / px) px: no fill entry
    b = [sp.Symbol(f"b{i}", real=True) for i in range(3)]
    x = red.lu_solve(scope, lu, b, "t")
    rng = np.random.default_rng(3)
    for _ in range(20):
        vals = dict(zip((px, py, q, r_, s_), rng.normal(size=5)))
        bv = rng.normal(size=3)
        num = scope.numeric(x, [px, py, q, r_, s_] + b)(*vals.values(), *bv)
        A = np.array([[float(sp.sympify(c).subs(vals)) for c in row] for row in C])
        assert np.allclose(num, np.linalg.solve(A, bv), rtol=1e-9, atol=1e-9)


def test_finiteness_sum_covers_every_output_once_in_a_shallow_tree():
    """The single finiteness test is only as good as its sum: every output exactly once, and the
    additions paired so that their depth grows as log2(n) (C99 guarantees 63 nested parentheses)."""
    import math
    import re

    from mmsgen.codegen.emit import finiteness_sum
    for n in list(range(1, 20)) + [64, 100, 137]:
        expr = finiteness_sum(n)
        assert sorted(int(k) for k in re.findall(r"out(\d+)_", expr)) == list(range(n))
        assert expr.count("+") == n - 1
        depth = deepest = 0
        for ch in expr:
            depth += {"(": 1, ")": -1}.get(ch, 0)
            deepest = max(deepest, depth)
        assert depth == 0 and deepest <= math.ceil(math.log2(n)), (n, expr)
        values = [float(k + 1) for k in range(n)]
        assert eval(re.sub(r"out(\d+)_", r"values[\1]", expr)) == sum(values)


def test_fold_parameters_cancels_the_terms_of_zero_and_unit_values():
    """cart4 has parameters whose defaults are 0 or 1: folded, the terms they cancel vanish (fewer
    operations than at run time) and the state derivative stays the same to rounding."""
    from .conftest import compiled
    runtime = compiled("cart4")
    model = api.load(MODELS / "cart4.yaml")
    folded = api.compile(api.generate(model, fold_parameters=True, prefix="cart4_folded"), model)
    assert folded.gen.meta["ops"]["rhs"] < runtime.gen.meta["ops"]["rhs"]
    rng = np.random.default_rng(8)
    x0 = runtime.initial_state({v: 1.0 for v in runtime.meta["independent"][:2]})
    for _ in range(20):
        x = x0.copy()
        x[7 + model.n_joints:] += rng.normal(size=len(x) - 7 - model.n_joints)
        u = rng.normal(size=runtime.nin)
        a, b = folded.rhs(x, u, folded.parameters()), runtime.rhs(x, u, runtime.parameters())
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(b)))


def test_cffi_declarations_are_the_headers_for_both_real_types(bike):
    """The cffi declarations are read from the emitted header itself: every prototype the header
    declares is declared, in the header's real type; a float build loads and runs through the same
    numpy API as the double one and agrees with it to float precision."""
    from mmsgen.runtime.build import cdef_from_header
    for real in ("double", "float"):
        gen = api.generate(bike.model, real=real)
        header = gen.header.read_text()
        cdef = cdef_from_header(header)
        assert f"typedef {real} {gen.prefix}_real;" in cdef
        declared = set(re.findall(rf"\b({gen.prefix}_\w+)\(", re.sub(r"/\*.*?\*/", "", header, flags=re.S)))
        assert declared and declared == set(re.findall(rf"\b({gen.prefix}_\w+)\(", cdef))
        assert "#" not in cdef and "extern" not in cdef
    single = api.compile(api.generate(bike.model, real="float"), bike.model)
    assert single.dtype == np.float32 and single.ffi.sizeof(f"{single.prefix}_real") == 4
    p = bike.parameters()
    x = bike.initial_state({"V0y": 4.6, "Omega0y": 0.5, "roll": 0.1, "r1": 0.2}, p)
    u = np.array([0.0, 0.3, 0.0])
    a, b = single.rhs(x, u, p), bike.rhs(x, u, p)
    assert np.max(np.abs(a - b)) / np.max(np.abs(b)) < 1e-4
    assert np.max(np.abs(a - b)) > 0                      # it really computed in float
    run_f = single.simulate(x, 1.0, 1e-3, "rk4", p=p, record=False)["x"]
    run_d = bike.simulate(x, 1.0, 1e-3, "rk4", p=p, record=False)["x"]
    assert np.max(np.abs(run_f[-1] - run_d[-1])) < 1e-3
    (xd,), status = single.batch("rhs", [np.stack([x, x]), u], single.workspace(p))
    assert not status.any() and np.allclose(xd[0], a, rtol=0, atol=0)


@pytest.mark.parametrize("stem", STEMS)
def test_c_indexes_arrays_through_the_headers_macros(stem):
    """The emitted .c reads and writes x, u, p, pw and every named output through the header's
    index macros, never by a literal index, and every such macro is defined in the header (its
    comment there says what the entry is)."""
    c = (ROOT / "generated" / stem / f"{stem}.c").read_text()
    h = (ROOT / "generated" / stem / f"{stem}.h").read_text()
    code = re.sub(r"/\*.*?\*/", "", c, flags=re.S)
    arrays = r"\b(x|u|p|pw|xdot|lambda|y|holonomic|velocity|energy|x_out|x_next|xs)"
    literal = [m.group(0) for m in re.finditer(arrays + r"\[\s*\d+\s*\]", code)
               if not re.search(r"(real_t|_real)\s+\w+\[\s*\d+\s*\]\s*$", code[max(0, m.start() - 40):m.end()])]
    assert not literal, literal[:5]
    prefix = c_identifier_upper(stem)
    used = set(re.findall(rf"\[({prefix}_(?:X|U|P|PW|LAMBDA|CV|HOL|Y|ENERGY)_\w+)\]", code))
    assert used
    defined = set(re.findall(rf"#define ({prefix}_\w+) ", h))
    assert used <= defined, sorted(used - defined)[:5]
