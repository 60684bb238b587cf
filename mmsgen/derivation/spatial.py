"""Spatial algebra on SE(3) (paper eqs. 1-3, 7-8), written once for any scalar type.

Vectors are 3-tuples and matrices tuples of rows, so the same functions work on SymPy expressions,
floats and complex numbers.  A twist is ``(V, Omega)`` and a wrench ``(F, N)``, both expressed in a
body frame; a rigid-body inertia (eq. 7) is kept in its structured form ``(m, h, I)`` with
``h = m * G`` the first moment and ``I`` the inertia about the frame origin, which is closed under
the change of frame and under sums (composite bodies), and never needs a dense 6x6 product.

Conventions: ``R = iR_j`` has the child's axes as columns in the parent frame and ``P = iP_j`` is
the child's origin in the parent frame, so ``Ad_{jg_i}`` maps a parent twist into the child frame.
"""
from __future__ import annotations


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def matvec(M, v):
    return tuple(M[i][0] * v[0] + M[i][1] * v[1] + M[i][2] * v[2] for i in range(3))


def tmatvec(M, v):
    """M^T v."""
    return tuple(M[0][i] * v[0] + M[1][i] * v[1] + M[2][i] * v[2] for i in range(3))


def matmul(A, B):
    return tuple(tuple(sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)) for i in range(3))


def quat_to_R(q):
    """Rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def quat_mul(a, b):
    """Hamilton product of quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def hat(v):
    """The skew matrix of eq. (3): hat(a) b = a x b."""
    return ((0, -v[2], v[1]), (v[2], 0, -v[0]), (-v[1], v[0], 0))


def axis_rotation(axis, c, s):
    """Rotation by the angle of cosine ``c`` and sine ``s`` about the unit vector ``axis``."""
    x, y, z = axis
    k = 1 - c
    return ((c + x * x * k, x * y * k - z * s, x * z * k + y * s),
            (y * x * k + z * s, c + y * y * k, y * z * k - x * s),
            (z * x * k - y * s, z * y * k + x * s, c + z * z * k))


# -- rotations kept as products of factors ---------------------------------------------------------
# A joint rotation iR_j = R0 Rot(a, r) is applied factor by factor: R0 is fixed (often sparse) and
# Rot(a, r) about a coordinate axis touches two components, so the zeros of both survive.
def rot(R, v):
    """R v for a matrix or a tuple of factors (R1, R2, ...) meaning R1 R2 ..."""
    if isinstance(R, Factors):
        for f in reversed(R.factors):
            v = matvec(f, v)
        return v
    return matvec(R, v)


def rot_t(R, v):
    """R^T v."""
    if isinstance(R, Factors):
        for f in R.factors:
            v = tmatvec(f, v)
        return v
    return tmatvec(R, v)


def rot_sym(R, I):
    """R I R^T for a symmetric I, factor by factor."""
    if isinstance(R, Factors):
        for f in reversed(R.factors):
            I = rot_sym(f, I)
        return I
    RI = matmul(R, I)
    return tuple(tuple(sum(RI[i][k] * R[j][k] for k in range(3)) for j in range(3)) for i in range(3))


class Factors:
    def __init__(self, *factors):
        self.factors = factors

    def matrix(self):
        M = self.factors[0]
        for f in self.factors[1:]:
            M = matmul(M, f)
        return M


# -- twists (eq. 2-5) --------------------------------------------------------------------------------
def twist_to_child(R, P, twist):
    """Ad_{jg_i} eta_i: a parent twist seen at the child's origin in the child's axes (eq. 3)."""
    V, W = twist
    return (rot_t(R, add(V, cross(W, P))), rot_t(R, W))


def twist_cross_axis(twist, axis):
    """ad_{eta} (0, a) = (V x a, Omega x a): the velocity-product term zeta_j / rdot_j (eq. 5)."""
    V, W = twist
    return (cross(V, axis), cross(W, axis))


# -- wrenches -------------------------------------------------------------------------------------------
def wrench_to_parent(R, P, wrench):
    """Ad_{jg_i}^T f_j: a child wrench moved to the parent's origin and axes."""
    F, N = wrench
    Fp = rot(R, F)
    return (Fp, add(cross(P, Fp), rot(R, N)))


# -- rigid-body inertia (eq. 7) ----------------------------------------------------------------------------
def inertia_at_origin(mass, com, I_com):
    """(m, h, I_O) from the mass, centre of mass and inertia at the centre of mass (parallel axes)."""
    h = scale(mass, com)
    c2 = dot(com, com)
    I = tuple(tuple(I_com[i][j] + mass * ((c2 if i == j else 0) - com[i] * com[j]) for j in range(3))
              for i in range(3))
    return (mass, h, I)


def inertia_times_twist(inertia, twist):
    """M eta = (m V + Omega x h, h x V + I Omega): the momentum of eq. (7)."""
    m, h, I = inertia
    V, W = twist
    return (add(scale(m, V), cross(W, h)), add(cross(h, V), matvec(I, W)))


def inertia_to_parent(R, P, inertia):
    """Ad^T M Ad without 6x6 products: (m, R h + m P, R I R^T - m P^P^ - P^ (Rh)^ - (Rh)^ P^)."""
    m, h, I = inertia
    hr = rot(R, h)
    Ir = rot_sym(R, I)
    Ph, hh = hat(P), hat(hr)
    PP = matmul(Ph, Ph)
    cross_term = matmul(Ph, hh)
    Inew = tuple(tuple(Ir[i][j] - m * PP[i][j] - cross_term[i][j] - cross_term[j][i] for j in range(3))
                 for i in range(3))
    return (m, add(hr, scale(m, P)), Inew)


def inertia_add(a, b):
    return (a[0] + b[0], add(a[1], b[1]), tuple(add(a[2][i], b[2][i]) for i in range(3)))


def bias_wrench_inertial(inertia, frame_twist, twist):
    """f_in = -ad_{eta_f}^T (M eta) (eq. 8), for a frame moving with ``frame_twist``.

    For a body frame eta_f = eta and this is eq. (8); for an axisymmetric wheel written in a frame
    that does not spin with it, eta_f is that frame's twist and M is constant in it.
    """
    Pm, L = inertia_times_twist(inertia, twist)
    Vf, Wf = frame_twist
    return (cross(Wf, Pm), add(cross(Vf, Pm), cross(Wf, L)))


def body_wrench(inertia, twist, bias_acc):
    """M kappa - ad_eta^T M eta (eqs. 6, 8) of a body whose frame moves with it, written about
    the mass centre c = h / m: with v_G = V + Omega x c the velocity of the centre,

        f = m (kappa_v + kappa_w x c + Omega x v_G),   n_O = I_G kappa_w + Omega x I_G Omega + c x f,

    I_G = I_O - m (|c|^2 1 - c c^T). Equal to the momentum form (M kappa plus
    (Omega x p, V x p + Omega x L_O)) term by term, without its two cross products V x p and
    h x V; c and I_G depend on the parameters alone."""
    m, h, I = inertia                  # m > 0, or a massless link (then no wrench of its own)
    if m == 0:
        return (0, 0, 0), (0, 0, 0)
    c = scale(1 / m, h)
    c2 = dot(c, c)
    IG = tuple(tuple(I[i][j] - m * ((c2 if i == j else 0) - c[i] * c[j]) for j in range(3)) for i in range(3))
    V, W = twist
    kv, kw = bias_acc
    vG = add(V, cross(W, c))
    f = scale(m, add(add(kv, cross(kw, c)), cross(W, vG)))
    n = add(add(matvec(IG, kw), cross(W, matvec(IG, W))), cross(c, f))
    return f, n


def kinetic_energy(inertia, twist):
    """1/2 eta^T M eta."""
    Pm, L = inertia_times_twist(inertia, twist)
    return (dot(twist[0], Pm) + dot(twist[1], L)) / 2
