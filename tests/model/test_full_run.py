"""The paper's forward motion, full length (slow): python -m pytest -m slow.

References: the slip limit (tracks slipping on the ground accelerate the vehicle at mu g,
mu = 0.1) and the steady speed omega R = 2.97 m/s (paper); the paper's account of link 50
(ground run, sprocket near t = 1.2 s, top run, idler). The paper's "largest force at the
sprocket" and its side stops acting at the idler are compared as findings, not targets.
"""

import numpy as np
import pytest

from trackchain.model.simulate import run
from trackchain.params import load_params
from trackchain.postproc.run_summary import joint_residual, run_summary
from trackchain.topology import CONTACT_KINDS as KINDS

pytestmark = pytest.mark.slow
P = load_params()


@pytest.fixture(scope="module")
def full():
    res = run(P, progress=False)
    return res.record, res, run_summary(res.record, res.steps, res.wall_split())


def test_completes_and_approaches_the_steady_speed(full):
    _, res, s = full
    assert res.completed, res.message
    assert s["final_chassis_velocity_mps"] > 0.95 * s["steady_speed_mps"]
    assert s["time_to_95pct_s"] is not None


def test_acceleration_phase_is_slip_limited(full):
    _, _, s = full
    assert s["acceleration_phase_mps2"] == pytest.approx(s["slip_limit_mu_g_mps2"], rel=0.05)


def test_joints_hold_along_the_run(full):
    rec, _, _ = full
    assert joint_residual(rec).max() < 1e-6


def test_link_50_travels_the_loop(full):
    rec, _, _ = full
    t = rec.time
    i50, ch = rec.body_row(50), rec.body_row(2)
    y = rec.bodies.position[:, i50, 1]
    x_rel = rec.bodies.position[:, i50, 0] - rec.bodies.position[:, ch, 0]
    from trackchain.model.layout import build_layout

    lay = build_layout(P)
    on_ground = y < 0.06
    on_top = y > 0.5
    assert on_ground[(t > 0.5) & (t < 1.0)].all()  # ground run
    assert on_top[(t > 1.7) & (t < 2.3)].all()  # top run
    assert on_ground[t > 3.0].all()  # back on the ground after the idler
    # it passes the sprocket (rear) and the idler (front)
    assert x_rel.min() < lay.sprocket[0] - lay.chassis[0] + 0.05
    assert x_rel.max() > lay.idler[0] - lay.chassis[0] - 0.05
    # sprocket engagement near t = 1.2 s (paper)
    k = KINDS.index("sprocket")
    lk = rec.link_index(50)
    fs = np.linalg.norm(rec.contact.force_global[:, k, lk], axis=-1)
    assert 1.0 < t[np.argmax(fs > 0)] < 1.4


def test_link_50s_contact_peaks_are_reported(full):
    """The paper's "largest contact force on link 50 comes from the sprocket" is a finding to
    report, not a target (the impact peaks are chaotic: runs that differ by round-off in the
    drive's time rank them differently). The summary reports, for each kind link 50 meets,
    its peak over every step and when; the side stops stay idle in the straight run."""
    _, _, s = full
    peaks = s["reference_link_peak_contact_force"]
    for kind in ("sprocket", "rollers", "carrier", "idler", "ground"):
        assert peaks[kind]["force_N"] > 5e3 and 0 < peaks[kind]["time_s"] <= s["t_end"], kind
    assert 1.0 < peaks["sprocket"]["time_s"] < 1.5  # the engagement after 1.2 s


def test_contact_ranking_is_reported_as_a_distribution_over_the_links(full):
    """Which wheel loads a link hardest is a finding, not a target: the impacts are chaotic
    (scripts/ensemble.py: runs perturbed by 1e-9 m rank them differently), so summary.json
    reports the distribution over the 84 links: per kind the median and 90th percentile of
    the per-link peaks, and how many links each wheel kind loads hardest (an ensemble of 5
    runs: the idler for 40-49 links, the carrier for 16-30, the sprocket for 12-21; median
    peaks idler 53-57, sprocket 44-49, carrier 41-47 kN: in this model sprocket, carrier and
    idler engagements are of one size, and no run ranks the sprocket first)."""
    from trackchain.postproc.ranking import WHEEL_CONTACTS, contact_ranking

    rec, _, s = full
    r = s["contact_ranking"]
    assert r["links"] == 84 and set(r["per_kind"]) == set(KINDS)
    assert set(r["largest_wheel_kind"]) == {*WHEEL_CONTACTS, "none"}
    counts = r["largest_wheel_kind"]
    assert sum(counts.values()) == 84 and counts["none"] == 0  # every link meets the wheels
    for kind in (*WHEEL_CONTACTS, "ground"):
        k = r["per_kind"][kind]
        assert 0 < k["median_N"] <= k["p90_N"] <= k["max_N"], kind
    # the numbers are the record's, and link 50's entry is its peaks
    assert r == contact_ranking(rec.contact.force_peak, rec.kinds,
                                link_numbers=rec.contact.link_number, reference_link=50)
    ref = s["reference_link_peak_contact_force"]
    assert r["reference_link"]["peak_N"] == {k: v["force_N"] for k, v in ref.items()}


def test_side_stops_stay_idle_in_the_straight_run(full):
    """A finding, stated as such (the paper has the side stops act at the idler, t = 2.6 s):
    in the symmetric straight run every link's lateral offset from its chain's wheels stays
    inside the side stops' 5 mm clearance (2026-12-14: within about 1 mm), so the side stops
    never act on any link."""
    from trackchain.kinematics import rotation_from_ep

    rec, _, s = full
    clearance = P.contact.side_stop.clearance
    com = np.asarray(rec.info.link_center_of_mass_m)
    top = rec.topology
    worst = 0.0
    for side in ("right", "left"):
        li = [rec.body_row(b) for b in top.links(side)]
        wi = [rec.body_row(b) for b in top.side_wheels(side)]
        A = rotation_from_ep(rec.bodies.euler_parameters[:, li])  # (n, links, 3, 3)
        origin = rec.bodies.position[:, li] - A @ com  # the link frames' origins
        rel = origin[:, :, None] - rec.bodies.position[:, None, wi]  # (n, links, wheels, 3)
        z = np.einsum("tli,tlwi->tlw", A[..., 2], rel)  # along each link's pin axis
        worst = max(worst, float(np.abs(z).max()))
    assert worst < clearance, f"lateral offset {worst * 1e3:.2f} mm"
    assert rec.contact.force_peak[:, KINDS.index("side_stop")].max() == 0
    assert not rec.contact.force_global[:, KINDS.index("side_stop")].any()
    assert s["contact_ranking"]["per_kind"]["side_stop"]["links_in_contact"] == 0


def test_mode_1_at_the_engagement_comes_from_the_joints_out_of_plane_loads(full):
    """docs/link-stress.md section 11: at link 50's sprocket engagement its mode-1 (torsion) modal
    force comes from the joints, not from the sprocket (zero by symmetry) nor any contact;
    the joints' out-of-plane loads (the orientation multipliers) have grown from round-off
    as the chains' mirror symmetry broke."""
    from trackchain.postproc.pipeline import postprocess_link

    rec, _, _ = full
    post = postprocess_link(rec, 50, 3)
    t = post.time
    w = (t > 1.15) & (t < 1.45)
    q = post.modal_forces
    joints = np.abs(q["joints"][w, 0]).max()
    assert np.abs(q["contact"][w, 0]).max() < 0.05 * joints
    # the sprocket's: zero for the symmetric vehicle (tests/postproc/test_mode1.py); here the
    # link's slight tilt against the sprocket gives it 3e-6 of its mode-2 modal force
    assert np.abs(q["contact_sprocket"][w, 0]).max() < 1e-4 * np.abs(
        q["contact_sprocket"][w, 1]).max()
    lam = rec.joints.multipliers[:, [rec.joint_index(k)
                                     for k in rec.topology.link_joints("right")], 3:]
    m = np.abs(lam).max(axis=(1, 2))
    tt = rec.time
    assert m[(tt > 0.4) & (tt < 0.5)].max() < 1e-2  # N m: the chains still symmetric
    assert m[(tt > 1.0) & (tt < 1.5)].max() > 10.0


def test_stress_routes_against_the_full_fe_reference(full):
    """docs/link-stress.md section 13 on the paper run: the full-FE reference (every mode of the
    paper mesh) is converged in the sense that 800 modes and the static rest move the named
    peaks by < 0.5 %; the corrected route (80 modes) is within 5 % of it at the named
    elements and at the median over the stressed elements, and converges in the mode
    count; the paper's ten-mode route misses a fifth of the pin region's peak."""
    from trackchain.postproc.stress_routes import stress_routes

    rec, _, _ = full
    s = stress_routes(rec, 50, counts=(10, 40, 80), convergence_counts=(800,)).summary
    assert all(abs(e) < 0.005 for e in s["reference"]["fewer_modes"][800]["named_error"]
               .values())
    r = s["routes"]
    for e in r["corrected_80"]["named_error"].values():
        assert abs(e) < 0.05
    assert abs(r["corrected_80"]["over_elements"]["median"] - 1) < 0.05
    worst = {n: max(abs(e) for e in r[f"corrected_{n}"]["named_error"].values())
             for n in (10, 40, 80)}
    assert worst[80] < worst[10] and worst[40] < worst[10]
    assert r["modal_10"]["named_error"]["element_865_pin_region"] < -0.15
    assert s["static"]["sigma_qs_over_paper_static"]["element_865_pin_region"] > 1.5
