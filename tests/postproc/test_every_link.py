"""Every link at every step (trackchain.postproc.every_link).

References: the every-step records route of the same run (pipeline.link_loads and
link_stress.load_components link by link, route_stress in double precision), the rainflow
package's count (fatigue.element_damage) and the statistics of numpy on the arrays listed.
"""

import dataclasses

import numpy as np
import pytest

from trackchain.fe_link.link import build_link
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.postproc import every_link as el
from trackchain.postproc import link_stress as ls
from trackchain.postproc.fatigue import link_damage
from trackchain.postproc.pipeline import element_picks
from trackchain.postproc.stress_routes import every_step_components, named_measures

# a short run recording at every step the chains' first and last links (their pins at the
# cut joints) and links 49-51, beside every link's streamed loads
P = with_changes(load_params(), simulation__record_links="23,49-51,64,65,106")
LINKS = (23, 49, 50, 51, 64, 65, 106)


@pytest.fixture(scope="module")
def rec():
    return run(P, t_end=0.06, progress=False).record


@pytest.fixture(scope="module")
def rec_bushing():
    """The same run on bushing pins (the cut a bushing too: joints 64 and 106)."""
    return run(with_changes(P, pins__model="bushing"), t_end=0.06, progress=False).record


@pytest.fixture(scope="module")
def model():
    fe = build_link(P.link, "paper")
    return ls.stress_model(fe, ls.STRESS_MODES["corrected"]), element_picks(fe)


@pytest.mark.parametrize("pins", ["revolute", "bushing"])
def test_streamed_loads_equal_the_every_step_records_route(pins, request, model):
    """With bushings the streamed loads and the records' both take the bushings' law from
    the state (the kernel of tests/model/test_bushing.py, which checks it against Exudyn's
    applied loads); the rest of the two routes is independent."""
    rec = request.getfixturevalue("rec" if pins == "revolute" else "rec_bushing")
    loads = rec.every_step_loads
    fe = model[0].fe
    assert loads.components.shape == (84, 33, len(rec.every_step.time))
    np.testing.assert_array_equal(loads.time, rec.every_step.time)
    for k in LINKS:
        c_rec, _, _ = every_step_components(rec, k, fe)
        c = el.expand(loads.components[list(loads.link_number).index(k)].T)
        scale = np.abs(c_rec).max(0)
        assert scale[18:30].max() > 1e3  # the pins carry load: the check can fail
        np.testing.assert_allclose(c, c_rec, rtol=0, atol=1e-12 * scale.max(), err_msg=str(k))


def test_streamed_stresses_equal_the_records_route_to_1e_9_of_the_peak(rec, model):
    """The must-show: a link's every-step stresses from the streamed loads against the
    every-step records' route (double precision both), named elements' histories and
    every element's peak; and the every-link route's single-precision element peaks within
    1e-6 of the largest peak."""
    m, picks = model
    loads = rec.every_step_loads
    dt = float(loads.time[1] - loads.time[0])
    for k in (23, 50, 106):
        c_rec, _, load = every_step_components(rec, k, m.fe)
        c = el.expand(loads.components[list(loads.link_number).index(k)].T)
        for route in ("corrected", "quasi_static"):
            h_rec = ls.route_stress(m, route, c_rec, dt, load)
            h = ls.route_stress(m, route, c, dt, load)
            peak = h_rec.peaks()
            np.testing.assert_allclose(h.peaks(), peak, rtol=0, atol=1e-9 * peak.max())
            a, b = (named_measures(x.at(list(picks.values())), picks) for x in (h, h_rec))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * b.max())
        r = el.link_results(m, c, dt, load, picks)
        pd = ls.route_stress(m, "corrected", c_rec, dt, load).peaks()
        ps = ls.route_stress(m, "quasi_static", c_rec, dt).peaks()
        np.testing.assert_allclose(r.peak_dynamic, pd, rtol=0, atol=1e-6 * pd.max())
        np.testing.assert_allclose(r.peak_static, ps, rtol=0, atol=1e-6 * ps.max())
        named = named_measures(ls.route_stress(m, "corrected", c_rec, dt, load).at(
            list(picks.values())), picks).max(0)
        np.testing.assert_allclose(r.named_dynamic, named, rtol=1e-12)


def test_every_link_fatigue_equals_the_rainflow_package_where_it_can_damage(rec, model):
    m, picks = model
    loads = rec.every_step_loads
    c = el.expand(loads.components[list(loads.link_number).index(50)].T)
    dt = P.simulation.dt
    peak = el.link_results(m, c, dt, "held", picks).peak_dynamic.max()
    # a cut-off at a third of the short run's largest peak: some elements can exceed it
    sn = dataclasses.replace(P.fatigue, cutoff_amplitude=peak / 3)
    r = el.link_results(m, c, dt, "held", picks, sn, dtype=np.float64)
    h = ls.route_stress(m, "corrected", c, dt, "held")
    hq = ls.route_stress(m, "quasi_static", c, dt)
    dyn, sta, _, _ = link_damage((h.coefficients, h.shapes), (hq.coefficients, hq.shapes), sn)
    counted = el.fatigue_candidates(r.peak_dynamic, r.peak_static, sn)
    assert 0 < counted.sum() < len(counted)
    for got, ref in ((r.fatigue_dynamic, dyn), (r.fatigue_static, sta)):
        # the damage above the cut-off: every element's, exactly (none outside the counted)
        np.testing.assert_allclose(got[:, 0], ref.damage, rtol=1e-10, atol=0)
        np.testing.assert_allclose(got[counted, 1], ref.damage_no_cutoff[counted],
                                   rtol=1e-10)
        np.testing.assert_allclose(got[counted, 2], ref.peak_amplitude[counted], rtol=1e-10)
        assert np.all(got[~counted] == 0)
        assert np.all(ref.peak_amplitude[~counted] <= sn.cutoff_amplitude)  # the bound


def test_every_link_summary_matches_its_arrays(rec, model):
    m, picks = model
    loads = rec.every_step_loads
    sel = [list(loads.link_number).index(k) for k in LINKS]
    ev = el.every_link(loads.components[sel], loads.time, LINKS, m, picks, "held", P.fatigue)
    s = el.every_link_summary(ev, 50)
    ratio = ev.named_dynamic / ev.named_static
    for j, name in enumerate(ev.names):
        d = s["named"][name]
        assert d["ratio_dynamic_static"]["median"] == pytest.approx(np.median(ratio[:, j]))
        assert d["ratio_dynamic_static"]["max"] == pytest.approx(ratio[:, j].max())
        assert d["static_not_conservative_share"] == pytest.approx(np.mean(ratio[:, j] > 1))
        assert d["reference_link"]["ratio_dynamic_static"] == pytest.approx(ratio[2, j])
        assert d["link_of_largest_dynamic"] == LINKS[int(np.argmax(ev.named_dynamic[:, j]))]
    top = s["fatigue"]["most_damaged"][0]
    li = LINKS.index(top["link"])
    assert top["damage_dynamic"] == ev.fatigue_dynamic[..., 0].max()
    assert ev.fatigue_dynamic[li, top["element"], 0] == top["damage_dynamic"]


@pytest.mark.parametrize("pins", ["revolute", "bushing"])
def test_the_runs_contact_points_carry_its_recorded_contact_loads(pins, request):
    """every_step_patches/ of a run against its every_step_loads/ (independent paths: the
    per-point forces turned to the link frame step by step, the sets' wrenches by the
    compiled compact kernel): the grouser points' forces sum to the ground set's force, and
    their moments about the centre of mass (at the contact model's points) to its moment;
    the rails' forces to the rails set's force (no side stop acts in this run) at the
    recorded stations; forces to single precision, moments to the prediction's rotation."""
    from trackchain.fe_link.mesh import ground_point_targets
    from trackchain.postproc.patch_loads import ground_point_forces, rail_contacts

    rec = request.getfixturevalue("rec" if pins == "revolute" else "rec_bushing")
    loads, pt = rec.every_step_loads, rec.every_step_patches
    assert pt.values.shape == (84, 37, len(loads.time)) and pt.values.dtype == np.float32
    np.testing.assert_array_equal(pt.time, loads.time)
    com = rec.info.link_center_of_mass_m
    arms = ground_point_targets(P.link.geometry) - com  # (9, 3) link frame
    v = np.moveaxis(pt.values, 1, -1).astype(float)  # (L, s, 37)
    c = np.moveaxis(loads.components, 1, -1)  # (L, s, 33)
    G = ground_point_forces(v)  # (L, s, 9, 3)
    scale = np.abs(c[..., 0:3]).max()
    assert scale > 5e3  # the ground carries the vehicle: the check can fail
    np.testing.assert_allclose(G.sum(2), c[..., 0:3], rtol=0, atol=1e-6 * scale)
    # the moments: the contact acts at the predicted state, its arm turned to the body
    # frame with the recorded state's rotation (they differ by the prediction's 1e-5 rad)
    np.testing.assert_allclose(np.cross(arms, G).sum(2), c[..., 3:6], rtol=0,
                               atol=1e-4 * scale * 0.2)
    x, spread, F = rail_contacts(v)
    assert np.abs(F).max() > 1e3 and spread.max() < 1e-6  # one wheel a rail at a time
    np.testing.assert_allclose(F.sum(2), c[..., 6:9], rtol=0, atol=1e-6 * np.abs(F).max())
    g = P.link.geometry
    p = np.stack([x, np.full_like(x, g.rail_top), np.broadcast_to(
        [-g.rail_center_z, g.rail_center_z], x.shape)], -1) - com
    np.testing.assert_allclose(np.cross(p, F).sum(2), c[..., 9:12], rtol=0,
                               atol=1e-4 * np.abs(F).max() * 0.2)  # (0.2 m: the arms)
