"""The implicit coupling's per-step arithmetic compiled (numba): the same formulas as
:func:`~trackchain.model.contact.jacobian.generalized_blocks`, ``wheel_of_contact``,
``corrected_forces`` and ``wheel_reactions`` (numpy, the reference), in loops over the links
(tests/model/contact/test_jacobian.py checks them equal to round-off)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _g_global(e, G):
    """G (3, 4) into ``G`` for Euler parameters e (4,), normalised first."""
    nrm = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
    e0, e1, e2, e3 = e[0] / nrm, e[1] / nrm, e[2] / nrm, e[3] / nrm
    G[0, 0], G[0, 1], G[0, 2], G[0, 3] = -2 * e1, 2 * e0, -2 * e3, 2 * e2
    G[1, 0], G[1, 1], G[1, 2], G[1, 3] = -2 * e2, 2 * e3, 2 * e0, -2 * e1
    G[2, 0], G[2, 1], G[2, 2], G[2, 3] = -2 * e3, -2 * e2, 2 * e1, 2 * e0


@njit(cache=True)
def linearise(J, q_lin, q_ref, qt_lin, K, D, force, G):
    """Per link: G (n, 3, 4) of the linearisation point q_lin (n, 7); K, D (n, 7, 7) =
    -T J S for the position and velocity columns of J (n, 6, 12) (T = diag(I, G^T),
    S = diag(I, G)); force (n, 7) = K (q_lin - q_ref) + D qt_lin."""
    n = J.shape[0]
    S = np.zeros((6, 7))
    JS = np.empty((6, 7))
    for i in range(n):
        _g_global(q_lin[i, 3:], G[i])
        for a in range(3):
            S[a, a] = 1.0
            for b in range(4):
                S[3 + a, 3 + b] = G[i, a, b]
        for half in range(2):
            out = K if half == 0 else D
            c0 = 6 * half
            for m in range(6):  # J S (6 x 7), the position or velocity columns of J
                for c in range(7):
                    acc = 0.0
                    for t in range(6):
                        acc += J[i, m, c0 + t] * S[t, c]
                    JS[m, c] = acc
            for c in range(7):  # -T (J S): the force rows as they are, G^T of the moment's
                for r in range(3):
                    out[i, r, c] = -JS[r, c]
                for r in range(4):
                    out[i, 3 + r, c] = -(G[i, 0, r] * JS[3, c] + G[i, 1, r] * JS[4, c]
                                         + G[i, 2, r] * JS[5, c])
        for r in range(7):
            acc = 0.0
            for c in range(7):
                acc += K[i, r, c] * (q_lin[i, c] - q_ref[i, c]) + D[i, r, c] * qt_lin[i, c]
            force[i, r] = acc


@njit(cache=True)
def wheel_of_contact(per_kind, moments, link_R, wheels_R, wheel_kind, n, ground, side_stop,
                     out):
    """contact_jacobian.wheel_of_contact into ``out`` (kinds, 2n) int: per kind and link the
    nearest allowed wheel of the link's side to the force's point of application, -1 where
    none acts."""
    nk, nl = per_kind.shape[0], per_kind.shape[1]
    ns = wheel_kind.shape[0]
    for k in range(nk):
        for i in range(nl):
            out[k, i] = -1
            f0, f1, f2 = per_kind[k, i, 0], per_kind[k, i, 1], per_kind[k, i, 2]
            if k == ground or (f0 == 0.0 and f1 == 0.0 and f2 == 0.0):
                continue
            m0, m1, m2 = moments[k, i, 0], moments[k, i, 1], moments[k, i, 2]
            ff = f0 * f0 + f1 * f1 + f2 * f2
            # the point of the line of action nearest the centre of mass: R + f x m / |f|^2
            p0 = link_R[i, 0] + (f1 * m2 - f2 * m1) / ff
            p1 = link_R[i, 1] + (f2 * m0 - f0 * m2) / ff
            p2 = link_R[i, 2] + (f0 * m1 - f1 * m0) / ff
            side = i // n
            best, best_d = -1, np.inf
            for j in range(ns):
                if k != side_stop and wheel_kind[j] != k:
                    continue
                w = side * ns + j
                d0, d1, d2 = p0 - wheels_R[w, 0], p1 - wheels_R[w, 1], p2 - wheels_R[w, 2]
                d = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                if d < best_d:
                    best, best_d = w, d
            out[k, i] = best


@njit(cache=True)
def settle(base_pk, base_mo, link_R, Jk, G, dq, dqt, wheel_of, wheels_R, per_kind, moments,
           f_w, m_w):
    """contact_jacobian.corrected_forces and wheel_reactions: the links' linearised forces
    per_kind, moments (kinds, 2n, 3) at the state change dq, dqt (2n, 7) from the
    linearisation point (G (2n, 3, 4)), and the wheels' reaction changes f_w, m_w (2ns, 3)."""
    nk, nl = base_pk.shape[0], base_pk.shape[1]
    ch = np.empty(12)
    f_w[:] = 0.0
    m_w[:] = 0.0
    for i in range(nl):
        for a in range(3):
            ch[a] = dq[i, a]
            ch[6 + a] = dqt[i, a]
            r, rt = 0.0, 0.0
            for b in range(4):
                r += G[i, a, b] * dq[i, 3 + b]
                rt += G[i, a, b] * dqt[i, 3 + b]
            ch[3 + a] = r
            ch[9 + a] = rt
        for k in range(nk):
            for r6 in range(6):
                acc = 0.0
                for c in range(12):
                    acc += Jk[k, i, r6, c] * ch[c]
                if r6 < 3:
                    per_kind[k, i, r6] = base_pk[k, i, r6] + acc
                else:
                    moments[k, i, r6 - 3] = base_mo[k, i, r6 - 3] + acc
            w = wheel_of[k, i]
            if w < 0:
                continue
            df0 = per_kind[k, i, 0] - base_pk[k, i, 0]
            df1 = per_kind[k, i, 1] - base_pk[k, i, 1]
            df2 = per_kind[k, i, 2] - base_pk[k, i, 2]
            a0, a1, a2 = (link_R[i, 0] - wheels_R[w, 0], link_R[i, 1] - wheels_R[w, 1],
                          link_R[i, 2] - wheels_R[w, 2])
            b0, b1, b2 = base_pk[k, i, 0], base_pk[k, i, 1], base_pk[k, i, 2]
            x0, x1, x2 = dq[i, 0], dq[i, 1], dq[i, 2]
            f_w[w, 0] -= df0
            f_w[w, 1] -= df1
            f_w[w, 2] -= df2
            m_w[w, 0] -= (a1 * df2 - a2 * df1) + (moments[k, i, 0] - base_mo[k, i, 0]) + (
                x1 * b2 - x2 * b1)
            m_w[w, 1] -= (a2 * df0 - a0 * df2) + (moments[k, i, 1] - base_mo[k, i, 1]) + (
                x2 * b0 - x0 * b2)
            m_w[w, 2] -= (a0 * df1 - a1 * df0) + (moments[k, i, 2] - base_mo[k, i, 2]) + (
                x0 * b1 - x1 * b0)
