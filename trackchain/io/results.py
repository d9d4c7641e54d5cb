"""HDF5 files of a run: ``results.h5`` (:class:`RunRecord`) and ``postproc.h5``
(:class:`PostprocRecord`), written atomically and read back with every dataset checked.

The datasets and attributes are those of :mod:`trackchain.io.schema` (documented in
``docs/results.md``). A reader raises :class:`trackchain.errors.FileFormatError` with one line
that names the file and what is wrong: missing, empty, not HDF5, truncated, another format or
version, a missing or misshapen dataset.
"""

from __future__ import annotations

import dataclasses
import json
import typing
from pathlib import Path

import h5py
import numpy as np

from trackchain.errors import FileFormatError, InputError
from trackchain.io.files import atomic_path
from trackchain.io.schema import (
    CHUNK_ROWS,
    COMPRESS_ABOVE,
    FORMAT_VERSION,
    PATCH_NAMES,
    POSTPROC_FORMAT,
    RESULTS_FORMAT,
    CorrectedRecord,
    EveryLinkRecord,
    EveryStepLoads,
    EveryStepPatches,
    FatigueRecord,
    FlexibleRecord,
    PostprocRecord,
    ReferenceRecord,
    RunRecord,
    attribute_names,
    build,
    check_shapes,
    datasets,
    flatten,
    to_json,
)


def _write(path: str | Path, fmt: str, record, subs: dict | None = None) -> Path:
    """Write ``record`` (and the records ``subs``, {group: record}, under their group
    names) to ``path`` atomically."""
    path = Path(path)
    cls = type(record)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = fmt
            f.attrs["version"] = FORMAT_VERSION
            for name, stored, spec in attribute_names(cls):
                value = getattr(record.info, name)
                f.attrs[stored] = to_json(value) if spec.dtype == "json" else value
            for prefix, rec in [("", record)] + [(f"{g}/", r) for g, r in (subs or {}).items()]:
                arrays = flatten(rec)
                check_shapes(type(rec), arrays, f"{path} (writing {prefix or 'records'})")
                _write_datasets(f, type(rec), arrays, prefix)
    return path


def _write_datasets(f, cls: type, arrays: dict, prefix: str) -> None:
    for name, spec in datasets(cls):
        a = np.asarray(arrays[name])
        if spec.dtype == "str":
            a = np.array([str(x) for x in a], dtype="S")
        kw = {}
        if spec.shape[0] in ("n", "N", "s") and a.size > COMPRESS_ABOVE:
            kw = {"chunks": (min(CHUNK_ROWS, a.shape[0]),) + a.shape[1:],
                  "compression": "gzip", "compression_opts": 4, "shuffle": True}
        elif spec.shape[-1] == "s" and a.size > COMPRESS_ABOVE:  # series: fast lzf, a chunk
            # a series each (every_step_loads: 2.2 s for 310 MB, gzip 6.2 s, 6 % smaller)
            kw = {"chunks": (1,) * (a.ndim - 2) + a.shape[-2:], "compression": "lzf",
                  "shuffle": True}
        d = f.create_dataset(prefix + name, data=a, **kw)
        d.attrs["unit"], d.attrs["frame"], d.attrs["meaning"] = (spec.unit, spec.frame,
                                                                 spec.meaning)


def _read(path: str | Path, fmt: str, cls: type, what: str, subs: dict[str, type] | None = None):
    """(arrays, attribute values, info class, {group: arrays} of the sub-records ``subs``
    ({group: record class}) present in the file), every dataset and attribute checked."""
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(f"{path}: no such {what} file")
    if path.stat().st_size == 0:
        raise FileFormatError(f"{path}: empty file, not a {fmt} file")
    if not h5py.is_hdf5(path):
        raise FileFormatError(f"{path}: not an HDF5 file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FileFormatError(f"{path}: truncated or damaged HDF5 file ({exc})") from exc
    with f:
        found = f.attrs.get("format")
        if found != fmt:
            raise FileFormatError(f"{path}: not a {fmt} file (format: {found!r})")
        version = f.attrs.get("version", -1)
        if not isinstance(version, (int, np.integer)) or version != FORMAT_VERSION:
            raise FileFormatError(f"{path}: written by an incompatible format version {version} "
                                  f"(this trackchain reads version {FORMAT_VERSION}); compute "
                                  "it again")
        values = {}
        for name, stored, spec in attribute_names(cls):
            if stored not in f.attrs:
                raise FileFormatError(f"{path}: missing attribute {stored}")
            try:
                values[name] = _attribute(f.attrs[stored], spec)
            except (TypeError, ValueError) as exc:  # JSONDecodeError is a ValueError
                raise FileFormatError(f"{path}: attribute {stored} is not {spec.dtype} of "
                                      f"shape {spec.shape} ({exc})") from exc
        arrays = _read_datasets(f, path, cls, "")
        sub_arrays = {g: _read_datasets(f, path, c, f"{g}/") for g, c in (subs or {}).items()
                      if g in f}
    info_cls = typing.get_type_hints(cls)["info"]
    return arrays, values, info_cls, sub_arrays


def _read_datasets(f, path: Path, cls: type, prefix: str) -> dict[str, np.ndarray]:
    arrays = {}
    for name, spec in datasets(cls):
        where = prefix + name
        if where not in f or not isinstance(f[where], h5py.Dataset):
            raise FileFormatError(f"{path}: missing dataset {where}")
        try:
            a = f[where][()]
        except (OSError, RuntimeError) as exc:
            raise FileFormatError(f"{path}: dataset {where} cannot be read, the file is "
                                  f"truncated or damaged ({exc})") from exc
        arrays[name] = _decoded(a, spec.dtype)
        if arrays[name].dtype.kind not in KINDS[spec.dtype]:
            raise FileFormatError(f"{path}: dataset {where} holds {a.dtype} values, "
                                  f"expected {spec.dtype}")
    check_shapes(cls, arrays, f"{path}" + (f" ({prefix[:-1]})" if prefix else ""))
    return arrays


KINDS = {"float": "f", "int": "iu", "str": "U", "bool": "b"}  # numpy dtype kinds allowed


def _attribute(value, spec):
    """An attribute's value checked against its spec (TypeError, ValueError otherwise)."""
    if spec.dtype in ("str", "json"):
        if isinstance(value, bytes):
            value = value.decode()
        if not isinstance(value, str):
            raise TypeError(f"a {type(value).__name__}")
        return json.loads(value) if spec.dtype == "json" else value
    a = np.asarray(value)
    if a.shape != spec.shape or a.dtype.kind not in KINDS[spec.dtype]:
        raise ValueError(f"found {a.dtype} of shape {a.shape}")
    if spec.dtype == "bool":
        return bool(a)
    if spec.dtype == "int":
        return int(a)
    return a.astype(float) if a.ndim else float(a)


def _decoded(a: np.ndarray, dtype: str) -> np.ndarray:
    if dtype == "str":
        return np.array([x.decode() if isinstance(x, bytes) else str(x) for x in a])
    return a


# --------------------------------------------------------------------------------------------
def write_results(path: str | Path, record: RunRecord) -> Path:
    """Write the records of a run to ``path`` (HDF5) atomically, with its every-step
    records (``record.every_step``) under ``every_step/``."""
    subs = {g: getattr(record, g) for g in ("every_step", "flexible", "every_step_loads",
                                            "every_step_patches")
            if getattr(record, g) is not None}
    return _write(path, RESULTS_FORMAT, record, subs)


def read_results(path: str | Path) -> RunRecord:
    """The run record of a results file, every dataset checked against the description and
    the numbering of its parameters; FileFormatError otherwise."""
    from trackchain.params import params_from_dict, with_postproc_tables
    from trackchain.topology import CONTACT_KINDS, Topology

    arrays, values, info_cls, subs = _read(path, RESULTS_FORMAT, RunRecord, "results",
                                           {"every_step": RunRecord,
                                            "flexible": FlexibleRecord,
                                            "every_step_loads": EveryStepLoads,
                                            "every_step_patches": EveryStepPatches})
    try:
        values["params"] = params_from_dict(with_postproc_tables(values["params"]))
    except InputError as exc:
        raise FileFormatError(f"{path}: its parameters are not valid here ({exc})") from exc
    top = Topology.of(values["params"])
    info = info_cls(**values)
    numbering = (("bodies/number", top.moving_bodies), ("joints/number", top.joints),
                 ("contact/link_number", top.link_bodies), ("contact/kinds", CONTACT_KINDS))
    for name, expected in numbering:
        if list(arrays[name]) != list(expected):
            raise FileFormatError(f"{path}: dataset {name} does not match the numbering of "
                                  "the file's parameters")
    every = None
    chosen = top.parse_links(info.params.simulation.record_links)
    if bool(chosen) != ("every_step" in subs):
        raise FileFormatError(f"{path}: {'missing' if chosen else 'unexpected'} group "
                              f"every_step (simulation.record_links = "
                              f"{info.params.simulation.record_links!r})")
    if chosen:
        sub = subs["every_step"]
        for name, expected in (("bodies/number", top.chain_neighbours(chosen)),
                               ("joints/number", top.recorded_joints(chosen)),
                               ("contact/link_number", chosen),
                               ("contact/kinds", CONTACT_KINDS)):
            if list(sub[name]) != list(expected):
                raise FileFormatError(f"{path}: dataset every_step/{name} does not match "
                                      "simulation.record_links and the numbering")
        t, every_n = sub["time"], round(info.output_dt / info.dt)
        steps = np.arange(len(t)) * info.dt
        if (np.abs(t - steps).max(initial=0.0) > 1e-9 * max(steps[-1:].max(initial=1.0), 1.0)
                or not np.array_equal(t[::every_n], arrays["time"])):
            raise FileFormatError(f"{path}: dataset every_step/time is not every step "
                                  f"({info.dt:g} s) of the records' times")
        every = build(RunRecord, sub, info)
    flexible = _check_flexible(path, info, subs.get("flexible"), arrays["time"])
    from trackchain.fe_link.quasi_static import compact_component_names

    loads = _every_link_series(path, info, subs.get("every_step_loads"), arrays["time"],
                               top.link_bodies, "every_step_loads", "components",
                               compact_component_names(), EveryStepLoads)
    patches = _every_link_series(path, info, subs.get("every_step_patches"), arrays["time"],
                                 top.link_bodies, "every_step_patches", "values", PATCH_NAMES,
                                 EveryStepPatches)
    return dataclasses.replace(build(RunRecord, arrays, info), every_step=every,
                               flexible=flexible, every_step_loads=loads,
                               every_step_patches=patches)


def _every_link_series(path, info, sub: dict | None, times: np.ndarray, links, group: str,
                       what: str, names: tuple, cls: type):
    """An every-link, every-step group (``every_step_loads/``, ``every_step_patches/``) as a
    record of ``cls``, checked to hold every link of the numbering, the ``names`` and every
    step of the records' ``times``; None if absent, FileFormatError otherwise."""
    if sub is None:
        return None
    if (list(sub["link_number"]) != list(links) or tuple(sub["names"]) != tuple(names)
            or not np.array_equal(sub["time"][::round(info.output_dt / info.dt)], times)):
        raise FileFormatError(f"{path}: group {group} does not hold every link's {what} "
                              f"{names[0]} ... at every step ({info.dt:g} s) of the "
                              "records' times")
    return build(cls, sub, None)


def _check_flexible(path, info, sub: dict | None, times: np.ndarray) -> FlexibleRecord | None:
    """The ``flexible/`` group, present exactly for an ffrf run with its links' numbers and
    every step's time; FileFormatError otherwise."""
    links = info.params.flexible_links()
    if bool(links) != (sub is not None):
        raise FileFormatError(f"{path}: {'missing' if links else 'unexpected'} group "
                              f"flexible (links.model = {info.params.links.model!r})")
    if sub is None:
        return None
    if list(sub["link_number"]) != links:
        raise FileFormatError(f"{path}: dataset flexible/link_number does not match "
                              "links.flexible")
    t, every_n = sub["time"], round(info.output_dt / info.dt)
    if not np.array_equal(t[::every_n], times):
        raise FileFormatError(f"{path}: dataset flexible/time is not every step "
                              f"({info.dt:g} s) of the records' times")
    return build(FlexibleRecord, sub, None)


# the optional groups of postproc.h5: group -> record (a PostprocRecord field of that name)
POSTPROC_SUBS = {"fatigue": FatigueRecord, "corrected": CorrectedRecord,
                 "reference": ReferenceRecord, "every_link": EveryLinkRecord}


def write_postproc(path: str | Path, record: PostprocRecord) -> Path:
    """Write the post-processing of a link to ``path`` (HDF5) atomically, with its fatigue
    damage (``record.fatigue``, if computed) under ``fatigue/``."""
    subs = {g: getattr(record, g) for g in POSTPROC_SUBS if getattr(record, g) is not None}
    return _write(path, POSTPROC_FORMAT, record, subs)


def read_postproc(path: str | Path) -> PostprocRecord:
    """The post-processing record of a postproc file, every dataset checked (``fatigue/``
    too, if present: its per-element arrays must match the elements of ``elements/``)."""
    arrays, values, info_cls, subs = _read(path, POSTPROC_FORMAT, PostprocRecord, "postproc",
                                           POSTPROC_SUBS)
    ne = len(arrays["elements/peak_von_mises_dynamic"])
    shape = arrays["picks/stress_dynamic"].shape
    n_t = len(arrays["time"])
    for group, name, expect in (("fatigue", "damage_dynamic", (ne,)),
                                ("reference", "peak_von_mises", (ne,)),
                                ("reference", "stress", shape),
                                ("corrected", "load_components", (n_t, None)),
                                ("corrected", "dynamic_part", (n_t, None))):
        got = subs[group][name].shape if group in subs else None
        if got is not None and (len(got) != len(expect) or any(
                e is not None and g != e for g, e in zip(got, expect))):
            raise FileFormatError(f"{path}: dataset {group}/{name} has shape {got}, expected "
                                  f"{expect} (as time, elements/ and picks/)")
    built = {g: build(cls, subs[g], None) if g in subs else None
             for g, cls in POSTPROC_SUBS.items()}
    return dataclasses.replace(build(PostprocRecord, arrays, info_cls(**values)), **built)
