"""Compile emitted C with cffi into an importable module, cached by content hash.

The module is rebuilt only when the C, the header or the compiler flags change; the cache lives in
``$MMSGEN_CACHE`` (default ``~/.cache/mmsgen``).
"""
from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import re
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


def cdef_from_header(header: str) -> str:
    """The cffi declarations of an emitted header, read from the header itself, so they cannot
    disagree with it for either real type: comments and preprocessor lines go, the C++ guard's
    ``extern "C"`` block with them, and each integer macro (``#define <PREFIX>_NX 13``) is replaced
    by its value where a declaration uses it (products such as ``NX * NIN`` evaluated)."""
    text = re.sub(r"/\*.*?\*/", " ", header, flags=re.S)
    macros, kept, skipping = {}, [], []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            directive = s[1:].split()
            word = directive[0] if directive else ""
            if word in ("if", "ifdef", "ifndef"):
                skipping.append(word == "ifdef" and directive[1:] == ["__cplusplus"])
            elif word == "endif":
                skipping.pop()
            elif word == "define" and len(directive) == 3 and re.fullmatch(r"-?\d+", directive[2]):
                macros[directive[1]] = directive[2]
            continue
        if not any(skipping):
            kept.append(line)
    body = "\n".join(kept)
    if macros:
        body = re.sub(r"\b(" + "|".join(map(re.escape, macros)) + r")\b", lambda m: macros[m[1]], body)
    body = re.sub(r"\[\s*(\d+(?:\s*\*\s*\d+)+)\s*\]",
                  lambda m: f"[{math.prod(int(f) for f in m[1].split('*'))}]", body)
    return "\n".join(line for line in body.splitlines() if line.strip())


def build(c_dir: str | Path, meta: dict, extra_flags=(), quiet=True):
    """Compile ``<prefix>.c`` in ``c_dir`` and return the loaded cffi module (``.ffi``, ``.lib``)."""
    c_dir = Path(c_dir)
    prefix = meta["prefix"]
    src, hdr = (c_dir / f"{prefix}.c").read_bytes(), (c_dir / f"{prefix}.h").read_bytes()
    # MMSGEN_CFLAGS: more compiler flags, after the defaults (e.g. -O0 for a quick build while iterating)
    flags = CFLAGS + os.environ.get("MMSGEN_CFLAGS", "").split() + list(extra_flags)
    cdef = cdef_from_header(hdr.decode())
    key = hashlib.sha256(src + b"\0" + hdr + b"\0" + " ".join(flags).encode() + cdef.encode()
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
            ffi.cdef(cdef)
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
