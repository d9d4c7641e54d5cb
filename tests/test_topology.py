"""The numbering derived from the parameters (trackchain.topology).

Reference: the paper's numbering (Section 2: 106 bodies, 20 wheel joints 3-22, link joints
23-63 and 65-105, chains cut between 64/23 and 106/65) for 7 rollers and 42 links, and, for
any roller or link count, the counting rules: every body has one number, every wheel one joint
on the chassis, every chain one joint fewer than links plus its cut joint.
"""

import pytest

from trackchain.errors import ParameterError
from trackchain.params import load_params, with_changes
from trackchain.topology import CHASSIS, CONTACT_KINDS, WHEEL_KINDS, Topology

PAPER = Topology(7, 42)


def test_the_papers_numbering():
    assert PAPER.n_bodies == 106
    assert PAPER.wheels("right") == {"sprocket": [3], "idler": [4],
                                     "rollers": list(range(5, 12)), "carrier": [12]}
    assert PAPER.side_wheels("left") == list(range(13, 23))
    assert PAPER.links("right") == list(range(23, 65))
    assert PAPER.links("left") == list(range(65, 107))
    assert PAPER.joints == list(range(3, 23)) + list(range(23, 64)) + list(range(65, 106))
    assert PAPER.cut_joint("right") == (64, 23) and PAPER.cut_joint("left") == (106, 65)
    assert PAPER.joint_bodies(49) == (49, 50)  # joint 49 acts between links 49 and 50
    assert PAPER.joint_bodies(12) == (CHASSIS, 12)
    assert PAPER.wheel_kind(12) == "carrier" and PAPER.wheel_kind(13) == "sprocket"
    assert Topology.of(load_params()) == PAPER
    assert PAPER.pin_joints(50) == ("joint 49", "joint 50")
    assert PAPER.pin_joints(23) == ("the right cut joint", "joint 23")
    assert PAPER.pin_joints(106) == ("joint 105", "the left cut joint")


@pytest.mark.parametrize("rollers, links", [(1, 6), (5, 42), (7, 42), (9, 40), (12, 61)])
def test_counting_rules(rollers, links):
    t = Topology(rollers, links)
    every = [1] + t.moving_bodies
    assert every == list(range(1, t.n_bodies + 1))  # each body once, no gaps
    assert sorted(t.wheel_bodies + t.link_bodies) == t.moving_bodies[1:]
    assert len(t.joints) == len(set(t.joints)) == 2 * (3 + rollers) + 2 * (links - 1)
    for side in ("right", "left"):
        assert len(t.links(side)) == links
        assert [t.wheel_kind(b) for b in t.side_wheels(side)] == (
            ["sprocket", "idler"] + ["rollers"] * rollers + ["carrier"])
        last, first = t.cut_joint(side)
        assert t.joint_bodies(t.link_joints(side)[-1]) == (last - 1, last)
        assert first == t.links(side)[0]
    assert set(WHEEL_KINDS) < set(CONTACT_KINDS)


def test_numbering_follows_the_parameters():
    p = with_changes(load_params(), rollers__count=5, track__reference_link=42)
    t = Topology.of(p)
    assert t.links("right")[0] == 3 + 2 * 8 == 19
    assert t.check_link(42) == 42
    with pytest.raises(ParameterError, match=r"link = 18: must be a link number in \[19, 102\]"):
        t.check_link(18)


def test_reference_link_must_be_on_the_right_chain():
    with pytest.raises(ParameterError, match=r"track.reference_link = 70: must be a right-chain "
                       r"link number in \[23, 64\]"):
        with_changes(load_params(), track__reference_link=70)


def test_links_text():
    """LINKS: numbers and ranges, 'all', '' (none); refused with the parameter's name."""
    assert PAPER.parse_links("49-51") == [49, 50, 51]
    assert PAPER.parse_links(" 60, 45-47,46 ") == [45, 46, 47, 60]
    assert PAPER.parse_links("all") == list(range(23, 107))
    assert PAPER.parse_links("") == []
    for bad, match in (("22", r"'22' must be link numbers in \[23, 106\]"),
                       ("51-49", "ascending"), ("5O", "is not a link number"),
                       ("45-", "is not a link number")):
        with pytest.raises(ParameterError, match=rf"record_links = '{bad}': .*{match}"):
            PAPER.parse_links(bad, "record_links")


def test_chain_neighbours_and_recorded_joints_stop_at_the_cut():
    assert PAPER.chain_neighbours([50]) == [49, 50, 51]
    assert PAPER.chain_neighbours([23, 64]) == [23, 24, 63, 64]  # not across the cut
    assert PAPER.recorded_joints([23, 64]) == [23, 63]  # the cut joint is not a joint
    assert PAPER.recorded_joints([49, 50, 51]) == [48, 49, 50, 51]


def test_bushing_pins_make_the_cut_a_joint_like_the_others():
    """With bushing pins (``ring``) each chain is a ring of 42 joints: joint k holds link k
    and the next link, the cut is joint ``last`` (64, 106) between the last and the first
    link, and nothing is left to a cut element (docs/model.md "Compliant pins")."""
    ring = Topology(7, 42, ring=True)
    for side, (first, last) in {"right": (23, 64), "left": (65, 106)}.items():
        assert ring.link_joints(side) == list(range(first, last + 1))
        assert ring.joint_bodies(last) == (last, first)
        assert ring.rear_joint(first) == last and ring.front_joint(last) == last
        assert PAPER.rear_joint(first) is None and PAPER.front_joint(last) is None
        assert ring.pin_joints(first) == (f"joint {last}", f"joint {first}")
        assert ring.next_link(last) == first
    assert len(ring.joints) == 20 + 84 and len(PAPER.joints) == 20 + 82
    assert ring.chain_neighbours([23]) == [23, 24, 64]
    assert PAPER.chain_neighbours([23]) == [23, 24]
    assert ring.recorded_joints([23]) == [23, 64]
    assert PAPER.recorded_joints([23]) == [23]
