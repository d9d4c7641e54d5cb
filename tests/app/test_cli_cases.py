"""`trackchain simulate --case` and the main job script's `--case` (docs/cli.md)."""

import json

import pytest

from trackchain.app.cli import main
from trackchain.io.results import read_results


def test_simulate_a_case_records_it(tmp_path, capsys):
    out = tmp_path / "turn"
    assert main(["simulate", "--case", "turning", "--t-end", "0.01", "--out", str(out),
                 "--no-progress"]) == 0
    rec = read_results(out / "results.h5")
    assert rec.params.case.name == "turning"
    s = json.loads((out / "summary.json").read_text())
    assert s["case"]["name"] == "turning"
    assert s["case"]["sprocket_speeds_radps"] == {"right": 10.0, "left": 5.0}


@pytest.mark.parametrize("toml, message", [
    ('[case]\nname = "bump"\n[case.bump]\nheight = 0.12\n',
     "case.bump.height = 0.12: a bump higher than the lower rollers can climb"),
    ('[case.turning]\nleft_speed = 9.8\n',
     "case.turning.left_speed / case.turning.right_speed = 9.8 / 10.0"),
    ('[case]\nname = "uphill"\n', "case.name = 'uphill': must be one of"),
])
def test_bad_case_parameters_exit_2_naming_them(tmp_path, capsys, toml, message):
    cfg = tmp_path / "p.toml"
    cfg.write_text(toml)
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--t-end", "0.01", "--out", str(out),
                 "--no-progress"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()  # refused before anything was written


def test_unknown_case_option_is_refused(capsys):
    with pytest.raises(SystemExit) as err:
        main(["simulate", "--case", "slalom"])
    assert err.value.code == 2
    assert "invalid choice: 'slalom'" in capsys.readouterr().err
