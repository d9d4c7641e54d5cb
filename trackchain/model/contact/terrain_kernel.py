"""The grouser points on a terrain other than the flat road, compiled (numba): the arithmetic
of :meth:`trackchain.model.contact.forces.ContactModel._ground_terrain` (numpy) in loops over
links and points, for :func:`trackchain.model.contact.kernel.contact_forces`.

``tk`` is the ground's law (``trackchain.terrain``: RIGID or SOIL), ``tf`` its constants
(``Ground.constants``), ``px``, ``ph`` the two-track profile, ``z_max`` and ``shear`` the
soil's memory (read only here), ``pend_shear``, ``pend_cell``, ``pend_sink`` what this
evaluation would make it (``Ground.commit`` applies them once a step).
"""

from __future__ import annotations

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
    bump_profile,
    grouser_point,
    kelvin_voigt,
    maximum,
    pairwise_sum,
    store_link_force,
    sum_point_force,
    tangent_unit,
)
from trackchain.terrain import (
    RIGID,
    T_AREA,
    T_C,
    T_CELL,
    T_DAMP,
    T_GX0,
    T_GZ0,
    T_JBACK,
    T_JCAP,
    T_K,
    T_KJ,
    T_KR,
    T_KU,
    T_N,
    T_TANPHI,
    T_ZIN_L,
    T_ZIN_R,
)

# soil (scratch columns beyond N_G): the point's shear displacement, its envelope's magnitude
# and the shear's factor (0 where not pressed; below 1 while unloading)
G_JX, G_JZ, G_ON, G_JM = 15, 16, 17, 18


@njit(cache=True)
def profile_height(x, z, px, ph, zr, zl):
    """trackchain.terrain.profile.profile_height at one ground point: (h, dh/dx, dh/dz)."""
    m = px.shape[0]
    k = np.searchsorted(px, x, side="right") - 1
    if k < 0:
        k = 0
    if k > m - 2:
        k = m - 2
    dx = px[k + 1] - px[k]
    t = (x - px[k]) / dx
    inside = t >= 0.0 and t <= 1.0
    t = min(max(t, 0.0), 1.0)
    hr = ph[0, k] + t * (ph[0, k + 1] - ph[0, k])
    hl = ph[1, k] + t * (ph[1, k + 1] - ph[1, k])
    sr = (ph[0, k + 1] - ph[0, k]) / dx if inside else 0.0
    sl = (ph[1, k + 1] - ph[1, k]) / dx if inside else 0.0
    width = zr - zl
    u = (zr - z) / width
    between = u > 0.0 and u < 1.0
    u = min(max(u, 0.0), 1.0)
    hz = -(hl - hr) / width if between else 0.0
    return hr + u * (hl - hr), sr + u * (sl - sr), hz


@njit(cache=True)
def ground_height(x, z, px, ph, tf, bump_on, bump_h, bump_l, bump_s):
    """ContactModel.height at one ground point: the profile plus the bump."""
    h, hx, hz = profile_height(x, z, px, ph, tf[T_ZIN_R], tf[T_ZIN_L])
    if bump_on:
        hb, sb = bump_profile(x, bump_h, bump_l, bump_s)
        h, hx = h + hb, hx + sb
    return h, hx, hz


@njit(cache=True)
def _virgin_pressure(z, k, n, k_r):
    """trackchain.terrain.soil.virgin_pressure for one z > 0."""
    a, b = k * z**n, k_r * z
    return a if a <= b else b


@njit(cache=True)
def _soil_pressure(z, z_max, k, n, k_u, k_r):
    """trackchain.terrain.soil.soil_pressure for one point."""
    if not z > 0:
        return 0.0
    zm = z_max if z_max > 0.0 else 0.0
    if z >= zm:
        return _virgin_pressure(z, k, n, k_r)
    p_max = _virgin_pressure(zm, k, n, k_r)
    k_e = maximum(k_u, p_max / zm)  # zm > 0 here (z < zm)
    p = p_max - k_e * (zm - z)
    return p if p > 0.0 else 0.0


@njit(cache=True)
def ground_terrain(LR, LA, Lv, Lw, gp, fc, ic, dt, bump_on, bump_h, bump_l, bump_s, tk, tf,
                   px, ph, z_max, shear, pend_shear, pend_cell, pend_sink, per_kind, moment,
                   gs, gpt, k_g, d_g, mu_l, mu_t, v_reg0, link_mass, reach, kg):
    """ContactModel._ground_terrain: the grouser points of every link within reach of the
    ground, on a rigid profile (tk RIGID) or the soil (each point's force also into gpt
    (2n, 9, 3))."""
    npt = gp.shape[0]
    soil = tk != RIGID
    nz = z_max.shape[1]
    nx = z_max.shape[0]
    acc = np.empty(6)  # a link's force and moment sums (sum_point_force)
    for i in range(LR.shape[0]):
        if soil:
            for p in range(npt):
                pend_shear[i, p, 0] = 0.0
                pend_shear[i, p, 1] = 0.0
                pend_shear[i, p, 2] = 0.0
                pend_cell[i * npt + p] = -1
        h, _, _ = ground_height(LR[i, 0], LR[i, 2], px, ph, tf, bump_on, bump_h, bump_l,
                                bump_s)
        if not LR[i, 1] - h < reach:
            continue
        A = LA[i]
        for p in range(npt):
            r0, r1, r2, v0, v1, v2 = grouser_point(A, gp, p, i, Lv, Lw)
            x0, x1, x2 = LR[i, 0] + r0, LR[i, 1] + r1, LR[i, 2] + r2
            h, hx, hz = ground_height(x0, x2, px, ph, tf, bump_on, bump_h, bump_l, bump_s)
            cn = 1.0 / np.sqrt(1.0 + hx * hx + hz * hz)
            n0, n1, n2 = -hx * cn, cn, -hz * cn
            delta = (h - x1) * cn
            ddot = -(v0 * n0 + v1 * n1 + v2 * n2)
            ex0, ex1, ex2 = tangent_unit(A[0, 0], A[1, 0], A[2, 0], n0, n1, n2)
            ez0, ez1, ez2 = tangent_unit(A[0, 2], A[1, 2], A[2, 2], n0, n1, n2)
            sx = v0 * ex0 + v1 * ex1 + v2 * ex2
            sz = v0 * ez0 + v1 * ez1 + v2 * ez2
            if soil:
                ci = int(np.floor((x0 - tf[T_GX0]) / tf[T_CELL]))
                cj = int(np.floor((x2 - tf[T_GZ0]) / tf[T_CELL]))
                on_field = ci >= 0 and ci < nx and cj >= 0 and cj < nz
                zm = z_max[ci, cj] if on_field else 0.0
                p_el = _soil_pressure(delta, zm, tf[T_K], tf[T_N], tf[T_KU], tf[T_KR])
                pr = 0.0
                jx = jz = jm = 0.0
                factor = 0.0
                if p_el > 0:
                    pr = maximum(p_el + tf[T_DAMP] * ddot, 0.0)
                if delta > 0:  # in the soil: the shear displacement kept and grown
                    jx = shear[i, p, 0] + sx * dt
                    jz = shear[i, p, 1] + sz * dt
                    jm = shear[i, p, 2]
                    jn = np.sqrt(jx * jx + jz * jz)
                    if jn > tf[T_JCAP]:  # beyond the cap the soil flows, keeps no more
                        jx, jz = jx * (tf[T_JCAP] / jn), jz * (tf[T_JCAP] / jn)
                        jn = tf[T_JCAP]
                    if jn >= jm:  # loading along the envelope
                        jm = jn
                        factor = 1.0
                    elif jm - jn >= tf[T_JBACK]:  # unloaded to zero: start afresh
                        jx = jz = jm = 0.0
                    else:  # unloading, linear over shear_back
                        factor = 1.0 - (jm - jn) / tf[T_JBACK]
                gs[p, G_FN] = pr * tf[T_AREA]
                gs[p, G_JX], gs[p, G_JZ] = jx, jz
                gs[p, G_ON] = factor if pr > 0 else 0.0  # shear only where pressed
                gs[p, G_JM] = jm
                pend_shear[i, p, 0], pend_shear[i, p, 1], pend_shear[i, p, 2] = jx, jz, jm
                pend_cell[i * npt + p] = ci * nz + cj if on_field else -1
                pend_sink[i * npt + p] = delta
            else:
                gs[p, G_FN] = kelvin_voigt(delta, ddot, k_g, d_g)
            gs[p, G_R], gs[p, G_R + 1], gs[p, G_R + 2] = r0, r1, r2
            gs[p, G_EX], gs[p, G_EX + 1], gs[p, G_EX + 2] = ex0, ex1, ex2
            gs[p, G_EZ], gs[p, G_EZ + 1], gs[p, G_EZ + 2] = ez0, ez1, ez2
            gs[p, G_N], gs[p, G_N + 1], gs[p, G_N + 2] = n0, n1, n2
            gs[p, G_SX], gs[p, G_SZ] = sx, sz
        v_reg = 0.0
        if not soil:
            v_reg = maximum(v_reg0, mu_l * pairwise_sum(gs, G_FN, npt) * (dt / link_mass))
        for p in range(npt):
            fn = gs[p, G_FN]
            if soil:
                jx, jz = gs[p, G_JX], gs[p, G_JZ]
                jn = np.sqrt(jx * jx + jz * jz)
                fx = fz = 0.0
                if jn > 0 and gs[p, G_ON] > 0:  # shear only where pressed
                    tau = (tf[T_C] + fn / tf[T_AREA] * tf[T_TANPHI]) * (
                        1.0 - np.exp(-gs[p, G_JM] / tf[T_KJ])) * gs[p, G_ON]
                    a = tau * tf[T_AREA] / jn
                    fx, fz = -a * jx, -a * jz
            else:
                sx, sz = gs[p, G_SX], gs[p, G_SZ]
                den = maximum(np.sqrt(sx * sx + sz * sz), v_reg)
                fx = -mu_l * fn * sx / den
                fz = -mu_t * fn * sz / den
            f0 = fx * gs[p, G_EX] + fz * gs[p, G_EZ] + fn * gs[p, G_N]
            f1 = fx * gs[p, G_EX + 1] + fz * gs[p, G_EZ + 1] + fn * gs[p, G_N + 1]
            f2 = fx * gs[p, G_EX + 2] + fz * gs[p, G_EZ + 2] + fn * gs[p, G_N + 2]
            gpt[i, p, 0], gpt[i, p, 1], gpt[i, p, 2] = f0, f1, f2
            sum_point_force(p, f0, f1, f2, gs, acc)
        store_link_force(kg, i, acc, per_kind, moment)
