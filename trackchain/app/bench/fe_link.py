"""The FE link: per mesh resolution, the wall seconds of meshing, of assembling K and M, and of
the free-free modal analysis (consistent mass)."""

from __future__ import annotations

import time
from collections.abc import Sequence

from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.link import mass_properties
from trackchain.fe_link.mesh import build_link_mesh
from trackchain.params import load_params


def bench_fe_link(mesh_names: Sequence[str], n_modes: int, repeat: int = 1) -> dict:
    """Best-of-``repeat`` wall seconds of meshing, assembly and modes per resolution."""
    link = load_params().link
    out = {}
    for name in mesh_names:
        res = link.mesh.get(name)
        best: dict[str, float] = {}
        for _ in range(repeat):
            t0 = time.perf_counter()
            mesh = build_link_mesh(link.geometry, res)
            t1 = time.perf_counter()
            rho = mass_properties(mesh, link.mass).density
            D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
            t2 = time.perf_counter()
            K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, link.mesh.formulation)
            M = assembly.mass_matrix(mesh.nodes, mesh.hexes, rho)
            t3 = time.perf_counter()
            modal.free_modes(K, M, n_modes)
            t4 = time.perf_counter()
            for key, dt in (("mesh_s", t1 - t0), ("assembly_s", t3 - t2),
                            (f"modes{n_modes}_s", t4 - t3)):
                best[key] = min(best.get(key, float("inf")), dt)
        out[name] = {"n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements,
                     "n_dof": 3 * mesh.n_nodes, **{k: round(v, 4) for k, v in best.items()}}
    return out
