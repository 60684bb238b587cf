"""Compile emitted C with cffi into an importable module, cached by content hash.

The module is rebuilt only when the C, the header or the compiler flags change; the cache lives in
``$MMSGEN_CACHE`` (default ``~/.cache/mmsgen``).
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

import cffi

CFLAGS = ["-O2", "-std=c99", "-fno-strict-aliasing"]


def cache_dir() -> Path:
    path = Path(os.environ.get("MMSGEN_CACHE", Path.home() / ".cache" / "mmsgen"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def cdef_for(meta: dict) -> str:
    """cffi declarations from the same description the header was rendered from."""
    p, s = meta["prefix"], meta["sizes"]
    size = {"x": s["NX"], "u": s["NIN"], "p": s["NP"], "pw": s["NPW"]}
    lines = [f"typedef double {p}_real;", f"void {p}_default_parameters(double p[{s['NP']}]);"]
    for f in meta["functions"]:
        args = ["double t" if a == "t" else f"const double {a}[{size[a]}]" for a in f["args"]]
        args += [f"double {arg}[{n}]" for arg, n in f["outputs"]]
        lines.append(f"int {p}_{f['name']}({', '.join(args)});")
    for f in meta["functions"]:
        if f["name"] in meta.get("batched", ()):
            args = [f"const double *{a}, int {a}_stride" for a in f["args"]]
            args += [f"double *{arg}" for arg, _ in f["outputs"]]
            lines.append(f"int {p}_{f['name']}_batch(int n, {', '.join(args)}, int *status);")
    nx, nin, npar = s["NX"], s["NIN"], s["NPW"]
    lines += [
        f"int {p}_project(const double x[{nx}], const double p[{npar}], double x_out[{nx}]);",
        f"int {p}_rk4_step(const double x[{nx}], const double u[{nin}], const double p[{npar}], double h, double x_next[{nx}]);",
        f"typedef struct {{ double f[4][{nx}]; double h; int count; }} {p}_abm_state;",
        f"void {p}_abm_init({p}_abm_state *s);",
        f"int {p}_abm_step({p}_abm_state *s, const double x[{nx}], const double u[{nin}], const double p[{npar}], double h, double x_next[{nx}]);",
        f"int {p}_integrate({p}_abm_state *s, const double x0[{nx}], const double u[{nin}], const double pw[{npar}], double h, "
        "int steps, int stepper, double *xs, int *done);",
    ]
    if meta.get("has_inputs"):
        lines.append(f"int {p}_simulate(const double x0[{nx}], const double pw[{npar}], double t0, double h, int steps, "
                     "int stepper, double *xs, double *us, int *done);")
    return "\n".join(lines)


def build(c_dir: str | Path, meta: dict, extra_flags=(), quiet=True):
    """Compile ``<prefix>.c`` in ``c_dir`` and return the loaded cffi module (``.ffi``, ``.lib``)."""
    c_dir = Path(c_dir)
    prefix = meta["prefix"]
    src, hdr = (c_dir / f"{prefix}.c").read_bytes(), (c_dir / f"{prefix}.h").read_bytes()
    flags = CFLAGS + list(extra_flags)
    key = hashlib.sha256(src + b"\0" + hdr + b"\0" + " ".join(flags).encode() + cdef_for(meta).encode()
                         + sys.version.encode()).hexdigest()[:16]
    name = f"_mmsgen_{prefix}_{key}"
    target = cache_dir() / "modules" / key
    found = list(target.glob(f"{name}*.so")) if target.exists() else []
    if not found:
        work = Path(tempfile.mkdtemp(prefix="mmsgen-build-"))
        try:
            shutil.copy(c_dir / f"{prefix}.c", work / f"{prefix}.c")
            shutil.copy(c_dir / f"{prefix}.h", work / f"{prefix}.h")
            ffi = cffi.FFI()
            ffi.cdef(cdef_for(meta))
            ffi.set_source(name, f'#include "{prefix}.h"', sources=[str(work / f"{prefix}.c")],
                           include_dirs=[str(work)], extra_compile_args=flags, libraries=["m"])
            if quiet:
                devnull = os.open(os.devnull, os.O_WRONLY)
                saved = os.dup(1), os.dup(2)
                os.dup2(devnull, 1)
                os.dup2(devnull, 2)
            try:
                so = ffi.compile(tmpdir=str(work), verbose=False)
            finally:
                if quiet:
                    os.dup2(saved[0], 1)
                    os.dup2(saved[1], 2)
                    os.close(devnull)
                    os.close(saved[0])
                    os.close(saved[1])
            target.mkdir(parents=True, exist_ok=True)
            tmp = target / (Path(so).name + ".tmp")
            shutil.copy(so, tmp)
            os.replace(tmp, target / Path(so).name)
            found = [target / Path(so).name]
        finally:
            shutil.rmtree(work, ignore_errors=True)
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, str(found[0]))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules[name] = module
    return module
