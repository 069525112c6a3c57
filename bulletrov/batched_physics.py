"""The reference model stepped for N vehicles at once (pure kernels on arrays, parallel over the cores).

One vehicle file, N vehicles, each with its own parameters (a row of every parameter array) and its own
state: ``x`` (N, 13) NED/FRD CO states, ``motor`` (N, M) thruster states (shaft speeds [RPM] of the
``kt`` model, transfer-function states of the ``command`` model), ``current`` (N, 3) [m/s NED].

:func:`advance` takes ``n`` explicit-Euler steps (thesis Method 1, eq. 4.10) of every active vehicle
with its command held, in one numba kernel parallel over the vehicles (``prange``). Each step does the
floating-point operations of :func:`bulletrov.engines.reference._reference_kernel` in the same order
(thrusters, then ``nu_dot`` of eq. 4.9: mass plus added mass, Coriolis with the Munk moment, damping,
restoring with the submerged fraction, current through ``nu_r``), so a vehicle with the parameters of
the vehicle file follows the reference engine bit for bit. It allocates nothing per step: the
products are written out on scalars and a small scratch row per vehicle. A 6 x 6 matrix that is
diagonal for every vehicle is multiplied by its diagonal alone (``sparse``): the reference's sum
starts at +0.0 and can never be -0.0, so adding the +-0 of ``0 * v`` changes no bit of a finite
result (measured: the general loop over the columns that are nonzero cost about a third of a step).

Optional ``bottom``: a penalty contact with a flat bottom at depth ``bottom_depth`` [m] (NED down),
felt by one point per vehicle at ``hull_bottom`` below the CO along body z: a spring-damper normal
force ``k d + c d_dot`` (never pulling) at that point, when it is ``d`` below the bottom. It models a
vehicle resting on or bumping into a flat, rigid, frictionless seabed, not the hull's shape.
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import inline_kernel, kernel, parallel_kernel, parallel_range
from bulletrov.hydro import pack_hydro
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


def sparsity(hydro: np.ndarray) -> np.ndarray:
    """(4,) int64: for each matrix of :data:`SPARSE`, 0 if it is diagonal for every vehicle (``hydro`` is
    (N, 200) of pack_hydro rows), else 1 (dense)."""
    out = np.ones(4, dtype=np.int64)
    for m, off in enumerate(_MATS):
        mats = hydro[:, off:off + 36].reshape(-1, 6, 6)
        if not np.any(mats * (1.0 - np.eye(6)) != 0.0):
            out[m] = 0
    return out


def hydro_rows(params: list) -> np.ndarray:  # type: ignore[type-arg]
    """(N, 200) of :func:`bulletrov.hydro.pack_hydro` of each vehicle's HydroParams."""
    return np.ascontiguousarray(np.stack([pack_hydro(p) for p in params]))


def _mv(h: np.ndarray, off: int, sp: np.ndarray, m: int, s: np.ndarray, v: int, o: int) -> None:
    """s[o + i] = 0 + M[i, 0] s[v] + M[i, 1] s[v + 1] + ... + M[i, 5] s[v + 5] (smallmat.matvec's order),
    M the 6 x 6 matrix at ``h[off:off + 36]``; for a diagonal M (``sp[m] == 0``) 0 + M[i, i] s[v + i]
    only. (Offsets into one scratch row, not views: a view costs a reference count a step.)"""
    if sp[m] == 0:
        for i in range(6):
            s[o + i] = 0.0 + h[off + 7 * i] * s[v + i]
        return
    for i in range(6):
        acc = 0.0
        for k in range(6):
            acc += h[off + 6 * i + k] * s[v + k]
        s[o + i] = acc


def _kt_thrusters(tb: np.ndarray, lag: np.ndarray, motor: np.ndarray, rpm: np.ndarray, nu_r: np.ndarray,
                  rho: float, gain: np.ndarray, thrust: np.ndarray, applied: np.ndarray) -> None:
    """``kt`` model over the coming step: shaft lag (motor moves), saturation, K_T(J) thrust per thruster
    [N] into ``thrust``, the applied shaft speeds [RPM] into ``applied`` (thruster_step's order)."""
    n = int(tb[0])
    advance = int(tb[1])
    o = PACKED_HEADER
    for i in range(n):  # motor_rpm
        target = min(lag[n + i], max(-lag[n + i], rpm[i]))
        m = motor[i] + lag[i] * (target - motor[i])
        motor[i] = m
        applied[i] = m
    kf = o + n
    kr = kf + 4
    lf = kr + 4
    lr = lf + n
    ax = lr + n + 6 * n
    mx = ax + 6 * n
    for i in range(n):
        r = min(tb[mx + i], max(-tb[mx + i], applied[i]))  # saturate_rpm
        applied[i] = r
        nrps = r / 60.0
        if advance == ADVANCE_SURGE:
            va = nu_r[0]
        elif advance == ADVANCE_AXIAL:
            va = 0.0
            for k in range(6):
                va += tb[ax + k * n + i] * nu_r[k]
        else:
            va = 0.0
        if nrps == 0.0:
            thrust[i] = 0.0
            continue
        d = tb[o + i]
        j = min(J_LIMIT, max(-J_LIMIT, va / (nrps * d)))
        if nrps > 0.0:
            kt = ((tb[kf] * j + tb[kf + 1]) * j + tb[kf + 2]) * j + tb[kf + 3]
            theta = tb[lf + i] * gain[i]
        else:
            kt = ((tb[kr] * j + tb[kr + 1]) * j + tb[kr + 2]) * j + tb[kr + 3]
            theta = tb[lr + i] * gain[i]
        d2 = d * d
        thrust[i] = kt * rho * (d2 * d2) * abs(nrps) * nrps * theta


def _curve(kind: int, tb: np.ndarray, o: int, m: int, c: float) -> float:
    """:func:`bulletrov.thrusters.curve_thrust` on the curve at ``tb[o:o + m]``."""
    if kind == CURVE_POLYNOMIAL:
        f = 0.0
        for t in range(m):
            f = f * c + tb[o + t]
        return f
    h = m // 2
    if c <= tb[o]:
        return tb[o + h]
    if c >= tb[o + h - 1]:
        return tb[o + 2 * h - 1]
    j = 1
    while tb[o + j] < c:
        j += 1
    w = (c - tb[o + j - 1]) / (tb[o + j] - tb[o + j - 1])
    return tb[o + h + j - 1] + w * (tb[o + h + j] - tb[o + h + j - 1])


def _command_thrusters(tb: np.ndarray, dyn: np.ndarray, state: np.ndarray, command: np.ndarray, gain: np.ndarray,
                       thrust: np.ndarray, applied: np.ndarray, s: np.ndarray, nxt: int) -> None:
    """``command`` model over the coming step (:func:`bulletrov.thrusters.command_thrust`'s order): the
    saturated command into ``applied``, the thrust [N] into ``thrust``; the dynamics' states advance."""
    n = int(tb[0])
    o = PACKED_HEADER + 8 + 16 * n
    kind = int(tb[o])
    m = int(tb[o + 1])
    lim0 = o + 2 + m
    lf = PACKED_HEADER + n + 8
    lr = lf + n
    k = int(dyn[0])
    for i in range(n):
        lim = tb[lim0 + i]
        c = min(lim, max(-lim, command[i]))
        applied[i] = c
        f = _curve(kind, tb, o + 2, m, c)
        f *= tb[lf + i] * gain[i] if c > 0.0 else tb[lr + i] * gain[i]
        if k == 0:
            thrust[i] = dyn[1] * f
            continue
        s0 = i * k  # state_space_step
        y = dyn[1 + k * k + 2 * k] * f
        for j in range(k):
            y += dyn[1 + k * k + k + j] * state[s0 + j]
        for r in range(k):
            acc = dyn[1 + k * k + r] * f
            for j in range(k):
                acc += dyn[1 + r * k + j] * state[s0 + j]
            s[nxt + r] = acc
        for r in range(k):
            state[s0 + r] = s[nxt + r]
        thrust[i] = y


def _allocation_offset(n: int) -> int:
    return PACKED_HEADER + n + 8 + 2 * n


def vehicle_step(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, sp: np.ndarray, x: np.ndarray, motor: np.ndarray,
                 rpm: np.ndarray, wrench: np.ndarray, c: np.ndarray, rho: float, dt: float, gain: np.ndarray,
                 bottom: np.ndarray, s: np.ndarray, out_cmd: np.ndarray, out_thrust: np.ndarray) -> None:
    """One Euler step of one vehicle in place (``x``, ``motor``); ``s`` is scratch (>= 32 + 3 N + k)."""
    n = int(tb[0])
    qw, qx, qy, qz = x[3], x[4], x[5], x[6]
    # R(q) (quat_to_rotation)
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qz * qw)
    r02 = 2.0 * (qx * qz + qy * qw)
    r10 = 2.0 * (qx * qy + qz * qw)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qx * qw)
    r20 = 2.0 * (qx * qz - qy * qw)
    r21 = 2.0 * (qy * qz + qx * qw)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    # nu_r = nu - [R^T v_c, 0] (current_body: matvec of R.T from 0.0)
    s[0] = x[7] - (((0.0 + r00 * c[0]) + r10 * c[1]) + r20 * c[2])
    s[1] = x[8] - (((0.0 + r01 * c[0]) + r11 * c[1]) + r21 * c[2])
    s[2] = x[9] - (((0.0 + r02 * c[0]) + r12 * c[1]) + r22 * c[2])
    s[3] = x[10] - 0.0
    s[4] = x[11] - 0.0
    s[5] = x[12] - 0.0
    # thrusters -> tau (allocate from 0.0, then + wrench)
    thrust = out_thrust
    if tb[PACKED_MODEL] == MODEL_KT:
        _kt_thrusters(tb, lag, motor, rpm, s, rho, gain, thrust, out_cmd)
    else:
        _command_thrusters(tb, lag, motor, rpm, gain, thrust, out_cmd, s, 32)
    al = _allocation_offset(n)
    for k in range(6):
        acc = 0.0
        for i in range(n):
            acc += tb[al + k * n + i] * thrust[i]
        s[6 + k] = acc + wrench[k]
    if bottom[0] > 0.0:
        _bottom_contact(h, bottom, x, r20, r21, r22, s, 6)
    mass = h[_MASS]
    xg, yg, zg = h[_RG], h[_RG + 1], h[_RG + 2]
    xb, yb, zb = h[_RB], h[_RB + 1], h[_RB + 2]
    u, v, w, p, q, r = x[7], x[8], x[9], x[10], x[11], x[12]
    # C_RB(nu) nu (coriolis_rigid_body_force)
    wv0 = q * w - r * v
    wv1 = r * u - p * w
    wv2 = p * v - q * u
    wg0 = q * zg - r * yg
    wg1 = r * xg - p * zg
    wg2 = p * yg - q * xg
    wwg0 = q * wg2 - r * wg1
    wwg1 = r * wg0 - p * wg2
    wwg2 = p * wg1 - q * wg0
    ia = _INERTIA
    iw0 = ((0.0 + h[ia] * p) + h[ia + 1] * q) + h[ia + 2] * r
    iw1 = ((0.0 + h[ia + 3] * p) + h[ia + 4] * q) + h[ia + 5] * r
    iw2 = ((0.0 + h[ia + 6] * p) + h[ia + 7] * q) + h[ia + 8] * r
    crb0 = mass * (wv0 + wwg0)
    crb1 = mass * (wv1 + wwg1)
    crb2 = mass * (wv2 + wwg2)
    crb3 = (q * iw2 - r * iw1) + mass * (yg * wv2 - zg * wv1)
    crb4 = (r * iw0 - p * iw2) + mass * (zg * wv0 - xg * wv2)
    crb5 = (p * iw1 - q * iw0) + mass * (xg * wv1 - yg * wv0)
    # C_A(nu_r) nu_r with the Munk moment (coriolis_added_mass_force)
    _mv(h, _M_A, sp, 0, s, 0, 12)
    a0, a1, a2, b0, b1, b2 = s[12], s[13], s[14], s[15], s[16], s[17]
    ur, vr, wr, pr, qr, rr = s[0], s[1], s[2], s[3], s[4], s[5]
    ca0 = -(a1 * rr - a2 * qr)
    ca1 = -(a2 * pr - a0 * rr)
    ca2 = -(a0 * qr - a1 * pr)
    ca3 = -(a1 * wr - a2 * vr) - (b1 * rr - b2 * qr)
    ca4 = -(a2 * ur - a0 * wr) - (b2 * pr - b0 * rr)
    ca5 = -(a0 * vr - a1 * ur) - (b0 * qr - b1 * pr)
    # D(nu_r) nu_r = D_L nu_r + D_q |nu_r| nu_r
    _mv(h, _D_LIN, sp, 2, s, 0, 18)  # D_L nu_r -> s[18:24]
    for k in range(6):
        s[24 + k] = abs(s[k]) * s[k]
    _mv(h, _D_QUAD, sp, 3, s, 24, 12)  # D_q |nu_r| nu_r -> s[12:18] (M_A nu_r is read)
    # g(eta), the buoyancy scaled by the submerged fraction at the CO depth
    hh = h[_HULL_HEIGHT]
    frac = 1.0 if hh <= 0.0 else min(1.0, max(0.0, (x[2] + h[_HULL_BOTTOM]) / hh))
    wt = h[_WEIGHT]
    nb = -(h[_BUOY] * frac)
    fg0, fg1, fg2 = wt * r20, wt * r21, wt * r22
    fb0, fb1, fb2 = nb * r20, nb * r21, nb * r22
    g0 = -(fg0 + fb0)
    g1 = -(fg1 + fb1)
    g2 = -(fg2 + fb2)
    g3 = -((yg * fg2 - zg * fg1) + (yb * fb2 - zb * fb1))
    g4 = -((zg * fg0 - xg * fg2) + (zb * fb0 - xb * fb2))
    g5 = -((xg * fg1 - yg * fg0) + (xb * fb1 - yb * fb0))
    # rhs = (tau - C_RB nu) + -((C_A nu_r + D nu_r) + g); nu_dot = M^-1 rhs
    s[24] = (s[6] - crb0) + -((ca0 + (s[18] + s[12])) + g0)  # rhs -> s[24:30]
    s[25] = (s[7] - crb1) + -((ca1 + (s[19] + s[13])) + g1)
    s[26] = (s[8] - crb2) + -((ca2 + (s[20] + s[14])) + g2)
    s[27] = (s[9] - crb3) + -((ca3 + (s[21] + s[15])) + g3)
    s[28] = (s[10] - crb4) + -((ca4 + (s[22] + s[16])) + g4)
    s[29] = (s[11] - crb5) + -((ca5 + (s[23] + s[17])) + g5)
    _mv(h, _M_INV, sp, 1, s, 24, 0)  # nu_dot -> s[0:6] (nu_r is read)
    # nu_{k+1} = nu + dt nu_dot; p_{k+1} = p + dt R nu_{k+1}; q_{k+1} = normalise(q + dt T_q(q) w_{k+1})
    nu0 = u + dt * s[0]
    nu1 = v + dt * s[1]
    nu2 = w + dt * s[2]
    nu3 = p + dt * s[3]
    nu4 = q + dt * s[4]
    nu5 = r + dt * s[5]
    x[0] = x[0] + dt * (((0.0 + r00 * nu0) + r01 * nu1) + r02 * nu2)
    x[1] = x[1] + dt * (((0.0 + r10 * nu0) + r11 * nu1) + r12 * nu2)
    x[2] = x[2] + dt * (((0.0 + r20 * nu0) + r21 * nu1) + r22 * nu2)
    m0 = ((qw * 0.0 - qx * nu3) - qy * nu4) - qz * nu5
    m1 = ((qw * nu3 + qx * 0.0) + qy * nu5) - qz * nu4
    m2 = ((qw * nu4 - qx * nu5) + qy * 0.0) + qz * nu3
    m3 = ((qw * nu5 + qx * nu4) - qy * nu3) + qz * 0.0
    e0 = qw + dt * (0.5 * m0)
    e1 = qx + dt * (0.5 * m1)
    e2 = qy + dt * (0.5 * m2)
    e3 = qz + dt * (0.5 * m3)
    norm = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    sc = 1.0 / norm if e0 >= 0.0 else -1.0 / norm
    x[3] = e0 * sc
    x[4] = e1 * sc
    x[5] = e2 * sc
    x[6] = e3 * sc
    x[7] = nu0
    x[8] = nu1
    x[9] = nu2
    x[10] = nu3
    x[11] = nu4
    x[12] = nu5


def _bottom_contact(h: np.ndarray, bottom: np.ndarray, x: np.ndarray, r20: float, r21: float, r22: float,
                    s: np.ndarray, tau: int) -> None:
    """Add the flat bottom's penalty force at the hull's lowest point (see the module docstring):
    ``bottom`` = [on (1), depth [m], stiffness [N/m], damping [N s/m]]."""
    hb = h[_HULL_BOTTOM]
    depth = x[2] + r22 * hb  # the point (0, 0, hb) body -> NED down
    pen = depth - bottom[1]
    if pen <= 0.0:
        return
    # its downward speed: (R (v + w x r_p))_z, r_p = (0, 0, hb)
    vz = r20 * (x[7] + x[11] * hb) + r21 * (x[8] - x[10] * hb) + r22 * x[9]
    fn = bottom[2] * pen + bottom[3] * vz
    if fn <= 0.0:
        return
    # force -fn along NED down, in body: -fn * R^T e_z = -fn (r20, r21, r22); moment r_p x f
    f0, f1, f2 = -fn * r20, -fn * r21, -fn * r22
    s[tau] += f0
    s[tau + 1] += f1
    s[tau + 2] += f2
    s[tau + 3] += -hb * f1
    s[tau + 4] += hb * f0


_mv = inline_kernel(_mv)
_kt_thrusters = inline_kernel(_kt_thrusters)
_curve = inline_kernel(_curve)
_command_thrusters = inline_kernel(_command_thrusters)
_bottom_contact = inline_kernel(_bottom_contact)
_allocation_offset = inline_kernel(_allocation_offset)
_vehicle_step = inline_kernel(vehicle_step)
prange = parallel_range()


def scratch_size(n_thrusters: int, order: int) -> int:
    """Scratch floats a vehicle's step needs."""
    return 32 + max(order, 1) + 3 * n_thrusters


@parallel_kernel
def advance(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, sp: np.ndarray, x: np.ndarray, motor: np.ndarray,
            cmd: np.ndarray, wrench: np.ndarray, current: np.ndarray, rho: float, dt: float, gain: np.ndarray,
            bottom: np.ndarray, n: int, active: np.ndarray, out_cmd: np.ndarray, out_thrust: np.ndarray) -> None:
    """``n`` steps of every vehicle i with ``active[i]``, commands ``cmd[i]`` and ``wrench[i]`` held.

    ``h`` (N, 200) hydro rows, ``tb`` (N, T) packed thrusters, ``lag`` (N, L) the thruster dynamics'
    parameters (motor_params or discrete_dynamics), ``sp`` :func:`sparsity` (diagonal or dense), ``gain`` (N, n_thr) thrust
    factors, ``bottom`` (N, 4) the flat-bottom contact; ``out_cmd``/``out_thrust`` (N, n_thr) get the
    applied command and thrust of the last step taken.
    """
    nv = x.shape[0]
    size = 32 + lag.shape[1] + 3 * out_cmd.shape[1]
    for i in prange(nv):
        if not active[i]:
            continue
        s = np.empty(size)
        hi = h[i]
        ti = tb[i]
        li = lag[i]
        xi = x[i]
        mi = motor[i]
        ci = cmd[i]
        wi = wrench[i]
        cu = current[i]
        gi = gain[i]
        bi = bottom[i]
        oc = out_cmd[i]
        ot = out_thrust[i]
        for _ in range(n):
            _vehicle_step(hi, ti, li, sp, xi, mi, ci, wi, cu, rho, dt, gi, bi, s, oc, ot)


#: below this many vehicles :func:`advance_serial` is faster: waking the other threads costs more
PARALLEL_MIN = 64


@kernel
def advance_serial(h: np.ndarray, tb: np.ndarray, lag: np.ndarray, sp: np.ndarray, x: np.ndarray, motor: np.ndarray,
                   cmd: np.ndarray, wrench: np.ndarray, current: np.ndarray, rho: float, dt: float, gain: np.ndarray,
                   bottom: np.ndarray, n: int, active: np.ndarray, out_cmd: np.ndarray, out_thrust: np.ndarray) -> None:
    """:func:`advance` on this thread alone (the same steps, the same bits)."""
    nv = x.shape[0]
    size = 32 + lag.shape[1] + 3 * out_cmd.shape[1]
    s = np.empty(size)
    for i in range(nv):
        if not active[i]:
            continue
        hi = h[i]
        ti = tb[i]
        li = lag[i]
        xi = x[i]
        mi = motor[i]
        ci = cmd[i]
        wi = wrench[i]
        cu = current[i]
        gi = gain[i]
        bi = bottom[i]
        oc = out_cmd[i]
        ot = out_thrust[i]
        for _ in range(n):
            _vehicle_step(hi, ti, li, sp, xi, mi, ci, wi, cu, rho, dt, gi, bi, s, oc, ot)
