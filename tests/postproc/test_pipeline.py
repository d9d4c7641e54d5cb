"""`trackchain postprocess` on a short saved run: files, refusals, and the physics checks
that hold on any run (Newton-Euler balance, vanishing rigid-field modal forces)."""

import json

import h5py
import numpy as np
import pytest

from trackchain.app.cli import main
from trackchain.app.jobs import checked_params, simulate_job
from trackchain.io.results import read_postproc, read_results
from trackchain.io.vtu import read_cell_field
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
        # every link's reported stress from its every-step loads
        assert f["every_link/peak_von_mises_dynamic"].shape == (84, 1488)
        assert list(f["every_link/links"][()]) == list(rec.contact.link_number)
        li = list(f["all_links/links"][()]).index(50)
        by_records = postprocess_link(rec, 50, 4, forcing="records", stress="modal")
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


def test_corrected_stress_on_the_run(run_dir, monkeypatch):
    """The corrected route on the run's own loads: its modal forces are the post-processor's
    (Q = c W^T, 1e-9); its static stress sigma_qs at a few steps equals an independent
    static solve of the same nodal loads (balanced by their rigid-body inertia, the link
    held by six statically determinate supports: the same stress as any other such
    support); the full-FE reference (here 60 modes and the static rest) is stored and
    summarised beside the routes."""
    import scipy.sparse.linalg as spla

    from trackchain.fe_link.link import build_link
    from trackchain.fe_link.loads import distribute_wrench
    from trackchain.fe_link.reduced import rigid_modes
    from trackchain.fe_link.stress import element_stresses
    from trackchain.postproc import link_stress as ls
    from trackchain.postproc.equilibrium import link_reactions
    from trackchain.postproc.pipeline import link_loads, reference_summary

    monkeypatch.setattr(ls, "DENSE_REFERENCE_DOFS", 0)
    monkeypatch.setattr(ls, "REFERENCE_MODES", 60)
    rec = read_results(run_dir / "results.h5")
    post = postprocess_link(rec, 50, 4, stress_modes=20, reference=True)
    assert post.stress_route == "corrected" and post.stress_modes == 20
    Q = sum(post.modal_forces[g] for g in ("contact", "joints", "gravity", "inertia",
                                           "centrifugal"))
    src = rec.every_step
    fe = build_link(rec.params.link, "paper")
    ld = link_loads(src, link_reactions(src), src.link_index(50), fe.props.center_of_mass,
                    rec.params.link.geometry.pitch)
    model = ls.stress_model(fe, 4)
    np.testing.assert_allclose(ls.load_components(ld) @ model.W.T, Q,
                               atol=1e-9 * np.abs(Q).max())
    # sigma_qs against an independent solve
    nodes = fe.mesh.nodes - fe.props.center_of_mass
    R = rigid_modes(nodes)
    n = len(nodes)
    a, b, c = (int(np.argmin(np.linalg.norm(nodes - p, axis=1))) for p in
               ([-0.1, 0, -0.2], [0.1, 0, -0.2], [0, 0, 0.2]))
    fixed = [3 * a, 3 * a + 1, 3 * a + 2, 3 * b + 1, 3 * b + 2, 3 * c + 1]
    free = np.setdiff1d(np.arange(3 * n), fixed)
    Kf = fe.K[free][:, free].tocsc()
    picks = list(post.picks.values())
    for i in (len(post.time) // 3, len(post.time) - 1):
        At = ld.A[i].T
        f = np.zeros((n, 3))
        for set_name, F, Mo in ld.wrenches.values():
            idx = np.asarray(fe.mesh.node_sets[set_name])
            Fb, Mb = At @ F[i], At @ Mo[i]
            centroid = nodes[idx].mean(0)
            f[idx] += distribute_wrench(nodes[idx], Fb, Mb - np.cross(centroid, Fb))
        w = ld.w_body[i]
        f = f.ravel() - fe.M @ np.cross(w, np.cross(w, nodes)).ravel()
        f_bal = f - fe.M @ R @ np.linalg.solve(R.T @ (fe.M @ R), R.T @ f)
        u = np.zeros(3 * n)
        u[free] = spla.spsolve(Kf, f_bal[free])
        direct = element_stresses(fe.mesh.nodes, fe.mesh.hexes, fe.D, u)[picks]
        qs = post.histories[1].at(picks)[i]
        np.testing.assert_allclose(qs, direct, atol=1e-6 * np.abs(direct).max())
    assert np.allclose(post.stress_static, post.histories[1].at(picks))
    r = reference_summary(post)
    assert r["method"] == "60 modes and the static rest"
    assert set(r["elements"]["element_865_pin_region"]) == {
        "peak_reference_Pa", "error_corrected", "error_modal"}
    # 20 corrected modes of 60: the named elements' peaks within a few per cent, the
    # paper's four-mode route far off at the pin region
    for e in r["elements"].values():
        assert abs(e["error_corrected"]) < 0.05
    assert abs(r["elements"]["element_865_pin_region"]["error_modal"]) > 0.2
