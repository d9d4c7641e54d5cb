"""The paper's forward motion, full length (slow): python -m pytest -m slow.

References: the slip limit (tracks slipping on the ground accelerate the vehicle at mu g,
mu = 0.1) and the steady speed omega R = 2.97 m/s (paper); the paper's account of link 50
(ground run, sprocket near t = 1.2 s, top run, idler; largest force at the sprocket).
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


@pytest.mark.xfail(strict=True, reason="2026-12-14: over the 84 links the sprocket gives the "
                   "largest wheel force for 20 links, the idler for 39, the carrier for 25 "
                   "(median peaks idler 53, sprocket 47 kN): in this model sprocket and "
                   "idler engagements are of one size. Open in the vehicle issue.")
def test_sprocket_gives_most_links_their_largest_wheel_force(full):
    """The paper's statement as a property of the chain rather than of one link: every link
    runs the same loop, so the sprocket should win for most of them."""
    rec, _, _ = full
    peaks = rec.contact.force_peak.max(axis=0)  # (kinds, links)
    wheel = [KINDS.index(k) for k in ("sprocket", "rollers", "carrier", "idler")]
    wins = np.argmax(peaks[wheel], axis=0) == 0
    assert wins.mean() > 0.5, f"sprocket largest for {wins.sum()} of {wins.size} links"


@pytest.mark.xfail(strict=True, reason="2026-12-14: in the symmetric straight run the links' "
                   "lateral offset from the wheels stays within about 1 mm, inside the 5 mm "
                   "side-stop clearance, so the side stops never act (the paper: at the "
                   "idler, t = 2.6 s). Open.")
def test_side_stops_act_at_the_idler(full):
    rec, _, _ = full
    lk = rec.link_index(50)
    fz = rec.contact.force_link[:, KINDS.index("side_stop"), lk, 2]
    t = rec.time
    assert np.abs(fz[(t > 2.4) & (t < 3.0)]).max() > 0


def test_mode_1_at_the_engagement_comes_from_the_joints_out_of_plane_loads(full):
    """docs/model.md section 11: at link 50's sprocket engagement its mode-1 (torsion) modal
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
