"""Generation: derive a model (:mod:`mmsgen.derivation`), emit its C (:mod:`mmsgen.codegen.emit`)
and keep the result in the cache, keyed by the model file, the options and the fingerprint of
what makes generated code (the derivation, the code generation and the templates).

A cache entry is a directory of ``<prefix>.h``, ``<prefix>.c`` and ``meta.json`` (the model's
:class:`~mmsgen.core.interface.Interface`), with the hashes of the three recorded when it was made:
an entry is used only after its files hash as recorded, and published by one rename.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from mmsgen import __version__
from mmsgen.core.errors import FileProblem
from mmsgen.core.files import cache_dir, read_bounded, sha256, write_files
from mmsgen.core.interface import BATCHED, Interface, Sizes
from mmsgen.core.options import Options
from mmsgen.model.schema import Model

PACKAGE = Path(__file__).resolve().parents[1]
# what changes generated code: a cached derivation is reused only by the same of these
GENERATING = ("derivation", "codegen", "core", "model")


def fingerprinted_files() -> list[tuple[str, Path]]:
    """(label, path) of every file that makes generated code: the sources of the packages of
    :data:`GENERATING` and the templates, in a fixed order."""
    from mmsgen.codegen.emit import TEMPLATES
    roots = [(PACKAGE / name, name) for name in GENERATING] + [(TEMPLATES, "templates")]
    return [(f"{label}/{f.relative_to(root)}", f) for root, label in roots for f in sorted(root.rglob("*"))
            if f.suffix in (".py", ".j2") and "__pycache__" not in f.parts]


def generator_fingerprint() -> str:
    """Hash of what makes generated code (:func:`fingerprinted_files`): a cached derivation is
    reused only by the generator that made it; editing the CLI, the runtime, an analysis or an
    export leaves the cache valid."""
    h = hashlib.sha256(__version__.encode())
    for label, f in fingerprinted_files():
        h.update(label.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def add_inputs_function(dyn, scenario):
    """The scenario's input laws as the emitted function <prefix>_inputs(t, x, pw, u)."""
    from mmsgen.derivation.dynamics import Function
    from mmsgen.model.scenario import TIME, input_laws
    laws = input_laws(scenario, dyn)
    dyn.symbol_names[TIME] = "t"
    dyn.functions["inputs"] = Function(
        "inputs", f"Input laws of scenario '{scenario.name}' (joint torques as functions of t and the state)",
        f"the laws of {Path(scenario.source).name}", ["t", "x", "p"], [("u", "NIN", laws, dyn.inputs)])


@dataclass
class Generated:
    """What :func:`generate` made: the directory holding ``<prefix>.h`` and ``<prefix>.c``, the
    prefix, and the metadata (``meta.json``: sizes, names, operation counts), typed as
    :attr:`interface`."""
    directory: Path
    prefix: str
    meta: dict

    @functools.cached_property
    def interface(self) -> Interface:
        """The metadata, typed: what the runtime reads."""
        return Interface.from_json(self.meta)

    @property
    def header(self) -> Path:
        """The emitted header."""
        return self.directory / f"{self.prefix}.h"

    @property
    def source(self) -> Path:
        """The emitted C source."""
        return self.directory / f"{self.prefix}.c"


def _meta(dyn, rendered, prefix) -> dict:
    """The model's :class:`~mmsgen.core.interface.Interface` as ``meta.json`` holds it."""
    from mmsgen.codegen.emit import initial_values
    model = dyn.model
    return {
        "prefix": prefix, "model": model.name, "source_hash": model.source_hash, "version": __version__,
        "sizes": {k: rendered.sizes[k] for k in Sizes.KEYS},      # the header's, as the emitter made them
        "states": [q.name for q in dyn.states], "state_units": [q.unit for q in dyn.states], "inputs": [q.name for q in dyn.inputs],
        "params": [[p.name, p.default, p.unit] for p in model.parameters],
        "lambdas": [q.name for q in dyn.lambdas], "lambda_doc": [q.doc for q in dyn.lambdas],
        "lambda_units": [q.unit for q in dyn.lambdas], "output_doc": [q.doc for q in dyn.outputs],
        "holonomic": [q.name for q in dyn.holonomic], "velocity_rows": [q.name for q in dyn.velocity_rows],
        "outputs": [q.name for q in dyn.outputs], "output_units": [q.unit for q in dyn.outputs],
        "independent": [model.velocity_names[i] for i in dyn.independent],
        "dependent": [model.velocity_names[i] for i in dyn.dependent],
        "velocity_names": list(model.velocity_names), "coordinates": list(model.coordinates),
        "free_coordinates": dyn.free_coordinates, "spin_free": dyn.spin_free, "speed": model.speed,
        "speed_scale": str(model.speed_scale),
        "derived": [[d.name, str(d.expr)] for d in model.derived],
        "has_inputs": "inputs" in dyn.functions,
        "redundant_rows": list(dyn.redundant),
        "reduction": dyn.reduction,
        "batched": [name for name in BATCHED if name in dyn.functions],
        "functions": [{"name": "prepare", "args": ["p"], "outputs": [("pw", rendered.npw)]}] +
                     [{"name": f.name, "args": ["pw" if a == "p" else a for a in f.args],
                       "outputs": [(arg, len(dyn.holonomic) * len(dyn.free_coordinates)
                                    if f.by_differences and arg == "jacobian" else len(exprs))
                                   for arg, _, exprs, _ in f.outputs]}
                      for f in dyn.functions.values()],
        "ops": rendered.ops, "ops_before_cse": rendered.ops_before, "section_ops": rendered.section_ops,
        "timings": {**dyn.timings, **rendered.timings},
        "ground_up": [float(c) for c in model.ground.up],
        "ground_forward": [float(c) for c in model.ground.forward],
        "reference_left": [float(c) for c in model.reference.left],
        "reference_forward": [float(c) for c in model.reference.forward],
        "initial": [[e["name"], e["default"]] for e in initial_values(dyn, "")],
    }


def generate(model: Model, out_dir=None, prefix: str | None = None, use_cse=True, spin_free=True,
             progress=None, use_cache=True, real: str = "double", fold_parameters: bool = False,
             scenario=None, jacobians: bool = False, force: bool = False, reduction: str = "auto") -> Generated:
    """Derive and emit the C of a model, or reuse a cached result of the same model and generator.

    Parameters
    ----------
    model : Model
        From :func:`load`.
    out_dir : str or os.PathLike, optional
        A directory the ``<prefix>.h`` and ``<prefix>.c`` are also written to: atomically, never
        through a link, and a file mmsgen did not write there is replaced only with ``force``.
    prefix : str, optional
        Name of the files and prefix of every C symbol (default: the model's name).
    real : {"double", "float"}
        The C's real type.
    fold_parameters : bool
        Bake the default parameter values into the C.
    jacobians : bool
        Also emit ``<prefix>_jacobian``.
    reduction : {"auto", "tree", "dense"}
        How §5 is carried out: by recursions over the tree (linear in the bodies; contacts only), by
        a dense LU of C_D and the assembled inertia matrix (any model), or ``auto``: the tree for a
        large model, whichever emits the cheaper rhs for a small one (mmsgen.derivation.dynamics.derive).
    scenario : Scenario, optional
        Emit the scenario's input laws as ``<prefix>_inputs`` and ``<prefix>_simulate``.
    use_cse, spin_free, use_cache, force, progress
        Common-subexpression elimination; the non-spinning wheel frames; the cache (its entries are
        used only after their files hash as recorded); replacing foreign files in ``out_dir``; a
        callable ``progress(stage, seconds)``.

    Returns
    -------
    Generated
        Where the files are (the cache's entry, or ``out_dir``), the prefix and the metadata.
    """
    from mmsgen.codegen.emit import render
    from mmsgen.derivation.dynamics import derive
    options = Options(prefix=prefix, real=real, use_cse=use_cse, spin_free=spin_free, fold_parameters=fold_parameters,
                      jacobians=jacobians, reduction=reduction).named(model.name)
    prefix = options.prefix or model.name
    # the file's name is in the key: the emitted header names it, so two files of the same content
    # under different names must not share an entry (the output would depend on the cache's history)
    key = hashlib.sha256(json.dumps([model.source_hash, Path(model.source).name, *options.key(),
                                     scenario.source_hash if scenario else None,
                                     generator_fingerprint()]).encode()).hexdigest()[:20]
    root = cache_dir("generated")
    cached = root / key
    files = _verified_entry(cached, prefix) if use_cache else None
    if files is None:
        t0 = time.perf_counter()
        dyn = derive(model, options, progress)
        if scenario is not None:
            add_inputs_function(dyn, scenario)
        rendered = render(dyn, options, progress)
        meta = _meta(dyn, rendered, prefix)
        meta["real"] = real
        meta["fold_parameters"] = fold_parameters
        meta["timings"]["total"] = time.perf_counter() - t0
        files = {f"{prefix}.h": rendered.header.encode(), f"{prefix}.c": rendered.source.encode(),
                 "meta.json": json.dumps(meta, indent=1, sort_keys=True).encode()}
        _publish_entry(root, cached, files, prefix)
    elif progress:
        progress("cached", 0.0)
    meta = json.loads(files["meta.json"])
    directory = cached
    if out_dir is not None:
        directory = Path(out_dir)
        write_files(directory, {name: files[name] for name in (f"{prefix}.h", f"{prefix}.c")}, force=force)
    return Generated(directory, prefix, meta)


ENTRY_HASHES = "hashes.json"


def _verified_entry(directory: Path, prefix: str) -> dict | None:
    """name -> bytes of a cached derivation whose every file hashes as recorded when it was made
    (None when it is missing, incomplete or altered: then it is derived again, never used)."""
    try:
        recorded = json.loads(read_bounded(directory / ENTRY_HASHES, follow=False))
        names = {f"{prefix}.h", f"{prefix}.c", "meta.json"}
        if not isinstance(recorded, dict) or set(recorded) != names:
            return None
        files = {n: read_bounded(directory / n, 64 << 20, follow=False) for n in sorted(names)}
    except (FileProblem, ValueError):
        return None
    return files if all(sha256(files[n]) == recorded[n] for n in files) else None


def _publish_entry(root: Path, cached: Path, files: dict, prefix: str) -> None:
    """Write a derivation into a fresh directory of a unique name and rename it into place. When
    another process published the same entry first, its (verified) copy stays: an entry in use is
    never deleted under a reader; one that fails verification is moved aside first."""
    tmp = Path(tempfile.mkdtemp(prefix=f".{cached.name}.", dir=root))
    try:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        (tmp / ENTRY_HASHES).write_text(json.dumps({n: sha256(d) for n, d in sorted(files.items())}, indent=1))
        try:
            os.replace(tmp, cached)
            return
        except OSError:
            pass
        if _verified_entry(cached, prefix) is not None:
            return                                  # the same derivation, published by another run
        stale = Path(tempfile.mkdtemp(prefix=f".{cached.name}.stale.", dir=root))
        try:
            os.replace(cached, stale / "entry")
            os.replace(tmp, cached)
        except OSError:
            pass                                    # another run replaced it meanwhile: theirs stays
        shutil.rmtree(stale, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@dataclass
class CasadiExport:
    """What :func:`casadi_module` made: the module's text, its prefix, and where it was written
    (None when it was not)."""
    text: str
    prefix: str
    path: Path | None


def casadi_module(model: Model, out=None, prefix: str | None = None, use_cse: bool = True,
                  reduction: str = "auto", force: bool = False, use_cache: bool = True,
                  progress=None) -> CasadiExport:
    """The model's CasADi functions as a Python module (:mod:`mmsgen.codegen.casadi`): rhs, dynamics
    with the multipliers, mass matrix, bias, input map, residuals, energy, outputs and the C's
    checks, named like the C functions, from the same expressions after the same CSE.

    ``out``: a file path to write the module to (atomically; a file mmsgen did not write there is
    replaced only with ``force``). The text is cached like :func:`generate`'s C, by the model file,
    the options and the generator's fingerprint. Writing needs no CasADi; importing the module does
    (``pip install 'mmsgen[control]'``)."""
    from mmsgen.codegen import casadi
    from mmsgen.derivation.dynamics import derive
    options = Options(prefix=prefix, use_cse=use_cse, reduction=reduction).named(model.name)
    prefix = options.prefix or model.name
    key = hashlib.sha256(json.dumps(["casadi", model.source_hash, Path(model.source).name, *options.key(),
                                     generator_fingerprint()]).encode()).hexdigest()[:20]
    entry = cache_dir("casadi") / f"{key}.py"
    text = _verified_text(entry) if use_cache else None
    if text is None:
        text = casadi.render(derive(model, options, progress), prefix, use_cse=use_cse)
        _publish_text(entry, text)
    elif progress:
        progress("cached", 0.0)
    path = None
    if out is not None:
        path = Path(out)
        write_files(path.parent if str(path.parent) else Path("."), {path.name: text.encode()}, force=force)
    return CasadiExport(text, prefix, path)


def _verified_text(entry: Path) -> str | None:
    """A cached module whose bytes hash as recorded beside it (None otherwise: made again)."""
    try:
        data = read_bounded(entry, 64 << 20, follow=False)
        recorded = read_bounded(entry.with_suffix(".sha256"), 1 << 10, follow=False).decode().strip()
    except (FileProblem, ValueError):
        return None
    return data.decode() if sha256(data) == recorded else None


def _publish_text(entry: Path, text: str) -> None:
    """Write a cached module and its hash under temporary names, then rename them into place."""
    data = text.encode()
    for target, content in ((entry, data), (entry.with_suffix(".sha256"), sha256(data).encode())):
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=entry.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(content)
            os.replace(tmp, target)
        except OSError:
            Path(tmp).unlink(missing_ok=True)
