"""The finite element track link: mesh, matrices, mass properties, modes and stress modes.

This is the single source of the link's rigid-body data for the vehicle
(:func:`mass_properties`) and of its modes and stress modes for the post-processor.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

import numpy as np
import scipy.sparse as sp

from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.mesh import Mesh, build_link_mesh
from trackchain.fe_link.stress import stress_modes
from trackchain.params import Link, ParameterError


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body data of the link in the link frame.

    mass kg; volume m^3; density kg/m^3; center_of_mass (3,) m; inertia (3, 3) kg m^2 about the
    centre of mass, axes of the link frame.
    """

    mass: float
    volume: float
    density: float
    center_of_mass: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class LinkFE:
    """An assembled link model: mesh, material matrix D (6, 6) Pa, K (3n, 3n) N/m and the
    consistent M (3n, 3n) kg, dofs interleaved x, y, z per node."""

    mesh_name: str
    mesh: Mesh
    D: np.ndarray
    K: sp.csr_matrix
    M: sp.csr_matrix
    props: MassProperties

    @property
    def M_lumped(self) -> sp.csr_matrix:
        """Row-sum lumped mass (diagonal), kg."""
        return assembly.lumped_mass_matrix(self.M)


def mass_properties(mesh: Mesh, mass: float) -> MassProperties:
    """Mass, centre of mass and inertia of the meshed solid with density chosen so that it
    weighs ``mass`` kg (3x3x3 Gauss: exact for the trilinear geometry)."""
    pts, wts = hex8.gauss_points(3)
    N, dN = hex8.shape_functions(pts)
    X = mesh.nodes[mesh.hexes]
    det, _ = hex8.jacobian(X, dN)
    return quadrature_mass_properties(np.einsum("ga,eai->egi", N, X), det * wts, mass)


def quadrature_mass_properties(x: np.ndarray, dV: np.ndarray, mass: float) -> MassProperties:
    """Mass properties of a solid from its quadrature points x (ne, ng, 3) m and weights
    dV (ne, ng) m^3, with the density that makes it weigh ``mass`` kg (any element)."""
    volume = float(dV.sum())
    density = mass / volume
    com = np.einsum("eg,egi->i", dV, x) / volume
    r = x - com
    second = density * np.einsum("eg,egi,egj->ij", dV, r, r)
    inertia = np.trace(second) * np.eye(3) - second
    return MassProperties(mass, volume, density, com, inertia)


def link_mesh(link: Link, mesh_name: str = "paper") -> Mesh:
    """The mesh of the link of ``link`` at resolution ``mesh_name`` (coarse|paper|fine),
    without assembling its matrices."""
    return build_link_mesh(link.geometry, link.mesh.get(mesh_name))  # validates the name


def build_link(link: Link, mesh_name: str = "paper") -> LinkFE:
    """Mesh and assemble the link of ``link`` at resolution ``mesh_name`` (coarse|paper|fine)."""
    mesh = link_mesh(link, mesh_name)
    props = mass_properties(mesh, link.mass)
    D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, link.mesh.formulation)
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, props.density)
    return LinkFE(mesh_name, mesh, D, K, M, props)


def link_modes(fe: LinkFE, n_modes: int, lumped: bool = False) -> modal.Modes:
    """Free-free elastic modes of the link (consistent or lumped mass)."""
    return modal.free_modes(fe.K, fe.M_lumped if lumped else fe.M, n_modes)


def mode_kinds(fe: LinkFE, modes: modal.Modes) -> list[str]:
    """Kind of each mode (see :func:`trackchain.fe_link.modal.classify_mode`)."""
    return [modal.classify_mode(fe.mesh.nodes, modes.shapes[:, k])
            for k in range(modes.shapes.shape[1])]


def link_stress_modes(fe: LinkFE, modes: modal.Modes) -> np.ndarray:
    """Element-centre stress of each mode per unit modal coordinate (n_modes, ne, 6), Pa."""
    return stress_modes(fe.mesh.nodes, fe.mesh.hexes, fe.D, modes.shapes)


def paper_reference() -> dict:
    """The paper's tables (Table I, Table II, vehicle data) as packaged JSON."""
    text = (resources.files("trackchain") / "data" / "paper_reference.json").read_text()
    return json.loads(text)


def modal_damping_ratios(n_modes: int) -> np.ndarray:
    """Modal damping ratios zeta_k (n_modes,), dimensionless (Table II's percent / 100), of
    the first ``n_modes`` modes: Table II's experimental modal analysis gives ten."""
    percent = paper_reference()["table2_experimental_modal_analysis"]["damping_ratio_percent"]
    n = len(percent)
    if not (isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool)
            and 1 <= n_modes <= n):
        raise ParameterError(f"modes = {n_modes!r}: must lie in [1, {n}] (Table II damping)")
    return np.asarray(percent[:n_modes], float) / 100.0


MAX_STRESS_MODES = 1000  # the most modes a stress route may be asked for (--stress-modes)


def extended_damping_ratios(n_modes: int) -> np.ndarray:
    """Damping ratios (n_modes,) for any number of modes: Table II's for the first ten, and
    for higher modes (which Table II did not measure) the mean of its ten ratios (0.19 %), a
    constant-ratio (structural) damping; the choice is stated in docs/link-stress.md section 13."""
    if not (isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool)
            and n_modes >= 1):
        raise ParameterError(f"modes = {n_modes!r}: must be an integer >= 1")
    table = modal_damping_ratios(10)
    return np.concatenate([table, np.full(max(n_modes - 10, 0), table.mean())])[:n_modes]


@dataclass(frozen=True)
class LinkAnalysis:
    """Result of the free-free modal analysis of the link (consistent and lumped mass)."""

    fe: LinkFE
    modes: modal.Modes
    lumped: modal.Modes
    kinds: list[str]

    def summary(self) -> dict:
        """The JSON record of ``trackchain modes`` (docs/cli.md)."""
        ref = paper_reference()["table1_link_natural_frequencies_hz"]
        n = len(self.modes.frequencies_hz)
        p = self.fe.props
        return {
            "mesh": self.fe.mesh_name,
            "n_nodes": self.fe.mesh.n_nodes,
            "n_elements": self.fe.mesh.n_elements,
            "mass_kg": p.mass,
            "density_kg_m3": p.density,
            "volume_m3": p.volume,
            "center_of_mass_m": p.center_of_mass,
            "inertia_kgm2": p.inertia,
            "consistent_hz": self.modes.frequencies_hz,
            "lumped_hz": self.lumped.frequencies_hz,
            "kinds": self.kinds,
            "table1_consistent_hz": ref["consistent_mass"][:n],
            "table1_lumped_hz": ref["lumped_mass"][:n],
            "node_sets": {k: len(v) for k, v in self.fe.mesh.node_sets.items()},
            "picks": dict(self.fe.mesh.picks),
        }


def analyse_link(link: Link, mesh_name: str = "paper", n_modes: int = 10) -> LinkAnalysis:
    """Build the link and compute its first ``n_modes`` free-free modes, both mass models."""
    if not (isinstance(n_modes, int) and 1 <= n_modes <= 100):
        raise ParameterError(f"n = {n_modes!r}: must be an integer in [1, 100]")
    fe = build_link(link, mesh_name)
    modes = link_modes(fe, n_modes)
    return LinkAnalysis(fe, modes, link_modes(fe, n_modes, lumped=True), mode_kinds(fe, modes))
