"""Private numba kernel of the arm's muscle units (flat arrays only).

``muscle_substep`` is :meth:`sim_bridge.worlds.arm_model.MuscleModel.substep` (the plain numpy
reference, documented there) in one compiled call; ``MuscleModel.kernel_arguments`` packs the
arrays.  Nothing here validates its arguments.  ``test/unit/test_arm_model.py`` checks the two
agree tick by tick.

Packed parameters
-----------------
``geo`` (4, n, 4): arms, span, sign of the arm, exponential mask (0 where a unit's elbow runs as
a line); ``lines`` (k, 5): unit index, a_u, e_u, b, e_f; ``sp``: spring w, h0, k, h_min, s0,
e_end, f_end, k_end; ``mp``: motor mass, friction, stall force, no-load speed, then gains kp, ki,
kd, kp_f, ki_f, kd_f, then the tendon damping.
"""
import math

from numba import njit

FLAGS = dict(cache=True, nogil=True, fastmath=False)

SP_W, SP_H0, SP_K, SP_HMIN, SP_S0, SP_EEND, SP_FEND, SP_KEND = range(8)
MP_MASS, MP_FRICTION, MP_STALL, MP_V0, G_KP, G_KI, G_KD, G_KPF, G_KIF, G_KDF, MP_TDAMP = \
    range(11)
ELBOW = 3


@njit(**FLAGS)
def spring_force(e, sp):
    """Tendon force (N) of the triangular spring at elongation ``e`` (m); 0 when slack."""
    if e <= 0.0:
        return 0.0
    w, h0, k = sp[SP_W], sp[SP_H0], sp[SP_K]
    if e > sp[SP_EEND]:
        return sp[SP_FEND] + sp[SP_KEND] * (e - sp[SP_EEND])
    s = max(sp[SP_S0] - 0.5 * e, w)
    h = math.sqrt(max(s * s - w * w, sp[SP_HMIN] * sp[SP_HMIN]))
    return k * (h0 - h) * s / (2.0 * h)


@njit(**FLAGS)
def muscle_substep(q, qd, dt, m, v, integral, mode, setpoint, geo, q_ref, lines, c, sp, mp,
                   joint_damping, torque, tendon, f_spring, elong):
    """One physics tick of the units (see MuscleModel.substep); updates ``m``, ``v``,
    ``integral`` in place and fills ``torque`` (4,), ``tendon``, ``f_spring``, ``elong`` (n,)."""
    n = m.shape[0]
    arms = geo[0].copy()
    pth = v.copy()
    for i in range(n):
        p = 0.0
        for j in range(4):
            if geo[3, i, j] == 0.0:
                arms[i, j] = 0.0
                continue
            a, span, sgn = geo[0, i, j], geo[1, i, j], geo[2, i, j]
            ex = math.exp(-sgn * (q[j] - q_ref[j]) / span)
            arms[i, j] = a * ex
            p -= abs(a) * span * (1.0 - ex)
        pth[i] = p
    qe = q[ELBOW]
    ce, se = math.cos(qe), math.sin(qe)
    for r in range(lines.shape[0]):
        i = int(lines[r, 0])
        a_u, e_u, b, e_f = lines[r, 1], lines[r, 2], lines[r, 3], lines[r, 4]
        dx = b * se + e_f * ce - e_u
        dy = -b * ce + e_f * se - a_u
        length = math.sqrt(dx * dx + dy * dy)
        dl = (dx * (b * ce - e_f * se) + dy * (b * se + e_f * ce)) / length
        pth[i] += length
        arms[i, ELBOW] = -dl
    for j in range(4):
        torque[j] = -joint_damping[j] * qd[j]
    stall, v0, mass, fric = mp[MP_STALL], mp[MP_V0], mp[MP_MASS], mp[MP_FRICTION]
    for i in range(n):
        e = m[i] + pth[i] - c[i]
        rate = v[i]
        for j in range(4):
            rate -= arms[i, j] * qd[j]
        fs = spring_force(e, sp)
        f = 0.0
        if e > 0.0:
            f = max(fs + mp[MP_TDAMP] * rate, 0.0)
        elong[i] = e
        f_spring[i] = fs
        tendon[i] = f
        for j in range(4):
            torque[j] += arms[i, j] * f
        vi = v[i]
        if mode[i] == 0:
            err = setpoint[i] - m[i]
            integral[i] += err * dt
            lim = stall / mp[G_KI]
            integral[i] = min(max(integral[i], -lim), lim)
            u = mp[G_KP] * err + mp[G_KI] * integral[i] - mp[G_KD] * vi
        else:
            err = setpoint[i] - fs
            integral[i] += err * dt
            lim = stall / mp[G_KIF]
            integral[i] = min(max(integral[i], -lim), lim)
            u = setpoint[i] + mp[G_KPF] * err + mp[G_KIF] * integral[i] - mp[G_KDF] * vi
        ratio = vi / v0
        lo = -stall * min(max(1.0 + ratio, 0.0), 1.0)
        hi = stall * min(max(1.0 - ratio, 0.0), 1.0)
        u = min(max(u, lo), hi)
        v[i] = vi + dt / mass * (u - f - fric * vi)
        m[i] = m[i] + dt * v[i]
