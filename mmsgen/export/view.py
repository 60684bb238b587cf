"""A 3D view of a run: one self-contained HTML page that plays a run's CSV in the browser.

The page is rendered from ``templates/view.html.j2`` with three things inlined, so that it opens with
no network and no server:

- the **scene** (:func:`scene`): the model's tree evaluated at the run's parameter values -- each
  body's parent, joint (type, coordinate, origin iP_j, fixed rotation R0, axis a_j; eq. (1)), mass
  and mass centre, and each contact's geometry (wheel radius, crown, centre and axle; a sphere's
  radius; a skate's blade; a support's point). ``mmsgen simulate`` and ``mmsgen run`` write it into
  the run's sidecar ``<run>.json``, so ``mmsgen view RUN.csv`` needs nothing else;
- the **frames** (:func:`frames`): time, the base pose (quaternion and O0's position in the ground
  frame), every joint coordinate and the contact points on the ground, thinned to at most
  :data:`MAX_FRAMES` rows (the page interpolates between them);
- the **script**: mmsgen's viewer (``web/view.js``) bundled with three.js from its npm package by
  ``make view`` into ``mmsgen/viewer.js``, with three.js's MIT licence beside it.

The page draws the bodies as a three.js scene graph that follows the tree (so the drawing is the
forward kinematics of eq. (1), evaluated by the browser from the joint coordinates), wheels as discs
with a tyre of their radius, links as sticks from each joint to the mass centre and the next joints,
the ground with the contact paths traced on it; it has a time slider, play and pause, a speed, and a
camera that follows O0 (docs/view.md).
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import jinja2
import numpy as np

from mmsgen import __version__
from mmsgen.core.errors import ViewError       # a run that cannot be viewed (with the other errors)
from mmsgen.core.files import FileProblem, atomic_write, read_bounded, starts_with
from mmsgen.core.layout import POSITION, QUATERNION
from mmsgen.core.rotations import quat_to_R

MAX_FRAMES = 3000                 # rows kept in the page; the player interpolates between them
DIGITS = 9                        # significant digits of the frames (1e-9 relative: far below a pixel)
THREE_VERSION = "0.187.0"         # web/package.json pins it; the bundle's header repeats it
MARKER = b"<!doctype html>\n<!-- mmsgen view: "

WEB = Path(__file__).resolve().parents[1]            # the package: viewer.js and three.LICENSE.txt


# -- the frames: the run's columns the page plays -------------------------------------------------------
def _rounded(a) -> list:
    return [float(f"{x:.{DIGITS}g}") for x in np.asarray(a, float)]


def frames(cols: dict, sc: dict, source: str = "the run") -> dict:
    """The columns of ``cols`` (a run's CSV) that the page plays, thinned to at most MAX_FRAMES rows
    (evenly in time, the first and last kept). A column the scene needs and the CSV lacks, or a
    value that is not finite, is a ViewError naming it."""
    coordinates = [b["joint"]["coordinate"] for b in sc["bodies"] if b["joint"]]
    tracks = [f"{c['name']}_{axis}" for c in sc["contacts"] for axis in "xy"]
    needed = ["t", *QUATERNION, *POSITION, *coordinates, *tracks]
    missing = [c for c in needed if c not in cols]
    if missing:
        raise ViewError(f"{source}: no column '{missing[0]}', which the model {sc['model']} needs "
                        f"(is this a run of {sc['model']}?)")
    t = np.asarray(cols["t"], float)
    if len(t) == 0:
        raise ViewError(f"{source}: no rows")
    if not np.all(np.diff(t) > 0):
        raise ViewError(f"{source}: column 't' does not increase")
    rows = _thinned(t)
    for name in needed:
        bad = np.flatnonzero(~np.isfinite(np.asarray(cols[name], float)[rows]))
        if len(bad):
            raise ViewError(f"{source}: column '{name}' is not finite at t = {t[rows][bad[0]]:.6g} s")
    paths = {c["name"]: [_rounded(cols[f"{c['name']}_x"][rows]), _rounded(cols[f"{c['name']}_y"][rows])]
             for c in sc["contacts"]}
    xy = [np.asarray(v) for p in paths.values() for v in p]
    pos = [np.asarray(cols[c], float)[rows] for c in POSITION]
    fwd, up = np.asarray(sc["ground"]["forward"]), np.asarray(sc["ground"]["up"])
    O0 = np.column_stack(pos)                      # the base's track, on the ground's (forward, left)
    xs = np.concatenate([O0 @ fwd, *xy[0::2]])
    ys = np.concatenate([O0 @ np.cross(up, fwd), *xy[1::2]])
    out = {"t": _rounded(t[rows]),
           "quat": [_rounded(cols[c][rows]) for c in QUATERNION],
           "pos": [_rounded(p) for p in pos],
           "coordinates": {c: _rounded(cols[c][rows]) for c in coordinates},
           "paths": paths,
           "extent": [float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max())],
           "heading": _heading(cols, sc)}
    if "valid" in cols:
        out["valid"] = [int(v) for v in np.asarray(cols["valid"])[rows]]
    out["readouts"] = [{"name": r["name"], "unit": r["unit"], "values": _rounded(cols[r["name"]][rows])}
                       for r in sc.get("readouts", []) if r["name"] in cols]      # shown beside the clock
    return out


def _thinned(t: np.ndarray) -> np.ndarray:
    """At most MAX_FRAMES row indices, spread evenly in time, the first and the last among them."""
    if len(t) <= MAX_FRAMES:
        return np.arange(len(t))
    marks = np.linspace(t[0], t[-1], MAX_FRAMES)
    rows = np.unique(np.searchsorted(t, marks, side="left").clip(0, len(t) - 1))
    return np.union1d(rows, [0, len(t) - 1])


def _heading(cols, sc) -> list:
    """B0's forward axis at the first row, on the ground, as (forward, left): the camera starts
    behind it."""
    R = quat_to_R([cols[c][0] for c in QUATERNION])
    d = R @ np.asarray(sc["reference_forward"], float)
    fwd, up = np.asarray(sc["ground"]["forward"]), np.asarray(sc["ground"]["up"])
    h = [float(d @ fwd), float(d @ np.cross(up, fwd))]
    return h if math.hypot(*h) > 1e-9 else [1.0, 0.0]


# -- the page ------------------------------------------------------------------------------------------------
def script() -> tuple[str, str]:
    """The bundled viewer and three.js's licence text (built by `make view`)."""
    bundle, licence = WEB / "viewer.js", WEB / "three.LICENSE.txt"
    if not bundle.is_file() or not licence.is_file():
        raise ViewError(f"the viewer's script {bundle} is not built: run `make view` (needs Node.js and npm) "
                        "in the mmsgen checkout")
    text = bundle.read_text()
    if "</script" in text.lower():
        raise ViewError(f"{bundle}: holds '</script', which would end the page's script early")
    return text, " ".join(licence.read_text().split()[:8]) + " ..."


def page(sc: dict, fr: dict, title: str) -> str:
    """The HTML page: deterministic to the byte for the same scene, frames and title."""
    from mmsgen.core.text import script_json
    from mmsgen.templates import DIRECTORY      # codegen.emit.templates_dir, without the derivation's imports
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(DIRECTORY)), autoescape=True,
                             keep_trailing_newline=True, undefined=jinja2.StrictUndefined)
    code, licence = script()
    # the page's two escaping points: Jinja2's autoescape for its text, script_json for its data
    data = script_json({"scene": sc, "frames": fr})
    return env.get_template("view.html.j2").render(
        title=title, version=__version__, three_version=THREE_VERSION, three_licence=licence,
        contacts=sc["contacts"], data=jinja2.utils.markupsafe.Markup(data),
        script=jinja2.utils.markupsafe.Markup(code))


def write_view(csv_path, out_path, model=None, overrides: dict | None = None, force: bool = False) -> Path:
    """Write the view of the run ``csv_path`` to ``out_path``. The scene comes from the run's sidecar
    JSON, or from ``model`` (a loaded Model, with ``overrides``) when given. A file at ``out_path``
    that is not a view mmsgen wrote is replaced only with ``force``."""
    from mmsgen.runtime.tables import read_csv
    csv_path, out = Path(csv_path), Path(out_path)
    if out.is_dir():
        raise FileProblem(out, "is a directory")
    if out.exists() and not force and not starts_with(out, MARKER):
        raise FileProblem(out, "exists and is not a view written by mmsgen (--force replaces it)")
    cols = read_csv(csv_path)
    if model is not None:
        from mmsgen.model.scene import scene      # SymPy's parser: only for a model given
        sc = scene(model, overrides)
    else:
        sc = run_scene(csv_path)
    html = page(sc, frames(cols, sc, source=str(csv_path)), title=csv_path.stem)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileProblem(out.parent, f"cannot create directory: {exc.strerror or exc}") from None
    atomic_write(out, html.encode())
    return out


def run_scene(csv_path) -> dict:
    """The scene the run's sidecar JSON holds (``mmsgen simulate`` and ``mmsgen run`` write it)."""
    side = Path(csv_path).with_suffix(".json")
    if not side.is_file():
        raise ViewError(f"{csv_path}: no run description {side.name} beside it: give the model "
                        "with --model MODEL.yaml (and the run's -p values)")
    try:
        sc = json.loads(read_bounded(side)).get("scene")
    except (ValueError, AttributeError):
        raise FileProblem(side, "not a run description (JSON)") from None
    if not isinstance(sc, dict):
        raise ViewError(f"{side}: holds no scene (written by an older mmsgen): give the model with "
                        "--model MODEL.yaml (and the run's -p values)")
    problem = scene_problem(sc)
    if problem:
        raise FileProblem(side, f"scene: {problem}")
    return sc


def _vector(v, n=3) -> bool:
    return isinstance(v, list) and len(v) == n and all(_finite(x) for x in v)


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def scene_problem(sc: dict) -> str | None:
    """What is wrong with a scene read from a file (None: nothing): the page trusts its shape."""
    bodies, contacts = sc.get("bodies"), sc.get("contacts")
    if not isinstance(sc.get("model"), str) or not isinstance(bodies, list) or not bodies \
            or not isinstance(contacts, list):
        return "needs 'model', a non-empty 'bodies' list and a 'contacts' list"
    readouts = sc.get("readouts", [])
    if not isinstance(readouts, list) or not all(isinstance(r, dict) and isinstance(r.get("name"), str)
                                                  and isinstance(r.get("unit"), str) for r in readouts):
        return "'readouts' must be a list of {name, unit}"
    if not (_finite(sc.get("size")) and sc["size"] > 0):
        return "'size' must be a positive number"
    ground = sc.get("ground")
    if not isinstance(ground, dict) or not _vector(ground.get("up")) or not _vector(ground.get("forward")) \
            or not _vector(sc.get("reference_forward")):
        return "'ground' needs 'up' and 'forward' vectors, and 'reference_forward' a vector"
    for k, b in enumerate(bodies):
        if not isinstance(b, dict) or not isinstance(b.get("name"), str) or not _finite(b.get("mass")) \
                or not _vector(b.get("com")):
            return f"body {k} needs a 'name', a 'mass' and a 'com'"
        j = b.get("joint")
        if (k == 0) != (j is None) or (k > 0 and not (isinstance(b.get("parent"), int) and 0 <= b["parent"] < k)):
            return f"body {k}: only the first body has no joint, and a parent comes before its child"
        if j is not None and not (isinstance(j, dict) and j.get("type") in ("revolute", "prismatic")
                                  and isinstance(j.get("coordinate"), str) and _vector(j.get("origin"))
                                  and _vector(j.get("axis")) and isinstance(j.get("rotation"), list)
                                  and len(j["rotation"]) == 3 and all(_vector(r) for r in j["rotation"])):
            return f"body {k}: its joint needs a type, a coordinate, an origin, a rotation and an axis"
    from mmsgen.model.contact_types import CONTACT_TYPES, CROWN, LENGTH
    for k, c in enumerate(contacts):
        if not isinstance(c, dict) or c.get("type") not in CONTACT_TYPES or not isinstance(c.get("name"), str) \
                or not (isinstance(c.get("body"), int) and 0 <= c["body"] < len(bodies)) \
                or not (isinstance(c.get("colour"), str) and re.fullmatch(r"#[0-9a-f]{6}", c["colour"])):
            return f"contact {k} needs a known type, a name, a body and a colour"
        for f, kind in CONTACT_TYPES[c["type"]].fields.items():     # the fields the model file gives
            if not (_finite(c.get(f)) if kind in (LENGTH, CROWN) else _vector(c.get(f))):
                return f"contact {k} ({c['type']}) needs '{f}'"
    return None
