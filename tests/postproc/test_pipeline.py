"""`trackchain postprocess` on a short saved run: files, refusals, and the physics checks
that hold on any run (Newton-Euler balance, vanishing rigid-field modal forces)."""

import json

import h5py
import numpy as np
import pytest

from trackchain.cli import main
from trackchain.io.results import read_postproc, read_results
from trackchain.io.vtu import read_cell_field
from trackchain.jobs import checked_params, simulate_job
from trackchain.params import load_params
from trackchain.postproc.pipeline import postprocess_link


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("pp")
    simulate_job(checked_params(load_params(), 0.05, None), out, progress=False)
    return out


def test_link_postprocessing(run_dir):
    post = postprocess_link(read_results(run_dir / "results.h5"), 50, 6)
    n_t = len(post.time)
    assert post.P_dynamic.shape == post.P_static.shape == (n_t, 6)
    assert post.stress_dynamic.shape == (n_t, 3, 6)
    assert post.ne_force_residual < 1e-6 * post.peak_joint_force
    q = post.modal_forces
    big = max(np.abs(q["contact"]).max(), np.abs(q["joints"]).max())
    assert np.abs(q["gravity"]).max() < 1e-9 * big  # rigid fields: M-orthogonal to the modes
    assert np.abs(q["inertia"]).max() < 1e-9 * big
    np.testing.assert_allclose(post.P_static, (q["contact"] + q["joints"] + q["gravity"])
                               / (2 * np.pi * post.frequencies_hz) ** 2)


def test_postprocess_command(run_dir, capsys):
    assert main(["postprocess", str(run_dir), "--modes", "4"]) == 0
    s = json.loads((run_dir / "postproc_summary.json").read_text())
    assert set(s["elements"]) == {"element_865_pin_region", "element_834_shoe_plate",
                                  "element_1354_max_shear"}
    rec = read_results(run_dir / "results.h5")
    with h5py.File(run_dir / "postproc.h5") as f:
        assert f["modal_coordinates/dynamic"].shape[1] == 4
        # link 50 driven by its every-step loads, every link by the output-step records
        assert f.attrs["forcing"] == "every_step" and s["forcing_dt_s"] == 2.5e-4
        np.testing.assert_array_equal(f["time"][()], rec.every_step.time)
        np.testing.assert_array_equal(f["all_links/time"][()], rec.time)
        n_out = len(rec.time)
        assert f["all_links/P_dynamic"].shape == (n_out, 84, 4)  # every link
        assert f["all_links/modal_forces/contact"].shape == (n_out, 84, 4)
        li = list(f["all_links/links"][()]).index(50)
        by_records = postprocess_link(rec, 50, 4, forcing="records")
        np.testing.assert_allclose(f["all_links/P_dynamic"][:, li], by_records.P_dynamic,
                                   rtol=1e-12, atol=1e-18)
    assert set(s["elements_output_step_forcing"]) == set(s["elements"])
    assert s["all_links_peak_modal_ratio"]["max"] > 0
    assert main(["figures", str(run_dir)]) == 0  # vehicle and post-processing figures
    names = {p.name for p in (run_dir / "figures").glob("*.png")}
    assert {"fig20a_rear_joint_reaction.png", "fig25_node_displacement.png",
            "fig29_element_1354_max_shear.png", "ratio_map.png"} <= names
    assert len(names) == 8 + 9 + len(s["static_snapshots"])
    pp = read_postproc(run_dir / "postproc.h5")
    assert list(pp.snapshots.kinds) == list(s["static_snapshots"]) == ["sprocket", "idler"]
    for kind, vm in zip(pp.snapshots.kinds, pp.snapshots.von_mises):
        # the snapshot's stresses live in postproc.h5; the VTU file is a ParaView export
        np.testing.assert_array_equal(read_cell_field(run_dir / f"static_{kind}.vtu",
                                                      "von_mises"), vm)
        assert vm.max() == s["static_snapshots"][kind]["peak_von_mises_Pa"]
    assert main(["postprocess", str(run_dir)]) == 2  # nothing overwritten without --force
    assert "--force" in capsys.readouterr().err
    assert main(["postprocess", str(run_dir), "--force", "--link", "107"]) == 2
    assert "link = 107" in capsys.readouterr().err


def test_postprocess_refuses_foreign_or_incomplete_files(tmp_path, run_dir, capsys):
    with h5py.File(tmp_path / "results.h5", "w") as f:
        f.attrs["format"] = "other"
    assert main(["postprocess", str(tmp_path)]) == 2
    assert "not a trackchain-results file" in capsys.readouterr().err
    import shutil

    d2 = tmp_path / "old"
    d2.mkdir()
    shutil.copy(run_dir / "results.h5", d2 / "results.h5")
    with h5py.File(d2 / "results.h5", "a") as f:
        del f["contact/moment_global"]
    assert main(["postprocess", str(d2)]) == 2
    assert "missing dataset contact/moment_global" in capsys.readouterr().err
