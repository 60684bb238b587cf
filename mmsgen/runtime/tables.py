"""The files of a run: its CSV (one column per recorded quantity) and its run description, the
sidecar ``<name>.json`` that says what the CSV cannot (which columns are the model's velocities,
their units and physical names, and the scene ``mmsgen view`` draws)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mmsgen.core.errors import FileProblem
from mmsgen.core.files import atomic_write, read_bounded, starts_with
from mmsgen.core.rotations import quat_to_R

if TYPE_CHECKING:                     # only a type here: plot and view start without SymPy
    from mmsgen.model.schema import Model


def column_labels(model: Model) -> dict:
    """The physical name of each velocity and contact angle of the model, for the figures' axes:
    B0's components along its forward, left and up axes are the forward, lateral and vertical speed
    and the roll, pitch and yaw rate (the paper's names, about B0's own axes), a joint's rate is
    named by its body, the declared speed velocity is the forward speed, and psi_k the angle of a
    wheel's contact point on its rim (eq. 17)."""
    ref = model.reference
    axes = {tuple(float(c) for c in ref.forward): ("forward speed", "roll rate"),
            tuple(float(c) for c in ref.left): ("lateral speed", "pitch rate"),
            tuple(float(c) for c in ref.up): ("vertical speed", "yaw rate")}
    names = list(model.velocity_names)
    out = {}
    for k in range(3):
        e = tuple(1.0 if i == k else 0.0 for i in range(3))
        minus = tuple(-c for c in e)
        lin, ang = axes.get(e) or axes.get(minus) or (f"speed along B0's axis {'xyz'[k]}",
                                                      f"angular rate about B0's axis {'xyz'[k]}")
        sign = "" if e in axes or minus not in axes else "minus "
        out[names[k]], out[names[3 + k]] = sign + lin, sign + ang
    for b in model.bodies[1:]:
        joint = b.joint
        if joint is not None and joint.type != "fixed" and joint.rate in names:
            out[joint.rate] = f"{b.name} joint rate"
    if model.speed is not None:
        out[model.speed] = ("forward speed" if model.speed_scale == 1
                            else f"{out.get(model.speed, model.speed)} (forward speed / {model.speed_scale})")
    for c in model.contacts:        # the angle of the contact point on a wheel's rim (eq. 17)
        if c.angle_name:
            out[c.angle_name] = f"{c.name} contact angle"
    return out


def run_description(cm, p=None) -> dict:
    """What a run's CSV cannot say by itself: which columns are the model's velocities, their units
    and their physical names, and (given the run's parameter vector ``p``) the scene that
    ``mmsgen view`` draws: the model's bodies and contacts at those values (:func:`mmsgen.model.scene.scene`)."""
    names = cm.meta["velocity_names"]
    out = {"model": cm.meta["model"], "velocities": list(cm.meta["independent"]),
           "units": {v: "m/s" if names.index(v) < 3 else "rad/s" for v in names},
           "labels": column_labels(cm.model) if cm.model is not None else {}}
    if p is not None and cm.model is not None:
        from mmsgen.model.scene import scene
        out["scene"] = scene(cm.model, dict(zip(cm.param_names, (float(v) for v in p))))
    return out


def read_run_description(csv_path) -> dict:
    path = Path(csv_path).with_suffix(".json")
    if not path.exists():
        return {}
    try:
        data = json.loads(read_bounded(path))
    except ValueError:
        raise FileProblem(path, "not a run description (JSON)") from None
    return data if isinstance(data, dict) else {}


def write_csv(path, cols: dict, description: dict | None = None, force: bool = False):
    """The columns as CSV; ``description`` (run_description) goes to a sidecar ``<name>.json``. Each
    file is written under a temporary name and renamed into place (a link at the path is
    replaced, never followed); a path that cannot be written is a FileProblem naming it. A regular
    file already there that is not a run's CSV (or description) is kept, a FileProblem, unless
    ``force``."""
    import io
    path = Path(path)
    if not force:
        for target, marker in ((path, b"t,"), (path.with_suffix(".json"), b'{\n "')):
            if target.is_file() and not target.is_symlink() and not starts_with(target, marker) \
                    and (target == path or description is not None):
                raise FileProblem(target, "exists and is not a run's " + ("CSV" if target == path else "description")
                                  + " (--force replaces it)")
    names = list(cols)
    data = np.column_stack([np.asarray(cols[n], float) for n in names])
    text = io.StringIO()
    np.savetxt(text, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    out = {path: text.getvalue().encode()}
    if description is not None:
        out[path.with_suffix(".json")] = (json.dumps(description, indent=1, sort_keys=True) + "\n").encode()
    for target, payload in out.items():
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FileProblem(target.parent, f"cannot create directory: {exc.strerror or exc}") from None
        if target.is_dir():
            raise FileProblem(target, "is a directory")
        atomic_write(target, payload)


MAX_CSV_BYTES = 1 << 30


def read_csv(path) -> dict:
    """The columns of a run's CSV: a regular file of at most a gigabyte (a device or FIFO is refused
    before it is read); a file that is not such a table is a FileProblem naming it."""
    import io
    text = read_bounded(path, MAX_CSV_BYTES).decode("utf-8", errors="replace")
    header = text.split("\n", 1)[0].strip().split(",")
    try:
        data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise FileProblem(path, f"not a table of numbers under a header line ({' '.join(str(exc).split())[:80]})") from None
    if data.shape[1] != len(header):
        raise FileProblem(path, f"{data.shape[1]} columns of numbers under a header of {len(header)} names")
    return {name: data[:, k] for k, name in enumerate(header)}


def contacts(cols) -> list:
    return [c[len("height_"):] for c in cols if c.startswith("height_")]


def ground_forces(cols, up, forward) -> dict:
    """Each contact's force in the ground frame: normal (along up), forward and left components."""
    up, forward = np.asarray(up, float), np.asarray(forward, float)
    left = np.cross(up, forward)
    out: dict = {}
    names = contacts(cols)
    n = len(cols["t"])
    if sum(1 for c in cols if c.startswith("lambda")) != 3 * len(names):
        return out          # not all contacts are wheels with three rows
    for k, name in enumerate(names):
        F = np.zeros((n, 3))
        for i in range(n):
            R = quat_to_R([cols["quat_w"][i], cols["quat_x"][i], cols["quat_y"][i], cols["quat_z"][i]])
            lam = np.array([cols[f"lambda{3 * k + j + 1}"][i] for j in range(3)])
            F[i] = R @ lam
        out[f"N_{name}"], out[f"Fx_{name}"], out[f"Fy_{name}"] = F @ up, F @ forward, F @ left
        if f"{name}_hx" in cols:   # along the wheel's heading on the ground, and across it
            head = np.outer(cols[f"{name}_hx"], forward) + np.outer(cols[f"{name}_hy"], left)
            across = np.cross(up, head)
            out[f"Flong_{name}"] = np.einsum("ij,ij->i", F, head)
            out[f"Flat_{name}"] = np.einsum("ij,ij->i", F, across)
    return out
