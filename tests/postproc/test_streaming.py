"""Counting as the run goes (trackchain.postproc.kernels' RainflowState, join_residues and
trackchain.postproc.streaming).

References: the ``rainflow`` package's ASTM E1049-85 count of the joined history with
Miner's sum (trackchain.postproc.fatigue.cycles, cycle_damage), and the every-link route
on the whole history at once (trackchain.postproc.every_link.link_results).
"""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.fe_link.link import build_link
from trackchain.params import load_params
from trackchain.postproc import every_link as el
from trackchain.postproc import link_stress as ls
from trackchain.postproc.fatigue import cycle_damage, cycles, equivalent_amplitude
from trackchain.postproc.kernels import (
    RainflowState,
    element_peaks_and_damage,
    element_rows,
    join_residues,
    stream_peaks_and_damage,
)
from trackchain.postproc.pipeline import element_picks
from trackchain.postproc.streaming import VehicleStream

SN = dataclasses.replace(load_params().fatigue, cutoff_amplitude=40e6)


def _uniaxial(x: np.ndarray) -> np.ndarray:
    """Kernel rows (6 ne, n_t) of uniaxial stresses sigma_x = x (ne, n_t) Pa, whose signed
    von Mises is x itself (the principal stresses x and 0: s1 + s3 = x)."""
    rows = np.zeros((6 * x.shape[0], x.shape[1]))
    rows[::6] = x
    return rows


def _reference(history: np.ndarray) -> np.ndarray:
    """The rainflow package's count of one history: damage, without the cut-off, the
    largest equivalent amplitude, the cycles above the cut-off."""
    cyc = cycles(history)
    amp = equivalent_amplitude(cyc[:, 0], cyc[:, 1], SN)
    d = cycle_damage(cyc, SN)
    no_cut = cycle_damage(cyc, dataclasses.replace(SN, cutoff_amplitude=0.0))
    return np.array([d.sum(), no_cut.sum(), amp.max(initial=0.0),
                     cyc[amp > SN.cutoff_amplitude, 2].sum()])


def _count_parts(x: np.ndarray, cuts: list[int], cap: int = 2) -> RainflowState:
    state = RainflowState(x.shape[0], cap=cap)
    for a, b in zip([0, *cuts], [*cuts, x.shape[1]]):
        stream_peaks_and_damage(_uniaxial(x[:, a:b]), state, SN)
    return state


def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-300)


# stresses in Pa, those below 1 mPa taken as 0: the von Mises of a stress under 1e-154 Pa
# underflows in its square (hypothesis found 1.9e-173 Pa, counted 0 against the package's
# 9.5e-174 amplitude), a value no stress history holds
histories = st.lists(st.floats(-400e6, 400e6, allow_nan=False).map(
    lambda v: 0.0 if abs(v) < 1e-3 else v), min_size=1, max_size=60)


@settings(max_examples=60, deadline=None)
@given(st.lists(histories, min_size=1, max_size=4), st.randoms(use_true_random=False))
def test_joined_segments_count_as_the_rainflow_package_on_the_joined_history(segs, rnd):
    """Each segment counted alone, in parts of random lengths (its state's stack growing
    from 2), then the segments' residues joined in order: their full cycles and the joined
    residue's count are the rainflow package's count of the joined history, residue (the
    half cycles) included."""
    full, residues = np.zeros(4), []
    for seg in segs:
        x = np.array(seg)[None]
        cuts = sorted(rnd.sample(range(1, len(seg)), min(3, len(seg) - 1))) if len(seg) > 1 \
            else []
        state = _count_parts(x, cuts)
        end = state.ended(SN)
        full[[0, 1, 3]] += end.full[0, [0, 1, 3]]
        full[2] = max(full[2], end.full[0, 2])
        residues.append((end.residue, end.residue_n))
    joint, _, _ = join_residues(residues, SN)
    total = full + joint[0]
    total[2] = max(full[2], joint[0, 2])
    _close(total, _reference(np.concatenate(segs)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_history_in_parts_counts_as_the_whole(seed):
    """RainflowState.ended after parts = element_peaks_and_damage of the whole (to
    round-off) and the rainflow package; the peaks to the last bit; the parts' lengths
    (one sample, a few thousand) and the stack's growth change nothing."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(0, 20e6, (5, 4000)), 1) + 100e6 * np.sin(
        np.linspace(0, 40, 4000))
    x[:, 500:520] = x[:, 500:501]  # a plateau across a cut
    state = _count_parts(x, [510, 511, 2900])
    peak, whole = element_peaks_and_damage(_uniaxial(x), SN)
    np.testing.assert_array_equal(state.peak, peak)
    res = state.ended(SN).counts
    _close(res, whole)
    for e in range(len(x)):
        _close(res[e], _reference(x[e]))
    assert state.stack.shape[1] > 2  # it grew
    assert whole[:, 0].min() > 0  # cycles above the cut-off: the check can fail


def test_ended_leaves_the_state_going_on():
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(0, 30e6, (3, 3000)), 1)
    a = _count_parts(x, [1000, 2000])
    b = RainflowState(3, cap=2)
    stream_peaks_and_damage(_uniaxial(x[:, :1000]), b, SN)
    b.ended(SN)  # a snapshot in between
    stream_peaks_and_damage(_uniaxial(x[:, 1000:]), b, SN)
    np.testing.assert_array_equal(a.ended(SN).counts, b.ended(SN).counts)


@pytest.fixture(scope="module")
def model():
    fe = build_link(load_params().link, "paper")
    return ls.stress_model(fe, ls.STRESS_MODES["corrected"]), element_picks(fe)


def _loads(seed: int, n_t: int, links: int = 2) -> np.ndarray:
    """Compact load components (L, 33, n_t): forces of kN and moments of tens of N m
    that ring (the run's orders), and an angular velocity."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_t) * 2.5e-4
    scale = np.tile(np.r_[np.full(3, 5e3), np.full(3, 50.0)], 5)[None, :, None]
    c = np.zeros((links, 33, n_t))
    c[:, :30] = scale * (0.1 * rng.normal(0, 1, (links, 30, n_t)) + rng.normal(
        0, 1, (links, 30, 1)) * np.sin(2 * np.pi * rng.uniform(5, 300, (links, 30, 1)) * t))
    c[:, 30:] = rng.normal(0, 3, (links, 3, 1))  # rad/s
    return c


def test_the_stream_equals_the_every_link_route_on_the_whole_history(model):
    """Fed in parts (the first counted sample inside the second part), the stream's named
    peaks, element peaks and fatigue are link_results' on the counted samples of the whole
    history (the modal response from the first sample): peaks to single precision's
    round-off, damage to 1e-4 (the stream's element histories are single precision: a
    damage of slope 5 magnifies their 6e-8)."""
    m, picks = model
    dt, n_t, start = 2.5e-4, 1601, 700
    c = _loads(3, n_t)
    stream = VehicleStream(m, picks, [10, 11], SN, dt, count_from=start * dt, max_part=600)
    t = np.arange(n_t) * dt
    for a, b in ((0, 600), (600, 1200), (1200, n_t)):
        stream.feed(c[:, :, a:b], t[a:b])
    r = stream.result()
    assert r.counted_s == pytest.approx((n_t - start) * dt)
    for li in range(2):
        full = el.expand(c[li].T)
        Q = full @ m.W.T
        ref = _tail_results(m, full, Q, dt, picks, start)
        np.testing.assert_allclose(r.named_dynamic[li], ref.named_dynamic, rtol=1e-12)
        np.testing.assert_allclose(r.named_static[li], ref.named_static, rtol=1e-12)
        np.testing.assert_allclose(r.peak_dynamic[li], ref.peak_dynamic, rtol=2e-6)
        np.testing.assert_allclose(r.peak_static[li], ref.peak_static, rtol=2e-6)
        damaged = ref.fatigue_dynamic[:, 0] > 0
        assert damaged.sum() > 10  # the check can fail
        np.testing.assert_allclose(r.fatigue_dynamic[li][damaged, 0],
                                   ref.fatigue_dynamic[damaged, 0], rtol=1e-4)
        np.testing.assert_allclose(r.fatigue_dynamic[li][:, 1], ref.fatigue_dynamic[:, 1],
                                   rtol=1e-4)
        np.testing.assert_allclose(r.fatigue_static[li][:, 0], ref.fatigue_static[:, 0],
                                   rtol=1e-4, atol=1e-30)


def _tail_results(m, c, Q, dt, picks, start) -> el.LinkResults:
    """link_results' peaks and damage of the samples from ``start`` on, the modal response
    run from the first sample: the whole history's X, the element histories of the tail."""
    from trackchain.postproc.modal_response import duhamel_recursive

    P, _ = duhamel_recursive(dt, Q, m.omega, m.zeta, load="held")
    X = (P - Q / m.omega**2)[start:]
    ct = c[start:]
    sta = np.einsum("tm,mei->tei", ct, m.basis.stresses)
    dyn = sta + np.einsum("tm,mei->tei", X, m.stress_modes)
    idx = list(picks.values())
    from trackchain.fe_link.stress import paper_measure

    meas = [paper_measure(k) for k in picks]
    nd = np.array([f(dyn[:, i]).max() for f, i in zip(meas, idx)])
    ns = np.array([f(sta[:, i]).max() for f, i in zip(meas, idx)])
    pd, fd = element_peaks_and_damage(element_rows(dyn), SN)
    ps, fs = element_peaks_and_damage(element_rows(sta), SN)
    return el.LinkResults(nd, ns, pd, ps, fd, fs)
