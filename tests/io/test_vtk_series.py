"""`trackchain export-vtk DIR` (docs/cli.md): the ParaView time series of a run read back with
meshio: counts, every link placed by its recorded frame, the collection's times, the
post-processed link's von Mises stress against the post-processor's, refusals (exit 2).

Reference for the placement: the record itself (centre of mass and Euler parameters; the
link frame's origin midway between the pins, so neighbouring links share their pins); for
the stresses: the post-processor's own stored values (the named elements' stresses at every
forcing sample, every element's peak).
"""

import shutil
import subprocess
import sys

import h5py
import meshio
import numpy as np
import pytest

from trackchain.app import cli
from trackchain.app.export_vtk import export_vtk
from trackchain.app.jobs import checked_params, postprocess_job, simulate_job
from trackchain.fe_link.link import build_link, link_mesh, link_modes, link_stress_modes
from trackchain.fe_link.stress import von_mises
from trackchain.io import vtk_series
from trackchain.io.results import read_postproc, read_results, write_postproc
from trackchain.io.vtk_series import KIND_CODE, box, cylinder, read_pvd
from trackchain.kinematics import rotation_from_ep
from trackchain.params import load_params
from trackchain.postproc.pipeline import pick_stresses, postprocess_link, to_record

EVERY = 5  # records 0, 5, 10 of the 0.01 s run's 11


def _main(argv):
    """The export-vtk command as ``trackchain`` runs it (bad input: exit 2)."""
    return cli.main(["export-vtk", *argv])


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("vtk") / "run"
    simulate_job(checked_params(load_params(), 0.01, None), out, progress=False)
    postprocess_job(out, 50, 3)
    assert _main([str(out), "--every", str(EVERY), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def rec(run_dir):
    return read_results(run_dir / "results.h5")


@pytest.fixture(scope="module")
def frame(run_dir):
    return meshio.read(run_dir / "vtk" / "run_000005.vtu")


def _field(mesh, name):
    return np.concatenate(mesh.cell_data[name])


def _connectivity(mesh):
    """(cells of the hexahedron block, their connectivity) and the same for the wedges."""
    return {c.type: c.data for c in mesh.cells}


def test_collection_lists_every_frame_with_its_time(run_dir, rec):
    entries = read_pvd(run_dir / "vtk" / "run.pvd")
    assert entries == [(float(rec.time[i]), f"run_{i:06d}.vtu") for i in (0, 5, 10)]
    assert [t for t, _ in entries] == sorted(t for t, _ in entries)
    assert sorted(p.name for p in (run_dir / "vtk").iterdir()) == ["run.pvd"] + [
        f for _, f in entries]  # nothing else: no temporary file left


def test_counts_kinds_and_bodies(frame, rec):
    mesh = link_mesh(rec.params.link, "paper")
    nn, ne = mesh.n_nodes, mesh.n_elements
    seg = vtk_series.WHEEL_SEGMENTS
    assert len(frame.points) == 84 * nn + 20 * 2 * (seg + 1) + 8
    blocks = _connectivity(frame)
    assert set(blocks) == {"hexahedron", "wedge"}
    assert len(blocks["hexahedron"]) == 84 * ne + 1 and len(blocks["wedge"]) == 20 * seg
    kind, body = _field(frame, "kind"), _field(frame, "body")
    counts = {name: int((kind == code).sum()) for name, code in KIND_CODE.items()}
    assert counts == {"link": 84 * ne, "sprocket": 2 * seg, "idler": 2 * seg,
                      "roller": 14 * seg, "carrier": 2 * seg, "chassis": 1}
    assert sorted(set(body.tolist())) == list(range(2, 107))
    assert sorted(set(body[kind == KIND_CODE["link"]].tolist())) == list(range(23, 107))
    element = _field(frame, "element")
    assert np.array_equal(np.sort(element[body == 50]), np.arange(ne))
    assert (element[kind != KIND_CODE["link"]] == -1).all()


def test_link_50_is_placed_by_its_recorded_frame(frame, rec):
    """Every node of every element of link 50 at record 5 is A X + origin with A from the
    record's Euler parameters and origin = centre of mass - A com, to 1e-9 m."""
    i, mesh = 5, link_mesh(rec.params.link, "paper")
    hexes = _connectivity(frame)["hexahedron"]
    body, element = (_field(frame, n)[:len(hexes)] for n in ("body", "element"))
    cells = np.flatnonzero(body == 50)
    row = rec.body_row(50)
    A = rotation_from_ep(rec.bodies.euler_parameters[i, row][None])[0]
    origin = rec.bodies.position[i, row] - A @ rec.info.link_center_of_mass_m
    expected = mesh.nodes[mesh.hexes[element[cells]]] @ A.T + origin  # (c, 8, 3)
    np.testing.assert_allclose(frame.points[hexes[cells]], expected, rtol=0, atol=1e-9)
    # the frame is the link frame: its front pin is link 51's rear pin (to the joint's
    # constraint residual), and the mesh's centre of mass lands on the recorded one
    r51 = rec.body_row(51)
    A51 = rotation_from_ep(rec.bodies.euler_parameters[i, r51][None])[0]
    o51 = rec.bodies.position[i, r51] - A51 @ rec.info.link_center_of_mass_m
    p = rec.params.link.geometry.pitch
    np.testing.assert_allclose(origin + A @ [p / 2, 0, 0], o51 + A51 @ [-p / 2, 0, 0],
                               atol=1e-6)
    nodes = frame.points[np.unique(hexes[cells])]
    assert np.abs(nodes.mean(0) - (A @ mesh.nodes.mean(0) + origin)).max() < 1e-9


def test_wheels_and_chassis_sit_on_their_bodies(frame, rec):
    i = 5
    blocks = _connectivity(frame)
    n_hex = len(blocks["hexahedron"])
    body = _field(frame, "body")
    for b in (2, 3, 4, 12, 13, 22):  # chassis, right sprocket, idler, carrier, left ones
        if b == 2:
            pts = frame.points[blocks["hexahedron"][body[:n_hex] == 2][0]]
        else:
            pts = frame.points[np.unique(blocks["wedge"][body[n_hex:] == b])]
        np.testing.assert_allclose(pts.mean(0), rec.bodies.position[i, rec.body_row(b)],
                                   atol=1e-12)
        if b != 2:  # the axis is the body z axis: the two rims' centres lie along it
            A = rotation_from_ep(rec.bodies.euler_parameters[i, rec.body_row(b)][None])[0]
            local = (pts - pts.mean(0)) @ A
            assert np.allclose(np.abs(local[:, 2]), np.abs(local[0, 2]), atol=1e-12)


def test_von_mises_is_the_post_processors(run_dir, rec):
    """At each exported record link 50's field is the stress of the post-processor's
    modal coordinates at that time: its named elements match the stresses postproc.h5
    stores for them, and no element exceeds its stored peak; NaN on every other body."""
    pp = read_postproc(run_dir / "postproc.h5")
    assert pp.info.forcing == "every_step"  # samples every 2.5e-4 s, the records among them
    for t, file in read_pvd(run_dir / "vtk" / "run.pvd"):
        m = meshio.read(run_dir / "vtk" / file)
        vm, body, element = (_field(m, n) for n in ("von_mises", "body", "element"))
        link = body == 50
        assert np.isnan(vm[~link]).all() and np.isfinite(vm[link]).all()
        j = int(np.flatnonzero(np.isclose(pp.time, t, rtol=0, atol=1e-12))[0])
        for p, e in enumerate(pp.picks.elements):
            got = vm[link & (element == e)]
            np.testing.assert_allclose(got, von_mises(pp.picks.stress_dynamic[j, p]),
                                       rtol=1e-9, atol=1e-6)
        order = np.argsort(element[link])
        assert (vm[link][order] <= pp.elements.peak_von_mises_dynamic * (1 + 1e-12)).all()


def test_every_record_of_a_records_forced_link_reaches_each_elements_peak(run_dir, rec,
                                                                          tmp_path):
    """Driven by the records (forcing ``records``), link 50's stress samples are the
    exported records: over an export of every record the largest von Mises of each element
    is the post-processor's peak of that element."""
    d = tmp_path / "run"
    d.mkdir()
    shutil.copy(run_dir / "results.h5", d)
    post = postprocess_link(rec, 50, 3, all_links=True, forcing="records", stress="modal")
    write_postproc(d / "postproc.h5", to_record(post, rec.info.run_id, {}))
    s = export_vtk(d, every=1)
    assert s["frames"] == len(rec.time) and s["von_mises"]["forcing"] == "records"
    peak = None
    for _, file in read_pvd(d / "vtk" / "run.pvd"):
        m = meshio.read(d / "vtk" / file)
        body, element, vm = (_field(m, n) for n in ("body", "element", "von_mises"))
        link = body == 50
        v = vm[link][np.argsort(element[link])]
        peak = v if peak is None else np.maximum(peak, v)
    np.testing.assert_allclose(peak, post.peak_vm_dynamic, rtol=1e-10)


def test_all_links_stress(run_dir, rec, tmp_path):
    """``--stress all``: the other links' stresses from postproc.h5's every-link modal
    coordinates (the records' forcing), link 50 still from its own."""
    out = tmp_path / "all"
    assert _main([str(run_dir), "--out", str(out), "--stress", "all", "--t-start", "0.005",
                  "--t-end", "0.005", "--every", "1", "--no-progress"]) == 0
    pp = read_postproc(run_dir / "postproc.h5")
    fe = build_link(rec.params.link, "paper")
    sm = link_stress_modes(fe, link_modes(fe, 3))
    picks = {f"e{e}": int(e) for e in pp.picks.elements}
    m = meshio.read(out / "run_000005.vtu")
    body, element, vm, kind = (_field(m, n) for n in ("body", "element", "von_mises", "kind"))
    assert np.isfinite(vm[kind == KIND_CODE["link"]]).all()
    assert np.isnan(vm[kind != KIND_CODE["link"]]).all()
    for b in (23, 45, 106):
        li = list(pp.all_links.links).index(b)
        want = von_mises(pick_stresses(pp.all_links.P_dynamic[5, li], sm, picks))
        got = [vm[(body == b) & (element == e)][0] for e in picks.values()]
        np.testing.assert_allclose(got, want, rtol=1e-9)
    j = int(np.flatnonzero(np.isclose(pp.time, 0.005, atol=1e-12))[0])
    got = [vm[(body == 50) & (element == e)][0] for e in pp.picks.elements]
    np.testing.assert_allclose(got, von_mises(pp.picks.stress_dynamic[j]), rtol=1e-9)


def test_without_postproc_no_stress(run_dir, tmp_path, capsys):
    d = tmp_path / "run"
    d.mkdir()
    shutil.copy(run_dir / "results.h5", d)
    assert _main([str(d), "--t-end", "0", "--no-progress", "--float32"]) == 0
    assert '"von_mises": null' in capsys.readouterr().out
    m = meshio.read(d / "vtk" / "run_000000.vtu")
    assert np.isnan(_field(m, "von_mises")).all()
    assert m.points.dtype == np.float32


def test_force_replaces_the_export_and_a_crash_leaves_no_collection(run_dir, tmp_path,
                                                                     monkeypatch, capsys):
    out = tmp_path / "out"
    assert _main([str(run_dir), "--out", str(out), "--every", "5", "--no-progress"]) == 0
    assert _main([str(run_dir), "--out", str(out), "--no-progress"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert _main([str(run_dir), "--out", str(out), "--every", "10", "--force",
                  "--no-progress"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["run.pvd", "run_000000.vtu",
                                                     "run_000010.vtu"]
    calls = []

    def failing(*args, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("crash")
        return write_frame(*args, **kw)

    write_frame = vtk_series.write_frame
    monkeypatch.setattr(vtk_series, "write_frame", failing)
    with pytest.raises(RuntimeError):
        export_vtk(run_dir, out, every=5, force=True)
    assert not (out / "run.pvd").exists()  # never a collection listing a missing frame
    assert not [p for p in out.iterdir() if p.name.endswith(".part")]


@pytest.mark.parametrize("case, argv, message", [
    ("missing", [], "no such run folder"),
    ("empty", [], "results.h5: no such results file"),
    ("bad_results", [], "results.h5: not an HDF5 file"),
    ("bad_postproc", [], "postproc.h5: not an HDF5 file"),
    ("other_run", [], "postproc.h5: computed from run"),
    ("run", ["--every", "0"], "every = 0"),
    ("run", ["--t-start", "0.008", "--t-end", "0.002"], "t-start = 0.008"),
    ("run", ["--t-start", "5"], "no record to export"),
    ("run", ["--link", "49"], "link = 49: "),
    ("run", ["--link", "12"], "link = 12"),
    ("no_postproc", ["--stress", "all"], "stress = 'all': needs"),
])
def test_bad_input_exits_2_with_one_line(run_dir, tmp_path, capsys, case, argv, message):
    d = tmp_path / "run"
    if case != "missing":
        d.mkdir()
    if case not in ("missing", "empty"):
        shutil.copy(run_dir / "results.h5", d)
    if case == "bad_results":
        (d / "results.h5").write_bytes(b"not a results file")
    if case in ("bad_postproc", "other_run", "run"):
        shutil.copy(run_dir / "postproc.h5", d)
    if case == "bad_postproc":
        (d / "postproc.h5").write_bytes(b"garbage")
    if case == "other_run":
        with h5py.File(d / "postproc.h5", "r+") as f:
            f.attrs["run_id"] = "0" * 32
    assert _main([str(d), *argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (d / "vtk" / "run.pvd").exists()


def test_registered_in_the_trackchain_command(run_dir, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["export-vtk", "--help"])
    assert exc.value.code == 0
    capsys.readouterr()
    assert cli.main(["export-vtk", str(tmp_path / "missing")]) == 2
    assert "no such run folder" in capsys.readouterr().err


def test_the_export_loads_no_exudyn(run_dir, tmp_path):
    code = ("import sys; from trackchain.app.export_vtk import export_vtk; "
            f"export_vtk({str(run_dir)!r}, {str(tmp_path / 'x')!r}, every=10); "
            "print('exudyn' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_solids_have_positive_volume_in_vtk_order():
    """VTK's wedge: the right-hand normal of (0, 1, 2) points away from (3, 4, 5) (checked
    with VTK 9.7's vtkCellSizeFilter: all positive); its hexahedron: the bottom face
    counter-clockwise seen from the top (trackchain.fe_link.hex8's order)."""
    from trackchain.fe_link.hex8 import volumes

    c = cylinder(0.3, 0.1, 12)
    P = c.points[c.cells]  # (12, 6, 3)
    normal = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    assert (np.einsum("ci,ci->c", normal, P[:, 3] - P[:, 0]) < 0).all()
    area = 0.5 * 12 * 0.3**2 * np.sin(2 * np.pi / 12)
    np.testing.assert_allclose(0.5 * np.linalg.norm(normal, axis=1).sum() * 0.1, area * 0.1)
    b = box([2.0, 1.0, 0.5])
    np.testing.assert_allclose(volumes(b.points[b.cells]), [1.0])
