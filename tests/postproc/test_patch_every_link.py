"""The screened every-link count (postproc.patch_every_link): the window bound is an upper
bound of every node's peak (von Mises is a seminorm: checked on random histories), and the
screened link's results (each place's largest corrected and quasi-static peak, the hot spots,
every damage with the cut-off) are those of counting every node (link_results over all of
them), on a synthetic stress model whose columns, modes and loads are random."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.fe_link.quadratic_convergence import hot_spots
from trackchain.fe_link.quasi_static import StaticBasis
from trackchain.fe_link.stress import von_mises
from trackchain.params import load_params
from trackchain.postproc import link_stress as ls
from trackchain.postproc import patch_every_link as pe
from trackchain.postproc.every_link import link_results

DT = 2.5e-4
# the histories are built in single precision (every_link.ELEMENT_DTYPE): the products of a
# subset of the nodes round differently from those of all of them (1e-7 measured)
SINGLE = 1e-6


def model_of(rng, J: int, n: int, N: int, scale: float = 1e3) -> ls.LinkStressModel:
    """A stress model of N "nodes" with J random columns and n damped modes (Pa per unit)."""
    S = rng.normal(size=(J, N, 6)) * scale * rng.uniform(0.05, 1.0, size=(1, N, 1))
    Phi = rng.normal(size=(n, N, 6)) * scale * 1e2
    omega = np.sort(rng.uniform(2e3, 2e4, n))
    empty = np.zeros((0, J))
    return ls.LinkStressModel(None, omega, np.full(n, 0.02), Phi,
                              StaticBasis(tuple(f"c{j}" for j in range(J)), {}, empty,
                                          empty, S), rng.normal(size=(n, J)) * 1e-2,
                              np.zeros((0, n)))


def loads_of(rng, n_t: int, J: int) -> np.ndarray:
    """Smooth random coefficient histories (n_t, J) N: a few sines each, some switched off
    over part of the history (as a contact that comes and goes)."""
    t = np.arange(n_t) * DT
    c = np.zeros((n_t, J))
    for j in range(J):
        for _ in range(3):
            c[:, j] += rng.normal() * 1e5 * np.sin(2 * np.pi * rng.uniform(1, 80) * t
                                                   + rng.uniform(0, 6.3))
        on = rng.uniform(0, t[-1], 2)
        c[(t < on.min()) | (t > on.max()), j] *= 0.05
    return c


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), window=st.integers(1, 50))
def test_window_bound_is_above_every_nodes_history(seed, window):
    rng = np.random.default_rng(seed)
    J, n, N, n_t = 5, 3, 7, 120
    S, Phi = rng.normal(size=(J, N, 6)), rng.normal(size=(n, N, 6))
    c, X = rng.normal(size=(n_t, J)), rng.normal(size=(n_t, n))
    sta = np.einsum("tj,jni->tni", c, S)
    dyn = sta + np.einsum("tk,kni->tni", X, Phi)
    plain = pe.peak_bounds(c, X, von_mises(S), von_mises(Phi), window)
    anchored = pe.peak_bounds(c, X, von_mises(S), von_mises(Phi), window, S, Phi, chunk=3)
    for ub_s, ub_d in (plain, anchored):
        assert np.all(von_mises(sta).max(0) <= ub_s * (1 + 1e-12))
        assert np.all(von_mises(dyn).max(0) <= ub_d * (1 + 1e-12))
    # a window of one step: the anchored bound is the exact peak
    s1, d1 = pe.peak_bounds(c, X, von_mises(S), von_mises(Phi), 1, S, Phi)
    assert np.allclose(s1, von_mises(sta).max(0)) and np.allclose(d1, von_mises(dyn).max(0))
    # a window of the whole history is the plain triangle inequality
    whole = pe.window_maxima(c, n_t)
    assert np.allclose(whole, np.abs(c).max(0)[None])


def test_window_maxima_of_a_ramp():
    a = np.arange(10.0)[:, None] * np.array([[1.0, -2.0]])
    assert np.array_equal(pe.window_maxima(a, 4), [[3, 6], [7, 14], [9, 18]])
    # anchors 2, 6, 9: the ramp's largest change from them over each window
    assert np.array_equal(pe.anchors(10, 4), [2, 6, 9])
    assert np.array_equal(pe.window_variation(a, 4), [[2, 4], [2, 4], [1, 2]])


@pytest.fixture(scope="module")
def screened():
    rng = np.random.default_rng(3)
    J, n, N, n_t = 12, 6, 600, 1500
    model = model_of(rng, J, n, N)
    c = loads_of(rng, n_t, J)
    pts = rng.uniform(-0.1, 0.1, size=(N, 3))
    index = rng.integers(0, 4, N)
    sharp, patch = rng.uniform(size=N) < 0.05, rng.uniform(size=N) < 0.3
    places = pe.Places(pts, index, ("a", "b", "c", "d"), sharp, patch)
    sn = load_params().fatigue
    points_model = pe.subset(model, np.arange(3))
    picks = {"element_865_pin_region": 0, "element_834_shoe_plate": 1,
             "element_1354_max_shear": 2}
    r = pe.screen_link(model, points_model, picks, c, DT, places, sn, seed=2, batch=16)
    full = link_results(model, c, DT, pe.LOAD, {}, sn)
    return r, full, places, picks, model, c, sn


def test_the_screen_computes_only_part_of_the_nodes(screened):
    r, *_ = screened
    assert 0 < r.computed.sum() < len(r.computed)
    assert np.all(r.bound_dynamic[r.computed] >= r.peak_dynamic[r.computed])


def test_screened_places_and_hot_spots_are_those_of_every_node(screened):
    r, full, places, *_ = screened
    t = pe.link_table(r, places)
    for p, name in enumerate(places.names):
        sel = np.flatnonzero((places.index == p) & ~places.sharp)
        i = sel[np.argmax(full.peak_dynamic[sel])]
        row = t["places"][name]
        assert row["node"] == i
        assert row["peak_dynamic_Pa"] == pytest.approx(full.peak_dynamic[i], rel=SINGLE)
        assert row["peak_static_Pa"] == pytest.approx(full.peak_static[i], rel=SINGLE)
        assert row["largest_static_Pa"] == pytest.approx(full.peak_static[sel].max(),
                                                         rel=SINGLE)
    spots = hot_spots(places.points, full.peak_dynamic, ~places.clear)
    assert [s["node"] for s in t["hot_spots"]] == spots.tolist()


def test_screened_damage_is_that_of_every_node(screened):
    r, full, places, *_ = screened
    assert full.fatigue_dynamic[:, 0].max() > 0  # the case does damage
    off = ~places.sharp
    assert np.allclose(r.fatigue_dynamic[off, 0], full.fatigue_dynamic[off, 0], rtol=SINGLE,
                       atol=0)
    assert np.allclose(r.fatigue_static[off, 0], full.fatigue_static[off, 0], rtol=SINGLE,
                       atol=0)
    # what is not counted does no damage with the cut-off
    assert np.all(full.fatigue_dynamic[off & ~r.counted, 0] == 0)


def test_a_fatigue_share_counts_fewer_nodes_at_the_places_largest_damage(screened):
    """With a share, fewer nodes are counted; on this case each place's largest damage is
    still found (a measured property, not a bound: the test case's, stated)."""
    r, full, places, picks, model, c, sn = screened
    points_model = pe.subset(model, np.arange(3))
    part = pe.screen_link(model, points_model, picks, c, DT, places, sn, seed=2, batch=16,
                          fatigue_share=0.8)
    assert part.counted.sum() < r.counted.sum()
    t_full, t_part = pe.link_table(r, places), pe.link_table(part, places)
    for name, row in t_full["places"].items():
        assert t_part["places"][name]["damage_dynamic"] == pytest.approx(
            row["damage_dynamic"], rel=SINGLE)


def test_named_points_are_the_routes_own(screened):
    r, _, _, picks, model, c, _ = screened
    from trackchain.postproc.stress_routes import named_measures

    pm = pe.subset(model, np.arange(3))
    h = ls.route_stress(pm, "corrected", c, DT, pe.LOAD, model.n_modes)
    assert np.allclose(r.named_dynamic, named_measures(h.at([0, 1, 2]), picks).max(0),
                       rtol=1e-9)


def test_summary_names_the_most_damaged_places(screened):
    r, _, places, picks, *_ = screened
    t = pe.link_table(r, places)
    s = pe.summary({50: t, 51: t}, {50: (r.named_dynamic, r.named_static),
                                    51: (r.named_dynamic, r.named_static)},
                   tuple(picks), places)
    assert s["links"] == 2
    worst = s["most_damaged"][0]
    assert worst["where"] in places.names
    assert worst["damage_dynamic"] == max(row["damage_dynamic"]
                                          for row in t["places"].values())
    for name in picks:
        assert s["named"][name]["ratio_dynamic_static"]["n"] == 2
