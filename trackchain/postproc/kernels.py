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
    damaging cycles]; sn = [S_ref, N_ref, slope, cut-off, goodman (0/1), R_m]."""
    amp = 0.5 * rng
    if sn[4] > 0 and mean > 0:
        amp = amp / (1.0 - mean / sn[5]) if mean < sn[5] else np.inf
    d = count * (amp / sn[0]) ** sn[2] / sn[1]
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


@numba.njit(cache=True, parallel=True)
def _elements(s, peak, res, sn, kind, fatigue, n_blocks):
    """s (6 ne, n_t): each element's six stress histories as rows. One pass over each
    element's history: its peak von Mises and, with ``fatigue``, the counted scalar's
    reversals (fatigue.turning_points' rule: plateaus merged, the first and last points
    kept) pushed on the rainflow stack as they are found; the elements shared among
    ``n_blocks`` threads."""
    n_t, ne = s.shape[1], s.shape[0] // 6
    for blk in numba.prange(n_blocks):
        stack = np.empty(n_t + 1)
        for e in range(blk, ne, n_blocks):
            pk = peak[e]
            top, start, n_distinct = 0, 0, 0
            cand, d = 0.0, 0.0
            r = res[e]
            for t in range(n_t):
                sx, sy, sz = float(s[6 * e, t]), float(s[6 * e + 1, t]), float(s[6 * e + 2, t])
                txy, tyz, tzx = (float(s[6 * e + 3, t]), float(s[6 * e + 4, t]),
                                 float(s[6 * e + 5, t]))
                vm = math.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                               + 3.0 * (txy ** 2 + tyz ** 2 + tzx ** 2))
                if vm > pk:
                    pk = vm
                if not fatigue:
                    continue
                x = _signed(sx, sy, sz, txy, tyz, tzx, vm, kind)
                if n_distinct == 0:  # the first point
                    top, start = _push(x, stack, top, start, sn, r)
                    cand, n_distinct = x, 1
                    continue
                if x == cand:  # a plateau
                    continue
                dn = x - cand
                if n_distinct >= 2 and d * dn < 0:  # cand was a reversal
                    top, start = _push(cand, stack, top, start, sn, r)
                d, cand = dn, x
                n_distinct += 1
            if fatigue:
                if n_distinct >= 2:  # the last point
                    top, start = _push(cand, stack, top, start, sn, r)
                for i in range(start, top - 1):  # the residue: half cycles
                    _cycle(abs(stack[i] - stack[i + 1]), 0.5 * (stack[i] + stack[i + 1]),
                           0.5, sn, r)
            peak[e] = pk


@numba.njit(cache=True, inline="always")
def _rot(e, A):
    """A (3, 3) = the rotation matrix of Euler parameters e (4,), normalised first
    (kinematics.rotation_from_ep)."""
    n = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2 + e[3] ** 2)
    e0, e1, e2, e3 = e[0] / n, e[1] / n, e[2] / n, e[3] / n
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
def _link_loads(Ab, lrows, lam, jrows, H0, H1, cut, side, F, M, kind_col, rear_j, front_j,
                arm_rear, arm_front, u_end, out):
    """One record of :func:`compact_loads`: Ab (B, 3, 3) the bodies' rotations, lam
    (J, 5), cut (2, 2, 3), F, M (K, L, 3), out (L, >=30)."""
    J, L = lam.shape[0], len(lrows)
    F0, M0 = np.empty((J, 3)), np.empty((J, 3))
    z0, x1, y1, v, w = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    f, m, cf, cm, arm = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    H0z, H1x, H1y = np.empty(3), np.empty(3), np.empty(3)
    for j in range(J):  # reactions.joint_loads
        for i in range(3):
            H0z[i], H1x[i], H1y[i] = H0[j, i, 2], H1[j, i, 0], H1[j, i, 1]
        _mv(Ab[jrows[j, 0]], H0z, z0)
        _mv(Ab[jrows[j, 1]], H1x, x1)
        _mv(Ab[jrows[j, 1]], H1y, y1)
        _cross(x1, z0, v)
        _cross(y1, z0, w)
        for i in range(3):
            F0[j, i] = lam[j, i]
            M0[j, i] = lam[j, 3] * v[i] + lam[j, 4] * w[i]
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
def compact_loads(ep, lrows, lam, jrows, H0, H1, cut, side, F, M, kind_col, rear_j,
                  front_j, arm_rear, arm_front, u_end, out):
    """The compact load components (without the angular velocity) of every link at every
    record into out (n, L, >=30): each set's body-frame force and moment about the CoM.

    ep (n, B, 4) the bodies' Euler parameters, lrows (L,) the links' rows among them; lam
    (n, J, 5) the link joints' multipliers, jrows (J, 2) their bodies' rows, H0, H1
    (J, 3, 3); cut (n, 2, 2, 3) the cut joints' forces on each side's last link, side (L,);
    F, M (n, K, L, 3) contact force and moment about the CoM (global), kind_col (K,) each
    kind's set column; rear_j, front_j (L,) the joint of each pin (-1: the cut); arm_rear,
    arm_front (3,) CoM -> pin, u_end (2, 3) the cut's pin ends, link frame."""
    Ab = np.empty((ep.shape[1], 3, 3))
    for t in range(ep.shape[0]):
        for b in range(ep.shape[1]):
            _rot(ep[t, b], Ab[b])
        _link_loads(Ab, lrows, lam[t], jrows, H0, H1, cut[t], side, F[t], M[t], kind_col,
                    rear_j, front_j, arm_rear, arm_front, u_end, out[t])


@numba.njit(cache=True)
def compact_step(q, qt, brows, ae, ae_index, lrows, jrows, H0, H1, cut, side, F, M,
                 kind_col, rear_j, front_j, arm_rear, arm_front, u_end, out):
    """One step of the run (:class:`trackchain.model.recorder.LoadRecorder`): out (L, 33)
    from the moving bodies' coordinates q, qt (nb, 7) (position, Euler parameters), the
    recorded bodies' rows brows (B,) among them, the algebraic coordinates ae and the
    joints' multiplier indices ae_index (5 J,), and :func:`compact_loads`' other arrays
    for one record; the last three columns the links' body angular velocity
    (kinematics.omega_body)."""
    B, J = len(brows), len(ae_index) // 5
    Ab = np.empty((B, 3, 3))
    for b in range(B):
        _rot(q[brows[b], 3:7], Ab[b])
    lam = np.empty((J, 5))
    for j in range(J):
        for i in range(5):
            lam[j, i] = ae[ae_index[5 * j + i]]
    _link_loads(Ab, lrows, lam, jrows, H0, H1, cut, side, F, M, kind_col, rear_j, front_j,
                arm_rear, arm_front, u_end, out)
    for li in range(len(lrows)):
        e, d = q[brows[lrows[li]], 3:7], qt[brows[lrows[li]], 3:7]
        n = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2 + e[3] ** 2)
        e0, e1, e2, e3 = e[0] / n, e[1] / n, e[2] / n, e[3] / n
        out[li, 30] = 2 * (-e1 * d[0] + e0 * d[1] + e3 * d[2] - e2 * d[3])
        out[li, 31] = 2 * (-e2 * d[0] - e3 * d[1] + e0 * d[2] + e1 * d[3])
        out[li, 32] = 2 * (-e3 * d[0] + e2 * d[1] - e1 * d[2] + e0 * d[3])


def sn_vector(sn: Fatigue) -> np.ndarray:
    """The S-N curve as the kernels take it: [S_ref, N_ref, slope, cut-off, goodman, R_m]."""
    return np.array([sn.reference_amplitude, sn.reference_cycles, sn.slope,
                     sn.cutoff_amplitude, float(sn.mean_stress_correction == "goodman"),
                     sn.ultimate_strength])


def element_peaks_and_damage(s_rows: np.ndarray, sn: Fatigue | None = None,
                             measure: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Peak von Mises (ne,) Pa of the stress histories s_rows (6 ne, n_t) Pa (element e's
    Voigt components in rows 6e ... 6e + 5) and, with an S-N curve ``sn``, each element's
    fatigue (ne, 4): Miner's damage, the damage without the cut-off, the largest equivalent
    amplitude (Pa) and the cycles above the cut-off, of ``measure`` (default
    ``sn.measure``): ``fatigue.ElementDamage``'s four."""
    s = np.ascontiguousarray(s_rows)
    if s.dtype not in (np.float32, np.float64):
        s = s.astype(float)
    ne = s.shape[0] // 6
    peak, res = np.zeros(ne), np.zeros((ne, 4))
    kind = _MEASURE[measure or (sn.measure if sn is not None else FATIGUE_MEASURES[0])]
    _elements(s, peak, res, sn_vector(sn) if sn is not None else np.ones(6), kind,
              sn is not None, max(1, min(numba.get_num_threads(), ne)))
    return peak, (res if sn is not None else None)


def element_rows(s: np.ndarray) -> np.ndarray:
    """Stress histories (n_t, ne, 6) as the kernels' rows (6 ne, n_t)."""
    return np.ascontiguousarray(np.asarray(s, dtype=float).reshape(len(s), -1).T)
