"""The contact model's forces as one compiled kernel (numba): the same laws, pairs and order
of accumulation as :meth:`trackchain.model.contact.forces.ContactModel.evaluate` (numpy), in loops
over links, grouser points and wheels.

The numpy path pays numpy's per-call overhead on many small arrays; here one call does it all.
The operations are those of the numpy path, in its order (the prefilters, the pairs within
reach, rail 0's hits before rail 1's, the wheel rims' sums of normal forces before the
friction, the contacts before the side stops, sums over grouser points in numpy's order), with
fastmath off: the results equal the numpy ones to round-off (1e-13 of the largest force on the
tests' states). They are not always bit-identical: numpy's stacked matrix products (the grouser
points' and the bushings' arms) go through BLAS, in its own order of operations, and numpy's
``arctan2`` is not libm's (it only picks the tooth gap of a bushing); the rail contacts are.

:class:`ContactKernel` packs a model's constants once and holds the scratch arrays (not
thread-safe: one evaluation at a time per kernel); the road's bump is passed at each call, so a
copy of the model with another ``bump`` shares its kernel.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from trackchain.model.contact.kernel_helpers import (
    G_EX,
    G_EZ,
    G_FN,
    G_N,
    G_R,
    G_SX,
    G_SZ,
    N_G_SOIL,
    grouser_point,
    store_link_force,
    sum_point_force,
)
from trackchain.model.contact.kernel_helpers import bump_profile as _bump_profile
from trackchain.model.contact.kernel_helpers import cross as _cross
from trackchain.model.contact.kernel_helpers import kelvin_voigt as _kelvin_voigt
from trackchain.model.contact.kernel_helpers import maximum as _maximum
from trackchain.model.contact.kernel_helpers import pairwise_sum as _pairwise_sum
from trackchain.model.contact.kernel_helpers import tangent_unit as _tangent_unit
from trackchain.model.contact.kernel_helpers import unit as _unit
from trackchain.model.contact.states import BodyStates, ContactForces
from trackchain.model.contact.terrain_kernel import ground_terrain
from trackchain.terrain import FLAT
from trackchain.topology import CONTACT_KINDS

# float constants (ContactKernel.fc)
F_RAIL_HALF, F_RAIL_TOP, F_BUSHING = 0, 1, 2
F_PIN = 3  # 3..5: CoM -> rear pin (bushing centre), link frame
F_COM = 6  # 6..8: centre of mass, link frame
F_R_SPROCKET, F_TOOTH_PHASE, F_SPROCKET_HALF_WIDTH, F_TEETH = 9, 10, 11, 12
F_SEAT_CLEARANCE, F_FLANK_ANGLE, F_TOOTH_HEIGHT = 13, 14, 15
F_K_WHEEL, F_D_WHEEL, F_K_RAIL, F_D_RAIL, F_MU_WHEEL = 16, 17, 18, 19, 20
F_K_GROUND, F_D_GROUND, F_MU_LONG, F_MU_LAT, F_GROUND_REACH = 21, 22, 23, 24, 25
F_SS_CLEARANCE, F_SS_K, F_SS_D = 26, 27, 28
F_V_REG, F_LINK_MASS = 29, 30
F_RAIL_Z = 31  # 31, 32
N_F = 33
# integer constants (ContactKernel.ic)
I_N, I_NS, I_SPROCKET, I_GROUND, I_SIDE_STOP = 0, 1, 2, 3, 4
N_I = 5
# columns of the scratch arrays
P_CL, P_AX = 0, 3  # rail pairs: wheel centre and axis in the link frame
N_P = 6
H_FN, H_NG, H_RL, H_RW, H_VT, H_RAIL, H_QX = 0, 1, 4, 7, 10, 13, 14  # rail hits
N_H = 15
# columns of a link rail's contact sums (ContactForces.rail_contacts)
R_FN, R_FNX, R_FNXX, R_F = 0, 1, 2, 3
N_R = 6


@njit(cache=True)
def _accumulate(k, i, wk, f0, f1, f2, rl0, rl1, rl2, rw0, rw1, rw2, per_kind, moment, wf, wt):
    """ContactModel._accumulate for one pair: force f on link i (arm rl from its centre of
    mass), kind k; the reaction on wheel wk (arm rw)."""
    per_kind[k, i, 0] += f0
    per_kind[k, i, 1] += f1
    per_kind[k, i, 2] += f2
    m0, m1, m2 = _cross(rl0, rl1, rl2, f0, f1, f2)
    moment[k, i, 0] += m0
    moment[k, i, 1] += m1
    moment[k, i, 2] += m2
    wf[wk, 0] += -f0
    wf[wk, 1] += -f1
    wf[wk, 2] += -f2
    m0, m1, m2 = _cross(rw0, rw1, rw2, f0, f1, f2)
    wt[wk, 0] += -m0
    wt[wk, 1] += -m1
    wt[wk, 2] += -m2


@njit(cache=True)
def _relative_velocity(i, wk, rl0, rl1, rl2, rw0, rw1, rw2, Lv, Lw, Wv, Ww):
    """Velocity of link i's point at arm rl relative to wheel wk's point at arm rw."""
    a0, a1, a2 = _cross(Lw[i, 0], Lw[i, 1], Lw[i, 2], rl0, rl1, rl2)
    b0, b1, b2 = _cross(Ww[wk, 0], Ww[wk, 1], Ww[wk, 2], rw0, rw1, rw2)
    return ((Lv[i, 0] + a0) - (Wv[wk, 0] + b0), (Lv[i, 1] + a1) - (Wv[wk, 1] + b1),
            (Lv[i, 2] + a2) - (Wv[wk, 2] + b2))


# ----------------------------------------------------------------------------------------
# the contacts
# ----------------------------------------------------------------------------------------
@njit(cache=True)
def _side_stop_penetration(clz, clearance):
    """law.side_stop of the link origin relative to the wheel, -clz (clz: the wheel centre's
    z in the link frame)."""
    z = -clz
    excess = abs(z) - clearance
    return np.sign(z) * excess if excess > 0 else 0.0


@njit(cache=True)
def _side_stop(i, wk, pen, LR, LA, Lv, Lw, WR, Wv, Ww, fc, ic, per_kind, moment, wf, wt):
    """ContactModel._side_stop for the pair (link i, wheel wk) within its ``near``
    prefilter with the penetration pen != 0 (``_side_stop_penetration``)."""
    A = LA[i]
    c0, c1, c2 = fc[F_COM], fc[F_COM + 1], fc[F_COM + 2]
    rl0 = -A[0, 0] * c0 + -A[0, 1] * c1 + -A[0, 2] * c2
    rl1 = -A[1, 0] * c0 + -A[1, 1] * c1 + -A[1, 2] * c2
    rl2 = -A[2, 0] * c0 + -A[2, 1] * c1 + -A[2, 2] * c2
    rw0 = LR[i, 0] + rl0 - WR[wk, 0]
    rw1 = LR[i, 1] + rl1 - WR[wk, 1]
    rw2 = LR[i, 2] + rl2 - WR[wk, 2]
    v0, v1, v2 = _relative_velocity(i, wk, rl0, rl1, rl2, rw0, rw1, rw2, Lv, Lw, Wv, Ww)
    ez0, ez1, ez2 = A[0, 2], A[1, 2], A[2, 2]
    zdot = v0 * ez0 + v1 * ez1 + v2 * ez2
    mag = fc[F_SS_K] * pen + fc[F_SS_D] * zdot
    if not pen * mag > 0:  # never pulling
        return
    _accumulate(ic[I_SIDE_STOP], i, wk, -mag * ez0, -mag * ez1, -mag * ez2,
                rl0, rl1, rl2, rw0, rw1, rw2, per_kind, moment, wf, wt)


@njit(cache=True)
def _ground(LR, LA, Lv, Lw, gp, fc, ic, dt, bump_on, bump_h, bump_l, bump_s, per_kind, moment,
            gs, gpt):
    """ContactModel._ground: the grouser points of every link within reach of the road
    (each point's force also into gpt (2n, 9, 3))."""
    kg = ic[I_GROUND]
    k_g, d_g = fc[F_K_GROUND], fc[F_D_GROUND]
    mu_l, mu_t = fc[F_MU_LONG], fc[F_MU_LAT]
    npt = gp.shape[0]
    acc = np.empty(6)  # a link's force and moment sums (sum_point_force)
    for i in range(LR.shape[0]):
        above = LR[i, 1]
        if bump_on:
            h, _ = _bump_profile(LR[i, 0], bump_h, bump_l, bump_s)
            above = above - h
        if not above < fc[F_GROUND_REACH]:
            continue
        A = LA[i]
        R0, R1 = LR[i, 0], LR[i, 1]
        ex0, ex1, ex2 = _unit(A[0, 0], A[1, 0] * 0.0, A[2, 0])  # on the flat road
        ez0, ez1, ez2 = _unit(A[0, 2], A[1, 2] * 0.0, A[2, 2])
        n0, n1, n2 = 0.0, 1.0, 0.0
        for p in range(npt):
            r0, r1, r2, v0, v1, v2 = grouser_point(A, gp, p, i, Lv, Lw)
            if not bump_on:
                delta, ddot = -(R1 + r1), -v1
            else:
                h, slope = _bump_profile(R0 + r0, bump_h, bump_l, bump_s)
                c = 1.0 / np.sqrt(1.0 + slope * slope)
                n0, n1, n2 = -slope * c, c, 0.0
                delta = (h - (R1 + r1)) * c
                ddot = -(v0 * n0 + v1 * n1 + v2 * n2)
                ex0, ex1, ex2 = _tangent_unit(A[0, 0], A[1, 0], A[2, 0], n0, n1, n2)
                ez0, ez1, ez2 = _tangent_unit(A[0, 2], A[1, 2], A[2, 2], n0, n1, n2)
            gs[p, G_R], gs[p, G_R + 1], gs[p, G_R + 2] = r0, r1, r2
            gs[p, G_EX], gs[p, G_EX + 1], gs[p, G_EX + 2] = ex0, ex1, ex2
            gs[p, G_EZ], gs[p, G_EZ + 1], gs[p, G_EZ + 2] = ez0, ez1, ez2
            gs[p, G_N], gs[p, G_N + 1], gs[p, G_N + 2] = n0, n1, n2
            gs[p, G_FN] = _kelvin_voigt(delta, ddot, k_g, d_g)
            gs[p, G_SX] = v0 * ex0 + v1 * ex1 + v2 * ex2
            gs[p, G_SZ] = v0 * ez0 + v1 * ez1 + v2 * ez2
        v_reg = _maximum(fc[F_V_REG], mu_l * _pairwise_sum(gs, G_FN, npt) * (
            dt / fc[F_LINK_MASS]))
        for p in range(npt):
            fn, sx, sz = gs[p, G_FN], gs[p, G_SX], gs[p, G_SZ]
            den = _maximum(np.sqrt(sx * sx + sz * sz), v_reg)
            fx = -mu_l * fn * sx / den
            fz = -mu_t * fn * sz / den
            f0 = fx * gs[p, G_EX] + fz * gs[p, G_EZ]
            f1 = fx * gs[p, G_EX + 1] + fz * gs[p, G_EZ + 1]
            f2 = fx * gs[p, G_EX + 2] + fz * gs[p, G_EZ + 2]
            if not bump_on:
                f1 = f1 + fn
            else:
                f0 = f0 + fn * gs[p, G_N]
                f1 = f1 + fn * gs[p, G_N + 1]
                f2 = f2 + fn * gs[p, G_N + 2]
            gpt[i, p, 0], gpt[i, p, 1], gpt[i, p, 2] = f0, f1, f2
            sum_point_force(p, f0, f1, f2, gs, acc)
        store_link_force(kg, i, acc, per_kind, moment)


@njit(cache=True)
def _rails(LR, LA, Lv, Lw, WR, WA, Wv, Ww, fc, ic, radius_w, rim_mass, wheel_kind, dt,
           per_kind, moment, wf, wt, pair_i, pair_f, hit_i, hit_f, on_wheel, rails):
    """ContactModel._rails: idler, rollers and carrier on both rails of every link within
    reach, surface and edge contact, then the side stops of the pairs near the rail top
    (each link rail's contact sums also into rails (2n, 2, N_R))."""
    n, ns = ic[I_N], ic[I_NS]
    half, top = fc[F_RAIL_HALF], fc[F_RAIL_TOP]
    c0, c1, c2 = fc[F_COM], fc[F_COM + 1], fc[F_COM + 2]
    # the pairs within reach, in numpy's order (side, link, wheel)
    m = 0
    for s in range(2):
        for li in range(n):
            i = s * n + li
            A = LA[i]
            for w in range(1, ns):
                wk = s * ns + w
                d0, d1, d2 = WR[wk, 0] - LR[i, 0], WR[wk, 1] - LR[i, 1], WR[wk, 2] - LR[i, 2]
                cl0 = A[0, 0] * d0 + A[1, 0] * d1 + A[2, 0] * d2 + c0
                cl1 = A[0, 1] * d0 + A[1, 1] * d1 + A[2, 1] * d2 + c1
                reach = radius_w[w] + 0.02
                if not (abs(cl0) < half + reach and cl1 > top and cl1 < top + reach):
                    continue
                cl2 = A[0, 2] * d0 + A[1, 2] * d1 + A[2, 2] * d2 + c2
                W = WA[wk]
                ax0 = A[0, 0] * W[0, 2] + A[1, 0] * W[1, 2] + A[2, 0] * W[2, 2]
                ax1 = A[0, 1] * W[0, 2] + A[1, 1] * W[1, 2] + A[2, 1] * W[2, 2]
                ax2 = A[0, 2] * W[0, 2] + A[1, 2] * W[1, 2] + A[2, 2] * W[2, 2]
                pair_i[m, 0], pair_i[m, 1], pair_i[m, 2] = s, li, w
                pair_f[m, P_CL], pair_f[m, P_CL + 1], pair_f[m, P_CL + 2] = cl0, cl1, cl2
                pair_f[m, P_AX], pair_f[m, P_AX + 1], pair_f[m, P_AX + 2] = ax0, ax1, ax2
                m += 1
    if m == 0:
        return
    # normal forces of the touching rails (rail 0's pairs, then rail 1's), the rims' sums
    for k in range(2 * ns):
        on_wheel[k] = 0.0
    nh = 0
    for rail in range(2):
        zr = fc[F_RAIL_Z + rail]
        for p in range(m):
            s, li, w = pair_i[p, 0], pair_i[p, 1], pair_i[p, 2]
            cl0, cl1, cl2 = pair_f[p, P_CL], pair_f[p, P_CL + 1], pair_f[p, P_CL + 2]
            ax0, ax1, ax2 = pair_f[p, P_AX], pair_f[p, P_AX + 1], pair_f[p, P_AX + 2]
            t = (zr - cl2) / ax2
            cj0, cj1 = cl0 + t * ax0, cl1 + t * ax1  # where the wheel's plane meets the rail
            if not cj1 > top:
                continue
            qx = cj0
            if qx < -half:
                qx = -half
            elif qx > half:
                qx = half
            dx, dy = cj0 - qx, cj1 - top
            dist = np.sqrt(dx * dx + dy * dy)
            delta = radius_w[w] - dist
            if not delta > 0:
                continue
            if dist > 0:
                mx = _maximum(dist, 1e-300)
                nx, ny = dx / mx, dy / mx
            else:
                nx, ny = 0.0, 1.0
            i, wk = s * n + li, s * ns + w
            A = LA[i]
            q0, q1, q2 = qx - c0, top - c1, zr - c2
            rl0 = A[0, 0] * q0 + A[0, 1] * q1 + A[0, 2] * q2
            rl1 = A[1, 0] * q0 + A[1, 1] * q1 + A[1, 2] * q2
            rl2 = A[2, 0] * q0 + A[2, 1] * q1 + A[2, 2] * q2
            rw0 = LR[i, 0] + rl0 - WR[wk, 0]
            rw1 = LR[i, 1] + rl1 - WR[wk, 1]
            rw2 = LR[i, 2] + rl2 - WR[wk, 2]
            v0, v1, v2 = _relative_velocity(i, wk, rl0, rl1, rl2, rw0, rw1, rw2, Lv, Lw, Wv,
                                            Ww)
            ng0 = A[0, 0] * nx + A[0, 1] * ny
            ng1 = A[1, 0] * nx + A[1, 1] * ny
            ng2 = A[2, 0] * nx + A[2, 1] * ny
            ddot = v0 * ng0 + v1 * ng1 + v2 * ng2
            fn = _kelvin_voigt(delta, ddot, fc[F_K_RAIL], fc[F_D_RAIL])
            hit_i[nh] = p
            hit_f[nh, H_FN] = fn
            hit_f[nh, H_NG], hit_f[nh, H_NG + 1], hit_f[nh, H_NG + 2] = ng0, ng1, ng2
            hit_f[nh, H_RL], hit_f[nh, H_RL + 1], hit_f[nh, H_RL + 2] = rl0, rl1, rl2
            hit_f[nh, H_RW], hit_f[nh, H_RW + 1], hit_f[nh, H_RW + 2] = rw0, rw1, rw2
            hit_f[nh, H_VT] = v0 - ddot * ng0
            hit_f[nh, H_VT + 1] = v1 - ddot * ng1
            hit_f[nh, H_VT + 2] = v2 - ddot * ng2
            hit_f[nh, H_RAIL], hit_f[nh, H_QX] = rail, qx
            on_wheel[wk] += fn
            nh += 1
    # friction: the link sees its pair's damper, a wheel's rim the sum over all its pairs
    mu, v_reg0 = fc[F_MU_WHEEL], fc[F_V_REG]
    for h in range(nh):
        p = hit_i[h]
        s, li, w = pair_i[p, 0], pair_i[p, 1], pair_i[p, 2]
        i, wk = s * n + li, s * ns + w
        fn = hit_f[h, H_FN]
        v_reg = _maximum(_maximum(v_reg0, mu * fn * (dt / fc[F_LINK_MASS])),
                         _maximum(v_reg0, mu * on_wheel[wk] * (dt / rim_mass[w])))
        vt0, vt1, vt2 = hit_f[h, H_VT], hit_f[h, H_VT + 1], hit_f[h, H_VT + 2]
        den = _maximum(np.sqrt(vt0 * vt0 + vt1 * vt1 + vt2 * vt2), v_reg)
        f0 = -fn * hit_f[h, H_NG] + -mu * fn * vt0 / den
        f1 = -fn * hit_f[h, H_NG + 1] + -mu * fn * vt1 / den
        f2 = -fn * hit_f[h, H_NG + 2] + -mu * fn * vt2 / den
        rail, qx = int(hit_f[h, H_RAIL]), hit_f[h, H_QX]
        rails[i, rail, R_FN] += fn
        rails[i, rail, R_FNX] += fn * qx
        rails[i, rail, R_FNXX] += fn * qx * qx
        rails[i, rail, R_F] += f0
        rails[i, rail, R_F + 1] += f1
        rails[i, rail, R_F + 2] += f2
        _accumulate(wheel_kind[w], i, wk, f0, f1, f2,
                    hit_f[h, H_RL], hit_f[h, H_RL + 1], hit_f[h, H_RL + 2],
                    hit_f[h, H_RW], hit_f[h, H_RW + 1], hit_f[h, H_RW + 2],
                    per_kind, moment, wf, wt)
    # side stops of the pairs near the rail top
    for p in range(m):
        s, li, w = pair_i[p, 0], pair_i[p, 1], pair_i[p, 2]
        if not abs(pair_f[p, P_CL + 1] - top - radius_w[w]) < 0.02:
            continue
        pen = _side_stop_penetration(pair_f[p, P_CL + 2], fc[F_SS_CLEARANCE])
        if pen != 0:
            _side_stop(s * n + li, s * ns + w, pen, LR, LA, Lv, Lw, WR, Wv, Ww, fc, ic,
                       per_kind, moment, wf, wt)


@njit(cache=True)
def _tooth_gap(u0, u1, fc):
    """law.tooth_gap for one bushing centre (u0, u1), sprocket frame: penetrations of
    [seat, left flank, right flank] and their normals (sprocket frame)."""
    R, phase, th = fc[F_R_SPROCKET], fc[F_TOOTH_PHASE], fc[F_TOOTH_HEIGHT]
    bushing, clearance, flank = fc[F_BUSHING], fc[F_SEAT_CLEARANCE], fc[F_FLANK_ANGLE]
    pitch = 2 * np.pi / fc[F_TEETH]
    ang = np.arctan2(u1, u0)
    j = np.round((ang - phase) / pitch)
    a = phase + j * pitch
    er0, er1 = np.cos(a), np.sin(a)
    et0, et1 = -np.sin(a), np.cos(a)
    w0, w1 = u0 - R * er0, u1 - R * er1
    wr, wt = w0 * er0 + w1 * er1, w0 * et0 + w1 * et1
    dist = math.hypot(wr, wt)
    seat_r = bushing + clearance
    sa, ca = np.sin(flank), np.cos(flank)
    # left flank (s = 1), right flank (s = -1)
    nr, nt1, nt2 = sa, -1.0 * ca, 1.0 * ca
    dr, dt1, dt2 = ca, 1.0 * sa, -1.0 * sa
    along1 = (wr + seat_r * nr) * dr + (wt + seat_r * nt1) * dt1
    along2 = (wr + seat_r * nr) * dr + (wt + seat_r * nt2) * dt2
    d1 = -clearance - (nr * wr + nt1 * wt) if (along1 > 0 and wr < th) else -1.0
    d2 = -clearance - (nr * wr + nt2 * wt) if (along2 > 0 and wr < th) else -1.0
    seat = not (along1 > 0 or along2 > 0) and dist < seat_r + bushing
    d0 = dist - clearance if seat else -1.0
    m = _maximum(dist, 1e-300)
    return (d0, d1, d2, -w0 / m, -w1 / m, nr * er0 + nt1 * et0, nr * er1 + nt1 * et1,
            nr * er0 + nt2 * et0, nr * er1 + nt2 * et1)


@njit(cache=True)
def _sprocket(LR, LA, Lv, Lw, WR, WA, Wv, Ww, fc, ic, per_kind, moment, wf, wt, pair_i,
              pair_f):
    """ContactModel._sprocket: the bushing of every link near its side's sprocket in the
    tooth gaps (seat and flanks), then the side stops of the pairs near the pitch circle."""
    n, ns, ks = ic[I_N], ic[I_NS], ic[I_SPROCKET]
    px, py, pz = fc[F_PIN], fc[F_PIN + 1], fc[F_PIN + 2]
    c2 = fc[F_COM + 2]
    R_s, bushing = fc[F_R_SPROCKET], fc[F_BUSHING]
    k_w, d_w = fc[F_K_WHEEL], fc[F_D_WHEEL]
    m = 0
    for s in range(2):
        ws = s * ns
        S = WA[ws]
        for li in range(n):
            i = s * n + li
            A = LA[i]
            rl0 = A[0, 0] * px + A[0, 1] * py + A[0, 2] * pz
            rl1 = A[1, 0] * px + A[1, 1] * py + A[1, 2] * pz
            rl2 = A[2, 0] * px + A[2, 1] * py + A[2, 2] * pz
            e0 = LR[i, 0] + rl0 - WR[ws, 0]
            e1 = LR[i, 1] + rl1 - WR[ws, 1]
            e2 = LR[i, 2] + rl2 - WR[ws, 2]
            u0 = e0 * S[0, 0] + e1 * S[1, 0] + e2 * S[2, 0]
            u1 = e0 * S[0, 1] + e1 * S[1, 1] + e2 * S[2, 1]
            u2 = e0 * S[0, 2] + e1 * S[1, 2] + e2 * S[2, 2]
            rho = math.hypot(u0, u1)
            if not (abs(rho - R_s) < fc[F_TOOTH_HEIGHT] + bushing
                    and abs(u2) < fc[F_SPROCKET_HALF_WIDTH]):
                continue
            pair_i[m, 0], pair_f[m, 0] = i, rho
            m += 1
            dl0, dl1, dl2, a0, a1, b0, b1, g0, g1 = _tooth_gap(u0, u1, fc)
            v0, v1, v2 = _relative_velocity(i, ws, rl0, rl1, rl2, e0, e1, e2, Lv, Lw, Wv, Ww)
            f0 = f1 = f2 = 0.0
            for k in range(3):
                if k == 0:
                    dk, nx, ny = dl0, a0, a1
                elif k == 1:
                    dk, nx, ny = dl1, b0, b1
                else:
                    dk, nx, ny = dl2, g0, g1
                ng0 = S[0, 0] * nx + S[0, 1] * ny
                ng1 = S[1, 0] * nx + S[1, 1] * ny
                ng2 = S[2, 0] * nx + S[2, 1] * ny
                fn = _kelvin_voigt(dk, -(v0 * ng0 + v1 * ng1 + v2 * ng2), k_w, d_w)
                if k == 0:
                    f0, f1, f2 = fn * ng0, fn * ng1, fn * ng2
                else:
                    f0, f1, f2 = f0 + fn * ng0, f1 + fn * ng1, f2 + fn * ng2
            _accumulate(ks, i, ws, f0, f1, f2, rl0, rl1, rl2, e0, e1, e2, per_kind, moment, wf,
                        wt)
    for p in range(m):
        i = pair_i[p, 0]
        if not abs(pair_f[p, 0] - R_s) < 2 * bushing:
            continue
        s = i // n
        ws = s * ns
        A = LA[i]
        d0, d1, d2 = WR[ws, 0] - LR[i, 0], WR[ws, 1] - LR[i, 1], WR[ws, 2] - LR[i, 2]
        pen = _side_stop_penetration(A[0, 2] * d0 + A[1, 2] * d1 + A[2, 2] * d2 + c2,
                                     fc[F_SS_CLEARANCE])
        if pen != 0:
            _side_stop(i, ws, pen, LR, LA, Lv, Lw, WR, Wv, Ww, fc, ic, per_kind, moment, wf,
                       wt)


@njit(cache=True)
def contact_forces(LR, LA, Lv, Lw, WR, WA, Wv, Ww, dt, bump_on, bump_h, bump_l, bump_s,
                   tk, tf, px, ph, z_max, shear, pend_shear, pend_cell, pend_sink,
                   fc, ic, gp, radius_w, rim_mass, wheel_kind,
                   per_kind, moment, link_force, link_torque, wf, wt,
                   gs, pair_i, pair_f, hit_i, hit_f, on_wheel, gpt, rails):
    """All contact forces (ContactModel.evaluate) into the outputs (overwritten) per_kind,
    moment (kinds, 2n, 3), wf, wt (2 ns, 3) on the wheels, link_force and link_torque (2n, 3)
    the sums over the kinds, gpt (2n, 9, 3) each grouser point's force and rails (2n, 2, N_R)
    each link rail's contact sums (ContactForces.ground_points, .rail_contacts). Links (2n)
    and wheels (2 ns) are flat, right side then left. The ground: ``tk`` its law
    (``trackchain.terrain``: FLAT, the paper's road, or a terrain of
    :mod:`trackchain.model.contact.terrain_kernel`, whose arguments the others are)."""
    per_kind[:] = 0.0
    moment[:] = 0.0
    wf[:] = 0.0
    wt[:] = 0.0
    gpt[:] = 0.0
    rails[:] = 0.0
    if tk == FLAT:
        _ground(LR, LA, Lv, Lw, gp, fc, ic, dt, bump_on, bump_h, bump_l, bump_s, per_kind,
                moment, gs, gpt)
    else:
        ground_terrain(LR, LA, Lv, Lw, gp, fc, ic, dt, bump_on, bump_h, bump_l, bump_s, tk, tf,
                       px, ph, z_max, shear, pend_shear, pend_cell, pend_sink, per_kind, moment,
                       gs, gpt, fc[F_K_GROUND], fc[F_D_GROUND], fc[F_MU_LONG], fc[F_MU_LAT],
                       fc[F_V_REG], fc[F_LINK_MASS], fc[F_GROUND_REACH], ic[I_GROUND])
    _rails(LR, LA, Lv, Lw, WR, WA, Wv, Ww, fc, ic, radius_w, rim_mass, wheel_kind, dt,
           per_kind, moment, wf, wt, pair_i, pair_f, hit_i, hit_f, on_wheel, rails)
    _sprocket(LR, LA, Lv, Lw, WR, WA, Wv, Ww, fc, ic, per_kind, moment, wf, wt, pair_i,
              pair_f)
    for i in range(per_kind.shape[1]):
        for c in range(3):
            f, t = per_kind[0, i, c], moment[0, i, c]
            for k in range(1, per_kind.shape[0]):
                f += per_kind[k, i, c]
                t += moment[k, i, c]
            link_force[i, c], link_torque[i, c] = f, t


@njit(cache=True)
def link_jacobians(LR, LA, Lv, Lw, WR, WA, Wv, Ww, dt, bump_on, bump_h, bump_l, bump_s,
                   tk, tf, px, ph, z_max, shear, pend_shear, pend_cell, pend_sink, fc, ic,
                   gp, radius_w, rim_mass, wheel_kind, base_pk, base_mo, eps, J,
                   per_kind, moment, link_force, link_torque, wf, wt,
                   gs, pair_i, pair_f, hit_i, hit_f, on_wheel, gpt, rails, R2, A2, v2, w2):
    """contact_jacobian.link_jacobians compiled: forward differences of contact_forces, every
    link perturbed at once in each of 12 directions (position, rotation about the global
    axes, velocity, angular velocity; steps ``eps`` (4,)), into J (kinds, 2n, 6, 12) from
    the base forces base_pk and moments base_mo (kinds, 2n, 3); the wheels held."""
    nl = LR.shape[0]
    for d in range(12):
        kind, axis = d // 3, d % 3
        e = eps[kind]
        R2[:] = LR
        A2[:] = LA
        v2[:] = Lv
        w2[:] = Lw
        if kind == 0:
            for i in range(nl):
                R2[i, axis] += e
        elif kind == 1:  # A -> Rot(axis, e) A, as contact_jacobian.small_rotation
            c, s = math.cos(e), math.sin(e)
            a, b = (axis + 1) % 3, (axis + 2) % 3
            for i in range(nl):
                for k in range(3):
                    ra, rb = LA[i, a, k], LA[i, b, k]
                    A2[i, a, k] = c * ra - s * rb
                    A2[i, b, k] = s * ra + c * rb
        elif kind == 2:
            for i in range(nl):
                v2[i, axis] += e
        else:
            for i in range(nl):
                w2[i, axis] += e
        contact_forces(R2, A2, v2, w2, WR, WA, Wv, Ww, dt, bump_on, bump_h, bump_l, bump_s,
                       tk, tf, px, ph, z_max, shear, pend_shear, pend_cell, pend_sink, fc, ic,
                       gp, radius_w, rim_mass, wheel_kind, per_kind, moment, link_force,
                       link_torque, wf, wt, gs, pair_i, pair_f, hit_i, hit_f, on_wheel, gpt,
                       rails)
        for k in range(per_kind.shape[0]):
            for i in range(nl):
                for c3 in range(3):
                    J[k, i, c3, d] = (per_kind[k, i, c3] - base_pk[k, i, c3]) / e
                    J[k, i, 3 + c3, d] = (moment[k, i, c3] - base_mo[k, i, c3]) / e


# ----------------------------------------------------------------------------------------
def _c(a: np.ndarray) -> np.ndarray:
    """a as a C-contiguous, aligned, writeable float64 array (itself when it is one already):
    one compiled specialisation serves every call."""
    if a.flags.carray and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


class ContactKernel:
    """A :class:`~trackchain.model.contact.forces.ContactModel`'s constants packed for
    :func:`contact_forces`, its scratch arrays, and the call. Built once per model (the
    model's attributes are read here, except ``bump``: passed to :meth:`evaluate`).

    ``load_s``: wall seconds of the first call at construction (numba compiling the kernel,
    or loading it from its cache)."""

    def __init__(self, model) -> None:
        c = model.p.contact
        sp = model.p.sprocket
        self.n, self.ns = model.n, model.n_side
        fc = np.zeros(N_F)
        fc[F_RAIL_HALF], fc[F_RAIL_TOP], fc[F_BUSHING] = (model.rail_half, model.rail_top,
                                                          model.bushing)
        fc[F_PIN:F_PIN + 3] = model.pin_rear - model.com
        fc[F_COM:F_COM + 3] = model.com
        fc[F_R_SPROCKET], fc[F_TOOTH_PHASE] = model.R_sprocket, model.tooth_phase
        fc[F_SPROCKET_HALF_WIDTH], fc[F_TEETH] = model.sprocket_half_width, sp.teeth
        fc[F_SEAT_CLEARANCE], fc[F_FLANK_ANGLE] = sp.seat_clearance, np.radians(
            sp.flank_angle_deg)
        fc[F_TOOTH_HEIGHT] = sp.tooth_height
        fc[F_K_WHEEL], fc[F_D_WHEEL], fc[F_MU_WHEEL] = (c.wheel.stiffness, c.wheel.damping,
                                                        c.wheel.friction)
        fc[F_K_RAIL], fc[F_D_RAIL] = c.wheel.stiffness / 2, c.wheel.damping / 2
        fc[F_K_GROUND], fc[F_D_GROUND] = c.ground.stiffness, c.ground.damping
        fc[F_MU_LONG], fc[F_MU_LAT] = (c.ground.friction_longitudinal,
                                       c.ground.friction_lateral)
        fc[F_GROUND_REACH] = np.linalg.norm(model.ground_pts, axis=1).max()
        fc[F_SS_CLEARANCE], fc[F_SS_K], fc[F_SS_D] = (c.side_stop.clearance,
                                                      c.side_stop.stiffness,
                                                      c.side_stop.damping)
        fc[F_V_REG], fc[F_LINK_MASS] = c.friction_regularisation, model.link_mass
        fc[F_RAIL_Z:F_RAIL_Z + 2] = model.rail_z
        self.fc = fc
        self.ground = model.ground  # the terrain's arrays (its soil memory changes in place)
        self.tf = model.ground.constants()
        ic = np.zeros(N_I, np.int64)
        ic[I_N], ic[I_NS] = self.n, self.ns
        ic[I_SPROCKET], ic[I_GROUND], ic[I_SIDE_STOP] = (CONTACT_KINDS.index(k) for k in (
            "sprocket", "ground", "side_stop"))
        self.ic = ic
        self.gp = np.ascontiguousarray(model.ground_pts, dtype=np.float64)
        self.radius_w = np.ascontiguousarray(model.wheel_radius, dtype=np.float64)
        self.rim_mass = np.ascontiguousarray(model.wheel_rim_mass, dtype=np.float64)
        self.wheel_kind = np.ascontiguousarray(model.wheel_kind, dtype=np.int64)
        # scratch: grouser points of a link; rail pairs (side, link, wheel) and hits
        n_pairs = 2 * self.n * self.ns
        self.gs = np.zeros((len(self.gp), N_G_SOIL))
        self.pair_i = np.zeros((n_pairs, 3), np.int64)
        self.pair_f = np.zeros((n_pairs, N_P))
        self.hit_i = np.zeros(2 * n_pairs, np.int64)
        self.hit_f = np.zeros((2 * n_pairs, N_H))
        self.on_wheel = np.zeros(2 * self.ns)
        t0 = time.perf_counter()
        self._warm_up()
        self.load_s = time.perf_counter() - t0

    def _warm_up(self) -> None:
        """One call on states far from any contact: numba compiles (or loads) the kernel for
        the argument types of every later call."""
        nl, nw = 2 * self.n, 2 * self.ns
        eye = np.broadcast_to(np.eye(3), (nl, 3, 3)).copy()
        R = np.zeros((nl, 3))
        R[:, 1] = 1e3
        links = BodyStates(R, eye, np.zeros((nl, 3)), np.zeros((nl, 3)))
        wheels = BodyStates(np.zeros((nw, 3)), eye[:nw].copy(), np.zeros((nw, 3)),
                            np.zeros((nw, 3)))
        self.evaluate(links, wheels, 0.0, None)

    def evaluate(self, links: BodyStates, wheels: BodyStates, dt: float,
                 bump: tuple[float, float, float] | None) -> ContactForces:
        """ContactModel.evaluate's forces for these states (the road's ``bump``: None for
        the flat road, else (height, length, start))."""
        nk, nl, nw = len(CONTACT_KINDS), 2 * self.n, 2 * self.ns
        per_kind, moment = np.empty((nk, nl, 3)), np.empty((nk, nl, 3))
        link_force, link_torque = np.empty((nl, 3)), np.empty((nl, 3))
        wf, wt = np.empty((nw, 3)), np.empty((nw, 3))
        gpt, rails = np.empty((nl, len(self.gp), 3)), np.empty((nl, 2, N_R))
        on = bump is not None
        bh, bl, bs = map(float, bump) if on else (0.0, 1.0, 0.0)
        G = self.ground
        contact_forces(_c(links.R), _c(links.A), _c(links.v), _c(links.w), _c(wheels.R),
                       _c(wheels.A), _c(wheels.v), _c(wheels.w), float(dt), on, bh, bl, bs,
                       G.kind, self.tf, G.px, G.ph, G.z_max, G.shear, G.pending_shear,
                       G.pending_cell, G.pending_sinkage, self.fc, self.ic, self.gp,
                       self.radius_w, self.rim_mass,
                       self.wheel_kind, per_kind, moment, link_force, link_torque, wf, wt,
                       self.gs, self.pair_i, self.pair_f, self.hit_i, self.hit_f,
                       self.on_wheel, gpt, rails)
        return ContactForces(per_kind, moment, link_force, link_torque, wf, wt, links.R, gpt,
                             rails)

    def jacobians(self, links: BodyStates, wheels: BodyStates, dt: float,
                  bump: tuple[float, float, float] | None, base: ContactForces,
                  eps: tuple[float, float, float, float]) -> np.ndarray:
        """The forward-difference Jacobians (kinds, 2n, 6, 12) of
        :func:`trackchain.model.contact.jacobian.link_jacobians`, compiled; ``base``: the
        forces of these states (:meth:`evaluate`)."""
        nk, nl, nw = len(CONTACT_KINDS), 2 * self.n, 2 * self.ns
        J = np.empty((nk, nl, 6, 12))
        on = bump is not None
        bh, bl, bs = map(float, bump) if on else (0.0, 1.0, 0.0)
        R, A, v, w = _c(links.R), _c(links.A), _c(links.v), _c(links.w)
        G = self.ground  # the soil's pending memory is scratch here: copies, never committed
        link_jacobians(R, A, v, w, _c(wheels.R), _c(wheels.A), _c(wheels.v), _c(wheels.w),
                       float(dt), on, bh, bl, bs, G.kind, self.tf, G.px, G.ph, G.z_max,
                       G.shear, G.pending_shear.copy(), G.pending_cell.copy(),
                       G.pending_sinkage.copy(), self.fc, self.ic, self.gp, self.radius_w,
                       self.rim_mass, self.wheel_kind, _c(base.per_kind), _c(base.moments),
                       np.asarray(eps, dtype=np.float64), J, np.empty((nk, nl, 3)),
                       np.empty((nk, nl, 3)), np.empty((nl, 3)), np.empty((nl, 3)),
                       np.empty((nw, 3)), np.empty((nw, 3)), self.gs, self.pair_i,
                       self.pair_f, self.hit_i, self.hit_f, self.on_wheel,
                       np.empty((nl, len(self.gp), 3)), np.empty((nl, 2, N_R)), np.empty_like(R),
                       np.empty_like(A), np.empty_like(v), np.empty_like(w))
        return J
