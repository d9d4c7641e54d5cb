"""The vehicle with flexible (ffrf) links: a short coupled run against the rigid one, its
records, the contact's modal forces against the post-processor's, and the file contract."""

import dataclasses

import h5py
import numpy as np
import pytest

from trackchain.errors import FileFormatError, ParameterError
from trackchain.io.results import read_results, write_results
from trackchain.io.schema import datasets
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.postproc.modal_forces import ModalLink, modal_forces
from trackchain.postproc.run_summary import joint_residual

T_END = 0.03  # s: settling onto the contacts; ground and roller contact on the links


@pytest.fixture(scope="module")
def runs():
    p = load_params()
    rigid = run(p, t_end=T_END, progress=False)
    ffrf = run(with_changes(p, links__model="ffrf", links__flexible="45-55,66"),
               t_end=T_END, progress=False)
    assert rigid.completed and ffrf.completed
    return rigid.record, ffrf.record


def test_ffrf_run_writes_the_rigid_datasets_and_its_flexible_group(runs, tmp_path):
    """Swapping rigid and ffrf changes no dataset of the rigid layout; flexible/ is added
    and read back (every dataset checked)."""
    rigid, ffrf = runs
    path = write_results(tmp_path / "results.h5", ffrf)
    back = read_results(path)
    assert back.info.links == "ffrf" and rigid.info.links == "rigid"
    with h5py.File(path) as f:
        names = set()
        f.visit(lambda n: names.add(n) if isinstance(f[n], h5py.Dataset) else None)
    ours = {n for n in names if not n.startswith(("flexible/", "every_step/",
                                                  "every_step_loads/",
                                                  "every_step_patches/"))}
    assert ours == {n for n, _ in datasets(type(rigid))}
    fx = back.flexible
    n_steps = round(T_END / ffrf.info.dt) + 1
    assert fx.link_number.tolist() == list(range(45, 56)) + [66]
    assert fx.modal_coordinates.shape == (n_steps, 12, 22)
    assert np.allclose(fx.time, np.arange(n_steps) * ffrf.info.dt)
    # the named stresses are the coordinates times the stress modes (float32 storage)
    s = np.einsum("tlm,mpc->tlpc", fx.modal_coordinates, fx.stress_modes_named)
    assert np.allclose(fx.stress_named, s, rtol=1e-6, atol=1e-6 * np.abs(s).max())


def test_pins_hold_with_the_bores_elastic_displacement(runs):
    """The pins of the rigid frames are apart by the bores' deformation (tens of um); with
    the bores' mean elastic displacement they coincide to the solver's tolerance, as in the
    rigid run."""
    rigid, ffrf = runs
    assert joint_residual(rigid).max() < 1e-8
    assert joint_residual(ffrf).max() < 1e-8
    bare = dataclasses.replace(ffrf, flexible=dataclasses.replace(
        ffrf.flexible, bore_displacement_modes=0 * ffrf.flexible.bore_displacement_modes))
    assert joint_residual(bare).max() > 1e-6


def test_flexible_links_move_like_rigid_ones_early_on(runs):
    """Before any impact the link deformation (the bores' tens of microns) cannot change the
    motion much: the chassis follows the rigid run within 1e-5 m (measured 1.8e-6 m), every
    link within 1 mm (measured 0.17 mm, link 47 on the ground, whose grousers stick or slip
    a little differently; 1 mm is 0.6 % of the pitch)."""
    rigid, ffrf = runs
    d = np.abs(rigid.bodies.position - ffrf.bodies.position).max(axis=(0, 2))
    assert d[rigid.body_row(2)] < 1e-5
    assert d.max() < 1e-3
    assert np.abs(ffrf.flexible.modal_coordinates).max() > 0  # they do deform


def test_contact_modal_forces_are_the_post_processors(runs):
    """The coupled run's contact modal forces equal the decoupled post-processor's modal
    forces of the same recorded contact wrenches on the same basis and node sets."""
    from trackchain.model.flexible import flexible_link_model

    _, ffrf = runs
    model = flexible_link_model(ffrf.params)
    fx = ffrf.flexible
    ml = ModalLink(model.fe.mesh.nodes - model.fe.props.center_of_mass, model.basis.Phi,
                   model.basis.omega, model.fe.mesh.node_sets, (model.fe.M @ model.basis.Phi).T)
    from trackchain.kinematics import rotation_from_ep
    from trackchain.postproc.modal_forces import KIND_SETS

    every = round(ffrf.info.output_dt / ffrf.info.dt)
    checked = 0
    for f, link in enumerate(fx.link_number.tolist()):
        li, row = ffrf.link_index(link), ffrf.body_row(link)
        A = rotation_from_ep(ffrf.bodies.euler_parameters[:, row])
        wrenches = {kind: (KIND_SETS[kind], ffrf.contact.force_global[:, k, li],
                           ffrf.contact.moment_global[:, k, li])
                    for k, kind in enumerate(ffrf.kinds)}
        n_t = len(ffrf.time)
        Q = sum(modal_forces(ml, A, np.zeros((n_t, 3)), np.zeros((n_t, 3)),
                             np.zeros((n_t, 3)), wrenches)[k] for k in wrenches)
        coupled = fx.contact_modal_force[::every][:n_t, f]
        # the record's rotation is the state's, the applied force's the predicted one's:
        # compare where the link is loaded, to the prediction's size (h^2 terms)
        scale = np.abs(Q).max()
        if scale > 0:
            assert np.abs(coupled - Q).max() < 2e-3 * scale
            checked += 1
    assert checked >= 3


def test_reader_requires_flexible_group_exactly_for_ffrf(runs, tmp_path):
    rigid, ffrf = runs
    path = write_results(tmp_path / "f.h5", ffrf)
    with h5py.File(path, "a") as f:
        del f["flexible"]
    with pytest.raises(FileFormatError, match="missing group flexible"):
        read_results(path)
    path = write_results(tmp_path / "r.h5", dataclasses.replace(rigid, flexible=ffrf.flexible))
    with pytest.raises(FileFormatError, match="unexpected group flexible"):
        read_results(path)


@pytest.mark.parametrize("changes, message", [
    (dict(links__model="ffrf", links__flexible="12"), "links.flexible = '12'"),
    (dict(links__model="ffrf", links__flexible=" "), "names no link"),
    (dict(links__basis="craig-bampton"), "links.basis"),
    (dict(links__free_modes=81), "links.free_modes = 81"),
    (dict(links__free_modes=0), "links.free_modes = 0"),
    (dict(links__interface_nodes=2), "links.interface_nodes = 2"),
    (dict(links__mesh="huge"), "links.mesh = 'huge'"),
    (dict(links__model="flexible"), "links.model = 'flexible'"),
])
def test_bad_flexible_parameters_are_refused_before_assembly(changes, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        with_changes(load_params(), **changes)
