"""The results file of a vehicle run (HDF5), written atomically; layout in the README.

Every dataset is indexed by output step first. Units SI; frames as named (``_global``:
global frame; ``_link``: the link's own frame; ``_body``: the body's centroidal frame;
``_local``: the joint's marker frame as Exudyn reports it).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import h5py
import numpy as np

from trackchain.io.files import atomic_path

FORMAT = "trackchain-results"
VERSION = 1

LAYOUT = {  # dataset -> (record key, description)
    "bodies/position": ("position", "centre of mass (n_out, 105, 3) m, global"),
    "bodies/euler_parameters": ("euler_parameters", "(n_out, 105, 4), body -> global"),
    "bodies/velocity": ("velocity", "(n_out, 105, 3) m/s, global"),
    "bodies/angular_velocity_body": ("angular_velocity_body", "(n_out, 105, 3) rad/s, body"),
    "bodies/acceleration": ("acceleration", "(n_out, 105, 3) m/s^2, global"),
    "bodies/angular_acceleration_body": ("angular_acceleration_body",
                                         "(n_out, 105, 3) rad/s^2, body"),
    "joints/multipliers": ("joint_multipliers", "Exudyn's raw multipliers (n_out, 102, 5)"),
    "joints/force_local": ("joint_force_local", "Exudyn ForceLocal (n_out, 102, 3) N"),
    "joints/torque_local": ("joint_torque_local", "Exudyn TorqueLocal (n_out, 102, 3) N m"),
    "cut/force": ("cut_force", "spring-damper forces (n_out, 2 sides, 2 pin ends, 3) N"),
    "contact/force_global": ("contact_force_global", "(n_out, 6 kinds, 84 links, 3) N"),
    "contact/force_link": ("contact_force_link", "(n_out, 6, 84, 3) N, link frame"),
    "contact/moment_global": ("contact_moment_global",
                              "(n_out, 6, 84, 3) N m about the link centre of mass, global"),
    "contact/point_global": ("contact_point_global", "(n_out, 6, 84, 3) m, NaN if none"),
    "contact/force_peak": ("contact_force_peak",
                           "(n_out, 6, 84) N, largest |force| of each kind on each link over "
                           "the steps of the output interval ending at the record"),
    "sprocket/angle": ("sprocket_angle", "(n_out, 2) rad about Z, right and left"),
}


JOINT_DATA = {  # static joint description (from the built system), order joints/number
    "body0": "paper number of the joint's body 0 (its multipliers' force acts on it, +)",
    "body1": "paper number of body 1",
    "u0": "(102, 3) m, joint point in body 0's frame, from its centre of mass",
    "u1": "(102, 3) m, joint point in body 1's frame",
    "H0": "(102, 3, 3) joint frame axes (columns) in body 0's frame",
    "H1": "(102, 3, 3) joint frame axes (columns) in body 1's frame",
}


def _stamp(f, fmt: str) -> None:
    """Format, version and producing trackchain version on an open HDF5 file."""
    import trackchain

    f.attrs["format"] = fmt
    f.attrs["version"] = VERSION
    f.attrs["trackchain_version"] = trackchain.__version__


def write_results(path: str | Path, data: dict[str, np.ndarray], *, params, body_numbers,
                  joint_numbers, link_numbers, kinds, attrs: dict,
                  joint_data: dict[str, np.ndarray] | None = None) -> Path:
    """Write the records of a run to ``path`` (HDF5) atomically."""
    path = Path(path)
    import exudyn

    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _stamp(f, FORMAT)
            f.attrs["exudyn_version"] = exudyn.__version__
            f.attrs["params_json"] = json.dumps(dataclasses.asdict(params))
            for k, v in attrs.items():
                f.attrs[k] = v
            f["time"] = data.get("time", np.zeros(0))
            f["bodies/number"] = np.asarray(body_numbers)
            f["joints/number"] = np.asarray(joint_numbers)
            f["contact/link_number"] = np.asarray(link_numbers)
            f["contact/kinds"] = np.array(kinds, dtype="S")
            for key, desc in JOINT_DATA.items():
                if joint_data is not None and key in joint_data:
                    f[f"joints/{key}"] = joint_data[key]
                    f[f"joints/{key}"].attrs["description"] = desc
            for name, (key, desc) in LAYOUT.items():
                if key in data:
                    ds = f.create_dataset(name, data=data[key], compression="gzip",
                                          compression_opts=1)
                    ds.attrs["description"] = desc
    return path


def _read(path: str | Path, fmt: str, what: str) -> dict:
    """All datasets and attributes of an HDF5 file of format ``fmt`` and our ``VERSION``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} file {path} not found")
    out: dict = {}
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != fmt or int(f.attrs.get("version", -1)) != VERSION:
            raise ValueError(f"{path}: not a {fmt} file of version {VERSION}")
        out["attrs"] = dict(f.attrs)
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


def read_results(path: str | Path) -> dict:
    """All datasets and attributes of a results file; refuses another format or version."""
    return _read(path, FORMAT, "results")

POSTPROC_FORMAT = "trackchain-postproc"


def write_postproc(path: str | Path, post, summary: dict) -> Path:
    """Write a :class:`trackchain.postproc.pipeline.LinkPost` to HDF5, atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _stamp(f, POSTPROC_FORMAT)
            f.attrs["link"] = post.link
            f.attrs["summary_json"] = json.dumps(summary)
            f["time"] = post.time
            f["frequencies_hz"] = post.frequencies_hz
            f["damping_ratio"] = post.damping
            for name, q in post.modal_forces.items():
                f[f"modal_forces/{name.replace(':', '_')}"] = q
            f["modal_coordinates/dynamic"] = post.P_dynamic
            f["modal_coordinates/static"] = post.P_static
            f["picks/names"] = np.array(list(post.picks), dtype="S")
            f["picks/elements"] = np.array(list(post.picks.values()))
            f["picks/stress_dynamic"] = post.stress_dynamic
            f["picks/stress_static"] = post.stress_static
            f["picks/node_displacement_dynamic"] = post.node_displacement_dynamic
            f["picks/node_displacement_static"] = post.node_displacement_static
            f["reactions/rear_force_link"] = post.rear_force_link
            f["reactions/front_force_link"] = post.front_force_link
            if post.all_links is not None:
                f["all_links/links"] = post.all_links["links"]
                for name, q in post.all_links["groups"].items():
                    f.create_dataset(f"all_links/modal_forces/{name}", data=q,
                                     compression="gzip", compression_opts=1)
                for name in ("P_dynamic", "P_static"):
                    f.create_dataset(f"all_links/{name}", data=post.all_links[name],
                                     compression="gzip", compression_opts=1)
            f["elements/peak_von_mises_dynamic"] = post.peak_vm_dynamic
            f["elements/peak_von_mises_static"] = post.peak_vm_static
    return path


def read_postproc(path: str | Path) -> dict:
    """All datasets and attributes of a postproc file; refuses another format or version."""
    return _read(path, POSTPROC_FORMAT, "postproc")
