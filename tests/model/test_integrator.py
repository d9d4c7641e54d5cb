"""Exudyn's integrator on the modal equations (trackchain.model.integrator).

References: Exudyn's own generalized-alpha on a free oscillator (its decay and period
per step against the closed form of trackchain.postproc.generalized_alpha); the exact
Duhamel response (duhamel_recursive), to which the integrated modal response converges as
the step is refined: at second order for a smooth load, at first order for held loads that
jump (each jump smeared over one step).
"""

import numpy as np
import pytest

from trackchain.model.integrator import modal_response
from trackchain.postproc.generalized_alpha import algorithmic_damping
from trackchain.postproc.modal_response import duhamel_recursive


@pytest.mark.parametrize("rho,omega_h", [(0.6, 0.9), (0.6, 2.0), (0.9, 1.5), (1.0, 1.0)])
def test_exudyn_free_decay_matches_the_closed_form(rho, omega_h):
    """Exudyn's solver on an undamped oscillator released from P = 1: the decay of its
    amplitude per cycle and its period are the closed form's (to 1 % of the damping, 0.1 %
    of the period)."""
    w, dt = 2 * np.pi * 100.0, None
    dt = omega_h / w
    n = int(round(40 * 2 * np.pi / omega_h))  # about 40 cycles
    P = modal_response(np.array([w]), np.array([0.0]), np.zeros((n, 1)), dt, 1, rho,
                       P0=np.ones(1), V0=np.zeros(1))[:, 0]
    xi, ratio = algorithmic_damping(np.array([omega_h]), rho)
    t = np.arange(n) * dt
    # fit P ~ exp(-s t) (a cos(wa t) + b sin(wa t)) with the closed form's wa and decay s,
    # the first few steps left out (the start's transient of the spurious root)
    wa = ratio[0] * w
    s = xi[0] * wa / np.sqrt(1 - xi[0] ** 2) if xi[0] > 0 else 0.0
    k = slice(5, None)
    basis = np.exp(-s * t[k])[:, None] * np.stack([np.cos(wa * t[k]), np.sin(wa * t[k])], 1)
    coef, *_ = np.linalg.lstsq(basis, P[k], rcond=None)
    assert np.max(np.abs(basis @ coef - P[k])) < 2e-3 * np.max(np.abs(P))


@pytest.mark.parametrize("loads,order", [("smooth", 2.0), ("held", 1.0)])
def test_modal_response_converges_to_the_exact_one(loads, order):
    """Three modes under loads sampled 1e-4 s apart: Exudyn's response approaches the exact
    one (fitted slope of the error against the step within 0.3 of ``order``): at second
    order for a smooth load (samples of a sum of sines); at first order for held loads that
    jump (a new load enters the step's end but the step's start keeps the old acceleration,
    so every jump is smeared over one step: an impulse error of (Q_new - Q_old) h / 2)."""
    rng = np.random.default_rng(1)
    w = 2 * np.pi * np.array([300.0, 800.0, 1500.0])
    z = np.array([0.002, 0.003, 0.002])
    dt, n = 1e-4, 201
    t = np.arange(n) * dt
    if loads == "smooth":
        Q = 1e3 * np.sin(2 * np.pi * np.outer(t, [150.0, 420.0, 700.0]) + rng.uniform(0, 1, 3))
        Q -= Q[0]
        kind = "linear"
    else:
        Q = np.vstack([np.zeros((1, 3)), np.repeat(rng.normal(size=(25, 3)), 8, 0) * 1e3])
        kind = "held"
    exact, _ = duhamel_recursive(dt, Q, w, z, P0=np.zeros(3), Pd0=np.zeros(3), load=kind)
    subs = (4, 8, 16)
    if loads == "smooth":  # the load between samples is linear: sample it at the substeps
        fine = [np.array([np.interp(np.arange((n - 1) * s + 1) * dt / s, t, q)
                          for q in Q.T]).T for s in subs]
        runs = [modal_response(w, z, f, dt / s, 1, 0.6, P0=np.zeros(3), V0=np.zeros(3))[::s]
                for f, s in zip(fine, subs)]
    else:
        runs = [modal_response(w, z, Q, dt, s, 0.6, P0=np.zeros(3), V0=np.zeros(3))
                for s in subs]
    err = [np.abs(r - exact).max() for r in runs]
    slope = np.polyfit(np.log(1.0 / np.array(subs)), np.log(err), 1)[0]
    assert slope == pytest.approx(order, abs=0.3)
    assert err[-1] < 0.05 * np.abs(exact).max()


def test_bad_input():
    with pytest.raises(ValueError, match="rho"):
        modal_response(np.ones(1), np.zeros(1), np.zeros((3, 1)), 1e-3, 1, 1.2)
    with pytest.raises(ValueError, match="substeps"):
        modal_response(np.ones(1), np.zeros(1), np.zeros((3, 1)), 1e-3, 0, 0.6)
