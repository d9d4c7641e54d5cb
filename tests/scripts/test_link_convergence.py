"""scripts/link_convergence.py run small: the coarse mesh refined once, three modes."""

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "link_convergence.py"


def load():
    spec = importlib.util.spec_from_file_location("link_convergence", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_link_convergence_small(tmp_path, capsys):
    out = tmp_path / "conv.json"
    assert load().main(["--mesh", "coarse", "--levels", "1", "--modes", "3",
                        "--standard-levels", "1", "--out", str(out)]) == 0
    data = json.loads(out.read_text())  # strict JSON: no NaN
    assert data["mesh"] == "coarse" and data["n_modes"] == 3 and data["wall_s"] > 0
    for form in ("incompatible", "standard"):
        study = data[form]
        assert study["formulation"] == form
        assert [lv["n_elements"] for lv in study["levels"]] == [1048, 8 * 1048]
        F = study["frequencies_hz"]
        assert len(F) == 2 and len(F[0]) == 3
        assert all(f1 < f0 for f0, f1 in zip(F[0], F[1]))  # softer when refined
        for lv in study["levels"]:
            assert lv["n_dofs"] == 3 * lv["n_nodes"] and lv["solve_s"] > 0
            assert min(lv["mac_to_previous_level"]) > 0.9
        assert abs(study["levels"][1]["volume_m3"] / study["levels"][0]["volume_m3"] - 1) < 1e-12
        assert "fit" not in study  # two levels: no three-level fit
    # the standard brick is stiffer than the incompatible one on the same mesh
    assert all(s > i for s, i in zip(data["standard"]["frequencies_hz"][0],
                                     data["incompatible"]["frequencies_hz"][0]))
    printed = capsys.readouterr().out
    assert "incompatible (coarse mesh)" in printed and "written:" in printed


def test_link_convergence_bad_input_exits_2(tmp_path, capsys):
    assert load().main(["--mesh", "huge", "--out", str(tmp_path / "x.json")]) == 2
    assert "mesh = 'huge'" in capsys.readouterr().err
    assert load().main(["--levels", "7", "--out", str(tmp_path / "x.json")]) == 2
    assert not (tmp_path / "x.json").exists()
