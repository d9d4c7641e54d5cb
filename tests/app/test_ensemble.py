"""`trackchain reproduce --ensemble N` (trackchain.app.ensemble, postproc.ensemble).

References: the per-run values the report and ensemble.json list (numpy's statistics of
them), and the run records of the members (a member's values computed again in-process).
"""

import json
import re

import numpy as np
import pytest

from trackchain.app.cli import main
from trackchain.app.ensemble import check_runs, member_job
from trackchain.params import ParameterError, load_params


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    out = tmp_path_factory.mktemp("ens") / "three"
    assert main(["reproduce", "--quick", "--ensemble", "3", "--workers", "2", "--out",
                 str(out), "--no-progress"]) == 0
    return out


def test_the_reported_spread_is_that_of_the_per_run_values(three):
    ens = json.loads((three / "ensemble.json").read_text())
    assert ens["runs"] == 3 and ens["used"] == 3 and ens["seeds"] == [0, 1, 2]
    assert not ens["failed"]
    md = (three / "report.md").read_text()
    assert "## An ensemble of 3 runs" in md
    ref = ens["members"][0]["values"]["links"].index(50)
    for name, q in ens["named"].items():
        per_run = [m["values"]["named"][name]["ratio"] for m in ens["members"]]
        link50 = [r[ref] for r in per_run]
        assert q["ratio"]["per_run_reference_link"] == link50
        assert q["ratio"]["reference_link"]["median"] == pytest.approx(np.median(link50))
        assert q["ratio"]["reference_link"]["max"] == pytest.approx(max(link50))
        medians = [np.median(r) for r in per_run]
        assert q["ratio"]["per_run_median_over_links"] == pytest.approx(medians)
        assert q["ratio"]["pooled"]["median"] == pytest.approx(np.median(per_run))
        label = name.replace("element_", "element ").replace("_", " ")
        row = re.search(rf"\| {label}: link 50's dynamic/static ratio[^|]*\| [^|]*\| "
                        r"([\d.]+) \(([\d.]+)-([\d.]+)\)[^\n]*per run: ([\d., ]+);", md)
        assert row, name
        assert float(row.group(1)) == pytest.approx(np.median(link50), abs=0.006)
        assert [float(x) for x in row.group(4).split(",")] == pytest.approx(link50, abs=0.006)
    assert (three / "figures" / "ensemble_ratios.png").stat().st_size > 0
    assert (three / "figures" / "ensemble_ranking.png").stat().st_size > 0


def test_a_member_is_the_perturbed_run_it_names(three):
    """Member 1's values computed again in this process from the same perturbed run."""
    ens = json.loads((three / "ensemble.json").read_text())
    from trackchain.app.jobs import QUICK_T_END, checked_params

    params = checked_params(load_params(), QUICK_T_END, None)
    again = member_job(params, 1)
    assert again["completed"]
    got = ens["members"][1]["values"]["named"]
    for name, v in again["values"]["named"].items():
        np.testing.assert_allclose(got[name]["dynamic_Pa"], v["dynamic_Pa"], rtol=1e-12)


def test_a_failed_member_is_reported_and_left_out(monkeypatch):
    from trackchain.model import simulate
    from trackchain.postproc.ensemble import ensemble_summary

    def boom(*args, **kwargs):
        raise RuntimeError("solver diverged at t = 0.012 s")

    monkeypatch.setattr(simulate, "run", boom)
    failed = member_job(load_params(), 3)
    assert not failed["completed"] and "diverged at t = 0.012 s" in failed["message"]
    good = {"seed": 0, "completed": True, "wall_s": 1.0, "values": {
        "links": [49, 50], "named": {"e": {"dynamic_Pa": [2.0, 3.0], "static_Pa": [1.0, 2.0],
                                           "ratio": [2.0, 1.5]}},
        "ranking": {"largest_wheel_kind": {"sprocket": 2}}, "chassis_speed_mps": 2.9}}
    s = ensemble_summary([good, failed], 50)
    assert s["used"] == 1 and s["seeds"] == [0]
    assert s["failed"] == [{"seed": 3, "message": failed["message"]}]
    assert s["named"]["e"]["ratio"]["per_run_reference_link"] == [1.5]
    from trackchain.app.report import ensemble_table

    t = ensemble_table({**s, "runs": 2})
    assert "seed 3: RuntimeError: solver diverged" in t.note


@pytest.mark.parametrize("bad", [0, -1, 65, 2.5, True])
def test_bad_ensemble_sizes_are_refused_naming_the_option(bad):
    with pytest.raises(ParameterError, match="ensemble"):
        check_runs(bad)


def test_reproduce_refuses_a_bad_ensemble_before_any_work(tmp_path, capsys):
    assert main(["reproduce", "--quick", "--ensemble", "0", "--out", str(tmp_path / "x"),
                 "--no-progress"]) == 2
    assert "ensemble = 0" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
