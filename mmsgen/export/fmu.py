"""A model as an FMI 2.0 Functional Mock-up Unit, for Model Exchange and Co-Simulation (`mmsgen fmu`).

The FMU is a zip archive (FMI 2.0.4, section 2.2): ``modelDescription.xml``, the emitted C with
its FMI interface ``<prefix>_fmi2.c`` (templates/fmi2.c.j2) under ``sources/``, and that C built
for this platform under ``binaries/<platform>/<prefix>.so``. The description lists

* every parameter (its default as start value, its unit, fixed once the initialisation ends),
* the initial values of ``<prefix>_initial_state`` as ``initial.<name>`` (the FMU makes the
  consistent state from them, as ``mmsgen simulate -i`` does),
* the co-simulation's solver: ``solver.stepper`` (0 RK4, 1 the predictor-corrector, 2 Dormand-
  Prince 5(4) with error control), ``solver.step`` (the fixed step; 0: the communication step),
  ``solver.rtol`` and ``solver.atol``,
* the joint torques as inputs; the named outputs, the energy, the Lagrange multipliers and each
  contact's normal force as outputs, under the names of ``mmsgen simulate``'s CSV columns,
* the state as ``state.<name>`` and its derivative ``der(state.<name>)`` (not ``x.``: the
  structured naming convention would make the output ``x`` clash with that record).

Everything in the archive but the binary is the same byte for byte on every build; entries are
stored in a fixed order with a fixed date, and the GUID is a hash of the description and sources.
"""
from __future__ import annotations

import hashlib
import io
import os
import platform
import subprocess
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path


from mmsgen import __version__
from mmsgen.codegen.generate import Generated
from mmsgen.core.errors import UsageError
from mmsgen.core.text import c_comment, c_macro_name, c_string, xml_text
from mmsgen.core.files import FileProblem, atomic_write

STEPPERS = {"rk4": 0, "abm": 1, "adaptive": 2}
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


@dataclass
class Variable:
    name: str
    vr: int
    causality: str
    variability: str
    initial: str | None = None
    start: float | None = None
    unit: str = ""
    description: str = ""
    derivative: int | None = None     # index (1-based) of the state this is the derivative of
    kind: str = "Real"


def fmi_platform() -> str:
    """The FMI 2.0 name of this platform's binary folder."""
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}.get(platform.system())
    if system is None:
        raise UsageError(f"an FMU binary cannot be built on {platform.system()} (FMI 2.0 names linux, darwin, win)")
    return system + bits


def _number(v: float) -> str:
    return repr(float(v))


def variables(gen: Generated, model, start: dict, stepper: int = 0, rtol: float = 1e-8) -> tuple[list[Variable], dict]:
    """The FMU's variables in value-reference order, and the first value reference of each range
    (the C's VR_* macros); ``start``: parameters' start values other than the model's defaults."""
    meta = gen.interface
    state_units = dict(zip(meta.states, meta.state_units or [""] * len(meta.states)))
    params = {p.name: p for p in model.parameters}
    out: list = []
    ranges: dict = {}

    def add(range_name, items):
        ranges[range_name] = len(out)
        for item in items:
            out.append(Variable(vr=len(out), **item))

    add("P0", [dict(name=n, causality="parameter", variability="fixed", initial="exact",
                    start=start.get(n, d), unit=u or "", description=params[n].description if n in params else "")
               for n, d, u in meta.params])
    init_unit = {"x": "m", "y": "m", "yaw": "rad", "roll": "rad", "pitch": "rad"}
    add("INIT0", [dict(name=f"initial.{n}", causality="parameter", variability="fixed", initial="exact", start=d,
                       unit=init_unit.get(n, state_units.get(n, "")),
                       description=f"initial value of {n} (mmsgen simulate -i {n}=...)")
                  for n, d in meta.initial])
    add("SOLVER0", [dict(name="solver.step", causality="parameter", variability="fixed", initial="exact",
                         start=0.0, unit="s",
                         description="co-simulation: the fixed step of RK4 or the predictor-corrector (0: the "
                                     "communication step itself)"),
                    dict(name="solver.rtol", causality="parameter", variability="fixed", initial="exact",
                         start=rtol, description="co-simulation: relative tolerance of the error-controlled stepper"),
                    dict(name="solver.atol", causality="parameter", variability="fixed", initial="exact",
                         start=rtol, description="co-simulation: absolute tolerance of the error-controlled stepper")])
    add("U0", [dict(name=n, causality="input", variability="continuous", start=0.0, unit="N m",
                    description="joint torque") for n in meta.inputs])
    docs = meta.output_doc or ("",) * len(meta.outputs)
    add("Y0", [dict(name=n, causality="output", variability="continuous", unit=u or "", description=d)
               for n, u, d in zip(meta.outputs, meta.output_units, docs)])
    add("ENERGY0", [dict(name=n, causality="output", variability="continuous", unit="J", description=d)
                    for n, d in (("kinetic", "kinetic energy"), ("potential", "potential energy"),
                                 ("energy", "total energy"))])
    add("LAMBDA0", [dict(name=n, causality="output", variability="continuous", unit=u, description=d)
                    for n, d, u in zip(meta.lambdas, meta.lambda_doc, meta.lambda_units or ("",) * len(meta.lambdas))])
    add("NORMAL0", [dict(name=f"normal_{c.name}", causality="output", variability="continuous", unit="N",
                         description=f"normal force of the ground on contact '{c.name}' (below zero: lift-off)")
                    for c in model.contacts])
    first_state = len(out) + 1
    add("X0", [dict(name=f"state.{n}", causality="local", variability="continuous", initial="calculated",
                    unit=state_units.get(n, ""), description="state of eq. (14)") for n in meta.states])
    add("DER0", [dict(name=f"der(state.{n})", causality="local", variability="continuous", initial="calculated",
                      derivative=first_state + i, description=f"derivative of state.{n}")
                 for i, n in enumerate(meta.states)])
    ranges["END"] = len(out)
    out.append(Variable(name="solver.stepper", vr=len(out), causality="parameter", variability="fixed",
                        initial="exact", start=stepper, kind="Integer",
                        description="co-simulation stepper: 0 RK4, 1 Adams-Bashforth-Moulton predictor-corrector, "
                                    "2 Dormand-Prince 5(4) with error control (solver.rtol, solver.atol)"))
    names = [v.name for v in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UsageError(f"the FMU would have two variables named {', '.join(twice)}: rename the output or "
                         "parameter in the model")
    records = {n.removeprefix("der(").split(".")[0] for n in names if "." in n}
    clash = sorted(records & set(names))      # structured naming: a scalar may not be a record's name
    if clash:
        raise UsageError(f"the FMU's variable {clash[0]} would clash with its record {clash[0]}.* "
                         "(variableNamingConvention structured): rename the output or parameter in the model")
    return out, ranges


def _element(parent, tag: str, attrs: dict | None = None) -> ET.Element:
    """An element of modelDescription.xml whose every attribute value has passed text.xml_text (the
    one way user text reaches the XML; ElementTree then escapes the markup)."""
    attrs = {k: xml_text(v) for k, v in (attrs or {}).items()}
    return ET.Element(tag, attrs) if parent is None else ET.SubElement(parent, tag, attrs)


def first_line(text: str) -> str:
    """The first line of ``text`` that is not blank, stripped ('' when there is none)."""
    return next((line.strip() for line in (text or "").splitlines() if line.strip()), "")


DEFAULT_TOLERANCE = "1e-10"     # DefaultExperiment's: what docs/fmu.md recommends for a bicycle


def directional(gen: Generated) -> bool:
    """Whether the FMU offers fmi2GetDirectionalDerivative: its model was generated with the exact
    Jacobians (of the state derivative and of the outputs)."""
    return {"jacobian", "output_jacobian"} <= {f["name"] for f in gen.meta["functions"]}


def model_description(gen: Generated, model, vs: list[Variable], guid: str) -> bytes:
    """modelDescription.xml (FMI 2.0, section 2.2.1), deterministic."""
    prefix = gen.prefix
    root = _element(None, "fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model.name, "guid": guid,
        "description": first_line(model.description) or model.name,
        "generationTool": f"mmsgen {__version__}", "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0"})
    sources = [f"{prefix}.c", f"{prefix}_fmi2.c"]
    for tag, extra in (("ModelExchange", {"completedIntegratorStepNotNeeded": "false"}),
                       ("CoSimulation", {"canHandleVariableCommunicationStepSize": "true",
                                         "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0"})):
        el = _element(root, tag, {"modelIdentifier": prefix, "needsExecutionTool": "false",
                                       "canBeInstantiatedOnlyOncePerProcess": "false",
                                       "canNotUseMemoryManagementFunctions": "false",
                                       "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false",
                                       "providesDirectionalDerivative": "true" if directional(gen) else "false",
                                       **extra})
        files = _element(el, "SourceFiles")
        for name in sources:
            _element(files, "File", {"name": name})
    units = sorted({v.unit for v in vs if v.unit})
    if units:
        ud = _element(root, "UnitDefinitions")
        for u in units:
            _element(ud, "Unit", {"name": u})
    cats = _element(root, "LogCategories")
    for name, doc in (("logEvents", "lift-off and the projections on the contacts"),
                      ("logStatusWarning", "warnings"), ("logStatusError", "errors, with their cause")):
        _element(cats, "Category", {"name": name, "description": doc})
    # the tolerance a master's integrator should use (docs/fmu.md): FMPy's own default, 1e-5, gets an
    # event (a projection back onto the contacts) at every output step and is 1e-3 rad off in 10 s
    _element(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "10.0", "tolerance": DEFAULT_TOLERANCE})
    mv = _element(root, "ModelVariables")
    for v in vs:
        attrs = {"name": v.name, "valueReference": str(v.vr)}
        if v.description:
            attrs["description"] = v.description
        attrs["causality"] = v.causality
        attrs["variability"] = v.variability
        if v.initial:
            attrs["initial"] = v.initial
        sv = _element(mv, "ScalarVariable", attrs)
        tattrs = {}
        if v.kind == "Real":
            if v.unit:
                tattrs["unit"] = v.unit
            if v.derivative is not None:
                tattrs["derivative"] = str(v.derivative)
            if v.start is not None:
                tattrs["start"] = _number(v.start)
        elif v.start is not None:
            tattrs["start"] = str(int(v.start))
        _element(sv, v.kind, tattrs)
    ms = _element(root, "ModelStructure")
    index = {v.name: i + 1 for i, v in enumerate(vs)}
    outputs = [index[v.name] for v in vs if v.causality == "output"]
    ders = [index[v.name] for v in vs if v.derivative is not None]
    states = [index[v.name] for v in vs if v.name.startswith("state.")]
    for tag, items in (("Outputs", outputs), ("Derivatives", ders), ("InitialUnknowns", sorted(outputs + ders + states))):
        if items:
            el = _element(ms, tag)
            for i in items:
                _element(el, "Unknown", {"index": str(i)})
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def wrapper_source(gen: Generated, model, ranges: dict, guid: str, stepper: int, rtol: float) -> str:
    """<prefix>_fmi2.c from templates/fmi2.c.j2."""
    from mmsgen.codegen.emit import environment
    from mmsgen.model.contact_types import contact_rows, redundant_contacts_of
    from mmsgen.core.tolerances import VALUES
    contacts = [dict(row=k, axes=1 if directions == ("axes",) else 0) for _, k, directions, _ in contact_rows(model)]
    # a redundant set of contacts (a dropped row: four wheels on a rigid cart) has normal forces that
    # are not unique, the reported ones one sharing among many: their sign says nothing of lift-off
    redundant = sorted(redundant_contacts_of(model, gen.interface.redundant_rows))
    env = environment()
    order = ["P0", "INIT0", "SOLVER0", "U0", "Y0", "ENERGY0", "LAMBDA0", "NORMAL0", "X0", "DER0", "END"]
    return env.get_template("fmi2.c.j2").render(
        prefix=gen.prefix, PREFIX=c_macro_name(gen.prefix), version=__version__, guid=guid,
        ranges=[(k, ranges[k]) for k in order], vr_stepper=ranges["END"], contacts=contacts,
        unjudged=bool(redundant), unjudged_comment=c_comment(", ".join(c.name for c in model.contacts)),
        unjudged_string=c_string(", ".join(c.name for c in model.contacts)),
        ground_up=[_number(c) for c in gen.interface.ground_up],
        default_stepper=stepper, default_rtol=_number(rtol), tol_accept=_number(VALUES["double"]["TOL_ACCEPT"]),
        directional=directional(gen))


def _guid(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(hashlib.sha256(part).digest())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=4)) + "}"


def build_binary(sources: dict, prefix: str, cc: str = "cc") -> bytes:
    """The shared library of the FMU, built from ``sources`` (name -> bytes) with strict warnings."""
    from mmsgen.runtime.build import CFLAGS
    with tempfile.TemporaryDirectory(prefix="mmsgen-fmu-") as tmp:
        for name, data in sources.items():
            (Path(tmp) / name).write_bytes(data)
        lib = Path(tmp) / f"{prefix}.so"
        cmd = [cc, *CFLAGS, "-fPIC", "-shared", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-I", tmp,
               *[str(Path(tmp) / n) for n in sorted(sources) if n.endswith(".c")], "-lm", "-o", str(lib)]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True)
        except FileNotFoundError:
            raise UsageError(f"no C compiler '{cc}' to build the FMU's binary (set CC)") from None
        if proc.returncode != 0:
            raise RuntimeError(f"building the FMU's binary failed:\n{proc.stderr}")
        return lib.read_bytes()


def archive(entries: dict) -> bytes:
    """A zip of ``entries`` (path -> bytes) in sorted order, with a fixed date and modes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16
            info.create_system = 3
            z.writestr(info, entries[name])
    return buf.getvalue()


GUID_PLACEHOLDER = "{00000000-0000-0000-0000-000000000000}"


def fmu_entries(gen: Generated, model, start: dict | None = None, stepper: str = "rk4", rtol: float = 1e-8,
                cc: str | None = None, binary: bool = True) -> dict:
    """The FMU's files (path in the archive -> bytes). The GUID is the hash of the description
    and the sources made with a placeholder in its place."""
    if gen.interface.real != "double":
        raise UsageError("an FMU computes in double (FMI 2.0's fmi2Real): generate with --real double")
    vs, ranges = variables(gen, model, dict(start or {}), STEPPERS[stepper], rtol)
    c_src, h_src = gen.source.read_bytes(), gen.header.read_bytes()
    desc = model_description(gen, model, vs, GUID_PLACEHOLDER)
    wrapper = wrapper_source(gen, model, ranges, GUID_PLACEHOLDER, STEPPERS[stepper], rtol).encode()
    guid = _guid(desc, wrapper, c_src, h_src).encode()
    desc, wrapper = (data.replace(GUID_PLACEHOLDER.encode(), guid) for data in (desc, wrapper))
    sources = {f"{gen.prefix}.c": c_src, f"{gen.prefix}.h": h_src, f"{gen.prefix}_fmi2.c": wrapper}
    entries = {"modelDescription.xml": desc, **{f"sources/{n}": b for n, b in sources.items()}}
    if binary:
        entries[f"binaries/{fmi_platform()}/{gen.prefix}.so"] = build_binary(sources, gen.prefix,
                                                                             cc or os.environ.get("CC", "cc"))
    return entries


def _written_by_mmsgen(path: Path) -> bool:
    """Whether ``path`` is an FMU this tool wrote (its description names mmsgen as the tool)."""
    try:
        with zipfile.ZipFile(path) as z:
            head = z.read("modelDescription.xml")[:4096]
    except (OSError, KeyError, zipfile.BadZipFile):
        return False
    return b'generationTool="mmsgen ' in head


def write_fmu(path, gen: Generated, model, start: dict | None = None, stepper: str = "rk4", rtol: float = 1e-8,
              cc: str | None = None, force: bool = False) -> Path:
    """Build the FMU and write it to ``path`` atomically; a file there that is not an FMU mmsgen
    wrote is replaced only with ``force``."""
    path = Path(path)
    if path.is_dir():
        raise FileProblem(path, "is a directory")
    if path.exists() and not force and not _written_by_mmsgen(path):
        raise FileProblem(path, "exists and is not an FMU written by mmsgen (--force replaces it)")
    data = archive(fmu_entries(gen, model, start, stepper, rtol, cc))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileProblem(path.parent, f"cannot create directory: {exc.strerror or exc}") from None
    atomic_write(path, data)
    return path
