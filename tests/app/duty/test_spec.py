"""The duty-cycle file (trackchain.app.duty.spec): what it runs, and its refusals before any
work, each naming the segment and the field.

References: the kinematics of a chain driven by its sprocket (v = omega R, R the pitch
radius), of a skid-steer turn (the outer and inner chains at v (R +- g/2) / R) and the
slip-limited start (v / (mu g)); the shipped examples parse."""

from pathlib import Path

import pytest

from trackchain.app.duty.spec import KMH, mission_from_dict, read_mission
from trackchain.errors import InputError
from trackchain.params import ParameterError, load_params

EXAMPLES = Path(__file__).resolve().parents[3] / "trackchain" / "data" / "duty_cycles"
P = load_params()


def _mission(*segments, **mission):
    return mission_from_dict({"mission": mission, "segment": list(segments)}, Path("."))


def _seg(**kw):
    return {"name": "a", "duration": 6.0, "share": 1.0, **kw}


@pytest.mark.parametrize("name", ["mil_mix", "paper_test_ground"])
def test_the_shipped_examples_parse_and_their_shares_sum_to_one(name):
    m = read_mission(EXAMPLES / f"{name}.toml")
    assert sum(s.share for s in m.segments) == pytest.approx(1.0)
    for s in m.segments:
        p = m.segment_params(s)
        assert p.simulation.t_end == pytest.approx(s.duration)
        assert s.duration > s.transient


def test_a_forward_speed_sets_the_sprocket_by_its_pitch_radius():
    m = _mission(_seg(speed=7.2))
    p = m.segment_params(m.segments[0])
    r = P.sprocket.pitch_radius(P.link.geometry.pitch)
    assert p.drive.speed * r == pytest.approx(7.2 * KMH, rel=1e-12)
    assert p.case.name == "forward"


def test_a_turn_sets_the_outer_and_inner_chains_by_the_radius():
    m = _mission(_seg(manoeuvre="turn", radius=8.0, direction="right", speed=9.0))
    t = m.segment_params(m.segments[0]).case.turning
    half = P.track.gauge / 2
    assert t.right_speed / t.left_speed == pytest.approx((8.0 - half) / (8.0 + half))


def test_the_auto_transient_is_the_ramp_and_the_slip_limited_start():
    m = _mission(_seg(speed=10.7))
    v = 10.7 * KMH
    rule = P.simulation.settle_time + P.drive.ramp_time + 1.2 * v / (
        P.contact.ground.friction_longitudinal * 9.81)
    assert rule <= m.segments[0].transient < rule + 0.1


def test_a_bump_is_met_after_the_transient():
    m = _mission(_seg(manoeuvre="bump", height=0.05, duration=8.0), transient=2.0)
    p = m.segment_params(m.segments[0])
    assert p.case.bump.start > m.segments[0].speed * KMH * 2.0
    assert p.case.bump.height == 0.05


def test_percent_shares_are_normalised():
    m = _mission(_seg(name="a", share=25), _seg(name="b", share=75))
    assert [s.share for s in m.segments] == [0.25, 0.75]


@pytest.mark.parametrize("segments, mission, words", [
    ([_seg(name="a", share=0.5), _seg(name="b", share=0.4)], {}, ["share", "sum to 1",
                                                                  "a: 0.5", "b: 0.4"]),
    ([_seg(terrain="moon")], {}, ["segment 'a'", "terrain", "moon"]),
    ([_seg(terrain="iso8608:Z")], {}, ["segment 'a'", "iso8608:Z"]),
    ([_seg(manoeuvre="drift")], {}, ["segment 'a'", "manoeuvre", "drift"]),
    ([_seg(duration=2.5)], {"transient": 2.5}, ["segment 'a'", "duration", "transient"]),
    ([_seg(duration=3.0)], {}, ["segment 'a'", "duration", "transient"]),
    ([_seg(length=10.0)], {}, ["segment 'a'", "duration", "length"]),
    ([_seg(speed=45.0)], {}, ["segment 'a'", "speed", "20"]),
    ([_seg(manoeuvre="turn", radius=0.5)], {}, ["segment 'a'", "radius"]),
    ([_seg(manoeuvre="turn", radius=8.0, direction="up")], {}, ["direction"]),
    ([_seg(radius=8.0)], {}, ["segment 'a'", "radius", "forward"]),
    ([_seg(grade=0.1)], {}, ["segment 'a'", "grade", "unknown"]),
    ([_seg(), _seg()], {}, ["segment 'a'", "two segments"]),
    ([_seg()], {"transient": 0.05}, ["transient"]),
    ([_seg()], {"share": "fuel"}, ["share", "fuel"]),
    ([_seg()], {"links": "200-300"}, ["links"]),
    ([_seg()], {"pins": "chain"}, ["pins"]),
    ([], {}, ["segment"]),
])
def test_bad_input_is_refused_naming_the_segment_and_the_field(segments, mission, words):
    with pytest.raises(ParameterError) as err:
        _mission(*segments, **mission)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_flexible_links_are_refused(tmp_path):
    (tmp_path / "p.toml").write_text('[links]\nmodel = "ffrf"\n')
    with pytest.raises(ParameterError, match="ffrf"):
        mission_from_dict({"mission": {"params": "p.toml"}, "segment": [_seg()]}, tmp_path)


def test_a_missing_file_is_refused():
    with pytest.raises(InputError, match="no such file"):
        read_mission("no/such/duty.toml")


@pytest.mark.parametrize("realisations", [True, False])
def test_an_ensemble_member_drives_its_own_realisation_of_a_rough_road(realisations):
    m = _mission(_seg(name="rough", terrain="iso8608:C", share=0.5), _seg(name="flat", share=0.5),
                 road_realisations=realisations)
    seed = P.terrain.iso8608.seed
    rough, flat = m.segments
    assert m.segment_params(rough, 0).terrain.iso8608.seed == seed
    assert m.segment_params(rough, 2).terrain.iso8608.seed == seed + (2 if realisations else 0)
    assert m.segment_params(flat, 2) == m.segment_params(flat, 0)
