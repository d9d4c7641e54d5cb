"""VTU output of meshes and mode shapes for ParaView (meshio lives only in trackchain.io)."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

from trackchain.fe_link.mesh import Mesh
from trackchain.io.files import atomic_path


def write_mesh_vtu(path: str | Path, mesh: Mesh, shapes: np.ndarray | None = None,
                   freqs_hz: np.ndarray | None = None,
                   cell_fields: dict[str, np.ndarray] | None = None) -> Path:
    """Write the hex8 mesh with node sets (point data ``set_<name>``, 0/1), regions and picks
    (cell data) and mode shapes (point data ``mode_<k>_<f>Hz``, (n, 3), mass-normalised)."""
    point_data: dict[str, np.ndarray] = {}
    for name, idx in mesh.node_sets.items():
        mask = np.zeros(mesh.n_nodes, dtype=np.int32)
        mask[idx] = 1
        point_data[f"set_{name}"] = mask
    pick_cells = np.zeros(mesh.n_elements, dtype=np.int32)
    for k, (name, idx) in enumerate(mesh.picks.items(), start=1):
        if name.startswith("element_"):
            pick_cells[idx] = k
        else:
            mask = np.zeros(mesh.n_nodes, dtype=np.int32)
            mask[idx] = 1
            point_data[f"pick_{name}"] = mask
    if shapes is not None:
        for k in range(shapes.shape[1]):
            label = f"mode_{k + 1}" + (f"_{freqs_hz[k]:.1f}Hz" if freqs_hz is not None else "")
            point_data[label] = shapes[:, k].reshape(-1, 3)
    cell_data = {"region": [mesh.region.astype(np.int32)], "pick": [pick_cells]}
    for name, values in (cell_fields or {}).items():
        cell_data[name] = [np.asarray(values, float)]
    m = meshio.Mesh(mesh.nodes, [("hexahedron", mesh.hexes)], point_data=point_data,
                    cell_data=cell_data)
    path = Path(path)
    with atomic_path(path) as tmp:
        meshio.write(tmp, m, file_format="vtu")
    return path


def read_cell_field(path: str | Path, name: str) -> np.ndarray:
    """A cell field (ne,) of a VTU file written by :func:`write_mesh_vtu`."""
    return np.asarray(meshio.read(path).cell_data[name][0])
