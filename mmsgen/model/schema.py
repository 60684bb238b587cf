"""The typed, checked description of a mobile multibody system (paper §2).

A :class:`Model` is what the loader produces from a YAML file and what the derivation consumes.
Every geometric or inertial quantity is a SymPy expression of the model's named parameters, so one
derivation serves every parameter value.  Bodies are stored in the paper's order: B0 first (the
reference body), then towards the tips, each body after its parent.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from mmsgen.core.errors import ModelError
from mmsgen.model.errors import field_name

Vec3 = tuple  # three SymPy expressions
Mat3 = tuple  # three rows of three SymPy expressions


@dataclass(frozen=True)
class Parameter:
    name: str
    symbol: sp.Symbol
    default: float
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Derived:
    """A derived quantity: a name for an expression of the parameters and earlier derived
    quantities. It stays a symbol in every other expression (so a chain of them costs linear
    time), and the emitted <prefix>_prepare computes it once per parameter set."""
    name: str
    symbol: sp.Symbol
    expr: sp.Expr


@dataclass(frozen=True)
class Joint:
    """The joint j between a body and its parent: ``i g_j(r_j)`` of eq. (1).

    ``origin`` is iP_j (the joint centre O_j in the parent frame), ``rotation`` the fixed part of
    iR_j (columns: the child's axes at r_j = 0 in the parent frame) and ``axis`` the unit vector a_j
    of the joint axis in the child frame.  A revolute joint turns about it: iR_j(r) = R0 Rot(a, r).
    """
    type: str                  # 'revolute' (turns about axis) or 'prismatic' (slides along it)
    coordinate: str            # name of r_j
    rate: str                  # name of rdot_j
    origin: Vec3
    rotation: Mat3
    axis: Vec3
    stiffness: object = 0      # a spring: torque -stiffness (r - rest) on the child
    rest: object = 0
    damping: object = 0        # a damper: torque -damping rdot on the child


@dataclass(frozen=True)
class Body:
    name: str
    index: int
    parent: int | None          # index of the antecedent body a(j); None for B0
    joint: Joint | None
    mass: sp.Expr
    com: Vec3                   # centre of mass in the body frame
    inertia: Mat3               # inertia tensor at the centre of mass, body axes


@dataclass(frozen=True)
class Contact:
    """A persistent contact of a body with the ground, handled by the contact model ``type``."""
    name: str
    type: str
    body: int
    data: dict                  # contact-model specific fields (SymPy expressions)
    angle_name: str             # name of the contact-angle output (e.g. psi2)
    friction: float | None = None   # Coulomb coefficient: the run reports where the contact would slip


@dataclass(frozen=True)
class Coupling:
    """A holonomic relation phi(r) = 0 between joint coordinates (a closed linkage such as an
    Ackermann steering, or gears): its row d phi / d r . rdot = 0 joins the constraints (10), its
    multiplier is the generalised force the linkage transmits, and the projection on the holonomic
    constraints adjusts ``follower`` to keep phi at zero."""
    name: str
    follower: str               # the coordinate the relation determines
    expr: sp.Expr               # phi, in the joint coordinates and the parameters
    description: str = ""


@dataclass(frozen=True)
class Loop:
    """A loop closure between two bodies of the tree (mmsgen.derivation.loops): a point of ``body`` held on a
    point of ``other`` (``spherical``: 3 rows), and for a ``hinge`` also ``axis`` of body held along
    ``other_axis`` of other (2 more rows). Its rows join (10), its residuals the holonomic ones, its
    multipliers are the force (and moment) ``other`` exerts on ``body``, in F0's axes; the projection
    keeps it closed by adjusting ``solve_for``."""
    name: str
    type: str                   # 'spherical' or 'hinge'
    body: int
    point: tuple                # in body's frame
    other: int
    other_point: tuple          # in other's frame
    axis: tuple | None = None   # hinge: in body's frame
    other_axis: tuple | None = None
    other_normals: tuple = ()   # hinge: two unit vectors of other's frame normal to other_axis (the
    #                             rows hold axis normal to both)
    solve_for: tuple = ()       # the joint coordinates the projection adjusts to close it
    description: str = ""

    @property
    def n_rows(self) -> int:
        return 3 if self.type == "spherical" else 5


@dataclass(frozen=True)
class Output:
    name: str
    expr: sp.Expr
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Frame:
    """Which axes of a frame are 'up' and 'forward' (unit vectors in that frame). For the ground,
    ``incline`` tilts gravity from -up towards +forward: the plane descends along forward."""
    up: Vec3
    forward: Vec3
    incline: object = 0

    @property
    def left(self) -> Vec3:
        u, f = self.up, self.forward
        return (u[1] * f[2] - u[2] * f[1], u[2] * f[0] - u[0] * f[2], u[0] * f[1] - u[1] * f[0])


@dataclass(frozen=True)
class Model:
    name: str
    source: str                         # path of the model file as given
    source_hash: str                    # sha256 of the file's bytes
    description: str
    parameters: tuple[Parameter, ...]
    bodies: tuple[Body, ...]
    contacts: tuple[Contact, ...]
    gravity: sp.Expr                    # magnitude g, acting along -up
    ground: Frame                       # ground frame axes
    reference: Frame                    # axes of B0 used for yaw/roll/pitch
    velocity_names: tuple[str, ...]     # names of eta_0 components, then joint rates
    independent: tuple[str, ...] | None  # declared independent velocities (None: automatic)
    speed: str | None                   # the independent velocity that gives the forward speed
    outputs: tuple[Output, ...] = field(default_factory=tuple)
    nominal: dict = field(default_factory=dict)   # nominal joint angles for linearisation
    couplings: tuple[Coupling, ...] = field(default_factory=tuple)
    loops: tuple[Loop, ...] = field(default_factory=tuple)   # loop closures between bodies
    speed_scale: object = 1                # forward speed = speed_scale * (the speed velocity)
    derived: tuple[Derived, ...] = field(default_factory=tuple)   # in definition (dependency) order
    strict_inertia: bool = False        # the triangle inequality refused (loader and <prefix>_prepare), not warned
    locations: dict = field(default_factory=dict, compare=False, repr=False)   # field path -> (line, column)

    def error(self, path: tuple, message: str) -> ModelError:
        """A ModelError located at the field ``path`` of the model file (or its nearest parent)."""
        at = tuple(path)
        while at not in self.locations and at:
            at = at[:-1]
        line, column = self.locations.get(at, (None, None))
        return ModelError(self.source, line, column, field_name(path), message)

    @property
    def n_joints(self) -> int:
        return len(self.bodies) - 1

    @property
    def n_velocities(self) -> int:
        return 6 + self.n_joints

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(b.joint.coordinate for b in self.bodies[1:] if b.joint is not None)

    @property
    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        return tuple(p.symbol for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    def values(self, overrides: dict | None = None) -> dict:
        """symbol -> float of every parameter (its default, or ``overrides[name]``) and of every
        derived quantity, evaluated in order (one pass over each definition's distinct nodes)."""
        from mmsgen.model.expr import float_value
        values = {p.symbol: float((overrides or {}).get(p.name, p.default)) for p in self.parameters}
        for d in self.derived:
            values[d.symbol] = float_value(d.expr, values)
        return values

    def substitutions(self, overrides: dict | None = None, digits: int = 17) -> dict:
        """:meth:`values` as SymPy Floats, for ``xreplace`` on the model's expressions."""
        return {s: sp.Float(v, digits) for s, v in self.values(overrides).items()}

    def children(self, index: int) -> list[int]:
        return [b.index for b in self.bodies if b.parent == index]
