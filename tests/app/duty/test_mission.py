"""The mission's damage per km and life (trackchain.app.duty.mission, .segment).

References: the rainflow count of the repeated history (the repeat rule of a segment's
residue), the share-weighted sum of the segments' damage per km with the distance each drove
(the mission's damage per km), time shares weighted by the measured speeds."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from trackchain.app.duty.mission import boundary_damage, distance_shares, member_life
from trackchain.app.duty.segment import closed_damage
from trackchain.app.duty.spec import mission_from_dict
from trackchain.params import load_params
from trackchain.postproc.kernels import RainflowState, stream_peaks_and_damage

SN = dataclasses.replace(load_params().fatigue, cutoff_amplitude=30e6)


def _count(x: np.ndarray) -> RainflowState:
    rows = np.zeros((6 * len(x), x.shape[1]))
    rows[::6] = x  # uniaxial: the signed von Mises is x
    st = RainflowState(len(x), cap=4)
    stream_peaks_and_damage(rows, st, SN)
    return st


def _history(seed, n=800, e=3):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0, 15e6, (e, n)), 1) + 60e6 * np.sin(np.linspace(0, 9, n))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_repeat_rule_is_the_count_of_the_history_repeated(seed):
    """A history H's full cycles and its residue closed with itself (closed_damage) are
    what each further repeat of H adds to the four-point count of H repeated: the count of
    H H H less that of H H."""
    h = _history(seed)
    one = _count(h).ended(SN)
    closed = closed_damage(one.full[None], one.residue[None], one.residue_n[None], SN)[0]
    two, three = (_count(np.tile(h, k)).ended(SN).full for k in (2, 3))
    np.testing.assert_allclose(closed[:, [0, 1, 3]], (three - two)[:, [0, 1, 3]],
                               rtol=1e-9)
    assert closed[:, 0].min() > 0  # damage above the cut-off: the check can fail


def test_the_boundary_cycles_are_those_a_repeated_mission_adds():
    """The cycles across the boundaries of segments A, B (their residues joined, the mission
    repeated, less one pass) plus each segment's own repeat rule bound what the joined
    mission A B A B adds per pass from above (each segment is one pass of the mission here,
    so its own residue's closing is counted twice: a conservative bound)."""
    a, b = _history(3), 2.0 * _history(4)
    ea, eb = _count(a).ended(SN), _count(b).ended(SN)
    bnd = boundary_damage([(ea.residue, ea.residue_n), (eb.residue, eb.residue_n)], SN)
    per_pass = (_count(np.hstack([a, b, a, b, a, b])).ended(SN).full
                - _count(np.hstack([a, b, a, b])).ended(SN).full)
    ours = ea.full + eb.full + bnd
    assert np.all(ours[:, 0] >= per_pass[:, 0] * (1 - 1e-9))
    assert np.all(ours[:, 0] <= 1.5 * per_pass[:, 0])


def test_the_mission_damage_is_the_share_weighted_sum_of_the_segments():
    """Segments without residues: the mission's damage per km is sum_i s_i D_i / km_i."""
    m = mission_from_dict({"mission": {"transient": 0.5}, "segment": [
        {"name": "a", "duration": 2.0, "share": 0.3},
        {"name": "b", "duration": 2.0, "share": 0.7}]}, Path("."))
    rng = np.random.default_rng(0)
    res, st = [], []
    for km in (0.2, 0.5):
        full = np.zeros((2, 5, 4))
        full[..., 0] = rng.uniform(0, 1e-3, (2, 5))
        full[..., 1] = 2 * full[..., 0]
        r = {f"full_{k}": full for k in ("dynamic", "static")}
        for k in ("dynamic", "static"):
            r[f"residue_{k}"] = np.zeros((2, 5, 1), np.float32)
            r[f"residue_{k}_n"] = np.zeros((2, 5), np.int32)
        res.append(r)
        st.append({"distance_m": 1e3 * km})
    shares = distance_shares(m, [1.0, 1.0])
    out = member_life(m, res, st, shares)
    want = 0.3 * res[0]["full_dynamic"][..., 0] / 0.2 + 0.7 * res[1]["full_dynamic"][..., 0] / 0.5
    np.testing.assert_allclose(out["dynamic"]["total"][..., 0], want, rtol=1e-12)
    np.testing.assert_allclose(out["dynamic"]["total"][..., 1], 2 * want, rtol=1e-12)


def test_time_shares_become_distance_shares_by_speed():
    m = mission_from_dict({"mission": {"transient": 0.5, "share": "time"}, "segment": [
        {"name": "a", "duration": 2.0, "share": 0.5},
        {"name": "b", "duration": 2.0, "share": 0.5}]}, Path("."))
    np.testing.assert_allclose(distance_shares(m, [1.0, 3.0]), [0.25, 0.75])


def test_the_weakest_place_breaks_ties_of_no_damage_by_miner_without_the_cut_off():
    from trackchain.app.duty.mission import weakest

    life = np.array([[np.inf, 5.0], [np.inf, np.inf]])
    nocut = np.array([[1.0, 9.0], [0.5, 2.0]])
    assert weakest(life, nocut) == (0, 1)  # a finite life first
    assert weakest(np.full((2, 2), np.inf), nocut) == (1, 0)  # then the shortest without


def test_the_report_draws_snapshots_with_infinite_damages(tiny_duty, tmp_path):
    """segment.json keeps an infinite damage as null (finite_json): the report reads it back
    as infinite (json_damage), not as a number to compare (a run of 2026-12-22 failed so)."""
    import json
    import shutil

    from trackchain.app.duty.mission import LIFE_NPZ, jobs_of
    from trackchain.app.duty.report import write_life_report
    from trackchain.app.duty.segment import finite_json, json_damage
    from trackchain.app.duty.spec import read_mission

    assert np.array_equal(json_damage(finite_json([1.0, np.inf, 0.0])), [1.0, np.inf, 0.0])
    run = tmp_path / "run"
    shutil.copytree(tiny_duty[1], run)
    seg = run / "segments" / "flat-m0" / "segment.json"
    st = json.loads(seg.read_text())
    st["snapshots"][-1]["link_damage_per_km"][1] = None
    seg.write_text(json.dumps(st))
    mission = read_mission(run / "duty_cycle.toml")
    life = json.loads((run / "life.json").read_text())
    jobs = [j for j in jobs_of(mission, run, 1) if j.member == 0]
    md, html = write_life_report(mission, run, life, run / LIFE_NPZ, jobs)
    assert Path(md).is_file() and (run / "figures" / "convergence.png").is_file()
