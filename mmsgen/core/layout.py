"""The state layout, named once.

    x = (eR0 as a unit quaternion (w, x, y, z) | position of O0 | joint coordinates r | independent velocities nu | dependent velocities v_D)
         0 ... 3                              | 4 ... 6        | 7 ... 7+n-1         | 7+n ... 7+n+p-1           | 7+n+p ...

The velocity part (nu, v_D) is the whole velocity v = (eta0, rdot) of eq. (10), permuted: nu first,
in the order of the model's independent velocities, then the others. Only nu is free (v_D follows
from it through the contacts, eq. 11), but the state carries all of v, so that a state keeps its
meaning at configurations where nu alone does not determine the motion (where the block C_D that
gives v_D from nu is singular, as the bicycle's is at a steer angle near 92 degrees): the emitted
functions read v as given and never divide by that block there.

The emitted header names every entry (<PREFIX>_X_<NAME>) and the emitted C reads and writes the
state through those macros only; Python code that handles states numerically takes the offsets
from here.
"""
from __future__ import annotations

QUATERNION = ("quat_w", "quat_x", "quat_y", "quat_z")
POSITION = ("pos_x", "pos_y", "pos_z")
# what places the reference body, in the user's terms: its x and y on the ground, and its attitude
# (yaw, roll, pitch in Meijaard's convention): initial values of every model, the attitude its outputs too
ATTITUDE = ("yaw", "roll", "pitch")
POSE = ("x", "y") + ATTITUDE
QUAT = slice(0, 4)                 # the orientation of B0
POS = slice(4, 7)                  # the position of O0
FIRST_JOINT = 7                    # the joint coordinates follow


def state_names(coordinates, independent_names, dependent_names=()) -> list[str]:
    """The names of the state's entries, in order."""
    return list(QUATERNION) + list(POSITION) + list(coordinates) + list(independent_names) + list(dependent_names)


def joints(n_joints: int) -> slice:
    """The joint coordinates r of a model with ``n_joints`` joints."""
    return slice(FIRST_JOINT, FIRST_JOINT + n_joints)


def velocities(n_joints: int, n_independent: int) -> slice:
    """The independent velocities nu."""
    return slice(FIRST_JOINT + n_joints, FIRST_JOINT + n_joints + n_independent)


def dependent_velocities(n_joints: int, n_independent: int) -> slice:
    """The dependent velocities v_D (eq. 11), after nu."""
    return slice(FIRST_JOINT + n_joints + n_independent, None)


def joint_index(coordinates, coordinate: str) -> int:
    """Where the joint coordinate ``coordinate`` sits in the state."""
    return FIRST_JOINT + list(coordinates).index(coordinate)


def n_configuration(n_joints: int) -> int:
    """The configuration part of the state: quaternion, position, joint coordinates."""
    return FIRST_JOINT + n_joints
