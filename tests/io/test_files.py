"""Atomic writes: a crash never leaves a half-written file under the final name."""

import json

import pytest

from trackchain.io.files import atomic_path, write_json


def test_write_json_roundtrip(tmp_path):
    import numpy as np

    p = write_json(tmp_path / "a" / "x.json", {"v": np.arange(3), "f": np.float64(1.5)})
    assert json.loads(p.read_text()) == {"v": [0, 1, 2], "f": 1.5}


def test_crash_leaves_old_file_and_no_partial(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash")
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_unserialisable_data_writes_nothing(tmp_path):
    with pytest.raises(TypeError):
        write_json(tmp_path / "x.json", {"bad": object()})
    assert list(tmp_path.iterdir()) == []


def test_written_files_have_ordinary_permissions(tmp_path):
    import os
    import stat

    p = write_json(tmp_path / "x.json", {"a": 1})
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask
