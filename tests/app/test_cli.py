"""The `trackchain` command line (docs/cli.md): output fields and exit codes."""

import json

import meshio
import numpy as np

from trackchain.app.cli import main
from trackchain.params import default_config_path


def test_modes_json_and_vtu(tmp_path, capsys):
    vtu = tmp_path / "link.vtu"
    assert main(["modes", "--mesh", "coarse", "--n", "5", "--json", "--vtu", str(vtu)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("n_nodes", "n_elements", "mass_kg", "center_of_mass_m", "inertia_kgm2",
                "consistent_hz", "lumped_hz", "kinds", "table1_consistent_hz",
                "table1_lumped_hz"):
        assert key in data
    assert len(data["consistent_hz"]) == 5 and len(data["table1_consistent_hz"]) == 5
    assert data["mass_kg"] == 18.7
    m = meshio.read(vtu)
    assert len(m.points) == data["n_nodes"]
    assert m.point_data["set_ground_points"].sum() == 9
    shape = [v for k, v in m.point_data.items() if k.startswith("mode_1_")][0]
    assert shape.shape == (data["n_nodes"], 3) and np.abs(shape).max() > 0


def test_modes_table(capsys):
    assert main(["modes", "--mesh", "coarse", "--n", "3"]) == 0
    out = capsys.readouterr().out
    assert "Table I" in out and "564.8" in out


def test_bad_mesh_and_bad_config_exit_2(tmp_path, capsys):
    assert main(["modes", "--mesh", "medium"]) == 2
    assert "mesh = 'medium'" in capsys.readouterr().err
    f = tmp_path / "p.toml"
    f.write_text(default_config_path().read_text().replace("plate_thickness = ",
                                                           "plate_thickness = -"))
    assert main(["modes", "--config", str(f)]) == 2
    assert "link.geometry.plate_thickness" in capsys.readouterr().err


def test_help_shows_defaults(capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["modes", "--help"])
    assert "default: paper" in capsys.readouterr().out


def test_version_and_python_m(capsys):
    import subprocess
    import sys

    import pytest

    import trackchain

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"trackchain {trackchain.__version__}"
    out = subprocess.run([sys.executable, "-m", "trackchain", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"trackchain {trackchain.__version__}"


def _help(command, capsys):
    import pytest

    with pytest.raises(SystemExit):
        main([command, "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_help_shows_each_real_default_once(capsys):
    from trackchain.app.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    for command in commands:
        text = _help(command, capsys)
        assert "default: None" not in text and "default: False" not in text, command
        for opt in ("--mesh", "--link", "--links", "--modes", "--n"):
            if f" {opt} " in text:
                after = text.split(f" {opt} ", 2)[-1]
                assert after.split(" --")[0].count("default:") == 1, (command, opt)
    sim = _help("simulate", capsys)
    assert "t_end of the parameter file, 3.5 s" in sim
    assert "dt of the parameter file, 0.00025 s" in sim
