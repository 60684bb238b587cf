"""Where each emitted quantity comes from: the equation tags of the derivation.

Every definition a stage makes carries the tag of the equation it implements (``Scope.let(...,
eq=...)``), so the emitted C says, where the tag changes, which equation the lines below compute
-- from where each quantity was made, not from its name. A tag's ``phase`` is its place in the data
flow: the emitted statements run phase by phase (configuration, velocities, accelerations,
multipliers, outputs); a tag without a phase (a helper, and every CSE temporary, which has no tag)
is emitted just before its first user. Plain data: the stages import it, and so does the code
emission.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Equation:
    comment: str            # what the emitted C says above the lines
    phase: int | None       # order of emission; None: where the first user is


ORIENTATION = Equation("orientation of B0: the vertical seen in F0, sigma = eR0^T s_e", 0)
INCLINE = Equation("the incline: the ground's forward axis seen in F0, and -gravity/g there (eq. 6)", None)
JOINT_ROTATIONS = Equation("joint rotations iR_j(r_j) (eq. 1)", 1)
JOINT_TRANSLATIONS = Equation("joint translations iP_j(r_j) of the prismatic joints (eq. 1)", 1)
FRAME_ORIENTATIONS = Equation("orientation of each frame in F0: 0R_j = 0R_i iR_j (eq. 1)", 1)
JACOBIANS = Equation("Jacobians J_j = Ad_{jg_i} J_i + A_j e_j^T (section 6.2)", 3)
FRAMES = Equation("vertical, height and origin of each frame", 4)
LIFT = Equation("the upward direction -gravity/g on an incline, seen in each frame (eq. 6)", 5)
INERTIAS = Equation("body inertias at the frame origins (eq. 7)", 6)
ROTOR_INERTIAS = Equation("inertias of the bodies with the rotors they carry (eq. 7)", 7)
COMPOSITE_INERTIAS = Equation("backward recursion: composite inertias M+ (Appendix A)", 8)
INERTIA_COLUMNS = Equation("backward recursion: columns of the assembled inertia matrix (eq. 9, Appendix A)", 9)
CONTACT_POINTS = Equation("contact points: lowest point of each rim (eq. 17)", 10)
BLADE_DIRECTIONS = Equation("contact points: the horizontal direction across each blade", None)
CONSTRAINT_ROWS = Equation("constraint rows (A, B) of eq. (10)", 11)
LU = Equation("LU factorisation of the dependent constraint block C_D", 12)
TREE_ROWS = Equation("the rows as wrenches on each body's twist, tip to root: each dependent joint rate solved from "
                     "one row of its subtree, the others moved to the parent (eq. 11 by the tree)", 12)
KERNEL = Equation("kernel H: dependent velocities v_D = -C_D^-1 C_I nu (eq. 11)", 13)
DEPENDENT_VELOCITIES = Equation("the dependent velocities v_D, as the recursions name them (eq. 11)", None)
TWISTS = Equation("twists eta_j = Ad_{jg_i} eta_i + rdot_j A_j (eq. 2)", 14)
BIAS_ACCELERATIONS = Equation("bias accelerations: Ad_{jg_i} kappa_i + zeta_j (eqs. 4, 5)", 15)
BODY_WRENCHES = Equation("body wrenches M_j kappa_j + f_in,j (eqs. 6, 8); a rotor's own: its spin's gyroscopic "
                         "torque", 16)
COMPOSITE_WRENCHES = Equation("backward recursion: bias wrenches F+ and joint forces Q+, with each subtree's weight "
                              "(Appendix A)", 17)
CONTACT_VELOCITIES = Equation("contact point velocities and heights", 18)
COUPLINGS = Equation("couplings: their residuals phi(r) and rates (d phi / d r) rdot", 19)
LOOPS = Equation("loop closures: the gap between their points, the hinge axes, and their rates (mmsgen.derivation.loops)", 19)
TIME_DERIVATIVES = Equation("time derivatives along the motion, for Cdot v (eq. 12)", 20)
HDOT = Equation("Hdot nu = -C_D^-1 Cdot v (eq. 12)", 21)
MH = Equation("M H and F - tau", 22)
PROJECTION = Equation("projection on the kernel: H^T M H and H^T (F - tau) + (M H)^T Hdot nu (eqs. 15, 16)", 23)
REDUCED = Equation("reduced dynamics nu_dot = -(H^T M H)^-1 H^T (...) by LDL^T (eq. 13)", 24)
RECONSTRUCTION = Equation("reconstruction (14): half the rotation rate, for the quaternion's rate", 25)
DEPENDENT_ACCELERATIONS = Equation("dependent accelerations v_D dot = Hdot nu + D nu_dot (eqs. 11, 12)", 24)
MULTIPLIERS = Equation("Lagrange multipliers: C_D^T lambda = (M a + F - tau)_D (eq. 9)", 26)
ENERGY = Equation("energy", 27)
HOLONOMIC_DERIVATIVES = Equation("derivatives of the holonomic residuals along the free coordinates", 28)
INPUT_MAP = Equation("the input map B = -d f_r / d u of the reduced dynamics M nu_dot = f + B u (eqs. 13, 16)", None)
BIAS = Equation("the reduced forcing at u = 0: f = -H^T (F - tau(0)) - (M H)^T Hdot nu (eq. 16)", None)
STATE_JACOBIANS = Equation("Jacobians of the state derivative (forward mode)", 29)
ATTITUDE = Equation("attitude in Meijaard's axes (x forward, y right, z down)", 30)
PARAMETERS = Equation("parameter-only subexpressions", 31)
