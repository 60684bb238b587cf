"""SymBRiM's own derivation of the bicycle-rider models, as an independent peer for mmsgen's.

SymBRiM (TU Delft's modular bicycle-rider models on sympy.physics.mechanics) builds each model
from its components and derives Kane's equations, M(q, u) (qdot, udot) = F(q, u), with its own
coordinates (Moore's: the rear contact's x, y, then yaw, roll and pitch of the rear frame, the
joint angles) and its own generalised speeds. Nothing of mmsgen takes part. The derivation is slow
(seconds to minutes), so its results are printed once as NumPy code and cached by the content of
this file and the versions of SymBRiM and SymPy (in mmsgen's cache directory: ``MMSGEN_CACHE``).

``Peer.state(...)`` turns a SymBRiM configuration and independent speeds into mmsgen's state
(quaternion and position of the rear frame, joint angles, body-frame velocities), and
``Peer.velocity_rates(...)`` gives the time derivatives of those velocities from SymBRiM's
accelerations: what mmsgen's rhs returns for them.
"""
from __future__ import annotations

import hashlib
import importlib.metadata
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from mmsgen.runtime.build import cache_dir
from mmsgen.core.rotations import rotation_to_quat

HERE = Path(__file__)


# -- the models, from SymBRiM's components ---------------------------------------------------------
def _whipple(suspension: bool = False):
    from symbrim.bicycle import (FlatGround, KnifeEdgeWheel, NonHolonomicTire, RigidFrontFrame,
                                 RigidRearFrame, SuspensionRigidFrontFrame, WhippleBicycleMoore)
    bike = WhippleBicycleMoore("bike")
    bike.ground = FlatGround("ground")
    bike.rear_frame = RigidRearFrame("rear_frame")
    bike.front_frame = (SuspensionRigidFrontFrame if suspension else RigidFrontFrame)("front_frame")
    bike.rear_wheel = KnifeEdgeWheel("rear_wheel")
    bike.front_wheel = KnifeEdgeWheel("front_wheel")
    bike.rear_tire = NonHolonomicTire("rear_tire")
    bike.front_tire = NonHolonomicTire("front_tire")
    return bike


def build_rider_lean():
    """WhippleBicycleMoore with a PlanarPelvis on a SideLeanSeat (spring-damper and torque)."""
    from symbrim.brim import BicycleRider, SideLeanSeat, SideLeanSeatSpringDamper, SideLeanSeatTorque
    from symbrim.rider import PlanarPelvis, Rider
    bike = _whipple()
    rider = Rider("rider")
    rider.pelvis = PlanarPelvis("pelvis")
    br = BicycleRider("br")
    br.bicycle, br.rider = bike, rider
    br.seat = SideLeanSeat("seat")
    br.seat.add_load_groups(SideLeanSeatSpringDamper("seat"), SideLeanSeatTorque("seat"))
    br.define_all()
    system = br.to_system()
    return bike, system, (list(br.seat.q), []), (list(br.seat.u), [])


def build_rider_arms():
    """build_rider_lean with a PlanarTorso fixed on the pelvis (FixedSacrum), and arms on spherical
    shoulders with pin elbows (PinElbowStick*Arm, Spherical*Shoulder) whose hands hold the
    handlebar (HolonomicHandGrips: two loops of three rows)."""
    from symbrim.brim import (BicycleRider, HolonomicHandGrips, SideLeanSeat, SideLeanSeatSpringDamper,
                              SideLeanSeatTorque)
    from symbrim.rider import (FixedSacrum, PinElbowStickLeftArm, PinElbowStickRightArm, PlanarPelvis,
                               PlanarTorso, Rider, SphericalLeftShoulder, SphericalRightShoulder)
    bike = _whipple()
    rider = Rider("rider")
    rider.pelvis = PlanarPelvis("pelvis")
    rider.torso = PlanarTorso("torso")
    rider.sacrum = FixedSacrum("sacrum")
    rider.left_arm = PinElbowStickLeftArm("left_arm")
    rider.right_arm = PinElbowStickRightArm("right_arm")
    rider.left_shoulder = SphericalLeftShoulder("left_shoulder")
    rider.right_shoulder = SphericalRightShoulder("right_shoulder")
    br = BicycleRider("br")
    br.bicycle, br.rider = bike, rider
    br.seat = SideLeanSeat("seat")
    br.seat.add_load_groups(SideLeanSeatSpringDamper("seat"), SideLeanSeatTorque("seat"))
    br.hand_grips = HolonomicHandGrips("hand_grips")
    br.define_all()
    system = br.to_system()
    # each arm keeps one motion, its swivel about the shoulder-hand line: the shoulder's rotation
    # is independent, its flexion and adduction and the elbow follow from the grip
    sh, arm = (rider.left_shoulder, rider.right_shoulder), (rider.left_arm, rider.right_arm)
    q_ind = [*br.seat.q, *(s.q[2] for s in sh)]
    q_dep = [x for s, a in zip(sh, arm) for x in (s.q[0], s.q[1], a.q[0])]
    u_ind = [*br.seat.u, *(s.u[2] for s in sh)]
    u_dep = [x for s, a in zip(sh, arm) for x in (s.u[0], s.u[1], a.u[0])]
    return bike, system, (q_ind, q_dep), (u_ind, u_dep)


def build_suspension():
    """WhippleBicycleMoore on a SuspensionRigidFrontFrame (its spring-damper built in)."""
    bike = _whipple(suspension=True)
    bike.define_all()
    system = bike.to_system()
    return bike, system, (list(bike.front_frame.q), []), (list(bike.front_frame.u), [])


BUILDERS = {"bicycle_rider_lean": build_rider_lean, "bicycle_rider_arms": build_rider_arms,
            "bicycle_suspension": build_suspension}
# SymBRiM's symbols mmsgen has no use for: a torque input's value, set per state; d9 places the
# fork's collinear spring forces, which make no moment
PEER_ONLY = {"seat_T": 0.0, "front_frame_d9": 0.05}
# SymBRiM's own route (Kane's equations with the dependent speeds eliminated symbolically) where
# SymPy does it in seconds; the constrained system solved numerically where it would take minutes
METHOD = {"bicycle_rider_lean": "kane", "bicycle_rider_arms": "kkt", "bicycle_suspension": "kane"}


# -- printing the derivation once, as NumPy code ---------------------------------------------------
def _symbol(f) -> sp.Symbol:
    return sp.Symbol(str(f.func) if isinstance(f, sp.core.function.AppliedUndef) else str(f))


def _numpy_function(name: str, args: list, exprs: sp.Matrix) -> str:
    """def name(q, u, p, ud): the matrix exprs, common subexpressions first (NumPy, complex-safe)."""
    from sympy.printing.numpy import NumPyPrinter
    printer = NumPyPrinter({"fully_qualified_modules": True, "allow_unknown_functions": False})
    repl, (red,) = sp.cse([exprs], symbols=sp.numbered_symbols("_x"))
    lines = [f"def {name}({', '.join(a for a, _ in args)}):"]
    for arg, syms in args:
        if syms:
            lines.append(f"    {', '.join(str(s) for s in syms)}, = {arg}")
    lines += [f"    {s} = {printer.doprint(e)}" for s, e in repl]
    rows = ", ".join("[" + ", ".join(printer.doprint(e) for e in red.row(i)) + "]" for i in range(red.rows))
    lines.append(f"    return numpy.array([{rows}], dtype=numpy.result_type(*[numpy.asarray(a) for a in "
                 f"({', '.join(a for a, _ in args)})], float))")
    return "\n".join(lines) + "\n"


def peer_system(kind: str):
    """(bike, system): one model from SymBRiM's components, under gravity, its coordinates and
    speeds split into independent and dependent ones (Moore's: the pitch, the rear contact's speeds,
    the front wheel's, and whatever closes a loop)."""
    bike, system, (extra_q, extra_q_dep), (extra_u, extra_u_dep) = BUILDERS[kind]()
    g = sp.Symbol("g")
    system.apply_uniform_gravity(-g * bike.ground.get_normal(bike.ground.origin))
    system.q_ind = [*bike.q[:4], *bike.q[5:], *extra_q]
    system.q_dep = [bike.q[4], *extra_q_dep]
    system.u_ind = [bike.u[3], *bike.u[5:7], *extra_u]
    system.u_dep = [*bike.u[:3], bike.u[4], bike.u[7], *extra_u_dep]
    system.validate_system()
    return bike, system


def tree_with_constraints(system):
    """Kane's equations of the tree with every speed independent (sympy.physics.mechanics on
    SymBRiM's bodies, joints and loads), with SymBRiM's velocity constraints A u = 0 kept apart:
    (M, F, A, Adot u, qdot, kinematic differential equations). The constrained system
    M udot - A^T mu = F, A udot = -Adot u is then solved numerically: the symbolic elimination of
    twelve dependent speeds, SymBRiM's own route, takes SymPy many minutes."""
    from sympy.physics.mechanics import KanesMethod
    loads = list(system.loads) + [load for act in system.actuators for load in act.to_loads()]
    eom = KanesMethod(system.frame, q_ind=list(system.q), u_ind=list(system.u), kd_eqs=list(system.kdes),
                      forcelist=loads, bodies=list(system.bodies), explicit_kinematics=True)
    eom.kanes_equations(list(system.bodies), loads)
    q_all, u_all = list(system.q), list(system.u)
    qd = eom.kindiffdict()
    A = sp.Matrix(system.velocity_constraints).xreplace(qd).jacobian(u_all)
    tt = _time()
    Adot_u = (A * sp.Matrix(u_all)).diff(tt).xreplace({u.diff(tt): 0 for u in u_all}).xreplace(qd)
    return eom.mass_matrix, eom.forcing, A, Adot_u, sp.Matrix([qd[x.diff(tt)] for x in q_all]), qd


def derive(kind: str) -> str:
    """SymBRiM's equations of one model, as the text of a Python module."""
    bike, system = peer_system(kind)
    kkt = METHOD[kind] == "kkt"
    if kkt:
        *eoms, qd = tree_with_constraints(system)
        eoms = tuple(eoms)
        q_all, u_all = list(system.q), list(system.u)
    else:
        system.form_eoms(constraint_solver="CRAMER")
        q_all, u_all = list(system.q), list(system.u)      # the order of (qdot, udot) in Kane's equations
        qd = system.eom_method.kindiffdict()                          # qdot in terms of the speeds
        eoms = (system.mass_matrix_full, system.forcing_full)
    t = sp.Symbol("t")
    qs, us = [_symbol(x) for x in q_all], [_symbol(x) for x in u_all]
    uds = [sp.Symbol(f"ud_{s}") for s in us]
    # everything else time-varying (a spring's stiffness, a torque) is a parameter here
    time_varying = set()
    printed = (*eoms, sp.Matrix(system.holonomic_constraints), sp.Matrix(system.velocity_constraints))
    for e in printed:
        time_varying |= {f for f in e.atoms(sp.core.function.AppliedUndef) if f not in q_all and f not in u_all}
    params = sorted({s for e in printed for s in e.free_symbols if s != t and s.name != "t"}
                    | {_symbol(f) for f in time_varying}, key=str)
    ud = {u.diff(): s for u, s in zip(u_all, uds)}
    plain = {**{x: s for x, s in zip(q_all, qs)}, **{x: s for x, s in zip(u_all, us)},
             **{f: _symbol(f) for f in time_varying}}

    def to_plain(m):
        return sp.Matrix(m).xreplace(ud).xreplace(qd).xreplace(plain)
    N, rear = bike.ground.frame, bike.rear_frame.body.frame
    centre = bike.rear_wheel.center
    omega = rear.ang_vel_in(N).to_matrix(rear)
    vel = centre.vel(N).to_matrix(rear)
    kinematics = sp.Matrix([*N.dcm(rear), *centre.pos_from(bike.ground.origin).to_matrix(N), *vel, *omega])
    tt = _time()
    rates = sp.Matrix([*vel.diff(tt), *omega.diff(tt)])
    args = [("q", qs), ("u", us), ("p", params)]
    src = [f"# SymBRiM {importlib.metadata.version('symbrim')}, SymPy {sp.__version__}: {kind}\n",
           "import numpy\n\n",
           f"Q = {[str(s) for s in qs]!r}\nU = {[str(s) for s in us]!r}\nP = {[str(s) for s in params]!r}\n",
           f"Q_DEP = {[str(_symbol(x)) for x in system.q_dep]!r}\nU_DEP = {[str(_symbol(x)) for x in system.u_dep]!r}\n\n",
           *([_numpy_function(nm, args, to_plain(e)) for nm, e in
              zip(("mass_matrix", "forcing", "constraint_jacobian", "constraint_bias", "qdot"), eoms)] if kkt else
             [_numpy_function("mass_matrix_full", args, to_plain(eoms[0])),
              _numpy_function("forcing_full", args, to_plain(eoms[1]))]),
           _numpy_function("holonomic", args, to_plain(system.holonomic_constraints)),
           _numpy_function("velocity_constraints", args, to_plain(system.velocity_constraints)),
           _numpy_function("kinematics", args, to_plain(kinematics)),
           _numpy_function("rates", args + [("ud", uds)], to_plain(rates))]
    return "".join(src)


def _time():
    from sympy.physics.mechanics import dynamicsymbols
    return dynamicsymbols._t


def cached_module(kind: str) -> dict:
    """The printed derivation of one model (derived and cached on first use)."""
    key = hashlib.sha256("\0".join([HERE.read_text(), kind, importlib.metadata.version("symbrim"),
                                    sp.__version__]).encode()).hexdigest()[:24]
    path = cache_dir("symbrim") / f"{kind}-{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")          # two test workers may derive it at once
        tmp.write_text(derive(kind))
        tmp.replace(path)
        for stale in path.parent.glob(f"{kind}-*.py"):         # an older peer's or SymBRiM's derivation
            if stale != path:
                stale.unlink(missing_ok=True)
    namespace: dict = {}
    exec(compile(path.read_text(), str(path), "exec"), namespace)       # our own cache, private (0700)
    return namespace


# -- evaluating it ---------------------------------------------------------------------------------
@dataclass
class Peer:
    """SymBRiM's model ``kind`` with the parameter values ``params`` (SymBRiM's symbol names)."""
    kind: str
    params: dict

    def __post_init__(self):
        self.ns = cached_module(self.kind)
        self.Q, self.U, self.P = self.ns["Q"], self.ns["U"], self.ns["P"]
        missing = [n for n in self.P if n not in self.params]
        if missing:
            raise KeyError(f"no value for SymBRiM's parameters {missing}")
        self.p = np.array([self.params[n] for n in self.P], float)
        self.dep_q = [self.Q.index(n) for n in self.ns["Q_DEP"]]
        self.dep_u = [self.U.index(n) for n in self.ns["U_DEP"]]

    def coordinates(self, values: dict) -> np.ndarray:
        """q from names -> values (0 where not given)."""
        q = np.zeros(len(self.Q), dtype=np.result_type(*values.values(), float))
        for k, v in values.items():
            q[self.Q.index(k)] = v
        return q

    def close(self, q):
        """q with its dependent coordinate (the pitch) solved from the holonomic constraint (Newton,
        complex-step safe: the iteration is analytic in q)."""
        q = np.array(q, dtype=np.result_type(q, float))
        zero_u = np.zeros(len(self.U))

        def h(q):
            return self.ns["holonomic"](q, zero_u, self.p).ravel()
        for _ in range(50):
            cols = []
            for k in self.dep_q:                 # the Jacobian by central differences, a column each
                e = np.zeros(len(q))
                e[k] = 1e-7
                cols.append((h(q + e) - h(q - e)) / 2e-7)
            step = np.linalg.solve(np.column_stack(cols), h(q))
            q[self.dep_q] -= step
            if np.max(np.abs(step)) < 1e-15:
                break
        return q

    def speeds(self, q, u_ind: dict):
        """All of SymBRiM's speeds from the independent ones (names -> values): the velocity
        constraints are linear in u, solved for the dependent speeds."""
        n = len(self.U)
        u = np.zeros(n, dtype=np.result_type(q, *u_ind.values(), float))
        for k, v in u_ind.items():
            u[self.U.index(k)] = v
        A = np.column_stack([self.ns["velocity_constraints"](q, np.eye(n)[j], self.p).ravel()
                             - self.ns["velocity_constraints"](q, np.zeros(n), self.p).ravel() for j in range(n)])
        free = [j for j in range(n) if j not in self.dep_u]
        u[self.dep_u] = np.linalg.solve(A[:, self.dep_u], -A[:, free] @ u[free])
        return u

    def accelerations(self, q, u, taus: dict | None = None):
        """(qdot, udot) from Kane's equations."""
        p = self.p.copy()
        for k, v in (taus or {}).items():
            p[self.P.index(k)] = v
        if "mass_matrix_full" in self.ns:
            M = self.ns["mass_matrix_full"](q, u, p)
            F = self.ns["forcing_full"](q, u, p).ravel()
            sol = np.linalg.solve(M, F)
            return sol[:len(self.Q)], sol[len(self.Q):]
        M, F = self.ns["mass_matrix"](q, u, p), self.ns["forcing"](q, u, p).ravel()
        A, b = self.ns["constraint_jacobian"](q, u, p), self.ns["constraint_bias"](q, u, p).ravel()
        n, m = M.shape[0], A.shape[0]
        K = np.block([[M, A.T], [A, np.zeros((m, m))]])
        sol = np.linalg.solve(K, np.concatenate([F, -b]))
        return self.ns["qdot"](q, u, p).ravel(), sol[:n]

    def mmsgen_state(self, cm, q, u, joints: dict):
        """mmsgen's state for SymBRiM's (q, u): the rear frame's attitude and wheel centre, the joint
        angles (``joints``: mmsgen's coordinate -> SymBRiM's), and the velocities in the rear frame."""
        k = self.ns["kinematics"](q, u, self.p).ravel()
        R, pos, V, W = k[:9].reshape(3, 3), k[9:12], k[12:15], k[15:18]
        names = cm.meta["states"]
        x = np.zeros(cm.nx)
        x[0:4] = rotation_to_quat(np.real(R))
        x[4:7] = np.real(pos)
        values = dict(zip(["V0x", "V0y", "V0z", "Omega0x", "Omega0y", "Omega0z"], np.real(np.concatenate([V, W]))))
        for ours, theirs in joints.items():
            x[names.index(ours)] = np.real(q[self.Q.index(theirs)])
            values[rate_of(cm, ours)] = np.real(u[self.U.index(speed_of(theirs))])
        for nm, v in values.items():
            x[names.index(nm)] = v
        return x

    def velocity_rates(self, q, u, ud, cm, joints: dict):
        """The time derivatives of mmsgen's velocities (V0 and Omega0 in the rear frame, the joint
        rates) from SymBRiM's accelerations, in the order of mmsgen's state."""
        r = self.ns["rates"](q, u, self.p, ud).ravel()
        values = dict(zip(["V0x", "V0y", "V0z", "Omega0x", "Omega0y", "Omega0z"], r))
        for ours, theirs in joints.items():
            values[rate_of(cm, ours)] = ud[self.U.index(speed_of(theirs))]
        names = cm.meta["states"]
        first = names.index(cm.meta["independent"][0])
        return np.array([values[n] for n in names[first:]])


def speed_of(coordinate: str) -> str:
    """SymBRiM's speed of a coordinate: bike_q7 -> bike_u7, seat_q -> seat_u,
    left_arm_q_elbow_flexion -> left_arm_u_elbow_flexion."""
    k = coordinate.rfind("_q")
    return coordinate[:k] + "_u" + coordinate[k + 2:]


def rate_of(cm, coordinate: str) -> str:
    """mmsgen's rate of a joint coordinate."""
    return next(b.joint.rate for b in cm.model.bodies if b.joint and b.joint.coordinate == coordinate)
