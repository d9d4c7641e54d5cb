"""Compiled per-element kernels of the every-link post-processing (numba): from the stress
histories of many elements at once, each element's peak von Mises stress and, optionally,
its fatigue damage (the signed measure of :func:`trackchain.postproc.fatigue.signed_measure`,
rainflow counted by ASTM E1049-85's three-point rule and summed by Miner with the S-N
curve of :class:`trackchain.params.Fatigue`).

They compute what :func:`trackchain.fe_link.stress.von_mises` and
:func:`trackchain.postproc.fatigue.element_damage` (the ``rainflow`` package) compute, in one
pass over each element's history and in parallel over the elements;
tests/postproc/test_kernels.py checks them against those to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from trackchain.params import FATIGUE_MEASURES, Fatigue

_MEASURE = {name: i for i, name in enumerate(FATIGUE_MEASURES)}


@numba.njit(cache=True, inline="always")
def _signed(sx, sy, sz, txy, tyz, tzx, vm, kind):
    """The signed scalar of one stress (signed_measure's three measures). The signs of
    signed_von_mises need no eigenvalue: with q the mean stress, p the deviator's scale and
    r = det(dev) / 2p^3, the principal stresses are q + 2p y for the three roots y of
    4y^3 - 3y = r; s1 + s3 = 3q - s2 is negative iff the middle root (in [-1/2, 1/2],
    where 4y^3 - 3y - r decreases) exceeds q / p."""
    if kind == 1:  # trace_signed_von_mises
        return -vm if sx + sy + sz < 0 else vm
    q = (sx + sy + sz) / 3.0
    p = vm / 3.0  # sqrt(J2 / 3)
    if kind == 0:
        if p == 0:
            return -vm if q < 0 else vm  # s1 + s3 = 2q
        a = q / p
        if a >= 0.5:
            return vm
        if a <= -0.5:
            return -vm
    dx, dy, dz = sx - q, sy - q, sz - q
    safe = p if p > 0 else 1.0
    det = (dx * (dy * dz - tyz * tyz) - txy * (txy * dz - tyz * tzx)
           + tzx * (txy * tyz - dy * tzx))
    r = min(max(det / (2.0 * safe ** 3), -1.0), 1.0)
    if kind == 2:  # max_principal
        return q + 2.0 * p * math.cos(math.acos(r) / 3.0)
    return vm if 4.0 * a ** 3 - 3.0 * a - r < 0 else -vm


@numba.njit(cache=True, inline="always")
def _cycle(rng, mean, count, sn, res):
    """Add one rainflow cycle to res = [damage, damage without cut-off, peak amplitude,
    damaging cycles]; sn = [S_ref, N_ref, slope, cut-off, goodman (0/1), R_m, whole slope
    (0/1)]."""
    amp = 0.5 * rng
    if sn[4] > 0 and mean > 0:
        amp = amp / (1.0 - mean / sn[5]) if mean < sn[5] else np.inf
    x = amp / sn[0]
    if sn[6] > 0:  # a whole slope: products, not pow (a cycle a sample or two in the runs)
        p = x
        for _ in range(int(sn[2]) - 1):
            p *= x
    else:
        p = x ** sn[2]
    d = count * p / sn[1]
    res[1] += d
    if amp > res[2]:
        res[2] = amp
    if amp > sn[3]:
        res[0] += d
        res[3] += count


@numba.njit(cache=True, inline="always")
def _push(x, stack, top, start, sn, res):
    """Push reversal x on the rainflow stack (stack[start:top] still open) and count what
    it closes (ASTM E1049-85's three-point rule, as the ``rainflow`` package); returns the
    new (top, start)."""
    stack[top] = x
    top += 1
    while top - start >= 3:
        X = abs(stack[top - 1] - stack[top - 2])
        Y = abs(stack[top - 2] - stack[top - 3])
        if X < Y:
            break
        if top - start == 3:  # Y contains the starting point: a half cycle
            _cycle(Y, 0.5 * (stack[start] + stack[start + 1]), 0.5, sn, res)
            start += 1
        else:
            _cycle(Y, 0.5 * (stack[top - 3] + stack[top - 2]), 1.0, sn, res)
            stack[top - 3] = stack[top - 1]
            top -= 2
    return top, start


@numba.njit(cache=True, inline="always")
def _push4(x, stack, top, sn, res):
    """Push reversal x on the stack and count the full cycles it closes by the four-point
    rule (x2, x3 close when |x2 - x3| <= |x1 - x2| and <= |x3 - x4|): what stays is the
    residue, which another part of the history can continue. Full cycles and the residue's
    ASTM count are the ASTM count of the whole (McInnes & Meehan 2008); returns the new top."""
    stack[top] = x
    top += 1
    while top >= 4:
        y = abs(stack[top - 3] - stack[top - 2])
        if y > abs(stack[top - 4] - stack[top - 3]) or y > abs(stack[top - 2] - stack[top - 1]):
            break
        _cycle(y, 0.5 * (stack[top - 3] + stack[top - 2]), 1.0, sn, res)
        stack[top - 3] = stack[top - 1]
        top -= 2
    return top


@numba.njit(cache=True, inline="always")
def _feed(x, stack, top, start, cand, d, n_distinct, sn, r, four):
    """One sample x of a history into the count: reversals found (fatigue.turning_points'
    rule: plateaus merged, the first point kept) and pushed by the ASTM three-point rule
    (``four`` False) or the four-point rule; returns (top, start, cand, d, n_distinct)."""
    if n_distinct == 0:  # the first point
        if four:
            top = _push4(x, stack, top, sn, r)
        else:
            top, start = _push(x, stack, top, start, sn, r)
        return top, start, x, d, 1
    if x == cand:  # a plateau
        return top, start, cand, d, n_distinct
    dn = x - cand
    if n_distinct >= 2 and d * dn < 0:  # cand was a reversal
        if four:
            top = _push4(cand, stack, top, sn, r)
        else:
            top, start = _push(cand, stack, top, start, sn, r)
    return top, start, x, dn, n_distinct + 1


@numba.njit(cache=True, inline="always")
def _finish(stack, top, start, cand, n_distinct, sn, r):
    """The end of a history counted by the three-point rule: its last point pushed, the
    residue stack[start:top] counted as half cycles (ASTM E1049-85, as ``rainflow``)."""
    if n_distinct >= 2:  # the last point
        top, start = _push(cand, stack, top, start, sn, r)
    for i in range(start, top - 1):  # the residue: half cycles
        _cycle(abs(stack[i] - stack[i + 1]), 0.5 * (stack[i] + stack[i + 1]), 0.5, sn, r)


@numba.njit(cache=True, parallel=True)
def _elements(s, peak, res, sn, kind, fatigue, n_blocks, st_stack, st_top, st_cand, st_d,
              st_n, four, need):
    """s (6 ne, n_t): each element's six stress histories as rows. One pass over each
    element's history: its peak von Mises and, with ``fatigue``, the counted scalar's
    reversals pushed on the rainflow stack as they are found (``_feed``); the elements
    shared among ``n_blocks`` threads. ``four`` False: the whole history, ASTM's
    three-point rule, ended here (its last point and residue counted). ``four`` True: a
    part of a history, counted by the four-point rule from the state of the parts before
    (per element the open stack st_stack[e, :st_top[e]], the last distinct point st_cand,
    the last difference st_d, the distinct points so far st_n; zero for a fresh history)
    and the state written back, need[e] its stack's length (not written where it exceeds
    st_stack's columns: the caller grows them)."""
    n_t, ne = s.shape[1], s.shape[0] // 6
    cap = st_stack.shape[1]
    for blk in numba.prange(n_blocks):
        stack = np.empty(cap + n_t + 1)
        for e in range(blk, ne, n_blocks):
            pk = peak[e]
            top, start, n_distinct = 0, 0, 0
            cand, d = 0.0, 0.0
            if fatigue and four:
                top, n_distinct = st_top[e], st_n[e]
                for i in range(top):
                    stack[i] = st_stack[e, i]
                cand, d = st_cand[e], st_d[e]
            r = res[e]
            for t in range(n_t):
                sx, sy, sz = float(s[6 * e, t]), float(s[6 * e + 1, t]), float(s[6 * e + 2, t])
                txy, tyz, tzx = (float(s[6 * e + 3, t]), float(s[6 * e + 4, t]),
                                 float(s[6 * e + 5, t]))
                vm = math.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                               + 3.0 * (txy ** 2 + tyz ** 2 + tzx ** 2))
                if vm > pk:
                    pk = vm
                if fatigue:
                    x = _signed(sx, sy, sz, txy, tyz, tzx, vm, kind)
                    top, start, cand, d, n_distinct = _feed(x, stack, top, start, cand, d,
                                                            n_distinct, sn, r, four)
            if fatigue:
                if not four:
                    _finish(stack, top, start, cand, n_distinct, sn, r)
                else:
                    need[e] = top
                    if top <= cap:
                        for i in range(top):
                            st_stack[e, i] = stack[i]
                    st_top[e], st_n[e], st_cand[e], st_d[e] = top, n_distinct, cand, d
            peak[e] = pk


@numba.njit(cache=True, inline="always")
def _astm_residue(stack, top, astm, sn, r):
    """The ASTM count (three-point rule, half cycles of its residue) of a four-point
    residue stack[:top] into r, on the scratch stack ``astm``."""
    t3, s3, c3, d3, n3 = 0, 0, 0.0, 0.0, 0
    for i in range(top):
        t3, s3, c3, d3, n3 = _feed(stack[i], astm, t3, s3, c3, d3, n3, sn, r, False)
    _finish(astm, t3, s3, c3, n3, sn, r)


@numba.njit(cache=True, parallel=True)
def _residues(st_stack, st_top, st_cand, st_n, sn, full, res, out, out_n, n_blocks):
    """Each element's open count ended now, on copies: its last point pushed by the
    four-point rule (``full`` (ne, 4), a copy of the counts, then holds the full cycles)
    leaves the residue (written to out[e, :out_n[e]] where it fits; out_n its length),
    whose ASTM count (the three-point rule and its half cycles) added to the full cycles
    gives ``res``: the whole history's ASTM count."""
    ne, cap = st_stack.shape
    for blk in numba.prange(n_blocks):
        stack = np.empty(cap + 1)
        astm = np.empty(cap + 1)
        for e in range(blk, ne, n_blocks):
            top = st_top[e]
            for i in range(top):
                stack[i] = st_stack[e, i]
            if st_n[e] >= 2:  # the last point
                top = _push4(st_cand[e], stack, top, sn, full[e])
            out_n[e] = top
            if top <= out.shape[1]:
                for i in range(top):
                    out[e, i] = stack[i]
            r = res[e]
            for j in range(4):
                r[j] = full[e, j]
            _astm_residue(stack, top, astm, sn, r)


@numba.njit(cache=True)
def _join(values, lengths, sn, res, out, out_n, astm_end, from_part):
    """Per element e the sequences values[k, e, :lengths[k, e]] (k the parts, in order)
    joined and counted by the four-point rule into res[e] (ne, 4), the cycles closed while
    the parts before ``from_part`` are fed left out; the residue written to
    out[e, :out_n[e]] (its columns at least the lengths' sum); with ``astm_end`` the
    residue's ASTM count added (the joined history ended)."""
    n_parts, ne = lengths.shape
    stack = np.empty(out.shape[1] + 1)
    astm = np.empty(out.shape[1] + 1)
    skipped = np.zeros(4)
    for e in range(ne):
        top, start, cand, d, nd = 0, 0, 0.0, 0.0, 0
        for k in range(n_parts):
            r = res[e] if k >= from_part else skipped
            for i in range(lengths[k, e]):
                top, start, cand, d, nd = _feed(values[k, e, i], stack, top, start, cand, d,
                                                nd, sn, r, True)
        r = res[e]
        if nd >= 2:
            top = _push4(cand, stack, top, sn, r)
        out_n[e] = top
        for i in range(top):
            out[e, i] = stack[i]
        if astm_end:
            _astm_residue(stack, top, astm, sn, r)


@numba.njit(cache=True, inline="always")
def _rot4(e0, e1, e2, e3, A):
    """A (3, 3) of the Euler parameters e0 ... e3 as given (diagonal 1 - 2 (e_j^2 + e_k^2))."""
    A[0, 0] = 1 - 2 * (e2 * e2 + e3 * e3)
    A[0, 1] = 2 * (e1 * e2 - e0 * e3)
    A[0, 2] = 2 * (e1 * e3 + e0 * e2)
    A[1, 0] = 2 * (e1 * e2 + e0 * e3)
    A[1, 1] = 1 - 2 * (e1 * e1 + e3 * e3)
    A[1, 2] = 2 * (e2 * e3 - e0 * e1)
    A[2, 0] = 2 * (e1 * e3 - e0 * e2)
    A[2, 1] = 2 * (e2 * e3 + e0 * e1)
    A[2, 2] = 1 - 2 * (e1 * e1 + e2 * e2)


@numba.njit(cache=True, inline="always")
def _rot(e, A):
    """A (3, 3) = the rotation matrix of Euler parameters e (4,), normalised first
    (kinematics.rotation_from_ep)."""
    n = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2 + e[3] ** 2)
    _rot4(e[0] / n, e[1] / n, e[2] / n, e[3] / n, A)


@numba.njit(cache=True, inline="always")
def _mv(A, x, y):
    """y = A x (3,)."""
    for i in range(3):
        y[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@numba.njit(cache=True, inline="always")
def _add_mtv(A, x, out, c):
    """out[c:c+3] += A^T x."""
    for i in range(3):
        out[c + i] += A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@numba.njit(cache=True, inline="always")
def _cross(a, b, y):
    y[0] = a[1] * b[2] - a[2] * b[1]
    y[1] = a[2] * b[0] - a[0] * b[2]
    y[2] = a[0] * b[1] - a[1] * b[0]


@numba.njit(cache=True)
def _revolute_loads(Ab, lam, sel, jrows, H0, H1, F0, M0):
    """Revolute joints' loads on body 0 (reactions.joint_loads): Ab (B, 3, 3) the bodies'
    rotations, lam (R, 5) the multipliers of joints sel (R,) (rows among the J joints),
    jrows (J, 2) the joints' bodies' rows, H0, H1 (J, 3, 3), into rows sel of F0, M0 (J, 3)
    global (the moment about the joint point)."""
    z0, x1, y1, v, w = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    H0z, H1x, H1y = np.empty(3), np.empty(3), np.empty(3)
    for r in range(len(sel)):
        j = sel[r]
        for i in range(3):
            H0z[i], H1x[i], H1y[i] = H0[j, i, 2], H1[j, i, 0], H1[j, i, 1]
        _mv(Ab[jrows[j, 0]], H0z, z0)
        _mv(Ab[jrows[j, 1]], H1x, x1)
        _mv(Ab[jrows[j, 1]], H1y, y1)
        _cross(x1, z0, v)
        _cross(y1, z0, w)
        for i in range(3):
            F0[j, i] = lam[r, i]
            M0[j, i] = lam[r, 3] * v[i] + lam[r, 4] * w[i]


@numba.njit(cache=True)
def bushing_loads(R, Rt, Ab, Wb, sel, jrows, u0, u1, H0, H1, K, D, F0, M0, FL, ML):
    """The bushings' loads on body 0 (the law of docs/model.md "Compliant pins", that of
    Exudyn's ObjectConnectorRigidBodySpringDamper): with J0 = A0 H0, J1 = A1 H1 the joint
    frames and p = R + A u the joint points, d = J0^T (p1 - p0), v = J0^T (p1_t - p0_t),
    theta the Tait-Bryan xyz angles of J0^T J1 (J0^T J1 = Rx Ry Rz), w = J0^T (w1 - w0):
    f = K[:3] d + D[:3] v, m = K[3:] theta + D[3:] w (joint frame 0); on body 0 the force
    J0 f at p0 and the moment J0 m, on body 1 their opposites at p1.

    R, Rt (B, 3) the bodies' centres of mass and velocities, Ab (B, 3, 3) rotations, Wb
    (B, 3) body-frame angular velocities (a point's velocity R_t + A (w-bar x u), the
    global angular velocity A w-bar, as Exudyn evaluates them); sel (S,) the bushings'
    rows among the J joints, jrows (J, 2), u0, u1 (J, 3) body frames, H0, H1 (J, 3, 3); K,
    D (6,) the diagonal stiffness and damping; into rows sel of F0, M0 (J, 3) global, and
    of FL, ML (J, 3) the law's f and m in joint frame 0 (Exudyn's ForceLocal and
    TorqueLocal; not J0^T F0, J0 being orthogonal only to the Euler parameters' norm)."""
    J0, J1, Rel = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    a0, a1, x, v, g, f, m = (np.empty(3), np.empty(3), np.empty(3), np.empty(3),
                             np.empty(3), np.empty(3), np.empty(3))
    for r in range(len(sel)):
        j = sel[r]
        b0, b1 = jrows[j, 0], jrows[j, 1]
        _mv(Ab[b0], u0[j], a0)
        _mv(Ab[b1], u1[j], a1)
        for i in range(3):
            for k in range(3):
                J0[i, k] = (Ab[b0, i, 0] * H0[j, 0, k] + Ab[b0, i, 1] * H0[j, 1, k]
                            + Ab[b0, i, 2] * H0[j, 2, k])
                J1[i, k] = (Ab[b1, i, 0] * H1[j, 0, k] + Ab[b1, i, 1] * H1[j, 1, k]
                            + Ab[b1, i, 2] * H1[j, 2, k])
        for i in range(3):
            for k in range(3):
                Rel[i, k] = J0[0, i] * J1[0, k] + J0[1, i] * J1[1, k] + J0[2, i] * J1[2, k]
        _cross(Wb[b1], u1[j], g)
        _mv(Ab[b1], g, v)
        _cross(Wb[b0], u0[j], f)
        _mv(Ab[b0], f, g)
        for i in range(3):
            x[i] = R[b1, i] + a1[i] - R[b0, i] - a0[i]
            v[i] = Rt[b1, i] + v[i] - Rt[b0, i] - g[i]
        _mv(Ab[b1], Wb[b1], a1)  # global angular velocities (a0, a1 reused)
        _mv(Ab[b0], Wb[b0], a0)
        for i in range(3):  # joint frame 0
            f[i] = K[i] * (J0[0, i] * x[0] + J0[1, i] * x[1] + J0[2, i] * x[2]) + D[i] * (
                J0[0, i] * v[0] + J0[1, i] * v[1] + J0[2, i] * v[2])
            g[i] = a1[i] - a0[i]
        theta0 = math.atan2(-Rel[1, 2], Rel[2, 2])  # Rx(a) Ry(b) Rz(c)
        theta1 = math.asin(min(1.0, max(-1.0, Rel[0, 2])))
        theta2 = math.atan2(-Rel[0, 1], Rel[0, 0])
        for i in range(3):
            th = theta0 if i == 0 else (theta1 if i == 1 else theta2)
            m[i] = K[3 + i] * th + D[3 + i] * (J0[0, i] * g[0] + J0[1, i] * g[1]
                                               + J0[2, i] * g[2])
        _mv(J0, f, F0[j])
        _mv(J0, m, M0[j])
        for i in range(3):
            FL[j, i], ML[j, i] = f[i], m[i]


@numba.njit(cache=True)
def _link_loads(Ab, lrows, F0, M0, cut, side, F, M, kind_col, rear_j, front_j, arm_rear,
                arm_front, u_end, out):
    """One record of :func:`compact_loads`: Ab (B, 3, 3) the bodies' rotations, F0, M0
    (J, 3) the joints' loads on their body 0, cut (2, 2, 3), F, M (K, L, 3), out
    (L, >=30)."""
    L = len(lrows)
    v, w = np.empty(3), np.empty(3)
    f, m, cf, cm, arm = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for li in range(L):
        Al = Ab[lrows[li]]
        o = out[li]
        for k in range(F.shape[0]):
            _add_mtv(Al, F[k, li], o, kind_col[k])
            _add_mtv(Al, M[k, li], o, kind_col[k] + 3)
        cf[:] = 0.0
        cm[:] = 0.0
        for e in range(2):
            _mv(Al, u_end[e], v)
            _cross(v, cut[side[li], e], w)
            for i in range(3):
                cf[i] += cut[side[li], e, i]
                cm[i] += w[i]
        for end in range(2):
            j = rear_j[li] if end == 0 else front_j[li]
            sign = -1.0 if end == 0 else 1.0
            for i in range(3):
                f[i] = sign * (F0[j, i] if j >= 0 else cf[i])
                m[i] = sign * (M0[j, i] if j >= 0 else cm[i])
            _mv(Al, arm_rear if end == 0 else arm_front, arm)
            _cross(arm, f, v)
            for i in range(3):
                m[i] += v[i]
            _add_mtv(Al, f, o, 18 + 6 * end)
            _add_mtv(Al, m, o, 21 + 6 * end)


@numba.njit(cache=True)
def compact_loads(ep, lrows, F0, M0, cut, side, F, M, kind_col, rear_j, front_j, arm_rear,
                  arm_front, u_end, out):
    """The compact load components (without the angular velocity) of every link at every
    record into out (n, L, >=30): each set's body-frame force and moment about the CoM.

    ep (n, B, 4) the bodies' Euler parameters, lrows (L,) the links' rows among them; F0, M0
    (n, J, 3) the link joints' loads on their body 0 (global, the moment about its joint
    point: ``joints/force``, ``joints/moment``); cut (n, 2, 2, 3) the cut joints' forces on
    each side's last link, side (L,); F, M (n, K, L, 3) contact force and moment about the
    CoM (global), kind_col (K,) each kind's set column; rear_j, front_j (L,) the joint of
    each pin (-1: the cut); arm_rear, arm_front (3,) CoM -> pin, u_end (2, 3) the cut's pin
    ends, link frame."""
    Ab = np.empty((ep.shape[1], 3, 3))
    for t in range(ep.shape[0]):
        for b in range(ep.shape[1]):
            _rot(ep[t, b], Ab[b])
        _link_loads(Ab, lrows, F0[t], M0[t], cut[t], side, F[t], M[t], kind_col, rear_j,
                    front_j, arm_rear, arm_front, u_end, out[t])


@numba.njit(cache=True)
def _exudyn_rot(e, A):
    """A (3, 3) of Euler parameters e (4,) as Exudyn evaluates it, not normalised: what its
    connectors apply, which differs from the normalised rotation by the solver's
    normalisation residual (~1e-8)."""
    _rot4(e[0], e[1], e[2], e[3], A)


@numba.njit(cache=True)
def _omega_body(e, d, w, scale=1.0):
    """Body angular velocity w (3,) = 2 G-bar(e) d / scale of Euler parameters e and their
    rates d (4,): with scale 1 as Exudyn evaluates it (e not normalised), with scale |e|
    as kinematics.omega_body (e normalised, d as given)."""
    c = 2.0 / scale
    w[0] = c * (-e[1] * d[0] + e[0] * d[1] + e[3] * d[2] - e[2] * d[3])
    w[1] = c * (-e[2] * d[0] - e[3] * d[1] + e[0] * d[2] + e[1] * d[3])
    w[2] = c * (-e[3] * d[0] + e[2] * d[1] - e[1] * d[2] + e[0] * d[3])


@numba.njit(cache=True)
def bushing_loads_of_state(q, qt, sel, jrows, u0, u1, H0, H1, K, D, F0, M0, FL, ML):
    """:func:`bushing_loads` of the bushings sel (S,) (rows among J joints) from the
    coordinates q, qt (nb, 7) (position, Euler parameters and their rates, as Exudyn holds
    them) with jrows (J, 2) the bodies' rows in them: the loads on body 0, global, into rows
    sel of F0, M0 (J, 3) and in joint frame 0 (the law's f and m, Exudyn's ForceLocal and
    TorqueLocal) into FL, ML (J, 3)."""
    nb = q.shape[0]
    Ax, R, Rt, W = np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3))
    for b in range(nb):
        _exudyn_rot(q[b, 3:7], Ax[b])
        _omega_body(q[b, 3:7], qt[b, 3:7], W[b])
        for i in range(3):
            R[b, i], Rt[b, i] = q[b, i], qt[b, i]
    bushing_loads(R, Rt, Ax, W, sel, jrows, u0, u1, H0, H1, K, D, F0, M0, FL, ML)


@numba.njit(cache=True)
def compact_step(q, qt, brows, ae, ae_index, rev, bus, lrows, jrows, u0, u1, H0, H1, K, D,
                 given, Fg, Mg, cut, side, F, M, kind_col, rear_j, front_j, arm_rear,
                 arm_front, u_end, out):
    """One step of the run (:class:`trackchain.model.recorder.LoadRecorder`): out (L, 33)
    from the moving bodies' coordinates q, qt (nb, 7) (position, Euler parameters), the
    recorded bodies' rows brows (B,) among them; the revolute joints rev (R,) (rows among
    the J joints) with their multipliers' indices ae_index (5 R,) in the algebraic
    coordinates ae, the bushings bus (S,) with the joint points u0, u1 (J, 3) and the law's
    K, D (6,) (:func:`bushing_loads_of_state`); the joints given (G,) with their loads Fg,
    Mg (G, 3) as they are (a bushing on a flexible link's bore, read from Exudyn); the
    others as :func:`compact_loads`' for one record; the last three columns the links' body
    angular velocity (kinematics.omega_body)."""
    B, J = len(brows), jrows.shape[0]
    Ab = np.empty((B, 3, 3))
    for b in range(B):
        _rot(q[brows[b], 3:7], Ab[b])
    F0, M0 = np.zeros((J, 3)), np.zeros((J, 3))
    lam = np.empty((len(rev), 5))
    for r in range(len(rev)):
        for i in range(5):
            lam[r, i] = ae[ae_index[5 * r + i]]
    _revolute_loads(Ab, lam, rev, jrows, H0, H1, F0, M0)
    if len(bus):  # the law as Exudyn applies it, on the recorded bodies' coordinates
        bushing_loads_of_state(q[brows], qt[brows], bus, jrows, u0, u1, H0, H1, K, D, F0, M0,
                               np.empty((J, 3)), np.empty((J, 3)))
    for g in range(len(given)):
        for i in range(3):
            F0[given[g], i], M0[given[g], i] = Fg[g, i], Mg[g, i]
    _link_loads(Ab, lrows, F0, M0, cut, side, F, M, kind_col, rear_j, front_j, arm_rear,
                arm_front, u_end, out)
    for li in range(len(lrows)):
        e, d = q[brows[lrows[li]], 3:7], qt[brows[lrows[li]], 3:7]
        _omega_body(e, d, out[li, 30:33], math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2
                                                     + e[3] ** 2))


@numba.njit(cache=True)
def patch_step(q, rows, gpt, rails, out):
    """One step of the contact points' record (:func:`trackchain.postproc.patch_loads
    .patch_record`, compiled): out (L, 37) from the links' coordinates q[rows] (L rows of
    (nb, 7)), the grouser points' forces gpt (L, 9, 3) and the rails' contact sums rails
    (L, 2, 6), global; an out (37,) row of zeros where no force acts."""
    A = np.empty((3, 3))
    for li in range(len(rows)):
        _rot(q[rows[li], 3:7], A)
        o = out[li]
        o[:] = 0.0
        for p in range(gpt.shape[1]):
            _add_mtv(A, gpt[li, p], o, 3 * p)
        base = 3 * gpt.shape[1]
        for r in range(2):
            c = base + 5 * r
            fn = rails[li, r, 0]
            if fn > 0:
                x = rails[li, r, 1] / fn
                o[c] = x
                o[c + 1] = math.sqrt(max(rails[li, r, 2] / fn - x * x, 0.0))
            _add_mtv(A, rails[li, r, 3:6], o, c + 2)


@numba.njit(cache=True)
def duhamel_loop(P, V, Q, a11, a12, a21, a22, b11, b12, b21, b22):
    """modal_response.duhamel_recursive's recurrence over Q (n_t, n) into P, V (n_t, n)
    (rows 0 given), in its order of operations."""
    for i in range(Q.shape[0] - 1):
        for j in range(Q.shape[1]):
            p, v, q0, q1 = P[i, j], V[i, j], Q[i, j], Q[i + 1, j]
            P[i + 1, j] = a11[j] * p + a12[j] * v + b11[j] * q0 + b12[j] * q1
            V[i + 1, j] = a21[j] * p + a22[j] * v + b21[j] * q0 + b22[j] * q1


def sn_vector(sn: Fatigue) -> np.ndarray:
    """The S-N curve as the kernels take it: [S_ref, N_ref, slope, cut-off, goodman, R_m,
    whole slope]."""
    whole = float(sn.slope == int(sn.slope) and 1 <= sn.slope <= 32)
    return np.array([sn.reference_amplitude, sn.reference_cycles, sn.slope,
                     sn.cutoff_amplitude, float(sn.mean_stress_correction == "goodman"),
                     sn.ultimate_strength, whole])


def element_peaks_and_damage(s_rows: np.ndarray, sn: Fatigue | None = None,
                             measure: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Peak von Mises (ne,) Pa of the stress histories s_rows (6 ne, n_t) Pa (element e's
    Voigt components in rows 6e ... 6e + 5) and, with an S-N curve ``sn``, each element's
    fatigue (ne, 4): Miner's damage, the damage without the cut-off, the largest equivalent
    amplitude (Pa) and the cycles above the cut-off, of ``measure`` (default
    ``sn.measure``): ``fatigue.ElementDamage``'s four."""
    s = _rows(s_rows)
    ne = s.shape[0] // 6
    peak, res = np.zeros(ne), np.zeros((ne, 4))
    kind = _MEASURE[measure or (sn.measure if sn is not None else FATIGUE_MEASURES[0])]
    st = RainflowState(ne, cap=0)
    _elements(s, peak, res, sn_vector(sn) if sn is not None else np.ones(7), kind,
              sn is not None, _blocks(ne), *st.arrays(), False, st.need)
    return peak, (res if sn is not None else None)


def _rows(s_rows: np.ndarray) -> np.ndarray:
    """Stress rows as the kernels take them: contiguous, single or double precision."""
    s = np.ascontiguousarray(s_rows)
    return s if s.dtype in (np.float32, np.float64) else s.astype(float)


def _blocks(ne: int) -> int:
    return max(1, min(numba.get_num_threads(), ne))


class RainflowState:
    """The open rainflow count of ``ne`` elements' histories between parts of them (the
    kernels' per-element state: the open stack (ne, cap), its length, the last distinct
    point, the last difference, the distinct points so far), and their peaks and counts so
    far (ne,), (ne, 4) as :func:`element_peaks_and_damage`'s."""

    def __init__(self, ne: int, cap: int = 64) -> None:
        self.stack = np.zeros((ne, cap))
        self.top = np.zeros(ne, np.int64)
        self.cand = np.zeros(ne)
        self.d = np.zeros(ne)
        self.n = np.zeros(ne, np.int64)
        self.need = np.zeros(ne, np.int64)
        self.peak = np.zeros(ne)
        self.res = np.zeros((ne, 4))

    def arrays(self) -> tuple:
        return self.stack, self.top, self.cand, self.d, self.n

    def copy(self) -> RainflowState:
        out = RainflowState.__new__(RainflowState)
        out.__dict__.update({k: v.copy() for k, v in self.__dict__.items()})
        return out

    def grow(self, cap: int) -> None:
        """Room for stacks of ``cap`` points (the stored ones kept)."""
        old = self.stack
        self.stack = np.zeros((len(old), cap))
        self.stack[:, :old.shape[1]] = old

    def ended(self, sn: Fatigue) -> Ended:
        """As if every history ended after the parts fed so far (the state unchanged)."""
        full, ne = self.res.copy(), len(self.res)
        res = np.zeros_like(full)
        out, out_n = np.zeros((ne, self.stack.shape[1] + 1)), np.zeros(ne, np.int64)
        _residues(self.stack, self.top, self.cand, self.n, sn_vector(sn), full, res, out,
                  out_n, _blocks(ne))
        return Ended(res, full, out[:, :max(1, int(out_n.max(initial=0)))], out_n)


@dataclass(frozen=True)
class Ended:
    """A count ended: the ASTM counts (ne, 4) (the whole history's), the four-point full
    cycles' counts among them (ne, 4) (columns 0, 1, 3 add over histories joined, column
    2 is a maximum), and the residue (ne, m) with its lengths (ne,): the turning points that
    close no full cycle, which a history joined after this one continues
    (:func:`join_residues`)."""

    counts: np.ndarray
    full: np.ndarray
    residue: np.ndarray
    residue_n: np.ndarray


def join_residues(residues: list[tuple[np.ndarray, np.ndarray]], sn: Fatigue,
                  end: bool = True, from_part: int = 0
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cycles that close across the parts' boundaries when histories are joined in the
    order given (those closed while feeding parts from ``from_part`` on): ``residues`` one
    (values (ne, m_k), lengths (ne,)) per history (each as :meth:`RainflowState.ended`'s
    residue, residue_n), counted joined by the four-point rule; with ``end`` the joined
    residue's ASTM count added (the joined history ends). The counts
    (ne, 4) and the joined residue (ne, m), its lengths (ne,). The full cycles of each
    history plus these are the ASTM count of the joined history (tests/postproc/
    test_streaming.py, against ``rainflow`` on the joined history)."""
    ne = len(residues[0][1])
    m = max(v.shape[1] for v, _ in residues)
    values = np.zeros((len(residues), ne, m))
    lengths = np.zeros((len(residues), ne), np.int64)
    for k, (v, n) in enumerate(residues):
        values[k, :, :v.shape[1]] = v
        lengths[k] = n
    res = np.zeros((ne, 4))
    out, out_n = np.zeros((ne, int(lengths.sum(0).max(initial=0)) + 1)), np.zeros(ne, np.int64)
    _join(values, lengths, sn_vector(sn), res, out, out_n, end, from_part)
    return res, out[:, :max(1, int(out_n.max(initial=0)))], out_n


def stream_peaks_and_damage(s_rows: np.ndarray, state: RainflowState, sn: Fatigue,
                            measure: str | None = None) -> None:
    """Feed the next part of the histories s_rows (6 ne, n_t) Pa to ``state`` (in place):
    the peaks as :func:`element_peaks_and_damage`'s over the parts joined (to the last bit),
    the rainflow counts by the four-point rule, whose full cycles and residue
    (:meth:`RainflowState.ended`) give its ASTM count to round-off (the sums' order
    differs). A stack longer than the state holds grows it and counts the part again from
    a copy: the result does not depend on the parts' lengths."""
    s = _rows(s_rows)
    ne = s.shape[0] // 6
    kind = _MEASURE[measure or sn.measure]
    before = state.copy()
    while True:
        _elements(s, state.peak, state.res, sn_vector(sn), kind, True, _blocks(ne),
                  *state.arrays(), True, state.need)
        need = int(state.need.max(initial=0))
        if need <= state.stack.shape[1]:
            return
        cap = max(need, 2 * state.stack.shape[1])
        state.__dict__.update(before.copy().__dict__)
        state.grow(cap)


def element_rows(s: np.ndarray) -> np.ndarray:
    """Stress histories (n_t, ne, 6) as the kernels' rows (6 ne, n_t)."""
    return np.ascontiguousarray(np.asarray(s, dtype=float).reshape(len(s), -1).T)
