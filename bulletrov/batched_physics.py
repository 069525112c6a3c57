"""The reference model stepped for N vehicles at once (pure kernels on arrays, parallel over the cores).

One vehicle file, N vehicles, each with its own parameters (a row of every parameter array) and its own
state: ``x`` (N, 13) NED/FRD CO states, ``motor`` (N, M) thruster states (shaft speeds [RPM] of the
``kt`` model, transfer-function states of the ``command`` model), ``current`` (N, 3) [m/s NED].

:func:`advance` takes ``n`` explicit-Euler steps (thesis Method 1, eq. 4.10) of every active vehicle
with its command held. Each step does the floating-point operations of
:func:`bulletrov.engines.reference._reference_kernel` in the same order (thrusters, then ``nu_dot`` of
eq. 4.9: mass plus added mass, Coriolis with the Munk moment, damping, restoring with the submerged
fraction, current through ``nu_r``), so a vehicle with the parameters of the vehicle file follows the
reference engine bit for bit.

The vehicles are taken in chunks of :data:`CHUNK` (spread over the cores by ``prange``): a chunk's
parameters and states are copied into blocks with one column a vehicle (structure of arrays), and
each part of a step is a loop over the columns, which LLVM turns into SIMD operations on 4 vehicles
at once (AVX2 ``<4 x double>``) without changing any vehicle's operations or their order (no
fast-math: no reassociation, no FMA contraction). A branch of the scalar code becomes a choice
between two values both computed (never a division by zero: a divisor that would be 0 is replaced
where its quotient is not used). The trip count and the row stride are constants when compiled, so
the loops need no run-time alias checks; the columns past the last vehicle of a short chunk are
copies of its first vehicle (computed, not written back), and a chunk whose vehicles' thrusters
differ in structure (a batch of several vehicle files) is stepped vehicle by vehicle, each in all
the columns. The products of the entries of the 6 x 6 matrices and the thrust allocation
that are zero for every vehicle are left out (:func:`sparsity`): the reference's sums start at +0.0
and can never be -0.0, so adding the +-0 of ``0 * v`` changes no bit of a finite result.

Optional ``bottom``: a penalty contact with a flat bottom at depth ``bottom_depth`` [m] (NED down),
felt by one point per vehicle at ``hull_bottom`` below the CO along body z: a spring-damper normal
force ``k d + c d_dot`` (never pulling) at that point, when it is ``d`` below the bottom. It models a
vehicle resting on or bumping into a flat, rigid, frictionless seabed, not the hull's shape.
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import ieee_kernel, inline_kernel, parallel_kernel, parallel_range
from bulletrov.thrusters import CURVE_POLYNOMIAL, J_LIMIT, MODEL_KT, PACKED_HEADER, PACKED_MODEL

#: matrices of the hydro buffer whose zero pattern :func:`sparsity` records, in this order
SPARSE = ("m_a", "m_inv", "d_lin", "d_quad")
#: offsets of the 6 x 6 matrices in :func:`bulletrov.hydro.pack_hydro`'s buffer (after mass, r_g, r_b, I, M_RB)
_M_A, _M_INV, _D_LIN, _D_QUAD = 52, 88, 124, 160
_MATS = (_M_A, _M_INV, _D_LIN, _D_QUAD)
#: scalar offsets in the hydro buffer
_MASS, _RG, _RB, _INERTIA, _WEIGHT, _BUOY, _HULL_BOTTOM, _HULL_HEIGHT = 0, 1, 4, 7, 196, 197, 198, 199
HYDRO_SIZE = 200

ADVANCE_SURGE, ADVANCE_AXIAL = 0, 1


def sparsity(hydro: np.ndarray, thr: np.ndarray) -> np.ndarray:
    """int64 (4 * 36 + 6 n_thr,): 1 where an entry of the 6 x 6 matrices of :data:`SPARSE` (row-major, in
    that order), then of the thrust allocation (6, n_thr), is nonzero for some vehicle, else 0 (``hydro``
    (N, 200) pack_hydro rows, ``thr`` (N, T) pack_thrusters rows). The products of the zero entries
    are left out of the sums: such a sum starts at +0.0, so it is never -0.0 and adding the +-0 of
    ``0 * v`` (v finite) changes no bit of it."""
    nt = int(thr[0, 0])
    al = PACKED_HEADER + nt + 8 + 2 * nt
    mats = np.concatenate([hydro[:, off:off + 36] for off in _MATS] + [thr[:, al:al + 6 * nt]], axis=1)
    return np.ascontiguousarray(np.any(mats != 0.0, axis=0).astype(np.int64))


#: vehicles stepped together in one chunk: the per-step loops run over a chunk's vehicles (SIMD lanes)
CHUNK = 64
#: rows of a chunk's parameter block: the hydro row, the bottom contact, then the thruster buffer,
#: the thruster dynamics and the thrust factors (offsets below; the buffers' own layouts inside)
_QB = HYDRO_SIZE  #: bottom: [on, depth, stiffness, damping]
_QT = _QB + 4  #: the packed thrusters (pack_thrusters)
#: rows of a chunk's work block (one column per vehicle)
_X, _NR, _R, _TAU, _MA, _DL, _AQ, _DQ, _RHS, _ND, _CU, _WR, _F = 0, 13, 19, 28, 34, 40, 46, 52, 58, 64, 70, 73, 79
_CMD = 80  #: then the commands, applied commands, thrusts (n_thr each), the thruster states, k rows


def _mv(q: np.ndarray, off: int, sp: np.ndarray, m: int, s: np.ndarray, v: int, o: int, w: int) -> None:
    """s[o + i] = 0 + M[i, 0] s[v] + ... + M[i, 5] s[v + 5] (smallmat.matvec's order) for each of the
    ``w`` vehicles, M the 6 x 6 matrix at rows ``off:off + 36`` of ``q``, the terms of its entries that
    are zero for every vehicle (``sp[36 m:36 m + 36]`` 0, see :func:`sparsity`) left out."""
    for i in range(6):
        first = True
        for k in range(6):
            if sp[36 * m + 6 * i + k] == 0:
                continue
            r = off + 6 * i + k
            if first:
                for j in range(w):
                    s[o + i, j] = 0.0 + q[r, j] * s[v + k, j]
                first = False
            else:
                for j in range(w):
                    s[o + i, j] += q[r, j] * s[v + k, j]
        if first:
            for j in range(w):
                s[o + i, j] = 0.0


def _kt_thrusters(q: np.ndarray, ql: int, qg: int, s: np.ndarray, nt: int, mo: int, rho: float, w: int) -> None:
    """``kt`` model over the coming step (thruster_step's order): shaft lag (the states at rows ``mo``
    move), saturation, K_T(J) thrust [N] per thruster; applied shaft speeds [RPM] and thrusts into
    their rows."""
    o = _QT + PACKED_HEADER
    kf = o + nt
    kr = kf + 4
    lf = kr + 4
    lr = lf + nt
    ax = lr + nt + 6 * nt
    mx = ax + 6 * nt
    advance = int(q[_QT + 1, 0])
    ap = _CMD + nt
    th = ap + nt
    va_row = _NR if advance == ADVANCE_SURGE else _F  # the advance speed: surge, or row F
    if advance != ADVANCE_SURGE and advance != ADVANCE_AXIAL:
        for j in range(w):
            s[_F, j] = 0.0
    for i in range(nt):
        if advance == ADVANCE_AXIAL:
            for j in range(w):
                va = 0.0
                va += q[ax + i, j] * s[_NR, j]
                va += q[ax + nt + i, j] * s[_NR + 1, j]
                va += q[ax + 2 * nt + i, j] * s[_NR + 2, j]
                va += q[ax + 3 * nt + i, j] * s[_NR + 3, j]
                va += q[ax + 4 * nt + i, j] * s[_NR + 4, j]
                va += q[ax + 5 * nt + i, j] * s[_NR + 5, j]
                s[_F, j] = va
        for j in range(w):
            lim = q[ql + nt + i, j]  # motor_rpm
            target = min(lim, max(-lim, s[_CMD + i, j]))
            m0 = s[mo + i, j]
            m = m0 + q[ql + i, j] * (target - m0)
            s[mo + i, j] = m
            top = q[mx + i, j]
            r = min(top, max(-top, m))  # saturate_rpm
            s[ap + i, j] = r
            nrps = r / 60.0
            d = q[o + i, j]
            den = 1.0 if nrps == 0.0 else nrps * d  # (where nrps is 0 the thrust is 0: J unused)
            jv = min(J_LIMIT, max(-J_LIMIT, s[va_row, j] / den))
            kt_f = ((q[kf, j] * jv + q[kf + 1, j]) * jv + q[kf + 2, j]) * jv + q[kf + 3, j]
            kt_r = ((q[kr, j] * jv + q[kr + 1, j]) * jv + q[kr + 2, j]) * jv + q[kr + 3, j]
            g = q[qg + i, j]
            th_f = q[lf + i, j] * g
            th_r = q[lr + i, j] * g
            forward = nrps > 0.0
            kt = kt_f if forward else kt_r
            theta = th_f if forward else th_r
            d2 = d * d
            f = kt * rho * (d2 * d2) * abs(nrps) * nrps * theta
            s[th + i, j] = 0.0 if nrps == 0.0 else f


def _curve_at(q: np.ndarray, kind: int, o: int, m: int, c: float, j: int) -> float:
    """:func:`bulletrov.thrusters.curve_thrust` of vehicle ``j`` on the curve at rows ``o:o + m``."""
    if kind == CURVE_POLYNOMIAL:
        f = 0.0
        for t in range(m):
            f = f * c + q[o + t, j]
        return f
    h = m // 2
    if c <= q[o, j]:
        return q[o + h, j]
    if c >= q[o + h - 1, j]:
        return q[o + 2 * h - 1, j]
    k = 1
    while q[o + k, j] < c:
        k += 1
    wt = (c - q[o + k - 1, j]) / (q[o + k, j] - q[o + k - 1, j])
    return q[o + h + k - 1, j] + wt * (q[o + h + k, j] - q[o + h + k - 1, j])


def _command_thrusters(q: np.ndarray, ql: int, qg: int, s: np.ndarray, nt: int, mo: int, nxt: int, w: int) -> None:
    """``command`` model over the coming step (:func:`bulletrov.thrusters.command_thrust`'s order): the
    saturated command and the thrust [N] into their rows; the dynamics' states (rows ``mo``) advance."""
    o = _QT + PACKED_HEADER + 8 + 16 * nt
    kind = int(q[o, 0])
    m = int(q[o + 1, 0])
    lim0 = o + 2 + m
    lf = _QT + PACKED_HEADER + nt + 8
    lr = lf + nt
    k = int(q[ql, 0])
    ap = _CMD + nt
    th = ap + nt
    for i in range(nt):
        for j in range(w):
            lim = q[lim0 + i, j]
            s[ap + i, j] = min(lim, max(-lim, s[_CMD + i, j]))
        if kind == CURVE_POLYNOMIAL:  # F(c) -> row F
            for j in range(w):
                s[_F, j] = 0.0
            for t in range(m):
                for j in range(w):
                    s[_F, j] = s[_F, j] * s[ap + i, j] + q[o + 2 + t, j]
        else:
            for j in range(w):
                s[_F, j] = _curve_at(q, kind, o + 2, m, s[ap + i, j], j)
        for j in range(w):
            g = q[qg + i, j]
            th_f = q[lf + i, j] * g
            th_r = q[lr + i, j] * g
            s[_F, j] *= th_f if s[ap + i, j] > 0.0 else th_r
        if k == 0:
            for j in range(w):
                s[th + i, j] = q[ql + 1, j] * s[_F, j]
            continue
        s0 = mo + i * k  # state_space_step
        dyn = ql + 1
        for j in range(w):
            s[th + i, j] = q[dyn + k * k + 2 * k, j] * s[_F, j]
        for c in range(k):
            for j in range(w):
                s[th + i, j] += q[dyn + k * k + k + c, j] * s[s0 + c, j]
        for r in range(k):
            for j in range(w):
                s[nxt + r, j] = q[dyn + k * k + r, j] * s[_F, j]
            for c in range(k):
                for j in range(w):
                    s[nxt + r, j] += q[dyn + r * k + c, j] * s[s0 + c, j]
        for r in range(k):
            for j in range(w):
                s[s0 + r, j] = s[nxt + r, j]


def _bottom_contact(q: np.ndarray, s: np.ndarray, w: int) -> None:
    """Add the flat bottom's penalty force at the hull's lowest point to tau (see the module
    docstring): rows ``_QB`` = [on (1), depth [m], stiffness [N/m], damping [N s/m]]."""
    for j in range(w):
        hb = q[_HULL_BOTTOM, j]
        r20, r21, r22 = s[_R + 6, j], s[_R + 7, j], s[_R + 8, j]
        pen = (s[2, j] + r22 * hb) - q[_QB + 1, j]  # the point (0, 0, hb) body -> NED down, below the bottom
        # its downward speed: (R (v + w x r_p))_z, r_p = (0, 0, hb)
        vz = r20 * (s[7, j] + s[11, j] * hb) + r21 * (s[8, j] - s[10, j] * hb) + r22 * s[9, j]
        fn = q[_QB + 2, j] * pen + q[_QB + 3, j] * vz
        hit = (q[_QB, j] > 0.0) & (pen > 0.0) & (fn > 0.0)
        # force -fn along NED down, in body: -fn * R^T e_z = -fn (r20, r21, r22); moment r_p x f
        f0, f1, f2 = -fn * r20, -fn * r21, -fn * r22
        t0, t1, t2, t3, t4 = s[_TAU, j], s[_TAU + 1, j], s[_TAU + 2, j], s[_TAU + 3, j], s[_TAU + 4, j]
        s[_TAU, j] = t0 + f0 if hit else t0
        s[_TAU + 1, j] = t1 + f1 if hit else t1
        s[_TAU + 2, j] = t2 + f2 if hit else t2
        s[_TAU + 3, j] = t3 + -hb * f1 if hit else t3
        s[_TAU + 4, j] = t4 + hb * f0 if hit else t4


def _rotation_and_nu_r(s: np.ndarray, w: int) -> None:
    """R(q) (quat_to_rotation) into rows R, nu_r = nu - [R^T v_c, 0] (current_body: matvec of R.T
    from 0.0) into rows NR."""
    for j in range(w):
        qw, qx, qy, qz = s[3, j], s[4, j], s[5, j], s[6, j]
        r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
        r01 = 2.0 * (qx * qy - qz * qw)
        r02 = 2.0 * (qx * qz + qy * qw)
        r10 = 2.0 * (qx * qy + qz * qw)
        r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
        r12 = 2.0 * (qy * qz - qx * qw)
        r20 = 2.0 * (qx * qz - qy * qw)
        r21 = 2.0 * (qy * qz + qx * qw)
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        s[_R, j], s[_R + 1, j], s[_R + 2, j] = r00, r01, r02
        s[_R + 3, j], s[_R + 4, j], s[_R + 5, j] = r10, r11, r12
        s[_R + 6, j], s[_R + 7, j], s[_R + 8, j] = r20, r21, r22
        c0, c1, c2 = s[_CU, j], s[_CU + 1, j], s[_CU + 2, j]
        s[_NR, j] = s[7, j] - (((0.0 + r00 * c0) + r10 * c1) + r20 * c2)
        s[_NR + 1, j] = s[8, j] - (((0.0 + r01 * c0) + r11 * c1) + r21 * c2)
        s[_NR + 2, j] = s[9, j] - (((0.0 + r02 * c0) + r12 * c1) + r22 * c2)
        s[_NR + 3, j] = s[10, j] - 0.0
        s[_NR + 4, j] = s[11, j] - 0.0
        s[_NR + 5, j] = s[12, j] - 0.0


def _allocate(q: np.ndarray, sp: np.ndarray, s: np.ndarray, nt: int, w: int) -> None:
    """tau = T f (allocate from 0.0; the entries of T zero for every vehicle left out, see
    :func:`sparsity`) + the external wrench, into rows TAU."""
    al = _QT + PACKED_HEADER + nt + 8 + 2 * nt
    th = _CMD + 2 * nt
    for k in range(6):
        for j in range(w):
            s[_F, j] = 0.0
        for i in range(nt):
            if sp[4 * 36 + k * nt + i] == 0:
                continue
            for j in range(w):
                s[_F, j] += q[al + k * nt + i, j] * s[th + i, j]
        for j in range(w):
            s[_TAU + k, j] = s[_F, j] + s[_WR + k, j]


def _rhs(q: np.ndarray, s: np.ndarray, w: int) -> None:
    """rhs = (tau - C_RB nu) + -((C_A nu_r + D nu_r) + g) into rows RHS (rows MA, DL, DQ ready)."""
    for j in range(w):
        mass = q[_MASS, j]
        xg, yg, zg = q[_RG, j], q[_RG + 1, j], q[_RG + 2, j]
        xb, yb, zb = q[_RB, j], q[_RB + 1, j], q[_RB + 2, j]
        u, v, wz, p, qq, r = s[7, j], s[8, j], s[9, j], s[10, j], s[11, j], s[12, j]
        # C_RB(nu) nu (coriolis_rigid_body_force)
        wv0 = qq * wz - r * v
        wv1 = r * u - p * wz
        wv2 = p * v - qq * u
        wg0 = qq * zg - r * yg
        wg1 = r * xg - p * zg
        wg2 = p * yg - qq * xg
        wwg0 = qq * wg2 - r * wg1
        wwg1 = r * wg0 - p * wg2
        wwg2 = p * wg1 - qq * wg0
        ia = _INERTIA
        iw0 = ((0.0 + q[ia, j] * p) + q[ia + 1, j] * qq) + q[ia + 2, j] * r
        iw1 = ((0.0 + q[ia + 3, j] * p) + q[ia + 4, j] * qq) + q[ia + 5, j] * r
        iw2 = ((0.0 + q[ia + 6, j] * p) + q[ia + 7, j] * qq) + q[ia + 8, j] * r
        crb0 = mass * (wv0 + wwg0)
        crb1 = mass * (wv1 + wwg1)
        crb2 = mass * (wv2 + wwg2)
        crb3 = (qq * iw2 - r * iw1) + mass * (yg * wv2 - zg * wv1)
        crb4 = (r * iw0 - p * iw2) + mass * (zg * wv0 - xg * wv2)
        crb5 = (p * iw1 - qq * iw0) + mass * (xg * wv1 - yg * wv0)
        # C_A(nu_r) nu_r with the Munk moment (coriolis_added_mass_force)
        a0, a1, a2 = s[_MA, j], s[_MA + 1, j], s[_MA + 2, j]
        b0, b1, b2 = s[_MA + 3, j], s[_MA + 4, j], s[_MA + 5, j]
        ur, vr, wr = s[_NR, j], s[_NR + 1, j], s[_NR + 2, j]
        pr, qr, rr = s[_NR + 3, j], s[_NR + 4, j], s[_NR + 5, j]
        ca0 = -(a1 * rr - a2 * qr)
        ca1 = -(a2 * pr - a0 * rr)
        ca2 = -(a0 * qr - a1 * pr)
        ca3 = -(a1 * wr - a2 * vr) - (b1 * rr - b2 * qr)
        ca4 = -(a2 * ur - a0 * wr) - (b2 * pr - b0 * rr)
        ca5 = -(a0 * vr - a1 * ur) - (b0 * qr - b1 * pr)
        # g(eta), the buoyancy scaled by the submerged fraction at the CO depth
        hh = q[_HULL_HEIGHT, j]
        hd = 1.0 if hh <= 0.0 else hh  # (where hh <= 0 the fraction is 1: sub unused)
        sub = min(1.0, max(0.0, (s[2, j] + q[_HULL_BOTTOM, j]) / hd))
        frac = 1.0 if hh <= 0.0 else sub
        wt = q[_WEIGHT, j]
        nb = -(q[_BUOY, j] * frac)
        r20, r21, r22 = s[_R + 6, j], s[_R + 7, j], s[_R + 8, j]
        fg0, fg1, fg2 = wt * r20, wt * r21, wt * r22
        fb0, fb1, fb2 = nb * r20, nb * r21, nb * r22
        g0 = -(fg0 + fb0)
        g1 = -(fg1 + fb1)
        g2 = -(fg2 + fb2)
        g3 = -((yg * fg2 - zg * fg1) + (yb * fb2 - zb * fb1))
        g4 = -((zg * fg0 - xg * fg2) + (zb * fb0 - xb * fb2))
        g5 = -((xg * fg1 - yg * fg0) + (xb * fb1 - yb * fb0))
        s[_RHS, j] = (s[_TAU, j] - crb0) + -((ca0 + (s[_DL, j] + s[_DQ, j])) + g0)
        s[_RHS + 1, j] = (s[_TAU + 1, j] - crb1) + -((ca1 + (s[_DL + 1, j] + s[_DQ + 1, j])) + g1)
        s[_RHS + 2, j] = (s[_TAU + 2, j] - crb2) + -((ca2 + (s[_DL + 2, j] + s[_DQ + 2, j])) + g2)
        s[_RHS + 3, j] = (s[_TAU + 3, j] - crb3) + -((ca3 + (s[_DL + 3, j] + s[_DQ + 3, j])) + g3)
        s[_RHS + 4, j] = (s[_TAU + 4, j] - crb4) + -((ca4 + (s[_DL + 4, j] + s[_DQ + 4, j])) + g4)
        s[_RHS + 5, j] = (s[_TAU + 5, j] - crb5) + -((ca5 + (s[_DL + 5, j] + s[_DQ + 5, j])) + g5)


def _integrate(s: np.ndarray, dt: float, w: int) -> None:
    """nu_{k+1} = nu + dt nu_dot; p_{k+1} = p + dt R nu_{k+1}; q_{k+1} = normalise(q + dt T_q(q) w_{k+1})."""
    for j in range(w):
        r00, r01, r02 = s[_R, j], s[_R + 1, j], s[_R + 2, j]
        r10, r11, r12 = s[_R + 3, j], s[_R + 4, j], s[_R + 5, j]
        r20, r21, r22 = s[_R + 6, j], s[_R + 7, j], s[_R + 8, j]
        qw, qx, qy, qz = s[3, j], s[4, j], s[5, j], s[6, j]
        nu0 = s[7, j] + dt * s[_ND, j]
        nu1 = s[8, j] + dt * s[_ND + 1, j]
        nu2 = s[9, j] + dt * s[_ND + 2, j]
        nu3 = s[10, j] + dt * s[_ND + 3, j]
        nu4 = s[11, j] + dt * s[_ND + 4, j]
        nu5 = s[12, j] + dt * s[_ND + 5, j]
        s[0, j] = s[0, j] + dt * (((0.0 + r00 * nu0) + r01 * nu1) + r02 * nu2)
        s[1, j] = s[1, j] + dt * (((0.0 + r10 * nu0) + r11 * nu1) + r12 * nu2)
        s[2, j] = s[2, j] + dt * (((0.0 + r20 * nu0) + r21 * nu1) + r22 * nu2)
        m0 = ((qw * 0.0 - qx * nu3) - qy * nu4) - qz * nu5
        m1 = ((qw * nu3 + qx * 0.0) + qy * nu5) - qz * nu4
        m2 = ((qw * nu4 - qx * nu5) + qy * 0.0) + qz * nu3
        m3 = ((qw * nu5 + qx * nu4) - qy * nu3) + qz * 0.0
        e0 = qw + dt * (0.5 * m0)
        e1 = qx + dt * (0.5 * m1)
        e2 = qy + dt * (0.5 * m2)
        e3 = qz + dt * (0.5 * m3)
        norm = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        sc_p = 1.0 / norm
        sc_n = -1.0 / norm
        sc = sc_p if e0 >= 0.0 else sc_n
        s[3, j] = e0 * sc
        s[4, j] = e1 * sc
        s[5, j] = e2 * sc
        s[6, j] = e3 * sc
        s[7, j] = nu0
        s[8, j] = nu1
        s[9, j] = nu2
        s[10, j] = nu3
        s[11, j] = nu4
        s[12, j] = nu5


def _uniform(tb: np.ndarray, lag: np.ndarray, a: int, b: int) -> bool:
    """Whether vehicles a..b-1 share the thrusters' structure (model, advance mode, curve, dynamics'
    order): one chunk's loops take them together."""
    n = int(tb[a, 0])
    o = PACKED_HEADER + 8 + 16 * n
    for i in range(a + 1, b):
        if tb[i, 1] != tb[a, 1] or tb[i, PACKED_MODEL] != tb[a, PACKED_MODEL]:
            return False
        if tb[a, PACKED_MODEL] != MODEL_KT and (tb[i, o] != tb[a, o] or tb[i, o + 1] != tb[a, o + 1]
                                                or lag[i, 0] != lag[a, 0]):
            return False
    return True


def _rows(src: np.ndarray, first: int, count: int, q: np.ndarray, at: int, idx: np.ndarray) -> None:
    """q[at + k, j] = src[idx[j], first + k] for k < count: parameters into their rows, a column a vehicle."""
    for k in range(count):
        for j in range(CHUNK):
            q[at + k, j] = src[idx[j], first + k]


def _gather(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, gain: np.ndarray, bottom: np.ndarray, sp: np.ndarray,
            q: np.ndarray, ql: int, qg: int, idx: np.ndarray) -> None:
    """The parameters a step reads into the rows of ``q`` (their rows of h, bottom, tb, lag, gain at
    0, _QB, _QT, ``ql``, ``qg``): not the matrices' entries that are zero for every vehicle, nor the
    thrusters' axes where the advance speed is not axial."""
    _rows(h, 0, _INERTIA + 9, q, 0, idx)
    _rows(h, _WEIGHT, 4, q, _WEIGHT, idx)
    for m in range(4):
        off = _M_A + 36 * m  # (the four matrices follow each other)
        for e in range(36):
            if sp[36 * m + e] != 0:
                _rows(h, off + e, 1, q, off + e, idx)
    _rows(bottom, 0, 4, q, _QB, idx)
    nt = int(tb[idx[0], 0])
    al = PACKED_HEADER + nt + 8 + 2 * nt
    _rows(tb, 0, al, q, _QT, idx)  # header, diameters, K_T cubics, losses
    for e in range(6 * nt):
        if sp[4 * 36 + e] != 0:
            _rows(tb, al + e, 1, q, _QT + al + e, idx)
    ax = al + 6 * nt
    if int(tb[idx[0], 1]) == ADVANCE_AXIAL:
        _rows(tb, ax, 6 * nt, q, _QT + ax, idx)
    _rows(tb, ax + 6 * nt, tb.shape[1] - ax - 6 * nt, q, _QT + ax + 6 * nt, idx)  # max rpm, the command part
    _rows(lag, 0, lag.shape[1], q, ql, idx)
    _rows(gain, 0, gain.shape[1], q, qg, idx)


def _chunk(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, gain: np.ndarray, bottom: np.ndarray, sp: np.ndarray,
           x: np.ndarray, motor: np.ndarray, cmd: np.ndarray, wrench: np.ndarray, current: np.ndarray, rho: float,
           dt: float, n: int, active: np.ndarray, out_cmd: np.ndarray, out_thrust: np.ndarray, a: int,
           w: int) -> None:
    """``n`` steps of vehicles a..a+w-1 (w <= CHUNK, one thruster structure): their parameters and states
    copied into column blocks of CHUNK columns (one a vehicle; the columns past w copies of vehicle a),
    stepped there, the active vehicles' states written back. The loops run over all CHUNK columns: a
    trip count and a row stride known when compiled let LLVM vectorise them without run-time checks."""
    nt = out_cmd.shape[1]
    nm = motor.shape[1]
    ql = _QT + tb.shape[1]
    qg = ql + lag.shape[1]
    q = np.empty((qg + nt, CHUNK))  # parameters, one column a vehicle
    mo = _CMD + 3 * nt
    nxt = mo + nm
    s = np.empty((nxt + lag.shape[1], CHUNK))  # work
    idx = np.empty(CHUNK, dtype=np.int64)  # the vehicle of each column
    for j in range(CHUNK):
        idx[j] = a + j if j < w else a
    _gather(h, tb, lag, gain, bottom, sp, q, ql, qg, idx)
    for j in range(CHUNK):
        i = idx[j]
        for k in range(nt):
            s[_CMD + k, j] = cmd[i, k]
        for k in range(13):
            s[_X + k, j] = x[i, k]
        for k in range(nm):
            s[mo + k, j] = motor[i, k]
        for k in range(3):
            s[_CU + k, j] = current[i, k]
        for k in range(6):
            s[_WR + k, j] = wrench[i, k]
    hit = False
    for j in range(w):
        hit |= bottom[a + j, 0] > 0.0
    kt_model = tb[a, PACKED_MODEL] == MODEL_KT
    for _ in range(n):
        _rotation_and_nu_r(s, CHUNK)
        if kt_model:
            _kt_thrusters(q, ql, qg, s, nt, mo, rho, CHUNK)
        else:
            _command_thrusters(q, ql, qg, s, nt, mo, nxt, CHUNK)
        _allocate(q, sp, s, nt, CHUNK)
        if hit:
            _bottom_contact(q, s, CHUNK)
        _mv(q, _M_A, sp, 0, s, _NR, _MA, CHUNK)
        _mv(q, _D_LIN, sp, 2, s, _NR, _DL, CHUNK)
        for k in range(6):
            for j in range(CHUNK):
                s[_AQ + k, j] = abs(s[_NR + k, j]) * s[_NR + k, j]
        _mv(q, _D_QUAD, sp, 3, s, _AQ, _DQ, CHUNK)
        _rhs(q, s, CHUNK)
        _mv(q, _M_INV, sp, 1, s, _RHS, _ND, CHUNK)  # nu_dot
        _integrate(s, dt, CHUNK)
    for j in range(w):
        i = a + j
        if not active[i]:
            continue
        for k in range(13):
            x[i, k] = s[_X + k, j]
        for k in range(nm):
            motor[i, k] = s[mo + k, j]
        for k in range(nt):
            out_cmd[i, k] = s[_CMD + nt + k, j]
            out_thrust[i, k] = s[_CMD + 2 * nt + k, j]


def _advance_chunk(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, gain: np.ndarray, bottom: np.ndarray,
                   sp: np.ndarray, x: np.ndarray, motor: np.ndarray, cmd: np.ndarray, wrench: np.ndarray,
                   current: np.ndarray, rho: float, dt: float, n: int, active: np.ndarray, out_cmd: np.ndarray,
                   out_thrust: np.ndarray, c: int) -> None:
    """Chunk ``c`` (vehicles c CHUNK .. (c + 1) CHUNK - 1): stepped together when it has an active vehicle
    and one thruster structure, vehicle by vehicle when the structures differ."""
    a = c * CHUNK
    b = min(x.shape[0], a + CHUNK)
    any_active = False
    for i in range(a, b):
        any_active |= active[i]
    if not any_active:
        return
    width = b - a if _uniform(tb, lag, a, b) else 1
    for i in range(a, b, width):
        if width > 1 or active[i]:
            _chunk(h, tb, lag, gain, bottom, sp, x, motor, cmd, wrench, current, rho, dt, n, active, out_cmd,
                   out_thrust, i, width)


_mv = inline_kernel(_mv)
_kt_thrusters = inline_kernel(_kt_thrusters)
_curve_at = inline_kernel(_curve_at)
_command_thrusters = inline_kernel(_command_thrusters)
_bottom_contact = inline_kernel(_bottom_contact)
_rotation_and_nu_r = inline_kernel(_rotation_and_nu_r)
_allocate = inline_kernel(_allocate)
_rhs = inline_kernel(_rhs)
_integrate = inline_kernel(_integrate)
_uniform = inline_kernel(_uniform)
_rows = inline_kernel(_rows)
_gather = inline_kernel(_gather)
_chunk = ieee_kernel(_chunk)  # (one compiled copy, called once a chunk by both drivers)
_advance_chunk = inline_kernel(_advance_chunk)
prange = parallel_range()


def chunks(n_vehicles: int) -> int:
    """Chunks of :data:`CHUNK` vehicles that ``n_vehicles`` make."""
    return (n_vehicles + CHUNK - 1) // CHUNK


@parallel_kernel
def advance(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, gain: np.ndarray, bottom: np.ndarray, sp: np.ndarray,
            x: np.ndarray, motor: np.ndarray, cmd: np.ndarray, wrench: np.ndarray, current: np.ndarray, rho: float,
            dt: float, n: int, active: np.ndarray, out_cmd: np.ndarray, out_thrust: np.ndarray) -> None:
    """``n`` steps of every vehicle i with ``active[i]``, commands ``cmd[i]`` and ``wrench[i]`` held, the
    chunks of :data:`CHUNK` vehicles spread over the cores.

    ``h`` (N, 200) hydro rows, ``tb`` (N, T) packed thrusters, ``lag`` (N, L) the thruster dynamics'
    parameters (motor_params or discrete_dynamics), ``gain`` (N, n_thr) thrust factors, ``bottom``
    (N, 4) the flat-bottom contact, ``sp`` :func:`sparsity` (the nonzero entries); ``out_cmd`` /
    ``out_thrust`` (N, n_thr) get the applied command and thrust of the last step taken.
    """
    for c in prange((x.shape[0] + CHUNK - 1) // CHUNK):
        _advance_chunk(h, tb, lag, gain, bottom, sp, x, motor, cmd, wrench, current, rho, dt, n, active, out_cmd,
                       out_thrust, c)


#: below this many vehicles (two chunks) :func:`advance_serial` is faster: waking the other threads costs more
PARALLEL_MIN = 2 * CHUNK


@ieee_kernel
def advance_serial(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, gain: np.ndarray, bottom: np.ndarray,
                   sp: np.ndarray, x: np.ndarray, motor: np.ndarray, cmd: np.ndarray, wrench: np.ndarray,
                   current: np.ndarray, rho: float, dt: float, n: int, active: np.ndarray, out_cmd: np.ndarray,
                   out_thrust: np.ndarray) -> None:
    """:func:`advance` on this thread alone (the same chunks, the same bits)."""
    for c in range((x.shape[0] + CHUNK - 1) // CHUNK):
        _advance_chunk(h, tb, lag, gain, bottom, sp, x, motor, cmd, wrench, current, rho, dt, n, active, out_cmd,
                       out_thrust, c)
