"""The coupled (ffrf) vehicle, full length (slow): python -m pytest -m slow.

References: the rigid vehicle's run of the same case (the decoupled route: the paper's
assumption is that the links' deformation does not change the vehicle's motion), the slip
limit mu g and the steady speed omega R of the forward motion, and the pins' holding (the
joint equations, with the bores' elastic displacement).
"""

import json

import numpy as np
import pytest

from tests.scripts.test_scripts import load
from trackchain.io.results import read_results
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.postproc.run_summary import joint_residual, run_summary

pytestmark = pytest.mark.slow
P = load_params()


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    """scripts/compare_coupled.py over the whole 3.5 s: rigid, links 45-55 flexible,
    baseline."""
    out = tmp_path_factory.mktemp("compare")
    assert load("compare_coupled").main(["--out", str(out), "--no-progress"]) == 0
    return out, json.loads((out / "compare.json").read_text())


def test_links_45_55_flexible_leave_the_vehicle_motion_as_the_rigid_one(compared):
    """The decoupling assumption at the vehicle's level: the chassis' speed history stays
    within 1 % of the rigid run's peak (measured 2026-12-16: see docs/findings.md)."""
    out, c = compared
    cpl = c["coupled_vs_decoupled"]
    assert abs(cpl["chassis_velocity_x"]["peak_diff_pct"]) < 1.0
    assert cpl["chassis_velocity_x"]["rms_diff_pct"] < 1.0
    rec = read_results(out / "ffrf" / "results.h5")
    assert rec.info.completed
    assert joint_residual(rec).max() < 1e-8


def test_coupled_stresses_are_reported_beside_the_decoupled(compared):
    out, c = compared
    s = json.loads((out / "ffrf" / "postproc_summary.json").read_text())
    for e in s["coupled"]["elements"].values():
        assert np.isfinite(e["peak_coupled_Pa"]) and e["peak_coupled_Pa"] > 0
        assert e["peak_decoupled_dynamic_Pa"] > 0
    assert set(c["coupled_vs_decoupled"]["elements"]) == set(s["coupled"]["elements"])


def test_all_84_flexible_links_run_the_forward_motion():
    """All links flexible, 3.5 s: completes, accelerates at the slip limit (within 5 %:
    measured 0.981 m/s^2) and ends within 1 % of the rigid vehicle's speed (measured
    2026-12-16: 2.945 against 2.943 m/s; a change of the rigid run's Newton tolerance moves
    it by 0.3-0.7 %; at spectral radius 0.8 instead of [links] spectral_radius = 0.6 the
    links' weak instability slowed the vehicle to 2.884 m/s); the pins hold with the bores'
    elastic displacement (measured 1.2e-8 m)."""
    res = run(with_changes(P, links__model="ffrf", links__flexible="all"), progress=False)
    assert res.completed, res.message
    s = run_summary(res.record, res.steps, res.wall_split())
    rigid = run_summary(*(lambda r: (r.record, r.steps, r.wall_split()))(run(P, progress=False)))
    assert s["final_chassis_velocity_mps"] == pytest.approx(
        rigid["final_chassis_velocity_mps"], rel=0.01)
    assert s["acceleration_phase_mps2"] == pytest.approx(s["slip_limit_mu_g_mps2"], rel=0.05)
    assert joint_residual(res.record).max() < 1e-7
    assert res.record.flexible.modal_coordinates.shape[1:] == (84, 22)


def test_a_standing_vehicle_with_flexible_links_comes_to_rest():
    """The drive held at zero: the links' elastic vibration of the settling must decay, not
    grow (reference: a passive structure on passive contacts comes to rest). At
    generalized-alpha's spectral radius 0.8 the explicit contact let the antisymmetric modes
    grow from 6e-7 to 8e-5 kg^0.5 m within 0.3 s (h/2 did not cure it); at [links]
    spectral_radius = 0.6 they stay at 6e-7 (measured 2026-12-16)."""
    p = with_changes(P, links__model="ffrf", links__flexible="45-55", drive__speed=0.0)
    rec = run(p, t_end=0.4, progress=False).record
    fx = rec.flexible
    t, q = fx.time, fx.free_modal_coordinates[..., [0, 2]]  # the antisymmetric modes 1, 3

    def rms(a, b):
        sel = (t >= a) & (t < b)
        return np.sqrt((q[sel] ** 2).mean(0)).max()

    assert rms(0.3, 0.4) < 2 * rms(0.0, 0.1)


def test_coupled_link_50_at_the_fine_step_is_within_10pct_of_its_own_reference(tmp_path):
    """Issue 19's coupled route (docs/flexible.md, "Coupled runs against the reference of
    their own loads"): links 45-55 flexible with 40 free-free modes and the attachment
    vectors, elastic contact gaps, a fortieth of the vehicle's step, t <= 0.45 s (link 50's
    first peak group at 0.39-0.41 s inside; about an hour on 2 cores). Reference: the
    full-FE response (400 modes and the static rest) to the same run's every-step loads of
    link 50 as the run applies them (the pin reactions on the joint markers' interface nodes).
    The coupled peaks of the three named elements are within 10 % of it (measured 2026-12-21:
    -0.1 / -8.9 / -5.4 %; the whole-bore spreading adds +17.6 % at the pin region), the
    reference is converged in its mode count (half the modes within 1 %) and the first ten
    free-free modes within 3 % of their exact response (no numerical damping of the
    modes)."""
    from trackchain.io.results import write_results
    from trackchain.postproc.coupled_stress import coupled_routes

    p = with_changes(P, links__model="ffrf", links__flexible="45-55", links__free_modes=40,
                     links__contact_gaps="elastic", simulation__record_links="49-51")
    res = run(p, t_end=0.45, dt=6.25e-6, progress=False)
    assert res.completed, res.message
    write_results(tmp_path / "results.h5", res.record)
    s = coupled_routes(read_results(tmp_path / "results.h5"), 50).summary
    # the reference of the loads as the coupled run applies them (pin reactions on the joint
    # markers' interface nodes); the whole-bore spreading moves the pin region (Saint-Venant)
    assert all(abs(e) < 10 for e in s["coupled_vs_reference_interface_pct"].values())
    assert all(abs(e) < 1 for e in s["reference_half_modes_pct"].values())
    assert all(abs(e) < 3 for e in s["free_part_vs_ten_modes_exact_pct"].values())
