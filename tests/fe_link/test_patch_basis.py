"""The patch route's basis on the filleted link: every column carries exactly the unit load it
stands for (closed form: a unit force, a unit bearing force along its angle, a unit wrench
about the centre of mass), on a coarse mesh; the stations and angles cover the rail and the
turn."""

import numpy as np
import pytest

from trackchain.fe_link import patch_basis as pb

COM = np.array([0.001, 0.012, 0.0])  # a reference point off the link's origin


@pytest.fixture(scope="module")
def columns(coarse_link):
    link, fe = coarse_link
    st, an = pb.rail_stations(link), pb.basis_angles()
    loads, names, slices = pb.basis_loads(fe, link, COM, st, an)
    return link, fe, st, an, loads, names, slices, pb.wrenches(fe.mesh.nodes, loads, COM)


def test_stations_span_the_rail_and_angles_the_turn(coarse_link):
    link, _ = coarse_link
    g = link.geometry
    st = pb.rail_stations(link)
    assert st[0] == pytest.approx(-(g.pitch / 2 + g.boss_half_size))
    assert st[-1] == pytest.approx(g.pitch / 2 + g.boss_half_size)
    assert np.diff(st).max() <= pb.STATION_SPACING + 1e-12
    w = link.quadratic.rail_strip_width
    assert np.diff(st).min() >= w / 4 - 1e-12
    for x in (0.0, w / 2, -w / 2, st[-1] - w / 2):  # the step's and the end's kinks
        assert np.min(np.abs(st - x)) < 1e-12
    an = pb.basis_angles(15.0)
    assert len(an) == 24 and an[0] == pytest.approx(-np.pi)
    assert np.allclose(np.diff(an), np.radians(15.0))
    with pytest.raises(ValueError, match="must divide 360"):
        pb.basis_angles(7.0)


def test_every_column_carries_its_unit_load(columns):
    link, fe, st, an, loads, names, sl, W = columns
    assert loads.shape == (fe.n_dofs, len(names)) and W.shape == (len(names), 6)
    E = np.eye(3)
    # ground points and rail strips: unit forces along x, y, z (ends of the rail included)
    for group in ("ground", "rail0", "rail1"):
        F = W[sl[group], :3]
        assert np.allclose(F, np.tile(E, (len(F) // 3, 1)), rtol=0, atol=1e-12), group
    # rail strips on their rail: the moment about the CoM is that of a force on rail z
    g = link.geometry
    for r, side in ((0, -1), (1, 1)):
        fy = W[sl[f"rail{r}"]][1::3]  # the unit Fy columns
        z_arm = -fy[:, 3] / 1.0  # Mx = (y - c_y) Fz - (z - c_z) Fy with Fy = 1
        assert np.all(np.sign(z_arm) == side)
        assert np.all(np.abs(np.abs(z_arm) - g.rail_center_z) < g.rail_offset + g.rail_width)
    # bearing columns: a unit force along each basis angle, nothing across or along z
    d = np.stack([np.cos(an), np.sin(an), 0 * an], 1)
    for group in pb.BEARING_GROUPS:
        F = W[sl[group], :3]
        assert np.allclose(np.sum(F * d, 1), 1.0, rtol=0, atol=1e-12), group
        # across: the faces' asymmetry about the angle only (3.7 % at most on this mesh of
        # 10 mm faces round a 17 mm bore; the route's wrench columns carry it back)
        assert np.abs(F - d).max() < 0.05, group
    # the sets' wrench columns: unit forces and moments about the CoM
    for label in pb.WRENCH_SETS:
        assert np.allclose(W[sl[f"wrench.{label}"]], np.eye(6), rtol=0, atol=1e-10), label


def test_centrifugal_fields_are_the_mass_times_the_arm(columns):
    """Column 3a + b is M (u_a e_b): its resultant is m (c_a - COM_a) e_b, c the FE link's
    centre of mass (closed form of the consistent mass's first moment)."""
    link, fe, st, an, loads, names, sl, W = columns
    c = fe.props.center_of_mass
    for a in range(3):
        for b in range(3):
            expected = np.zeros(3)
            expected[b] = fe.props.mass * (c[a] - COM[a])
            got = W[sl["centrifugal"]][3 * a + b, :3]
            assert np.allclose(got, expected, rtol=0, atol=1e-9 * fe.props.mass)
