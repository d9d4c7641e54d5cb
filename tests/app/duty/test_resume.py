"""A duty cycle killed and resumed (trackchain.app.duty.mission, .segment and
trackchain.model.chunked): SIGTERM ends a run between checkpoints, ``--resume`` goes on from
the last whole chunk, and the result is that of the uninterrupted run, bit for bit; a resume
of a folder whose parameters or code version changed is refused before any work.

Reference: the same duty cycle run without interruption."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from trackchain.app.duty.mission import run_mission
from trackchain.errors import InputError


@pytest.fixture(scope="module")
def duty(tiny_duty):
    return tiny_duty[0].parent


@pytest.fixture(scope="module")
def uninterrupted(tiny_duty):
    return tiny_duty[1]


def _results(out: Path) -> dict:
    res = {}
    for seg in ("flat", "rough"):
        with np.load(out / "segments" / f"{seg}-m0" / "result.npz") as z:
            res.update({f"{seg}.{k}": z[k] for k in z.files})
    return res


def test_a_run_killed_by_sigterm_and_resumed_equals_the_uninterrupted_one(duty,
                                                                          uninterrupted):
    out = duty / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "trackchain", "duty-cycle",
                             str(duty / "duty.toml"), "--out", str(out), "--workers", "1",
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    cp = out / "segments" / "flat-m0" / "checkpoint.pkl"
    t0 = time.time()
    while not cp.exists() and proc.poll() is None and time.time() - t0 < 300:
        time.sleep(0.05)
    assert cp.exists(), proc.communicate()
    time.sleep(0.3)  # into a later chunk
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 143, err
    assert "--resume" in err and "SIGTERM" in err
    status = json.loads((out / "segments" / "flat-m0" / "segment.json").read_text())
    assert not status["completed"] and "SIGTERM" in status["message"]
    assert not (out / "life.json").exists()  # nothing that looks complete
    life = run_mission(None, out, workers=1, progress=False, resume=True)
    assert life["completed"]
    st = json.loads((out / "segments" / "flat-m0" / "segment.json").read_text())
    assert st["resumed_from_s"] > 0  # went on from a checkpoint, not from the start
    a, b = _results(uninterrupted), _results(out)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    la = json.loads((uninterrupted / "life.json").read_text())
    assert la["weakest"] == life["weakest"]
    assert la["per_link"] == life["per_link"]


def test_a_resume_is_refused_when_the_parameters_or_the_version_changed(duty,
                                                                         uninterrupted):
    out = uninterrupted
    copy = out / "duty_cycle.toml"
    text = copy.read_text()
    try:
        copy.write_text(text.replace("share = 0.6", "share = 0.5").replace("share = 0.4",
                                                                           "share = 0.5"))
        with pytest.raises(InputError, match="digest"):
            run_mission(None, out, workers=1, progress=False, resume=True)
    finally:
        copy.write_text(text)
    man = out / "manifest.json"
    m = man.read_text()
    try:
        man.write_text(m.replace('"trackchain_version": "', '"trackchain_version": "0.0.0-'))
        with pytest.raises(InputError, match="trackchain_version"):
            run_mission(None, out, workers=1, progress=False, resume=True)
    finally:
        man.write_text(m)
    with pytest.raises(InputError, match="no duty-cycle run"):
        run_mission(None, duty / "nothing", workers=1, progress=False, resume=True)
    with pytest.raises(InputError, match="exists"):
        run_mission(duty / "duty.toml", out, workers=1, progress=False)
    other = duty / "other"
    other.mkdir(exist_ok=True)
    (other / "keep.txt").write_text("not a run")
    with pytest.raises(InputError, match="not a duty-cycle run folder"):
        run_mission(duty / "duty.toml", other, workers=1, progress=False, force=True)
    assert (other / "keep.txt").is_file()
