"""results.h5 and postproc.h5: the description, the round trip, and a clear one-line refusal
of every kind of bad file (exit status 2 on the command line).

Reference: the run record's description (trackchain.io.schema): every dataset it names is
written, read back unchanged and checked; a file lacking any one of them, or of another
format, version or shape, is refused with a message naming the file and the defect.
"""

import shutil

import h5py
import numpy as np
import pytest

from trackchain.app.cli import main
from trackchain.app.jobs import checked_params, postprocess_job, simulate_job
from trackchain.errors import FileFormatError
from trackchain.io.results import read_postproc, read_results
from trackchain.io.schema import PostprocRecord, RunRecord, datasets, flatten
from trackchain.params import load_params


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    simulate_job(checked_params(load_params(), 0.005, None), out, progress=False)
    postprocess_job(out, 50, 3)
    return out


def _copy(run_dir, tmp_path, name):
    d = tmp_path / "copy"
    shutil.copytree(run_dir, d)
    return d, d / name


def test_round_trip_holds_every_dataset_and_attribute(tmp_path):
    """Reference: the run's record in memory, as the simulation made it: written and read
    back, every dataset and attribute is the same to the bit (no renormalising, no cast)."""
    import dataclasses

    from trackchain.io.results import write_results
    from trackchain.model.simulate import run

    made = run(load_params(), t_end=0.003, progress=False).record
    rec = read_results(write_results(tmp_path / "results.h5", made))
    for a, b in ((made, rec), (made.every_step, rec.every_step),  # and the every-step group
                 (made.every_step_loads, rec.every_step_loads)):  # and every link's loads
        for path, x in flatten(a).items():
            np.testing.assert_array_equal(flatten(b)[path], x, err_msg=path)
            assert flatten(b)[path].dtype.kind == np.asarray(x).dtype.kind, path
    for f in dataclasses.fields(made.info):
        np.testing.assert_array_equal(getattr(rec.info, f.name), getattr(made.info, f.name))
    with h5py.File(tmp_path / "results.h5") as f:
        for path, spec in datasets(RunRecord):
            assert f[path].attrs["unit"] == spec.unit
    assert len(rec.info.run_id) == 32


def test_postproc_file_names_its_run(run_dir):
    assert (read_postproc(run_dir / "postproc.h5").info.run_id
            == read_results(run_dir / "results.h5").info.run_id)


def test_bulk_datasets_are_chunked_and_compressed(run_dir):
    with h5py.File(run_dir / "results.h5") as f:
        d = f["contact/force_global"]
        assert d.compression == "gzip" and d.shuffle and d.chunks[0] <= 64


def test_every_link_loads_are_one_lzf_series_per_link(run_dir):
    with h5py.File(run_dir / "results.h5") as f:
        d = f["every_step_loads/components"]
        assert d.shape[:2] == (84, 33) and d.chunks == (1, 33, d.shape[2])
        assert d.compression == "lzf" and d.shuffle


def _refused(path, match, capsys, command):
    with pytest.raises(FileFormatError, match=match):
        (read_results if path.name == "results.h5" else read_postproc)(path)
    assert main(command) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err, err
    return err


@pytest.mark.parametrize("name", ["results.h5", "postproc.h5"])
@pytest.mark.parametrize("damage, match", [
    ("empty", "empty file"),
    ("text", "not an HDF5 file"),
    ("truncated", "truncated or damaged"),
    ("version", "incompatible format version 1"),
    ("format", "not a trackchain-"),
])
def test_bad_files_give_one_line_and_exit_2(run_dir, tmp_path, capsys, name, damage, match):
    d, path = _copy(run_dir, tmp_path, name)
    if damage == "empty":
        path.write_bytes(b"")
    elif damage == "text":
        path.write_text("time,x\n0,1\n")
    elif damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        with h5py.File(path, "a") as f:
            if damage == "version":
                f.attrs["version"] = 1
            else:
                f.attrs["format"] = "something-else"
    _refused(path, match, capsys, ["figures", str(d), "--no-progress"])


@pytest.mark.parametrize("dataset", [p for p, _ in datasets(RunRecord)])
def test_every_results_dataset_is_checked(run_dir, tmp_path, capsys, dataset):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        del f[dataset]
    _refused(path, f"missing dataset {dataset}$", capsys,
             ["postprocess", str(d), "--force", "--no-progress"])


@pytest.mark.parametrize("dataset", [p for p, _ in datasets(PostprocRecord)])
def test_every_postproc_dataset_is_checked(run_dir, tmp_path, capsys, dataset):
    d, path = _copy(run_dir, tmp_path, "postproc.h5")
    with h5py.File(path, "a") as f:
        del f[dataset]
    _refused(path, f"missing dataset {dataset}$", capsys, ["figures", str(d), "--no-progress"])


def test_a_misshapen_dataset_is_refused(run_dir, tmp_path, capsys):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        a = f["contact/force_global"][()]
        del f["contact/force_global"]
        f["contact/force_global"] = a[:, :, :10]
    _refused(path, r"dataset contact/force_global has shape \(\d+, 6, 10, 3\), expected "
             r"\(\d+, 6, 84, 3\)", capsys, ["figures", str(d), "--no-progress"])


@pytest.mark.parametrize("attribute, value, match", [
    ("version", "two", "incompatible format version"),
    ("params_json", "{not json", "attribute params_json is not json"),
    ("link_center_of_mass_m", np.zeros(2), r"attribute link_center_of_mass_m is not float "
                                           r"of shape \(3,\)"),
    ("completed", "yes", "attribute completed is not bool"),
])
def test_a_bad_attribute_is_refused(run_dir, tmp_path, capsys, attribute, value, match):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        f.attrs[attribute] = value
    _refused(path, match, capsys, ["figures", str(d), "--no-progress"])


def test_a_dataset_of_the_wrong_type_is_refused(run_dir, tmp_path, capsys):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        n = len(f["time"])
        del f["time"]
        f["time"] = np.array([b"t"] * n)
    _refused(path, "dataset time holds .* values, expected float", capsys,
             ["figures", str(d), "--no-progress"])


def test_a_missing_file_is_bad_input(tmp_path, capsys):
    assert main(["figures", str(tmp_path), "--no-progress"]) == 2
    assert "no such results file" in capsys.readouterr().err


@pytest.mark.parametrize("damage, match", [
    ("delete group", "missing group every_step"),
    ("other body", "every_step/bodies/number does not match"),
    ("other joint", "every_step/joints/number does not match"),
    ("doubled time", "every_step/time is not every step"),
])
def test_a_bad_every_step_group_is_refused(run_dir, tmp_path, capsys, damage, match):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        if damage == "delete group":
            del f["every_step"]
        else:
            name = {"other body": "every_step/bodies/number",
                    "other joint": "every_step/joints/number",
                    "doubled time": "every_step/time"}[damage]
            a = f[name][()]
            a = 2 * a if damage == "doubled time" else np.where(a == a[0], a[0] - 1, a)
            del f[name]
            f[name] = a
    _refused(path, match, capsys, ["postprocess", str(d), "--force", "--no-progress"])


@pytest.mark.parametrize("damage", ["other links", "other names", "short time"])
def test_a_bad_every_link_loads_group_is_refused(run_dir, tmp_path, capsys, damage):
    d, path = _copy(run_dir, tmp_path, "results.h5")
    with h5py.File(path, "a") as f:
        name = {"other links": "every_step_loads/link_number",
                "other names": "every_step_loads/names",
                "short time": "every_step_loads/time"}[damage]
        a = f[name][()]
        a = a[::-1] if damage != "short time" else a * 0.5
        del f[name]
        f[name] = a
    _refused(path, "every_step_loads does not hold every link", capsys,
             ["postprocess", str(d), "--force", "--no-progress"])
