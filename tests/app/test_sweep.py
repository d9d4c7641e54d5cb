"""``trackchain sweep`` (trackchain.app.sweep): the spec's checks before any run, and short runs
on local Dask clusters of two worker processes (a rerun skips the finished runs, a failed
run is reported while the others complete)."""

import csv

import pytest

from trackchain.app import cli
from trackchain.app import sweep as sw
from trackchain.params import load_params

SHORT = '[sweep.set]\n"simulation.t_end" = 0.01\n'


def main(argv):
    """The command as ``trackchain sweep`` runs it (bad input exits 2)."""
    return cli.main(["sweep", *argv])


def write_spec(tmp_path, body, name="spec.toml"):
    path = tmp_path / name
    path.write_text('[sweep]\nname = "t"\n' + body)
    return path


def read_csv(path):
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


GRID = '[sweep.grid]\n"drive.speed" = [8.0, 10.0]\n'


@pytest.mark.parametrize("body, message", [
    ('[sweep.grid]\n"drive.sped" = [8.0, 10.0]\n',
     "sweep.grid: unknown parameter drive.sped (nearest valid: drive.speed"),
    ('[sweep.grid]\n"contact.ground.friction" = [0.1]\n',
     "unknown parameter contact.ground.friction (nearest valid: "
     "contact.ground.friction_l"),
    ('[sweep.grid]\n"drive" = [1.0]\n', "drive is a table, not a parameter"),
    ('[sweep.grid]\n', "sweep.grid: empty grid"),
    ('mode = "grid"\n', "sweep.grid: empty grid"),
    ('[sweep.grid]\n"drive.speed" = []\n', "sweep.grid.drive.speed = []: an empty list"),
    ('[sweep.grid]\n"drive.speed" = 8.0\n', "sweep.grid.drive.speed = 8.0: must be a list"),
    ('[sweep.grid]\n"drive.speed" = [8.0, 8]\n', "sweep.grid.drive.speed: the value 8.0 is "
     "given twice"),
    ('[sweep.grid]\n"drive.speed" = [8.0, 200.0]\n',
     "run drive.speed=200): drive.speed = 200.0: must lie in [-100, 100]"),
    ('[sweep.grid]\n"drive.speed" = ["fast"]\n', "drive.speed = 'fast': must be of type float"),
    ('[sweep.grid]\n"idler.radius" = [0.25, 1.0]\n',
     "track.links_per_chain = 42: a chain of 42 x 0.175 m"),
    ('[sweep.set]\n"drive.speed" = 8.0\n' + GRID, "sweep.set: drive.speed is both fixed and "
     "varied"),
    ('[sweep.set]\n"simulation.t_end" = -1.0\n' + GRID,
     "simulation.t_end = -1.0: must lie in (0, 10000]"),
    ('nme = "x"\n' + GRID, "sweep.nme: unknown key"),
    ('mode = "cube"\n' + GRID, "sweep.mode = 'cube': must be one of grid, list"),
    ('base = "nowhere.toml"\n' + GRID, "sweep.base = 'nowhere.toml': no such file"),
    ('mode = "list"\n', "sweep.runs: empty list"),
    ('mode = "list"\n' + GRID, "sweep.grid: not used with sweep.mode = 'list'"),
    ('[[sweep.runs]]\n"drive.speed" = 8.0\n[[sweep.runs]]\n"contact.ground.frction" = 0.2\n',
     "sweep.runs[1]: unknown parameter contact.ground.frction (nearest valid: "
     "contact.ground.friction_"),
    ('[[sweep.runs]]\n"drive.speed" = 8.0\n[[sweep.runs]]\n"drive.speed" = 150.0\n',
     "sweep.runs[1] (run drive.speed=150): drive.speed = 150.0: must lie in"),
    ('[[sweep.runs]]\n"drive.speed" = 8.0\n[[sweep.runs]]\n[sweep.runs.drive]\nspeed = 8\n',
     "sweep.runs[1] (run drive.speed=8): the same run folder name as an earlier run"),
    ('[[sweep.runs]]\n"drive.speed" = 10.0\n[[sweep.runs]]\n',
     "sweep.runs[1] (run base): the same parameters as run drive.speed=10"),
    # a value the pin model does not read (docs/model.md "Compliant pins")
    ('[sweep.grid]\n"pins.tilt_stiffness" = [300.0, 5e5]\n',
     "pins.tilt_stiffness is not used with pins.model = 'revolute'"),
    ('[sweep.set]\n"pins.model" = "bushing"\n[sweep.grid]\n"cut_joint.stiffness" = [1e8, 2e8]\n',
     "cut_joint.stiffness is not used with pins.model = 'bushing'"),
    ('[sweep.set]\n"pins.model" = "bushing"\n[sweep.grid]\n"pins.tilt_stiffness" = [-1.0]\n',
     "pins.tilt_stiffness = -1.0: must lie in (0, 1e+12]"),
])
def test_a_bad_spec_is_refused_before_any_run(tmp_path, capsys, body, message):
    out = tmp_path / "out"
    assert main([str(write_spec(tmp_path, body)), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert err.startswith("trackchain sweep: bad input: ") and err.count("\n") == 1
    assert not out.exists()


def test_bad_options_and_files_exit_2(tmp_path, capsys):
    spec = write_spec(tmp_path, SHORT + GRID)
    assert main([str(tmp_path / "none.toml")]) == 2
    assert "spec = " in capsys.readouterr().err
    (tmp_path / "bad.toml").write_text("[sweep\n")
    assert main([str(tmp_path / "bad.toml")]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert main([str(spec), "--workers", "0", "--out", str(tmp_path / "o")]) == 2
    assert "workers = 0: must be >= 1" in capsys.readouterr().err
    assert main([str(spec), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "not with --scheduler" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_pins_option_sets_every_runs_pin_model(tmp_path):
    """``--pins bushing`` is ``pins.model`` in ``sweep.set``: the bushing values can then be
    swept; given both ways it is refused."""
    spec = write_spec(tmp_path, SHORT + '[sweep.grid]\n"pins.tilt_stiffness" = [300.0, 5e5]\n')
    s = sw.load_sweep(spec, "bushing")
    assert [r.params.pins.model for r in s.runs] == ["bushing", "bushing"]
    assert [r.params.pins.tilt_stiffness for r in s.runs] == [300.0, 5e5]
    both = write_spec(tmp_path, '[sweep.set]\n"pins.model" = "bushing"\n' + GRID, "b.toml")
    with pytest.raises(sw.InputError, match="pins = 'revolute': the spec sets pins.model"):
        sw.load_sweep(both, "revolute")


def test_the_spec_resolves_each_run(tmp_path):
    """Grid: every combination, the first parameter slowest; sub-tables are dotted names;
    the base overlay and the fixed changes apply to every run; a run's name shows its own
    changes, and its parameters are the packaged ones with those changes only."""
    (tmp_path / "vehicle.toml").write_text("[drive]\nramp_time = 0.2\n")
    spec = write_spec(tmp_path, 'base = "vehicle.toml"\n' + SHORT
                      + '[sweep.grid]\n"drive.speed" = [8, 10.0]\n'
                      + '[sweep.grid.contact.ground]\nfriction_longitudinal = [0.1, 0.25]\n')
    s = sw.load_sweep(spec)
    assert s.mode == "grid" and s.swept == ("drive.speed", "contact.ground.friction_longitudinal")
    assert [r.name for r in s.runs] == [
        "drive.speed=8__contact.ground.friction_longitudinal=0.1",
        "drive.speed=8__contact.ground.friction_longitudinal=0.25",
        "drive.speed=10__contact.ground.friction_longitudinal=0.1",
        "drive.speed=10__contact.ground.friction_longitudinal=0.25"]
    base = load_params()
    for r in s.runs:
        p = r.params
        assert p.drive.ramp_time == 0.2 and p.simulation.t_end == 0.01
        assert isinstance(p.drive.speed, float)
        assert p.contact.ground.friction_lateral == base.contact.ground.friction_lateral
    assert s.runs[3].changes == {"drive.speed": 10.0,
                                 "contact.ground.friction_longitudinal": 0.25}
    # list mode: the columns are every name any run changes; the empty run is "base"
    spec = write_spec(tmp_path, '[[sweep.runs]]\n"case.name" = "backward"\n'
                      '[[sweep.runs]]\n"simulation.record_links" = "45-55,60"\n'
                      '[[sweep.runs]]\n', "list.toml")
    s = sw.load_sweep(spec)
    assert s.mode == "list" and s.swept == ("case.name", "simulation.record_links")
    assert [r.name for r in s.runs] == ["case.name=backward",
                                        "simulation.record_links=45-55_60", "base"]
    assert sw.format_value(1e7) == "1e+07" and sw.format_value(1234567.0) == "1234567"
    long = sw.run_name({f"link.geometry.x{i}": 0.123456789 for i in range(20)})
    assert len(long) == sw.MAX_NAME


def test_a_run_that_raises_in_its_worker_is_a_failed_row(tmp_path):
    """run_one (what each Dask task calls) turns an exception into a failed result."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    params = sw.load_sweep(write_spec(tmp_path, SHORT + GRID)).runs[0].params
    res = sw.run_one(params, str(blocker))
    assert res["status"] == "failed" and res["summary"] is None
    assert res["message"].startswith("InputError: out = ") and "not a folder" in res["message"]


def test_two_run_sweep_on_two_workers_then_a_rerun_skips_both(tmp_path, capsys, monkeypatch):
    spec = write_spec(tmp_path, SHORT + GRID)
    out = tmp_path / "sweep"
    assert main([str(spec), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    names = ["drive.speed=8", "drive.speed=10"]
    for n in names:
        d = out / n
        assert {"params.toml", "results.h5", "summary.json"} <= {p.name for p in d.iterdir()}
        assert load_params(d / "params.toml") == sw.load_sweep(spec).runs[names.index(n)].params
    rows = read_csv(out / "sweep.csv")
    assert [r["run"] for r in rows] == names and [r["status"] for r in rows] == ["done"] * 2
    assert [float(r["drive.speed"]) for r in rows] == [8.0, 10.0]
    for r in rows:
        assert float(r["wall_s"]) > 0 and float(r["job_s"]) > 0
        assert r["final_chassis_velocity_mps"] and r["median_peak_rollers_N"]
        assert float(r["max_constraint_residual"]) < 1e-6
    assert (out / "sweep.png").stat().st_size > 0 and (out / "sweep.json").is_file()
    assert not list(out.rglob("*.part"))
    printed = capsys.readouterr().out
    assert "2 runs: 2 done, 0 skipped, 0 failed" in printed and "v_end m/s" in printed

    # the rerun: nothing runs (no cluster is even started), the files stay as they were
    stamps = {p: p.stat().st_mtime_ns for n in names for p in (out / n).iterdir()}

    def no_cluster(*a, **k):
        raise AssertionError("a cluster was started for finished runs")

    monkeypatch.setattr(sw, "_client", no_cluster)
    assert main([str(spec), "--out", str(out), "--no-progress"]) == 0
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    again = read_csv(out / "sweep.csv")
    assert [r["status"] for r in again] == ["skipped"] * 2
    for a, b in zip(rows, again):
        for key in ("final_chassis_velocity_mps", "median_peak_rollers_N", "job_s"):
            assert a[key] == b[key]
    assert "2 runs: 0 done, 2 skipped, 0 failed" in capsys.readouterr().out

    # other fixed parameters into the same folders: refused, naming the folder and parameter
    other = write_spec(tmp_path, SHORT.replace("0.01", "0.02") + GRID, "other.toml")
    assert main([str(other), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "the run folder drive.speed=8 holds other parameters (simulation.t_end" in err
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert set(sw.plan_sweep(sw.load_sweep(other), out, force=True).values()) == {"run"}


@pytest.fixture
def cluster():
    """An existing local cluster of two worker processes (for --scheduler)."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        yield c


def test_a_failed_run_is_reported_and_the_other_completes(tmp_path, capsys, cluster):
    """A ground stiffness that passes the checks but that the step cannot resolve: the
    solver stops in that run (its row: failed, with the message); the other run is done.
    On the scheduler of an existing cluster."""
    spec = write_spec(tmp_path, SHORT + '[[sweep.runs]]\n"contact.ground.stiffness" = 1e13\n'
                      '[[sweep.runs]]\n"drive.speed" = 8.0\n')
    out = tmp_path / "sweep"
    argv = [str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address,
            "--no-progress"]
    assert main(argv) == 1
    rows = {r["run"]: r for r in read_csv(out / "sweep.csv")}
    bad, good = rows["contact.ground.stiffness=1e+13"], rows["drive.speed=8"]
    assert bad["status"] == "failed" and "solver stopped" in bad["message"]
    assert good["status"] == "done" and good["message"] == "completed"
    assert bad["drive.speed"] == "10.0" and good["contact.ground.stiffness"] == "10000000.0"
    io = capsys.readouterr()
    assert "failed: contact.ground.stiffness=1e+13: solver stopped" in io.out
    assert "[1/2]" in io.err and "failed" in io.err
    assert (out / "sweep.png").stat().st_size > 0
    # a rerun skips the finished run and runs the failed one again
    assert main(argv) == 1
    rows = {r["run"]: r["status"] for r in read_csv(out / "sweep.csv")}
    assert rows == {"contact.ground.stiffness=1e+13": "failed", "drive.speed=8": "skipped"}
