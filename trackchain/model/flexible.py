"""Flexible track links in Exudyn: floating frame of reference bodies with the reduced basis
of :mod:`trackchain.fe_link.reduced` (``ObjectFFRFreducedOrder``), their pin-bore markers and
their modal loads. Used by :mod:`trackchain.model.assembly` (the only code that builds the
vehicle's ``mbs``) and by the flexible-link tests.

A flexible link's rigid node sits at the link-frame origin (the mid-point of its pins; the FE
mesh's origin), not at its centre of mass; its modal coordinates are the reduced basis's.
Joints act on ``MarkerSuperElementRigid`` markers averaging ``interface_nodes`` nodes of each
pin bore; the contact forces enter as a resultant on the rigid node and as modal forces
Q = Phi^T f of their nodal distribution on the contact node sets (the decoupled route's,
:class:`trackchain.postproc.modal_forces.ModalLink`); the damping is Table II's,
D = diag(2 zeta omega) (the basis is mass-normalised).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.link import LinkFE, build_link
from trackchain.fe_link.reduced import (
    ReducedBasis,
    basis_stress_modes,
    bore_centre,
    reduced_basis,
)
from trackchain.params import Links, Params
from trackchain.postproc.modal_forces import KIND_SETS, ModalLink
from trackchain.topology import CONTACT_KINDS

#: the named elements whose stresses a coupled run records (fe_link's picks)
STRESS_PICKS = ("element_865_pin_region", "element_834_shoe_plate", "element_1354_max_shear")


@dataclass
class FlexibleLinkModel:
    """What every flexible link of a vehicle shares: the FE link, its reduced basis, the
    Exudyn component-mode interface, the contact projectors and the named elements' stress
    modes.

    contact_TF, contact_TM (kinds, m, 3): modal force per unit body-frame force and per unit
    moment about the kind's node-set centroid, which is ``contact_centroid`` (kinds, 3) m from
    the centre of mass (body frame); stress_named (m, picks, 6) Pa per unit coordinate."""

    links: Links
    fe: LinkFE
    basis: ReducedBasis
    cms: object
    contact_TF: np.ndarray
    contact_TM: np.ndarray
    contact_centroid: np.ndarray
    picks: tuple[str, ...]
    pick_elements: np.ndarray
    stress_named: np.ndarray

    @property
    def contact_S(self) -> np.ndarray:
        """S (kinds, 6, m): per unit reduced coordinate, each kind's node set moved as a rigid
        body, given as a motion of the centre of mass in the body frame (translation m,
        rotation rad): the set's mean displacement u = T_F^T q and least-squares rotation
        theta = T_M^T q about its centroid C carry the centre of mass by u + C x theta. Work
        conjugate to the modal force Q = T_F F + T_M M_C of that kind's wrench, so contact
        gaps that follow S q make the contact's coupling with the elastic coordinates
        conservative (``links.contact_gaps = "elastic"``)."""
        th = np.swapaxes(self.contact_TM, 1, 2)  # (kinds, 3, m)
        u = np.swapaxes(self.contact_TF, 1, 2)
        pos = u + np.cross(self.contact_centroid[:, :, None], th, axisa=1, axisb=1, axisc=1)
        return np.concatenate([pos, th], axis=1)

    @property
    def center_of_mass(self) -> np.ndarray:
        """Centre of mass (3,) m in the link frame (from the rigid node)."""
        return self.fe.props.center_of_mass

    @property
    def n_modes(self) -> int:
        return self.basis.n_modes

    def bore_displacement_modes(self) -> np.ndarray:
        """(2, m, 3): the mean displacement of the rear and front bore's interface nodes
        (what their joint markers follow) per unit reduced coordinate, link frame."""
        Phi = self.basis.Phi.reshape(len(self.fe.mesh.nodes), 3, -1)
        return np.stack([Phi[self.basis.interface[b]].mean(0).T
                         for b in ("rear_bore", "front_bore")])

    def free_projection(self) -> np.ndarray:
        """P (n_free, m): the coupled deformation Phi q projected on the free-free,
        mass-normalised modes of the decoupled route, p = Phi_free^T M Phi q = P q."""
        return self.basis.free_shapes.T @ (self.fe.M @ self.basis.Phi)


def flexible_link_model(params: Params, links: Links | None = None) -> FlexibleLinkModel:
    """Build the FE link, the reduced basis ``params.links`` asks for and the Exudyn
    interface (a few seconds on the paper mesh). Bad choices raise ParameterError first."""
    from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface

    links = links or params.links
    fe = build_link(params.link, links.mesh)
    basis = reduced_basis(fe, links.basis, links.free_modes, links.interface_nodes)
    fem = FEMinterface()
    fem.nodes = {"Position": np.array(fe.mesh.nodes, float)}
    fem.elements = [{"Name": "link", "Hex8": np.array(fe.mesh.hexes, int)}]
    fem.massMatrix, fem.stiffnessMatrix = fe.M.tocsr(), fe.K.tocsr()
    fem.modeBasis = {"matrix": basis.Phi, "type": "NormalModes"}
    fem.eigenValues = basis.omega**2
    cms = ObjectFFRFreducedOrderInterface(fem)
    ml = ModalLink(fe.mesh.nodes - fe.props.center_of_mass, basis.Phi, basis.omega,
                   fe.mesh.node_sets, np.zeros((0, 0)))
    TF, TM, C = zip(*(ml.set_projector(KIND_SETS[k]) for k in CONTACT_KINDS))
    picks = tuple(p for p in STRESS_PICKS if p in fe.mesh.picks)
    elements = np.array([fe.mesh.picks[p] for p in picks], int)
    S = basis_stress_modes(fe, basis, elements)  # (m, picks, 6)
    return FlexibleLinkModel(links, fe, basis, cms, np.array(TF), np.array(TM), np.array(C),
                             picks, elements, S)


@dataclass(frozen=True)
class FlexibleBody:
    """Handles of one flexible link: its rigid ``node`` (at the link-frame origin), the
    ``body`` object, the ``modal_node`` (generic ODE2 node of the modal coordinates)."""

    node: int
    body: int
    modal_node: int


def add_flexible_link(mbs, model: FlexibleLinkModel, origin, rotation, gravity,
                      velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0)
                      ) -> FlexibleBody:
    """Add one flexible link with its frame at ``origin`` (3,) m, ``rotation`` (3, 3) link
    -> global, with gravity (3,) m/s^2 and Table II's modal damping."""
    b = model.basis
    d = model.cms.AddObjectFFRFreducedOrder(
        mbs, positionRef=[float(x) for x in origin], rotationMatrixRef=np.asarray(rotation),
        initialVelocity=list(map(float, velocity)),
        initialAngularVelocity=list(map(float, angular_velocity)),
        gravity=[float(x) for x in gravity])
    body = d["oFFRFreducedOrder"]
    mbs.SetObjectParameter(body, "dampingMatrixReduced", np.diag(2 * b.zeta * b.omega))
    return FlexibleBody(d["nRigidBody"], body, d["nGenericODE2"])


def bore_point(model: FlexibleLinkModel, bore: str) -> np.ndarray:
    """The centre (3,) m of pin bore ``bore`` (rear_bore/front_bore) in the link frame."""
    return bore_centre(model.fe, bore)


def bore_marker(mbs, model: FlexibleLinkModel, body: int, bore: str,
                rotation: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """A ``MarkerSuperElementRigid`` at the centre of ``bore`` averaging its interface nodes
    (equal weights), its axes those of the link frame turned by ``rotation`` (3, 3) (columns:
    the marker axes in the link frame; default identity); (marker, its point (3,) m link
    frame)."""
    import exudyn as exu
    import exudyn.itemInterface as ei

    idx = model.basis.interface[bore]
    point = bore_point(model, bore)
    offset = point - model.fe.mesh.nodes[idx].mean(0)
    rot = np.eye(3) if rotation is None else np.asarray(rotation, float)
    m = mbs.AddMarker(ei.MarkerSuperElementRigid(
        bodyNumber=body, localHT=exu.HT(rotation=rot, translation=offset),
        meshNodeNumbers=[int(i) for i in idx], weightingFactors=[1.0 / len(idx)] * len(idx)))
    return m, point


def pin_end_marker(mbs, model: FlexibleLinkModel, body: int, bore: str, point) -> int:
    """A marker at ``point`` (3,) m (link frame) moving with the interface nodes of ``bore``
    on the same side of the link's mid-plane z = 0 (a ``MarkerSuperElementRigid``, which
    takes an offset from their mean)."""
    import exudyn.itemInterface as ei

    idx = model.basis.interface[bore]
    nodes = model.fe.mesh.nodes
    idx = idx[np.sign(nodes[idx, 2]) == np.sign(point[2])]
    offset = np.asarray(point, float) - nodes[idx].mean(0)
    return mbs.AddMarker(ei.MarkerSuperElementRigid(
        bodyNumber=body, offset=offset.tolist(), meshNodeNumbers=[int(i) for i in idx],
        weightingFactors=[1.0 / len(idx)] * len(idx)))


def add_modal_loads(mbs, modal_node: int, n_modes: int) -> list[int]:
    """One ``LoadCoordinate`` (zero) on each modal coordinate of ``modal_node``."""
    import exudyn.itemInterface as ei

    out = []
    for k in range(n_modes):
        m = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=modal_node, coordinate=k))
        out.append(mbs.AddLoad(ei.LoadCoordinate(markerNumber=m, load=0.0)))
    return out


def contact_modal_forces(model: FlexibleLinkModel, A: np.ndarray, F: np.ndarray,
                         M: np.ndarray) -> np.ndarray:
    """Modal forces (n, m) of the contact forces on n flexible links: A (n, 3, 3) rotation;
    F (kinds, n, 3) N global force of each kind, M (kinds, n, 3) N m its moment about the
    centre of mass (global); spread on each kind's node set (``KIND_SETS``)."""
    Fb = np.einsum("nji,knj->kni", A, F)  # body frame
    Mb = np.einsum("nji,knj->kni", A, M) - np.cross(model.contact_centroid[:, None], Fb)
    return (np.einsum("kni,kmi->nm", Fb, model.contact_TF)
            + np.einsum("kni,kmi->nm", Mb, model.contact_TM))


def named_stresses(model: FlexibleLinkModel, q: np.ndarray) -> np.ndarray:
    """Stresses (..., picks, 6) Pa of the named elements for modal coordinates q (..., m)."""
    return np.einsum("...m,mpc->...pc", q, model.stress_named)
