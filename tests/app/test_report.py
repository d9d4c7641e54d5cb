"""The paper-reproduction report (trackchain.app.report, `trackchain reproduce`).

References: the paper's numbers (trackchain/data/paper_reference.json); each verdict against
its stated tolerance, on hand-made inputs either side of it; the HTML readable offline (every
figure embedded, no link to a file)."""

import json
import re

import pytest

from trackchain.app.cli import main
from trackchain.app.report import (
    TOL_SPEED,
    build_report,
    table1,
    to_html,
    to_markdown,
    vehicle_table,
)
from trackchain.fe_link.link import paper_reference

PAPER = paper_reference()


def _summary(v=2.95, t95=3.0, acc=0.98, onsets=None, t_end=3.5):
    return {"t_end": t_end, "final_chassis_velocity_mps": v, "steady_speed_mps": 2.969,
            "slip_limit_mu_g_mps2": 0.981, "time_to_95pct_s": t95,
            "acceleration_phase_mps2": acc, "reference_link": 50,
            "case": {"reference_link_contact_onsets_s": onsets or {
                "sprocket": [1.19], "idler": [0.001, 2.49]}, "side_stops": {}}}


def _verdicts(table):
    return {r.quantity: r.verdict for r in table.rows}


@pytest.mark.parametrize("v, verdict", [(2.97 * (1 - TOL_SPEED) + 1e-3, "agrees"),
                                        (2.97 * (1 - TOL_SPEED) - 1e-3, "differs")])
def test_speed_verdict_follows_its_tolerance(v, verdict):
    assert _verdicts(vehicle_table(_summary(v=v), PAPER["vehicle"]))[
        "chassis speed at 3.5 s"] == verdict


def test_idler_instant_is_the_engagement_after_the_sprocket():
    """Link 50 starts on the idler arc: its t = 0 contact is not the paper's 2.4 s one."""
    rows = {r.quantity: r for r in vehicle_table(_summary(), PAPER["vehicle"]).rows}
    assert rows["link 50 meets the idler"].ours == "2.49 s"
    assert rows["link 50 meets the idler"].verdict == "agrees"
    short = {r.quantity: r for r in vehicle_table(
        _summary(onsets={"sprocket": [], "idler": [0.001]}), PAPER["vehicle"]).rows}
    assert short["link 50 meets the idler"].ours == "not in this run"
    assert short["link 50 meets the sprocket"].verdict == "differs"


def test_table1_marks_a_frequency_beyond_ten_percent():
    ref = PAPER["table1_link_natural_frequencies_hz"]
    modes = {"mesh": "paper", "n_elements": 1488, "kinds": ["torsion", "bending-x"],
             "consistent_hz": [ref["consistent_mass"][0] * 1.05,
                               ref["consistent_mass"][1] * 1.12],
             "lumped_hz": ref["lumped_mass"][:2], "table1_consistent_hz": ref[
                 "consistent_mass"], "table1_lumped_hz": ref["lumped_mass"]}
    assert [r.verdict for r in table1(modes).rows] == ["agrees", "differs"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "quick"
    assert main(["reproduce", "--quick", "--ensemble", "1", "--out", str(out),
                 "--no-progress"]) == 0
    return out


TITLES = ["Model size", "Table I", "Table II", "The forward motion", "Contact forces",
          "Dynamic versus static stress", "Modal forces by origin", "Fatigue damage",
          "Every link of this run", "Provenance", "Figures"]


def test_reproduce_quick_writes_every_table(quick):
    md = (quick / "report.md").read_text()
    for title in TITLES:
        assert re.search(rf"^## {re.escape(title)}", md, re.M), title
    assert "QUICK RUN" in md
    for key in ("run id", "exudyn", "trackchain", "parameters", "wall simulate"):
        assert f"| {key} |" in md
    s = json.loads((quick / "summary.json").read_text())
    assert s["run_id"] in md
    # every figure the run drew is in the report, Fig. 12/13 of the link's modes too
    figs = sorted(p.name for p in (quick / "figures").glob("*.png"))
    assert {"fig12_mesh.png", "fig13_modes.png", "fig06_chassis_velocity.png"} <= set(figs)
    for name in figs:
        assert f"(figures/{name})" in md
    # a single run (--ensemble 1): no ensemble, the figures say which run they show
    assert not (quick / "ensemble.json").exists() and "## An ensemble" not in md
    assert "fig20a rear joint reaction (the unperturbed run, seed 0" in md


def test_reproduce_html_is_self_contained(quick):
    page = (quick / "report.html").read_text()
    n_figs = len(list((quick / "figures").glob("*.png")))
    assert page.count("src='data:image/png;base64,") == n_figs
    assert "src='figures" not in page and "href=" not in page
    for title in TITLES:
        assert f"<h2>{title}" in page


def test_reproduce_refuses_an_existing_folder(quick, capsys):
    assert main(["reproduce", "--quick", "--out", str(quick), "--no-progress"]) == 2
    assert "pass --force" in capsys.readouterr().err


def test_report_counts_and_renderings_agree():
    post = {"link": 50, "forcing": "every_step", "damping_ratio": [0.002] * 10,
            "elements": {"element_865_pin_region": {
                "measure": "von_mises", "peak_dynamic_Pa": 2e7, "peak_static_Pa": 1e7,
                "ratio_dynamic_static": 2.0}},
            "modal_force_share": {"contact": 0.3, "joints": 0.69, "centrifugal": 0.01,
                                  "inertia": 0.0, "gravity": 0.0}}
    ref = PAPER["table1_link_natural_frequencies_hz"]
    modes = {"mesh": "paper", "n_elements": 1488, "kinds": ["torsion"] * 10,
             "consistent_hz": ref["consistent_mass"], "lumped_hz": ref["lumped_mass"],
             "table1_consistent_hz": ref["consistent_mass"],
             "table1_lumped_hz": ref["lumped_mass"]}
    counts = {"bodies": 106, "revolute_joints": 102, "constraint_equations": 510,
              "ground_constraints": 6, "dof": 120}
    rep = build_report(_summary(), post, modes, counts, PAPER, {"run id": "x"}, [])
    c = rep.counts()
    md, page = to_markdown(rep), to_html(rep)
    assert md.count("**agrees**") == c["agrees"] and md.count("**differs**") == c["differs"]
    assert page.count("<tr class='agrees'>") == c["agrees"]
    assert c["agrees"] >= 5 + 10 + 3  # counts, Table I, speed / t95 / acceleration


def test_counts_table_with_bushing_pins_reports_what_differs_by_design():
    """With bushing pins the joint counts differ from the paper's on purpose: reported, not
    'differs', with the reason; the bodies still agree."""
    from trackchain.app.report import counts_table

    counts = {"pins": "bushing", "bodies": 106, "revolute_joints": 20, "pin_bushings": 84,
              "constraint_equations": 100, "ground_constraints": 6, "dof": 530}
    t = counts_table(counts, PAPER["vehicle"])
    verdict = {r.quantity: r.verdict for r in t.rows}
    assert verdict["bodies"] == "agrees" and verdict["ground constraints"] == "agrees"
    for q in ("revolute joints", "joint constraint equations", "degrees of freedom",
              "pin bushings"):
        assert verdict[q] == "reported", q
    assert "differs" not in verdict.values()
    assert next(r for r in t.rows if r.quantity == "revolute joints").ours == "20"
