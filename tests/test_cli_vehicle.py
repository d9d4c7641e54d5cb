"""`trackchain info`, `simulate` and `figures` (INTERFACE.md): fields, files, exit codes."""

import json

import h5py
import pytest

from trackchain.cli import main
from trackchain.io.results import read_results


def test_info_json(capsys):
    assert main(["info", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    for key, value in {"bodies": 106, "revolute_joints": 102, "constraint_equations": 510,
                       "ground_constraints": 6, "dof": 120, "links_per_chain": 42,
                       "links": "rigid"}.items():
        assert c[key] == value
    assert c["ode2_coordinates"] == 735


def test_info_refuses_ffrf(capsys):
    assert main(["info", "--links", "ffrf"]) == 2
    assert "links = 'ffrf'" in capsys.readouterr().err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    assert main(["simulate", "--t-end", "0.01", "--out", str(out), "--no-progress"]) == 0
    return out


def test_simulate_writes_results_and_summary(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    for key in ("t_end", "steps", "wall_s", "links", "final_chassis_velocity_mps",
                "max_constraint_residual"):
        assert key in s
    assert s["max_constraint_residual"] < 1e-8
    r = read_results(run_dir / "results.h5")
    assert r.bodies.position.shape[1:] == (105, 3)
    assert list(r.bodies.number) == list(range(2, 107))
    assert r.info.completed


def test_figures(run_dir, capsys):
    assert main(["figures", str(run_dir)]) == 0
    assert len(list((run_dir / "figures").glob("fig*.png"))) == 8
    assert main(["figures", str(run_dir), "--link", "12"]) == 2
    assert "link = 12" in capsys.readouterr().err


def test_results_of_another_format_refused(tmp_path, capsys):
    with h5py.File(tmp_path / "results.h5", "w") as f:
        f.attrs["format"] = "something-else"
    assert main(["figures", str(tmp_path)]) == 2
    assert "not a trackchain-results file" in capsys.readouterr().err


def test_simulate_bad_input_exit_2(tmp_path, capsys):
    assert main(["simulate", "--dt", "-1", "--out", str(tmp_path)]) == 2
    assert "simulation.dt" in capsys.readouterr().err
    assert not (tmp_path / "results.h5").exists()


def test_failed_run_exits_1_and_keeps_its_results(tmp_path, capsys):
    from trackchain.params import default_config_path

    cfg = tmp_path / "stiff.toml"
    cfg.write_text(default_config_path().read_text().replace(
        "stiffness = 1e7             # N/m (chosen)", "stiffness = 1e12            # N/m")
        .replace("damping = 5e3               # N s/m (chosen)", "damping = 0.0"))
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--t-end", "0.05", "--dt", "1e-3",
                 "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "t = " in err and "likely cause" in err
    s = json.loads((out / "summary.json").read_text())
    assert not s["completed"]
    r = read_results(out / "results.h5")
    assert not r.info.completed and len(r.time) >= 1
