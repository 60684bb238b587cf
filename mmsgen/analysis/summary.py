"""What ``mmsgen info`` says of a model: its tree, contacts, couplings and loops, the constraints'
rank and the chosen velocities (paper §2: m' rows of (10), 6 + n - m' degrees of freedom), the
state's layout and the parameters, as lines of text. The command line prints them escaped for the
terminal (``core.text.terminal_text``)."""
from __future__ import annotations

from mmsgen.derivation import partition
from mmsgen.derivation.dynamics import state_names
from mmsgen.model.contact_types import n_rows
from mmsgen.model.schema import Model


def speed_label(model: Model) -> str:
    """The forward speed in the model's terms: its speed velocity, times the scale if one is given."""
    if model.speed is None:
        return "speed (none declared: rest only)"
    return model.speed if model.speed_scale == 1 else f"{model.speed_scale}*{model.speed}"


def model_summary(model: Model) -> list[str]:
    """The lines of ``mmsgen info``: the model's structure and the partition chosen for it."""
    part = partition.choose(model)
    indep, dep, C, rank = part.independent, part.dependent, part.rows, part.rank
    names = list(model.velocity_names)
    out: list[str] = []
    out.append(f"model {model.name}: {model.description}")
    out.append(f"  file {model.source} (sha256 {model.source_hash[:16]}...)")
    out.append(f"bodies ({len(model.bodies)}):")
    for b in model.bodies:
        j = b.joint
        if b.parent is None or j is None:
            out.append(f"  B{b.index} {b.name}: reference body, free on SE(3); velocity {', '.join(names[:6])}")
        else:
            passive = (f", spring {j.stiffness} about {j.rest}" if j.stiffness != 0 else "") + \
                (f", damper {j.damping}" if j.damping != 0 else "")
            out.append(f"  B{b.index} {b.name}: {j.type} joint '{j.coordinate}' on B{b.parent} "
                       f"{model.bodies[b.parent].name}, axis {list(map(str, j.axis))}, rate '{j.rate}'{passive}")
    out.append(f"contacts ({len(model.contacts)}):")
    for c in model.contacts:
        detail = f"radius {c.data['radius']}" if "radius" in c.data else f"at {list(map(str, c.data['point']))}"
        if "crown" in c.data:
            detail += f", crown {c.data['crown']}"
        out.append(f"  {c.name}: {c.type} on {model.bodies[c.body].name}, {detail}, {n_rows(c.type)} rows")
    if model.couplings:
        out.append(f"couplings ({len(model.couplings)}):")
        for cp in model.couplings:
            out.append(f"  {cp.name}: {cp.expr} = 0, follower {cp.follower}, 1 row"
                       + (f"; {cp.description}" if cp.description else ""))
    if model.loops:
        out.append(f"loop closures ({len(model.loops)}):")
        for lp in model.loops:
            a, b_name = model.bodies[lp.body].name, model.bodies[lp.other].name
            held = (f"point {list(map(str, lp.point))} of {a} on {list(map(str, lp.other_point))} of {b_name}"
                    + (f", axis {list(map(str, lp.axis or ()))} along {list(map(str, lp.other_axis or ()))}"
                       if lp.type == "hinge" else ""))
            out.append(f"  {lp.name}: {lp.type}, {held}, {lp.n_rows} rows, closed through {', '.join(lp.solve_for)}"
                       + (f"; {lp.description}" if lp.description else ""))
    m = C.shape[0]
    out.append(f"constraints: {m} rows, rank {rank} at a generic configuration"
               + ("" if rank == m else f" (redundant: {m - rank} of them follow from the others)"))
    if rank < m:     # name the rows the emitted code drops
        dropped = part.redundant
        out.append(f"  dropped rows: {', '.join(dropped)}; the multipliers of a redundant set are not unique: "
                   "lambda is the solution with zero on the dropped rows")
    out.append(f"degrees of freedom: {len(names)} velocities - {rank} constraints = {len(names) - rank}")
    how = "declared" if model.independent else "chosen automatically (pivoted QR at a generic configuration)"
    out.append(f"independent velocities ({how}): {', '.join(names[i] for i in indep)}")
    out.append(f"dependent velocities: {', '.join(names[i] for i in dep)}")
    if part.free_coordinates:       # what an initial state cannot be given: the projection solves it
        out.append(f"the projection on the holonomic constraints solves: {', '.join(part.free_coordinates)}")
    if model.speed:
        out.append(f"forward speed: {speed_label(model)}")
    out.append("state x (the dependent velocities last: they follow from the independent ones):")
    for k, nm in enumerate(state_names(model, [names[i] for i in indep], [names[i] for i in dep])):
        out.append(f"  {k:3d} {nm}")
    out.append(f"parameters ({len(model.parameters)}):")
    for p in model.parameters:
        out.append(f"  {p.name:10s} = {p.default!r:24s} {p.unit:8s} {p.description}")
    return out
