# ruff: noqa: N803, N806  (M, L, R: the matrices of the algorithms, as the literature names them)
"""Rigid-body dynamics of a chain of revolute joints, compiled, from a ``pinocchio.Model``.

    M(q) qdd + C(q, qd) qd + G(q) = tau                                   (eq 1, F_f = delta = 0)

Pinocchio is the model of record: :func:`from_pinocchio` copies, from the model built from the
URDF, each joint's parent, placement (rotation, translation), axis (its motion subspace) and
spatial inertia (mass, centre of mass, rotational inertia about it), and gravity. The compiled
functions below evaluate the same algorithms as Pinocchio on those numbers (a test checks them
against ``pinocchio.rnea``, ``crba``, ``nonLinearEffects``, ``computeGeneralizedGravity`` and
``aba`` on random states, with and without a mass error, to 1e-12 relative):

* :func:`rnea`: ``tau = M(q) qdd + C(q, qd) qd + G(q)``, recursive Newton-Euler, in
  Pinocchio's convention (spatial motion ``[linear; angular]`` in each joint's frame, the base
  accelerated by ``-g``);
* :func:`crba`: ``M(q)``, the composite-rigid-body algorithm (both triangles);
* :func:`forward_dynamics`: ``qdd = M^-1 (tau - C qd - G)``, as ``M qdd = tau - rnea(q, qd, 0)``
  solved by Cholesky (``M`` is symmetric positive definite); for the nominal model this is
  ``V(q) tau + H(q, qd)`` of eq 7.

Units: q rad, qd rad/s, qdd rad/s^2, tau N m, M kg m^2.

Every function writes its result into an array it is given and allocates nothing: a 3-vector
is three floats. The :data:`Dynamics` record also holds the scratch of the recursions, so one
record serves one thread at a time (every node and every loop has its own).
"""

from __future__ import annotations

from math import cos, sin, sqrt

import numpy as np
import pinocchio as pin

from fara_common.compiled import kernel
from fara_common.errors import DomainError


def dynamics_dtype(n: int) -> np.dtype:
    """The record of a chain of ``n`` revolute joints: the model (from Pinocchio) and the
    scratch of the recursions."""
    f8 = np.float64
    return np.dtype([
        ('parent', np.int64, (n,)),    # parent joint index, -1 for the base
        ('rot', f8, (n, 3, 3)),        # joint placement in the parent's frame: rotation
        ('trans', f8, (n, 3)),         # ... and translation (m)
        ('axis', f8, (n, 3)),          # unit rotation axis in the joint's frame
        ('mass', f8, (n,)),            # kg
        ('lever', f8, (n, 3)),         # centre of mass in the joint's frame (m)
        ('inertia', f8, (n, 3, 3)),    # rotational inertia about the centre of mass (kg m^2)
        ('gravity', f8, (3,)),         # m/s^2, in the base frame
        # scratch
        ('R', f8, (n, 3, 3)), ('p', f8, (n, 3)),            # joint i in its parent's frame
        ('vel', f8, (n, 6)), ('acc', f8, (n, 6)), ('frc', f8, (n, 6)),
        ('cm', f8, (n,)), ('cc', f8, (n, 3)), ('ci', f8, (n, 3, 3)),  # composite inertias
        ('M', f8, (n, n)), ('L', f8, (n, n)), ('rhs', f8, (n,)), ('zero', f8, (n,)),
    ], align=True)


def from_pinocchio(model: pin.Model) -> np.ndarray:
    """The :data:`Dynamics` record (an array of one record) of ``model``: its joints must all
    be revolute with one degree of freedom (the FARA-AT2's are), else DomainError."""
    n = model.nv
    if model.nq != n or model.njoints != n + 1:
        raise DomainError(f'expected {n} one-degree-of-freedom joints, got nq={model.nq}, '
                          f'njoints={model.njoints}')
    rec = np.zeros(1, dynamics_dtype(n))[0]
    for i in range(n):
        joint = model.joints[i + 1]
        data = joint.createData()
        joint.calc(data, np.zeros(model.nq))
        s = np.asarray(data.S).ravel()  # motion subspace [linear; angular]
        if s.shape != (6,) or np.any(s[:3] != 0.0) or abs(np.linalg.norm(s[3:]) - 1.0) > 1e-12:
            raise DomainError(f'joint {model.names[i + 1]} ({joint.shortname()}) is not a '
                              'revolute joint')
        placement = model.jointPlacements[i + 1]
        inertia = model.inertias[i + 1]
        rec['parent'][i] = model.parents[i + 1] - 1
        rec['rot'][i] = placement.rotation
        rec['trans'][i] = placement.translation
        rec['axis'][i] = s[3:]
        rec['mass'][i] = inertia.mass
        rec['lever'][i] = inertia.lever
        rec['inertia'][i] = inertia.inertia
        if rec['parent'][i] >= i:
            raise DomainError('joints must be ordered parents first')
    rec['gravity'] = model.gravity.linear
    return np.array([rec])


# --- 3-vectors as tuples of floats ------------------------------------------------------------

@kernel
def _cross(ax: float, ay: float, az: float, bx: float, by: float, bz: float
           ) -> tuple[float, float, float]:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel
def _placement(d, i: int, qi: float) -> None:
    """``R_i, p_i``: joint i's frame in its parent's frame at angle ``qi``: the placement
    times the rotation by ``qi`` about the axis (Rodrigues)."""
    x, y, z = d.axis[i, 0], d.axis[i, 1], d.axis[i, 2]
    c, s = cos(qi), sin(qi)
    t = 1.0 - c
    j00, j01, j02 = t * x * x + c, t * x * y - s * z, t * x * z + s * y
    j10, j11, j12 = t * x * y + s * z, t * y * y + c, t * y * z - s * x
    j20, j21, j22 = t * x * z - s * y, t * y * z + s * x, t * z * z + c
    for r in range(3):
        a0, a1, a2 = d.rot[i, r, 0], d.rot[i, r, 1], d.rot[i, r, 2]
        d.R[i, r, 0] = a0 * j00 + a1 * j10 + a2 * j20
        d.R[i, r, 1] = a0 * j01 + a1 * j11 + a2 * j21
        d.R[i, r, 2] = a0 * j02 + a1 * j12 + a2 * j22
        d.p[i, r] = d.trans[i, r]


@kernel
def _motion_in_child(d, i: int, lin: tuple, ang: tuple) -> tuple:
    """A parent-frame spatial motion ``[lin; ang]`` in joint i's frame: ``ang' = R^T ang``,
    ``lin' = R^T (lin - p x ang)``."""
    px, py, pz = d.p[i, 0], d.p[i, 1], d.p[i, 2]
    cx, cy, cz = _cross(px, py, pz, ang[0], ang[1], ang[2])
    ux, uy, uz = lin[0] - cx, lin[1] - cy, lin[2] - cz
    R = d.R[i]
    lo = (R[0, 0] * ux + R[1, 0] * uy + R[2, 0] * uz,
          R[0, 1] * ux + R[1, 1] * uy + R[2, 1] * uz,
          R[0, 2] * ux + R[1, 2] * uy + R[2, 2] * uz)
    ao = (R[0, 0] * ang[0] + R[1, 0] * ang[1] + R[2, 0] * ang[2],
          R[0, 1] * ang[0] + R[1, 1] * ang[1] + R[2, 1] * ang[2],
          R[0, 2] * ang[0] + R[1, 2] * ang[1] + R[2, 2] * ang[2])
    return lo, ao


@kernel
def _force_in_parent(d, i: int, lin: tuple, ang: tuple) -> tuple:
    """A joint-i-frame spatial force ``[lin; ang]`` in its parent's frame: ``lin' = R lin``,
    ``ang' = R ang + p x lin'``."""
    R = d.R[i]
    lo = (R[0, 0] * lin[0] + R[0, 1] * lin[1] + R[0, 2] * lin[2],
          R[1, 0] * lin[0] + R[1, 1] * lin[1] + R[1, 2] * lin[2],
          R[2, 0] * lin[0] + R[2, 1] * lin[1] + R[2, 2] * lin[2])
    cx, cy, cz = _cross(d.p[i, 0], d.p[i, 1], d.p[i, 2], lo[0], lo[1], lo[2])
    ao = (R[0, 0] * ang[0] + R[0, 1] * ang[1] + R[0, 2] * ang[2] + cx,
          R[1, 0] * ang[0] + R[1, 1] * ang[1] + R[1, 2] * ang[2] + cy,
          R[2, 0] * ang[0] + R[2, 1] * ang[1] + R[2, 2] * ang[2] + cz)
    return lo, ao


@kernel
def _inertia_times(m: float, c: tuple, inertia, lin: tuple, ang: tuple) -> tuple:
    """Spatial inertia (mass ``m``, centre of mass ``c``, rotational inertia about it) times the
    motion ``[lin; ang]``: ``f = m (lin - c x ang)``, ``n = I ang + c x f``."""
    kx, ky, kz = _cross(c[0], c[1], c[2], ang[0], ang[1], ang[2])
    fx, fy, fz = m * (lin[0] - kx), m * (lin[1] - ky), m * (lin[2] - kz)
    nx, ny, nz = _cross(c[0], c[1], c[2], fx, fy, fz)
    return (fx, fy, fz), (
        inertia[0, 0] * ang[0] + inertia[0, 1] * ang[1] + inertia[0, 2] * ang[2] + nx,
        inertia[1, 0] * ang[0] + inertia[1, 1] * ang[1] + inertia[1, 2] * ang[2] + ny,
        inertia[2, 0] * ang[0] + inertia[2, 1] * ang[1] + inertia[2, 2] * ang[2] + nz)


@kernel
def rnea(dyn, q, qd, qdd, gravity: bool, tau) -> None:
    """``tau = M(q) qdd + C(q, qd) qd + G(q)`` (N m) into ``tau``, by recursive Newton-Euler;
    ``gravity`` False drops ``G(q)`` (then ``rnea(q, 0, a) = M(q) a``).

    Forward, joint by joint (S_i = [0; axis_i]):
    ``v_i = X_i v_parent + S_i qd_i``, ``a_i = X_i a_parent + S_i qdd_i + v_i x S_i qd_i`` with
    ``a_base = -g``; ``f_i = I_i a_i + v_i x* I_i v_i``. Backward: ``tau_i = S_i . f_i``,
    ``f_parent += X_i^T f_i``.
    """
    d = dyn[0]
    n = q.shape[0]
    g = 1.0 if gravity else 0.0
    for i in range(n):
        _placement(d, i, q[i])
        par = d.parent[i]
        if par < 0:
            vl, va = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            al = (-g * d.gravity[0], -g * d.gravity[1], -g * d.gravity[2])
            aa = (0.0, 0.0, 0.0)
        else:
            vl = (d.vel[par, 0], d.vel[par, 1], d.vel[par, 2])
            va = (d.vel[par, 3], d.vel[par, 4], d.vel[par, 5])
            al = (d.acc[par, 0], d.acc[par, 1], d.acc[par, 2])
            aa = (d.acc[par, 3], d.acc[par, 4], d.acc[par, 5])
        vl, va = _motion_in_child(d, i, vl, va)
        al, aa = _motion_in_child(d, i, al, aa)
        x, y, z = d.axis[i, 0], d.axis[i, 1], d.axis[i, 2]
        w = qd[i]
        va = (va[0] + x * w, va[1] + y * w, va[2] + z * w)
        # a += S qdd + v x (S qd): [lin; ang] x [0; s] = [lin x s; ang x s]
        sx, sy, sz = x * w, y * w, z * w
        c1 = _cross(vl[0], vl[1], vl[2], sx, sy, sz)
        c2 = _cross(va[0], va[1], va[2], sx, sy, sz)
        u = qdd[i]
        al = (al[0] + c1[0], al[1] + c1[1], al[2] + c1[2])
        aa = (aa[0] + x * u + c2[0], aa[1] + y * u + c2[1], aa[2] + z * u + c2[2])
        for k in range(3):
            d.vel[i, k], d.vel[i, 3 + k] = vl[k], va[k]
            d.acc[i, k], d.acc[i, 3 + k] = al[k], aa[k]
        c = (d.lever[i, 0], d.lever[i, 1], d.lever[i, 2])
        fl, fa = _inertia_times(d.mass[i], c, d.inertia[i], al, aa)
        hl, ha = _inertia_times(d.mass[i], c, d.inertia[i], vl, va)
        # v x* h = [ang x h_lin; ang x h_ang + lin x h_lin]
        e1 = _cross(va[0], va[1], va[2], hl[0], hl[1], hl[2])
        e2 = _cross(va[0], va[1], va[2], ha[0], ha[1], ha[2])
        e3 = _cross(vl[0], vl[1], vl[2], hl[0], hl[1], hl[2])
        for k in range(3):
            d.frc[i, k] = fl[k] + e1[k]
            d.frc[i, 3 + k] = fa[k] + e2[k] + e3[k]
    for i in range(n - 1, -1, -1):
        tau[i] = (d.axis[i, 0] * d.frc[i, 3] + d.axis[i, 1] * d.frc[i, 4]
                  + d.axis[i, 2] * d.frc[i, 5])
        par = d.parent[i]
        if par >= 0:
            fl, fa = _force_in_parent(d, i, (d.frc[i, 0], d.frc[i, 1], d.frc[i, 2]),
                                      (d.frc[i, 3], d.frc[i, 4], d.frc[i, 5]))
            for k in range(3):
                d.frc[par, k] += fl[k]
                d.frc[par, 3 + k] += fa[k]


@kernel
def crba(dyn, q, M) -> None:
    """The joint-space inertia matrix ``M(q)`` (kg m^2, both triangles) into ``M``.

    Composite inertias from the tip: ``Ic_i = I_i + sum of X_c^T Ic_c X_c`` over the children
    c (mass, centre of mass and rotational inertia combined with the parallel-axis rule); then
    ``F = Ic_i S_i``, ``M_ii = S_i . F`` and, carried up to each ancestor j, ``M_ji = S_j . F``.
    """
    d = dyn[0]
    n = q.shape[0]
    for i in range(n):
        _placement(d, i, q[i])
        d.cm[i] = d.mass[i]
        for r in range(3):
            d.cc[i, r] = d.lever[i, r]
            for k in range(3):
                d.ci[i, r, k] = d.inertia[i, r, k]
    for i in range(n - 1, -1, -1):
        par = d.parent[i]
        if par >= 0:  # add Ic_i, expressed in the parent's frame, to the parent's composite
            R = d.R[i]
            m1, m2 = d.cm[par], d.cm[i]
            c2 = (R[0, 0] * d.cc[i, 0] + R[0, 1] * d.cc[i, 1] + R[0, 2] * d.cc[i, 2] + d.p[i, 0],
                  R[1, 0] * d.cc[i, 0] + R[1, 1] * d.cc[i, 1] + R[1, 2] * d.cc[i, 2] + d.p[i, 1],
                  R[2, 0] * d.cc[i, 0] + R[2, 1] * d.cc[i, 1] + R[2, 2] * d.cc[i, 2] + d.p[i, 2])
            m = m1 + m2
            mu = m1 * m2 / m
            dx, dy, dz = d.cc[par, 0] - c2[0], d.cc[par, 1] - c2[1], d.cc[par, 2] - c2[2]
            dd = dx * dx + dy * dy + dz * dz
            delta = (dx, dy, dz)
            for r in range(3):
                for k in range(3):
                    rir = 0.0  # (R I R^T)[r, k]
                    for a in range(3):
                        for b in range(3):
                            rir += R[r, a] * d.ci[i, a, b] * R[k, b]
                    shift = mu * ((dd if r == k else 0.0) - delta[r] * delta[k])
                    d.ci[par, r, k] += rir + shift
            for r in range(3):
                d.cc[par, r] = (m1 * d.cc[par, r] + m2 * c2[r]) / m
            d.cm[par] = m
    for i in range(n):
        c = (d.cc[i, 0], d.cc[i, 1], d.cc[i, 2])
        s = (d.axis[i, 0], d.axis[i, 1], d.axis[i, 2])
        fl, fa = _inertia_times(d.cm[i], c, d.ci[i], (0.0, 0.0, 0.0), s)
        M[i, i] = s[0] * fa[0] + s[1] * fa[1] + s[2] * fa[2]
        j = i
        while d.parent[j] >= 0:
            fl, fa = _force_in_parent(d, j, fl, fa)
            j = d.parent[j]
            M[j, i] = d.axis[j, 0] * fa[0] + d.axis[j, 1] * fa[1] + d.axis[j, 2] * fa[2]
            M[i, j] = M[j, i]


@kernel
def forward_dynamics(dyn, q, qd, tau, qdd) -> None:
    """``qdd = M(q)^-1 (tau - C(q, qd) qd - G(q))`` (rad/s^2) into ``qdd``: ``M`` by
    :func:`crba`, the bias by :func:`rnea` at zero acceleration, the system solved by Cholesky
    ``M = L L^T``."""
    d = dyn[0]
    n = q.shape[0]
    rnea(dyn, q, qd, d.zero, True, d.rhs)
    for i in range(n):
        d.rhs[i] = tau[i] - d.rhs[i]
    crba(dyn, q, d.M)
    L = d.L
    for j in range(n):
        acc = d.M[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        ljj = sqrt(acc)
        L[j, j] = ljj
        for i in range(j + 1, n):
            acc = d.M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / ljj
    for i in range(n):  # L y = rhs
        acc = d.rhs[i]
        for k in range(i):
            acc -= L[i, k] * qdd[k]
        qdd[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        acc = qdd[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * qdd[k]
        qdd[i] = acc / L[i, i]
