"""Stopping a run by signal, and Exudyn's allocation warning (trackchain.model.solver).

References: the contract of docs/cli.md: SIGINT and SIGTERM end `trackchain simulate` like a
failure (records up to then written atomically, ``completed = false``, the message
"interrupted (SIGINT)" or "(SIGTERM)" at t = ..., exit code 130 or 143); Exudyn's own check
(exudyn.solver.CheckSolverInfoStatistics) prints its warning outside the quiet context and
not inside it.
"""

import json
import os
import random
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from trackchain.io.results import read_results
from trackchain.model.solver import STOP_SIGNALS, quiet_allocation_check, stop_on_signals


def _start_and_stop(tmp_path, sig: signal.Signals, after_steps: int, pause: float):
    """``trackchain simulate`` of 3 s in a subprocess, sent ``sig`` ``pause`` s after its
    progress bar has passed ``after_steps`` steps; (exit code, summary, stderr, folder)."""
    out = tmp_path / sig.name
    p = subprocess.Popen([sys.executable, "-m", "trackchain", "simulate", "--t-end", "3",
                          "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen, deadline = b"", time.time() + 120
    while time.time() < deadline:  # tqdm redraws with \r: read bytes, not lines
        seen += os.read(p.stderr.fileno(), 256)
        done = [int(x) for x in re.findall(rb"\| (\d+)/\d+ \[", seen)]
        if done and done[-1] >= after_steps:
            break
    time.sleep(pause)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    return p.returncode, json.loads((out / "summary.json").read_text()), err.decode(), out


@pytest.mark.parametrize("attempt", [1, 2])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_run_like_a_failure(tmp_path, sig, attempt):
    """At a random step (the bar's count, then a random pause up to 0.3 s, so the signal
    lands anywhere in Exudyn's step or in the pre- and post-step): exit 130 / 143, the
    records up to then readable, the message naming the signal and the time reached."""
    rng = random.Random()
    code, summary, err, out = _start_and_stop(tmp_path, sig, rng.randint(200, 1200),
                                              rng.uniform(0.0, 0.3))
    assert code == STOP_SIGNALS[sig.name]
    assert summary["completed"] is False and summary["interrupted"] == sig.name
    m = re.fullmatch(rf"interrupted \({sig.name}\) at t = ([0-9.]+) s", summary["message"])
    assert m, summary["message"]
    rec = read_results(out / "results.h5")
    assert not rec.info.completed and rec.info.message == summary["message"]
    t_stop = float(m.group(1))
    assert 0.05 <= t_stop < 3.0 and rec.time[-1] <= t_stop + 1e-12
    assert np.all(np.isfinite(rec.bodies.position))
    assert "Traceback" not in err and "memory allocations" not in err
    assert not list(out.glob("*.part"))


def test_the_handlers_are_restored_and_record_the_first_signal():
    before = signal.getsignal(signal.SIGTERM)
    with stop_on_signals() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
        assert stop.name == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is before


def test_allocation_warning_silenced_inside_only(capfd):
    import exudyn
    import exudyn.solver as es

    many = [-10**9] * len(exudyn.special.InfoStat(False))  # as if 1e9 allocations were made
    with quiet_allocation_check():
        es.CheckSolverInfoStatistics("solver", many, 1)
    assert "memory allocations" not in capfd.readouterr().out
    es.CheckSolverInfoStatistics("solver", many, 1)
    assert "memory allocations" in capfd.readouterr().out
