"""`trackchain info`, `simulate` and `figures` (docs/cli.md): fields, files, exit codes."""

import json

import h5py
import numpy as np
import pytest

from trackchain.app.cli import main
from trackchain.io.results import read_results


def test_info_json(capsys):
    assert main(["info", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    for key, value in {"bodies": 106, "revolute_joints": 102, "constraint_equations": 510,
                       "ground_constraints": 6, "dof": 120, "links_per_chain": 42,
                       "links": "rigid"}.items():
        assert c[key] == value
    assert c["ode2_coordinates"] == 735


def test_info_ffrf_counts(capsys):
    """docs/cli.md: the paper's counts stay, the elastic coordinates are added."""
    assert main(["info", "--json", "--flexible", "45-55"]) == 0
    c = json.loads(capsys.readouterr().out)
    for key, value in {"bodies": 106, "revolute_joints": 102, "constraint_equations": 510,
                       "links": "ffrf", "flexible_links": 11, "modes_per_flexible_link": 22,
                       "elastic_coordinates": 242}.items():
        assert c[key] == value
    assert c["ode2_coordinates"] == 735 + 242
    assert c["dof"] == 120 + 242


def test_info_bushing_counts(capsys):
    """docs/cli.md: with bushing pins the wheels' 20 revolute joints (5 equations each)
    remain and the 84 pins are connectors; a bushing on flexible links (a bore marker) too."""
    assert main(["info", "--json", "--pins", "bushing"]) == 0
    c = json.loads(capsys.readouterr().out)
    for key, value in {"pins": "bushing", "revolute_joints": 20, "pin_bushings": 84,
                       "cut_joints": 0, "constraint_equations": 100, "dof": 530,
                       "dof_driven": 528, "algebraic_coordinates": 207}.items():
        assert c[key] == value, key
    assert main(["info", "--json", "--pins", "bushing", "--flexible", "45-55"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert (c["pin_bushings"], c["dof"]) == (84, 530 + 242)


@pytest.mark.parametrize("argv, message", [
    (["--pins", "spherical"], "invalid choice"),
    (["--flexible", "200"], "links.flexible = '200'"),
    (["--flexible", "55-45"], "links.flexible = '55-45'"),
    (["--flexible", ""], "links.flexible = ''"),
    (["--links", "rigid", "--flexible", "50"], "needs links = 'ffrf'"),
    (["--links", "lumped"], "invalid choice"),
])
def test_info_refuses_bad_flexible_links(capsys, argv, message):
    with pytest.raises(SystemExit) if {"lumped", "spherical"} & set(argv) else _no_raise():
        assert main(["info", *argv]) == 2
    assert message in capsys.readouterr().err


def _no_raise():
    import contextlib

    return contextlib.nullcontext()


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


def _same_results(a, b):
    """Every dataset of two results files equal to the bit (the run ids differ)."""
    from trackchain.io.schema import flatten

    ra, rb = read_results(a), read_results(b)
    for path, x in flatten(ra).items():
        np.testing.assert_array_equal(x, flatten(rb)[path], err_msg=path)
    assert ra.params == rb.params and ra.info.run_id != rb.info.run_id


def test_resolved_parameter_file_gives_a_bit_identical_run(tmp_path, capsys, run_dir):
    """`trackchain params > p.toml && trackchain simulate --config p.toml` is the run without
    --config (the run_dir fixture)."""
    assert main(["params"]) == 0
    cfg = tmp_path / "p.toml"
    cfg.write_text(capsys.readouterr().out)
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--t-end", "0.01", "--out", str(out),
                 "--no-progress"]) == 0
    _same_results(run_dir / "results.h5", out / "results.h5")


def test_an_existing_run_folder_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["simulate", "--t-end", "0.005", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    capsys.readouterr()
    first = read_results(out / "results.h5").info.run_id
    assert main(["postprocess", str(out), "--modes", "2", "--no-progress"]) == 0
    assert main(["figures", str(out), "--no-progress"]) == 0
    # postprocess --force removes the figures drawn from the post-processing it replaces
    assert main(["postprocess", str(out), "--modes", "2", "--force", "--no-progress"]) == 0
    assert not list((out / "figures").glob("*.png"))
    assert (out / "static_sprocket.vtu").is_file()
    assert main(["figures", str(out), "--no-progress"]) == 0
    (out / "notes.txt").write_text("the user's own file")
    assert main(args) == 2
    assert "--force" in capsys.readouterr().err
    assert read_results(out / "results.h5").info.run_id == first  # untouched
    assert main(args + ["--force"]) == 0
    assert read_results(out / "results.h5").info.run_id != first
    # the files derived from the old run are gone, the user's file stays
    assert not (out / "postproc.h5").exists() and not (out / "postproc_summary.json").exists()
    assert not list(out.glob("static_*.vtu")) and not list((out / "figures").glob("*.png"))
    assert (out / "notes.txt").read_text() == "the user's own file"


def test_figures_refuse_a_postproc_file_of_another_run(tmp_path, capsys):
    import shutil

    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        assert main(["simulate", "--t-end", "0.005", "--out", str(d), "--no-progress"]) == 0
    assert main(["postprocess", str(a), "--modes", "2", "--no-progress"]) == 0
    shutil.copy(a / "postproc.h5", b / "postproc.h5")
    capsys.readouterr()
    assert main(["figures", str(b), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "postproc.h5: computed from run" in err and "postprocess --force" in err


@pytest.mark.parametrize("rollers", [5, 7])
def test_other_roller_counts_run_end_to_end(tmp_path, capsys, rollers):
    """Reference: the counting rules (topology): with n rollers a side the vehicle has
    2 + 2 (3 + n) + 84 bodies and 2 (3 + n) + 82 revolute joints, 5 equations each."""
    cfg = tmp_path / "p.toml"
    cfg.write_text(f"[rollers]\ncount = {rollers}\n")
    assert main(["info", "--config", str(cfg), "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    wheels = 2 * (3 + rollers)
    assert c["bodies"] == 2 + wheels + 84
    assert c["revolute_joints"] == wheels + 82
    assert c["constraint_equations"] == 5 * (wheels + 82)
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--t-end", "0.005", "--out", str(out),
                 "--no-progress"]) == 0
    first_link = 3 + wheels
    assert main(["postprocess", str(out), "--modes", "2", "--link", str(first_link + 27),
                 "--stress", "modal", "--no-progress"]) == 0
    assert main(["figures", str(out), "--link", str(first_link + 27), "--no-progress"]) == 0
    rec = read_results(out / "results.h5")
    assert rec.bodies.position.shape[1] == c["bodies"] - 1
    assert list(rec.contact.link_number) == list(range(first_link, first_link + 84))
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] and s["max_constraint_residual"] < 1e-8
    assert main(["postprocess", str(out), "--force", "--link", str(first_link - 1)]) == 2
    assert f"link = {first_link - 1}: must be a link number in [{first_link}, " in (
        capsys.readouterr().err)


def test_summary_states_the_step_and_the_end_time_used(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["dt"] == 2.5e-4 and s["t_end"] == 0.01 and s["steps"] == 40
    assert s["records"] == 11
    assert s["run_id"] == read_results(run_dir / "results.h5").info.run_id


def test_info_with_the_tensioner(tmp_path, capsys):
    """Reference: the counting rules (tests/model/test_tensioner.py): with [tensioner]
    enabled each idler's revolute joint (5 equations) becomes a sliding joint (4), so two
    revolute joints and two constraint equations fewer, two degrees of freedom more; the
    text output names the tensioner too."""
    cfg = tmp_path / "tensioner.toml"
    cfg.write_text("[tensioner]\nenabled = true\n")
    assert main(["info", "--config", str(cfg), "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    for key, value in {"bodies": 106, "tensioner": True, "revolute_joints": 100,
                       "idler_sliding_joints": 2, "constraint_equations": 508, "dof": 122,
                       "dof_driven": 120, "ode2_coordinates": 735}.items():
        assert c[key] == value, key
    assert main(["info", "--config", str(cfg)]) == 0
    text = capsys.readouterr().out
    assert "tensioner: True" in text and "constraint_equations: 508" in text
