"""An independent numerical implementation of the method, for checking the generated C.

It shares nothing with the symbolic path but the model and the contact registry's declarations
(plain data: which point of a contact touches the ground, along which directions its rows run):
it imports nothing of the derivation, not even its spatial algebra, and nothing of the derivation
imports it (tests/test_layout.py reads the imports to hold both rules). every body is written in its own (spinning)
frame, Jacobians are built from dense 6x6 adjoint matrices, the inertia matrix is sum J^T M J,
the time derivatives Jdot v and Cdot v are taken by complex step along the motion, and the
contact constraints are projected out with a numerical (SVD) null space as the paper's Matlab did
(§6.3): a = N w + a_p with C a_p = -Cdot v, N^T M N w = N^T (tau - F - M a_p), and the multipliers
solve C^T lambda = M a + F - tau in the least-squares sense. A coupling phi(r) = 0 adds the row
d phi / d r (its gradient by SymPy, evaluated by NumPy) on the joint rates; a loop closure adds the
velocity of its point on body a relative to its point on body b (and a hinge the relative angular
velocity about u_a x w_k), from the joint columns of the dense Jacobians.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import sympy as sp

from mmsgen.model.contact_types import CONTACT_TYPES
from mmsgen.core.layout import POS, QUAT, dependent_velocities, joints, velocities
from mmsgen.model.schema import Model

CSTEP = 1e-30


def _f(expr, subs) -> float:
    return float(sp.sympify(expr).xreplace(subs).evalf(17)) if sp.sympify(expr).free_symbols else float(expr)


def hat(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=v.dtype if hasattr(v, "dtype") else float)


def axis_rot(a, angle):
    c, s = np.cos(angle), np.sin(angle)
    A = hat(a.astype(complex) if np.iscomplexobj(angle) else a)
    return np.eye(3) + s * A + (1 - c) * (A @ A)


def adjoint(R, P):
    """Ad of the pose (R, P): maps a twist in the moved frame to the reference frame."""
    Ad = np.zeros((6, 6), dtype=np.result_type(R, P))
    Ad[:3, :3] = R
    Ad[:3, 3:] = hat(P) @ R
    Ad[3:, 3:] = R
    return Ad


def _left(q) -> np.ndarray:
    """The matrix of p -> q p (Hamilton product, quaternions as (w, x, y, z))."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def quat_to_R(q):
    """The rotation of a quaternion (normalised first), as a numpy array: the matrix of
    v -> q v q*, i.e. q's left multiplication after q*'s right multiplication."""
    q = np.asarray(q, float) / math.sqrt(float(np.dot(q, q)))
    w, x, y, z = q
    right_conj = np.array([[w, x, y, z], [-x, w, -z, y], [-y, z, w, -x], [-z, -y, x, w]])     # p -> p q*
    return (_left(q) @ right_conj)[1:, 1:]


def quat_mul(a, b):
    """Hamilton product a b, as a's left-multiplication matrix applied to b."""
    return _left(np.asarray(a)) @ np.asarray(b)


class Reference:
    """The model evaluated numerically for one set of parameter values."""

    def __init__(self, model: Model, params: dict | None = None, independent: list[str] | None = None):
        self.model = model
        subs = model.substitutions(params)          # the parameters, then the derived quantities
        self.g = _f(model.gravity, subs)
        self.up_e = np.array([_f(c, subs) for c in model.ground.up])
        self.fwd_e = np.array([_f(c, subs) for c in model.ground.forward])
        alpha = _f(model.ground.incline, subs)
        self.lift_e = math.cos(alpha) * self.up_e - math.sin(alpha) * self.fwd_e   # -gravity / g
        self.bodies = []
        for b in model.bodies:
            m = _f(b.mass, subs)
            G = np.array([_f(c, subs) for c in b.com])
            Ig = np.array([[_f(c, subs) for c in row] for row in b.inertia])
            IO = Ig + m * (G @ G * np.eye(3) - np.outer(G, G))
            Mb = np.zeros((6, 6))
            Mb[:3, :3] = m * np.eye(3)
            Mb[:3, 3:] = -m * hat(G)
            Mb[3:, :3] = m * hat(G)
            Mb[3:, 3:] = IO
            entry: dict[str, Any] = dict(mass=m, com=G, M=Mb, parent=b.parent)
            if b.joint is not None:
                entry.update(R0=np.array([[_f(c, subs) for c in row] for row in b.joint.rotation]),
                             P=np.array([_f(c, subs) for c in b.joint.origin]),
                             axis=np.array([_f(c, subs) for c in b.joint.axis]),
                             spring=(_f(b.joint.stiffness, subs), _f(b.joint.rest, subs)),
                             damping=_f(b.joint.damping, subs), prismatic=b.joint.type == "prismatic")
            self.bodies.append(entry)
        self.contacts: list[dict[str, Any]] = []
        for c in model.contacts:
            t = CONTACT_TYPES[c.type]
            entry = dict(type=c.type, body=c.body, touch=t.touch, directions=t.directions)
            for key, val in c.data.items():
                entry[key] = np.array([_f(x, subs) for x in val]) if isinstance(val, tuple) else _f(val, subs)
            self.contacts.append(entry)
        self.N = model.n_velocities
        # couplings phi(r) = 0: phi and its gradient over the joint coordinates, as numpy functions
        # (complex arguments allowed, for the complex-step derivatives)
        r_syms = [sp.Symbol(c, real=True) for c in model.coordinates]
        self.couplings = []
        for cp in model.couplings:
            phi = cp.expr.xreplace(subs)
            self.couplings.append((sp.lambdify([r_syms], phi, "numpy"),
                                   sp.lambdify([r_syms], [sp.diff(phi, s) for s in r_syms], "numpy"),
                                   list(model.coordinates).index(cp.follower)))
        # loop closures: a point of body a on a point of body b (and a hinge's axis normal to b's w_k)
        vec = lambda t: np.array([_f(c, subs) for c in t])      # noqa: E731
        self.loops: list[dict[str, Any]] = [
            dict(a=lp.body, b=lp.other, Pa=vec(lp.point), Pb=vec(lp.other_point),
                 ua=None if lp.axis is None else vec(lp.axis), w=[vec(w) for w in lp.other_normals])
            for lp in model.loops]
        self.m = (sum(len(CONTACT_TYPES[c["type"]].rows) for c in self.contacts) + len(self.couplings)
                  + sum(3 + len(lp["w"]) for lp in self.loops))
        names = list(model.velocity_names)
        indep = independent or model.independent
        self.independent: list[int] | None = [names.index(v) for v in indep] if indep else None
        self.dependent = None if self.independent is None else \
            [i for i in range(self.N) if i not in self.independent]

    # -- kinematics in the spinning body frames -------------------------------------------------
    def poses(self, r):
        """0g_j = (0R_j, 0P_j) for every body."""
        out = [(np.eye(3, dtype=np.result_type(r, float)), np.zeros(3, dtype=np.result_type(r, float)))]
        for j, b in enumerate(self.bodies[1:], start=1):
            Rp, Pp = out[b["parent"]]
            if b["prismatic"]:
                out.append((Rp @ b["R0"], Pp + Rp @ (b["P"] + r[j - 1] * (b["R0"] @ b["axis"]))))
            else:
                out.append((Rp @ b["R0"] @ axis_rot(b["axis"], r[j - 1]), Pp + Rp @ b["P"]))
        return out

    def jacobians(self, r):
        """J_j with eta_j = J_j (eta0, rdot), in F_j."""
        poses = self.poses(r)
        Js = []
        for j, (R, P) in enumerate(poses):
            J = np.zeros((6, self.N), dtype=np.result_type(r, float))
            # twist of F0 seen in F_j: Ad(jg0) with jg0 = (0g_j)^-1
            J[:, :6] = adjoint(R.T, -R.T @ P)
            k = j
            while k != 0:
                Rk, Pk = poses[k]
                Ajk = adjoint(R.T @ Rk, R.T @ (Pk - P))
                bk = self.bodies[k]
                A = np.concatenate([bk["axis"], np.zeros(3)] if bk["prismatic"] else [np.zeros(3), bk["axis"]])
                J[:, 6 + k - 1] = Ajk @ A
                k = self.bodies[k]["parent"]
            Js.append(J)
        return poses, Js

    def contact_points(self, R_e0, r):
        """Lowest point of each rim, in its body frame, and its height above O0 (F0 axes)."""
        poses = self.poses(r)
        sigma0 = R_e0.T @ self.up_e
        out = []
        for c in self.contacts:
            R, P = poses[c["body"]]
            if c["touch"] == "rim":
                up = R.T @ sigma0
                a = c["axis"]
                d = up - (up @ a) * a
                rho = c.get("crown", 0.0)      # torus: the crown circle's lowest point, then rho down
                Pc = c["center"] - (c["radius"] - rho) * d / np.sqrt(d @ d) - rho * up
            elif c["touch"] == "sphere":
                Pc = c["center"] - c["radius"] * (R.T @ sigma0)
            else:   # a material point: skate or point support
                Pc = c["point"]
            out.append((c["body"], Pc, sigma0 @ (P + R @ Pc)))
        return out

    def constraint_matrix(self, R_e0, r):
        """(A, B) of (10), rows in the axes of F0 (three per contact)."""
        poses, Js = self.jacobians(r)
        C = np.zeros((self.m, self.N), dtype=np.result_type(R_e0, r, float))
        sigma0 = R_e0.T @ self.up_e
        row = 0
        for c, (j, Pc, _) in zip(self.contacts, self.contact_points(R_e0, r)):
            J = Js[j]
            Vp = J[:3] - hat(Pc) @ J[3:]
            up = poses[j][0].T @ sigma0
            dirs = []
            for d in c["directions"]:
                if d == "axes":                 # three rows along the axes of F0
                    dirs += list(poses[j][0])
                elif d == "normal":
                    dirs.append(up)
                else:                           # across the blade
                    lat = np.cross(up, c["direction"])
                    dirs.append(lat / np.sqrt(lat @ lat))
            dirs = np.array(dirs)
            C[row:row + len(dirs)] = dirs @ Vp
            row += len(dirs)
        for _, grad, _ in self.couplings:        # (d phi / d r) rdot = 0
            C[row, 6:] = np.asarray(grad(r), dtype=C.dtype)
            row += 1
        for lp in self.loops:                    # d/dt of the gap and of the hinge's u_a . w_k, in F0
            (Ra, _), (Rb, _) = poses[lp["a"]], poses[lp["b"]]
            Ja, Jb = Js[lp["a"]][:, 6:], Js[lp["b"]][:, 6:]    # joint columns: motion relative to F0
            C[row:row + 3, 6:] = Ra @ (Ja[:3] - hat(lp["Pa"]) @ Ja[3:]) - Rb @ (Jb[:3] - hat(lp["Pb"]) @ Jb[3:])
            row += 3
            for w in lp["w"]:
                n = np.cross(Ra @ lp["ua"], Rb @ w)
                C[row, 6:] = n @ (Ra @ Ja[3:] - Rb @ Jb[3:])
                row += 1
        return C

    def loop_residuals(self, r):
        """Each loop's gap O_a + R_a P_a - O_b - R_b P_b (F0 axes), then a hinge's (R_a u_a) . (R_b w_k)."""
        poses = self.poses(r)
        out = []
        for lp in self.loops:
            (Ra, Oa), (Rb, Ob) = poses[lp["a"]], poses[lp["b"]]
            out += list(Oa + Ra @ lp["Pa"] - Ob - Rb @ lp["Pb"])
            out += [(Ra @ lp["ua"]) @ (Rb @ w) for w in lp["w"]]
        return np.array(out, dtype=np.result_type(r, float))

    def coupling_residuals(self, r):
        return np.array([phi(r) for phi, _, _ in self.couplings], dtype=np.result_type(r, float))

    # -- state handling -----------------------------------------------------------------------------
    def split_state(self, x):
        n = self.model.n_joints
        return x[QUAT], x[POS], x[joints(n)], x[velocities(n, len(self.independent))]

    def state_velocity(self, x):
        """The whole velocity v the state carries: nu, then the dependent velocities."""
        n, p = self.model.n_joints, len(self.independent)
        v = np.zeros(self.N, dtype=np.result_type(x, float))
        v[self.independent] = x[velocities(n, p)]
        v[self.dependent] = x[dependent_velocities(n, p)]
        return v

    def full_velocity(self, x):
        """The velocity v of the contacts' kernel whose independent part is the state's nu."""
        q, pos, r, nu = self.split_state(x)
        R = quat_to_R(np.asarray(q, float))
        C = self.constraint_matrix(R, r)
        S = np.zeros((len(self.independent), self.N))
        for k, i in enumerate(self.independent):
            S[k, i] = 1.0
        # least squares: exact for a consistent system, also when redundant rows make it tall
        return np.linalg.lstsq(np.vstack([C, S]), np.concatenate([np.zeros(self.m), nu]), rcond=None)[0]

    def _along_motion(self, R, r, v):
        """Configuration moved by i*h along the motion, for complex-step time derivatives."""
        Rc = R @ (np.eye(3) + 1j * CSTEP * hat(v[3:6]))
        rc = r + 1j * CSTEP * v[6:]
        return Rc, rc

    def free_dynamics(self, R, r, v):
        """M and F of (9) as sum over bodies of J^T (M J, M Jdot v + f_in + f_ext)."""
        _, Js = self.jacobians(r)
        Rc, rc = self._along_motion(R, r, v)
        _, Jc = self.jacobians(rc)
        lift0 = R.T @ self.lift_e          # -gravity / g in F0 (the vertical, unless on an incline)
        poses = self.poses(r)
        M = np.zeros((self.N, self.N))
        F = np.zeros(self.N)
        for j, b in enumerate(self.bodies):
            J = Js[j]
            eta = J @ v
            Jdv = (Jc[j] @ v).imag / CSTEP
            Mb = b["M"]
            V, W = eta[:3], eta[3:]
            ad = np.zeros((6, 6))
            ad[:3, :3] = hat(W)
            ad[:3, 3:] = hat(V)
            ad[3:, 3:] = hat(W)
            sig = poses[j][0].T @ lift0
            fext = np.concatenate([b["mass"] * self.g * sig, b["mass"] * self.g * np.cross(b["com"], sig)])
            M += J.T @ Mb @ J
            F += J.T @ (Mb @ Jdv - ad.T @ Mb @ eta + fext)
        return M, F

    def accelerations(self, x, u):
        """Full accelerations and multipliers by the SVD projection of (9) on the constraint kernel."""
        q, pos, r, nu = self.split_state(x)
        R = quat_to_R(np.asarray(q, float))
        v = self.state_velocity(x)
        M, F = self.free_dynamics(R, r, v)
        C = self.constraint_matrix(R, r)
        Rc, rc = self._along_motion(R, r, v)
        Cdv = (self.constraint_matrix(Rc, rc) @ v).imag / CSTEP
        tau = np.concatenate([np.zeros(6), np.asarray(u, float) + self.passive_torques(r, v[6:])])
        _, s, Vt = np.linalg.svd(C)
        rank = int((s > 1e-10 * s[0]).sum())
        Nk = Vt[rank:].T
        a_p = np.linalg.lstsq(C, -Cdv, rcond=None)[0]
        w = np.linalg.solve(Nk.T @ M @ Nk, Nk.T @ (tau - F - M @ a_p))
        a = Nk @ w + a_p
        lam = np.linalg.lstsq(C.T, M @ a + F - tau, rcond=None)[0]
        return v, a, lam

    def passive_torques(self, r, rdot):
        """Joint springs and dampers: -k (r - r0) - c rdot on each child."""
        return np.array([-b["spring"][0] * (r[j] - b["spring"][1]) - b["damping"] * rdot[j]
                         for j, b in enumerate(self.bodies[1:])])

    def rhs(self, x, u):
        q, pos, r, nu = self.split_state(x)
        v, a, lam = self.accelerations(x, u)
        qn = np.asarray(q, float)
        qdot = 0.5 * quat_mul(qn, np.concatenate([[0.0], v[3:6]]))
        posdot = quat_to_R(qn) @ v[:3]
        return np.concatenate([qdot, posdot, v[6:], a[self.independent], a[self.dependent]])

    def multipliers(self, x, u):
        return self.accelerations(x, u)[2]

    def energy(self, x):
        q, pos, r, nu = self.split_state(x)
        R = quat_to_R(np.asarray(q, float))
        v = self.state_velocity(x)
        poses, Js = self.jacobians(r)
        T = Vg = 0.0
        lift0 = R.T @ self.lift_e
        for j, b in enumerate(self.bodies):
            eta = Js[j] @ v
            T += 0.5 * eta @ b["M"] @ eta
            Rj, Pj = poses[j]
            Vg += b["mass"] * self.g * (self.lift_e @ pos + lift0 @ (Pj + Rj @ b["com"]))
        for j, b in enumerate(self.bodies[1:]):
            Vg += 0.5 * b["spring"][0] * (r[j] - b["spring"][1]) ** 2
        return T, Vg

    def contact_heights(self, x):
        q, pos, r, nu = self.split_state(x)
        R = quat_to_R(np.asarray(q, float))
        return np.array([self.up_e @ pos + h for _, _, h in self.contact_points(R, r)])

    def heights(self, x):
        """The holonomic residuals, as the generated code orders them: contact heights, then the
        couplings' phi, then the loops' gaps."""
        r = np.asarray(self.split_state(x)[2], float)
        return np.concatenate([self.contact_heights(x), self.coupling_residuals(r), self.loop_residuals(r)])
