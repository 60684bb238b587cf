"""Initial states: a consistent state from the user's initial values (``<prefix>_initial_state``:
the attitude and joint angles given, the contacts' heights and the couplings' followers solved by
the projection, the dependent velocities from the independent ones by eq. 11), with a damped
Gauss-Newton start where the C's plain Newton steps cannot reach the contacts, and what was not
taken as given said in the user's terms."""
from __future__ import annotations

import numpy as np

from mmsgen.core import layout
from mmsgen.core.errors import StatusError, UsageError
from mmsgen.core.interface import NEWTON, OK, SINGULAR
from mmsgen.model.validity import MAX_VALUE


def followers(cm) -> list:
    """The joint coordinates that the projection solves: couplings' followers, loops' solved
    coordinates, and the joints that keep contacts on the ground (a trailer's hitch)."""
    return [fc for fc in cm.interface.free_coordinates if fc in cm.interface.coordinates]


def initial_names(cm) -> set:
    """What an initial state may be given: independent velocities, joint angles (but not those
    the projection solves, :func:`followers`), and the reference body's x, y, yaw, roll and
    pitch (the entries of the C's ``<prefix>_initial_state``, ``interface.initial``)."""
    return {name for name, _ in cm.interface.initial}


def initial_init(cm, values: dict | None = None) -> np.ndarray:
    """The input of the C's ``<prefix>_initial_state``: its defaults (0 and the joints' nominal
    angles), with ``values`` (name -> value, as :meth:`initial_state` takes them) set."""
    names = [e[0] for e in cm.interface.initial]
    init = np.array([e[1] for e in cm.interface.initial], float)
    for k, v in (values or {}).items():
        init[names.index(k)] = v
    return init


def _check_initial_names(cm, values: dict) -> None:
    allowed = initial_names(cm)
    for k in values:
        if k in followers(cm):
            closing = {c: lp.name for lp in cm.model.loops for c in lp.solve_for}
            coupled = {cp.follower for cp in cm.model.couplings}
            what = f"closes the loop '{closing[k]}'" if k in closing else "follows a coupling" if k in coupled \
                else "keeps the contacts on the ground (the projection's free coordinates, mmsgen info)"
            raise UsageError(f"'{k}' {what}: it is solved from the other joint angles, so it cannot be given")
        if k not in allowed:
            raise UsageError(f"unknown initial value '{k}' (allowed: {', '.join(sorted(allowed))})")
        value = float(values[k])
        if not (abs(value) <= MAX_VALUE):          # NaN fails too
            raise UsageError(f"initial value {k} = {value:.6g}: not a finite number of at most {MAX_VALUE:g} "
                             "in magnitude (SI units: m, rad, m/s, rad/s)")


def initial_state(cm, values: dict | None = None, p=None) -> np.ndarray:
    """A consistent state from initial values.

    Parameters
    ----------
    values : dict, optional
        Name -> value: the independent velocities, the joint angles (not those the projection
        solves, :meth:`followers`), and the reference body's ``x``, ``y``, ``yaw``, ``roll``
        and ``pitch`` (Meijaard's convention; see the header's "frames" section). Missing
        entries are 0, or a joint's nominal angle.
    p : numpy.ndarray, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    numpy.ndarray
        The state (length ``nx``): on the contacts (height, pitch and the couplings' followers
        solved) with the dependent velocities from the independent ones (eq. 11).

    This is the emitted C's ``<prefix>_initial_state``; where its plain Newton steps cannot reach
    the contacts (a vehicle that must tilt far to touch the ground with every contact), a damped
    Gauss-Newton start is tried before giving up.

    Examples
    --------
    >>> cm = open_model("models/rolling_disc.yaml")
    >>> x = cm.initial_state({"roll": 0.1})
    >>> bool(abs(cm.residuals(x, cm.parameters())[0]).max() < 1e-12)
    True
    """
    values = dict(values or {})
    _check_initial_names(cm, values)
    p = cm.parameters() if p is None else p
    x = np.zeros(cm.nx)
    st = cm._call("initial_state", [initial_init(cm, values), p], x, check=False)
    if st == OK:
        return x
    if st == NEWTON:
        return damped_initial_state(cm, values, p)
    if st == SINGULAR:
        raise _undetermined(cm)
    raise StatusError("initial_state", st)


def _undetermined(cm) -> UsageError:
    return UsageError("the independent velocities " + ", ".join(cm.interface.independent) + " do not "
                      "determine the motion at this configuration (the block of the constraints that "
                      "gives the others from them is singular here): start a little away from it")


def start_state(cm, values: dict, p) -> np.ndarray:
    """The state ``initial_state`` starts its projection from, built here in Python from the
    rotations of :mod:`mmsgen.core.rotations` (a computation independent of the C's): the attitude
    R = R(-up, yaw) R(forward, roll) R(-left, pitch) R0, the position, the joint angles and the
    independent velocities, lowered by the mean contact height."""
    from mmsgen.core.rotations import axis_rot, frame_rotation, rotation_to_quat
    up = np.array(cm.interface.ground_up)
    model = cm.model
    fwd = np.array([float(c) for c in model.ground.forward])
    left = np.cross(up, fwd)
    yaw, roll, pitch = values.get("yaw", 0.0), values.get("roll", 0.0), values.get("pitch", 0.0)
    R = axis_rot(-up, yaw) @ axis_rot(fwd, roll) @ axis_rot(-left, pitch)
    R = np.real(R) @ frame_rotation(model.reference, model.ground)
    x = np.zeros(cm.nx)
    x[layout.QUAT] = rotation_to_quat(R)
    x[layout.POS] = values.get("x", 0.0) * fwd + values.get("y", 0.0) * left
    for k, c in enumerate(cm.interface.coordinates):
        x[layout.FIRST_JOINT + k] = values.get(c, model.nominal.get(c, 0.0))
    for nm in cm.interface.independent:
        x[cm.states.index(nm)] = values.get(nm, 0.0)
    h = cm.residuals(x, p)[0][:len(model.contacts)]      # contact heights (then the couplings)
    if len(h):
        x[layout.POS] -= up * float(np.mean(h))
    return x


def _onto_contacts(cm, x, p, iterations=60):
    """Damped Gauss-Newton on the contact heights over the free coordinates, from a start the
    emitted projection's few plain Newton steps may not reach (a stranger's vehicle that must
    tilt far to touch the ground with every contact). x is returned as far as it got."""
    from mmsgen.derivation.partition import perturb
    free = cm.interface.free_coordinates
    if not free:
        return x
    x = np.array(x, float)

    def moved(z, d):
        q = z[:cm.interface.sizes.nq]
        for fc, step in zip(free, d):
            q = perturb(cm.model, q, fc, float(step))
        out = z.copy()
        out[:len(q)] = q
        return out

    for _ in range(iterations):
        h, J = cm.holonomic_jacobian(x, p)
        worst = float(np.abs(h).max(initial=0.0))
        if worst < 1e-12:
            break
        d = np.linalg.lstsq(J, -h, rcond=None)[0]
        scale = 1.0
        while scale > 1e-4:           # halve the step until the worst height decreases
            trial = moved(x, scale * d)
            try:
                if float(np.abs(cm.residuals(trial, p)[0]).max(initial=0.0)) < worst:
                    x = trial
                    break
            except StatusError:
                pass
            scale /= 2
        else:
            break
    return x


def damped_initial_state(cm, values: dict, p) -> np.ndarray:
    """initial_state from a damped Gauss-Newton start on the contacts, where the C's plain Newton
    steps from the mean height did not converge."""
    x = start_state(cm, values, p)
    nu = x[cm.independent_slice].copy()
    x = _onto_contacts(cm, x, p)
    try:
        x = cm.project(x, p)
    except StatusError as e:
        if e.status != NEWTON:
            raise
        h = cm.residuals(x, p)[0]
        k = int(np.argmax(np.abs(h)))
        names = cm.interface.holonomic
        nc, nf = len(h), len(cm.interface.free_coordinates)
        over = (f" ({nc} heights on {nf} free coordinates: the extra contacts must touch the ground where the "
                "others put the body)" if nc > nf else "")
        raise StatusError("initial_state", NEWTON, message=(
            "no initial state: the contacts cannot all be brought onto the ground from this configuration "
            f"(the closest found leaves {names[k]} = {h[k]:.3g}){over}; check the contacts' heights and radii, "
            "or give the reference body's roll and the joint angles of a configuration that stands")) from None
    x[cm.independent_slice] = nu          # the velocities given are kept: v_D follows from them
    try:
        return cm.complete(x, p)
    except StatusError as e:
        if e.status != SINGULAR:
            raise
        raise _undetermined(cm) from None


def initial_adjustments(cm, values: dict, x, p=None) -> list[str]:
    """What ``initial_state`` did not take as given, in the user's terms: an attitude outside
    its range (yaw and pitch in (-pi, pi], roll in [-pi/2, pi/2]) read back as another angle,
    or a value the projection on the contacts changed (a pitch or height the contacts fix)."""
    p = cm.parameters() if p is None else p
    y = dict(zip(cm.outputs, cm.named_outputs(x, p)))
    got = {**y, **{nm: x[cm.states.index(nm)] for nm in cm.states}}
    out = []
    for name, value in values.items():
        if name not in got:
            continue
        used = float(got[name])
        limit = np.pi / 2 if name == "roll" else np.pi
        if name in ("yaw", "roll", "pitch") and not -limit < value <= limit:
            out.append(f"{name}={value:g} is outside its range ({'[-pi/2, pi/2]' if name == 'roll' else '(-pi, pi]'}):"
                       f" the same attitude has {name} = {used:.6g} rad")
            continue
        if abs(value - used) > 1e-9 * max(1.0, abs(value)):
            out.append(f"{name}={value:g} was changed by the projection on the contacts: {name} = {used:.6g}")
    return out
