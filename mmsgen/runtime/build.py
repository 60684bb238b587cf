"""Compile emitted C with cffi into an importable module, cached by content hash.

The module is rebuilt only when the C, the header or the compiler flags change; the cache lives in
``$MMSGEN_CACHE`` (default ``~/.cache/mmsgen``), a private directory (:func:`mmsgen.core.files.private_directory`).
The cache is trusted only after verification: a module is stored under the SHA-256 of its own
bytes (``<name>-<sha>.so``, published by one rename), and is loaded only when its bytes hash to
that name, from a private copy of the bytes just verified, so that a truncated, tampered or
half-written file is rebuilt, never executed.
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

from mmsgen.core.files import FileProblem, cache_dir, read_bounded, sha256

# after Python's own (sysconfig's CFLAGS: -g -O3 ...), so these win: -g0 because the cached module's
# debug information served no one and cost a fifth of gcc's time on a model (MMSGEN_CFLAGS=-g, which
# comes after, brings it back; gcc's code is the same either way)
CFLAGS = ["-O2", "-std=c99", "-fno-strict-aliasing", "-g0"]


MAX_MODULE_BYTES = 64 << 20


def _verified_module(target: Path, name: str) -> bytes | None:
    """The bytes of a cached module of ``name`` whose content hashes to the name it is stored
    under; any other file of that name (truncated, tampered, half written) is removed."""
    for path in sorted(target.glob(f"{name}-*.so")):
        recorded = path.name[len(name) + 1:-3]
        try:
            data = read_bounded(path, MAX_MODULE_BYTES, follow=False)
        except FileProblem:
            data = None
        if data is not None and sha256(data) == recorded:
            return data
        try:
            path.unlink()
        except OSError:
            pass
    return None


def _load_module(name: str, data: bytes):
    """Import the extension module ``name`` from ``data``, through a private copy (a file that
    someone changes after it was verified is never the one loaded)."""
    fd, tmp = tempfile.mkstemp(prefix=f"{name}-", suffix=".so", dir=cache_dir("loaded"))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        spec = importlib.util.spec_from_file_location(name, tmp)
        assert spec is not None and spec.loader is not None     # an extension module's file: always a spec
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        os.unlink(tmp)          # the loaded mapping stays valid
    return module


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
    src, hdr = (c_dir / f"{prefix}.c").read_bytes(), (c_dir / f"{prefix}.h").read_bytes()   # compiled as read
    # MMSGEN_CFLAGS: more compiler flags, after the defaults (e.g. -O0 for a quick build while iterating)
    flags = CFLAGS + os.environ.get("MMSGEN_CFLAGS", "").split() + list(extra_flags)
    cdef = cdef_from_header(hdr.decode())
    key = hashlib.sha256(src + b"\0" + hdr + b"\0" + " ".join(flags).encode() + cdef.encode()
                         + sys.version.encode()).hexdigest()[:16]
    name = f"_mmsgen_{prefix}_{key}"
    if name in sys.modules:
        return sys.modules[name]
    target = cache_dir("modules")
    data = _verified_module(target, name)
    if data is None:
        data = _compile(name, prefix, src, hdr, cdef, flags, quiet)
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=".tmp", dir=target)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, target / f"{name}-{sha256(data)}.so")
    module = _load_module(name, data)
    sys.modules[name] = module
    return module


def _compile(name, prefix, src: bytes, hdr: bytes, cdef: str, flags, quiet) -> bytes:
    """The bytes of the cffi extension module built from ``src`` and ``hdr`` in a fresh directory."""
    work = Path(tempfile.mkdtemp(prefix="mmsgen-build-"))
    try:
        (work / f"{prefix}.c").write_bytes(src)
        (work / f"{prefix}.h").write_bytes(hdr)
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
        return Path(so).read_bytes()
    finally:
        shutil.rmtree(work, ignore_errors=True)
