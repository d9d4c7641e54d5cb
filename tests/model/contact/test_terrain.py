"""The contact on terrains other than the flat road (``[terrain]``).

References: Bekker's closed form for a plate pressed into soil, z = (W / (A k))^(1/n), and
the unloading line of the same soil element; Janosi-Hanamoto's tau(j) for a plate sheared at
constant pressure; a rigid profile of constant height H against the flat road's contact with
the link raised by H; the compiled kernel against the numpy model on random states over a
rough road and over soil (forces and the soil's pending memory, to 1e-9 of the largest).
"""

import dataclasses

import numpy as np
import pytest

from trackchain.fe_link.link import link_mesh, mass_properties
from trackchain.model.contact.forces import BACKENDS, ContactModel
from trackchain.model.contact.states import BodyStates
from trackchain.model.layout import build_layout
from trackchain.params import load_params, with_changes
from trackchain.terrain import RIGID, SOIL
from trackchain.terrain.soil import plate_sinkage, virgin_pressure
from trackchain.topology import CONTACT_KINDS

P = load_params()
GROUND = CONTACT_KINDS.index("ground")
SOILS = ("dry_sand", "sandy_loam", "clayey_soil", "heavy_clay", "scm_soft", "scm_hard")


@pytest.fixture(scope="module")
def parts():
    """The paper link's mass properties and the layout (no Exudyn)."""
    return mass_properties(link_mesh(P.link, "paper"), P.link.mass), build_layout(P)


def model(parts, backend="numpy", **changes) -> ContactModel:
    props, layout = parts
    return ContactModel(with_changes(P, **changes), props, layout, backend)


def one_link(m: ContactModel, sinkage: float, x: float = 0.5, v=(0.0, 0.0, 0.0)):
    """Link states with link 0 (right chain) flat, its grouser tips ``sinkage`` m below
    Y = 0 at X = ``x``, velocity v; every other link and every wheel far above the ground."""
    nl, nw = 2 * m.n, 2 * m.n_side
    R = np.zeros((nl, 3))
    R[:, 1] = 100.0
    R[0] = (x, -sinkage - m.ground_pts[0, 1], 1.0)
    V = np.zeros((nl, 3))
    V[0] = v
    eye = np.broadcast_to(np.eye(3), (nl, 3, 3)).copy()
    links = BodyStates(R, eye, V, np.zeros((nl, 3)))
    W = np.zeros((nw, 3))
    W[:, 1] = 200.0
    wheels = BodyStates(W, eye[:nw].copy(), np.zeros((nw, 3)), np.zeros((nw, 3)))
    return links, wheels


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("soil", SOILS)
def test_plate_sinkage_and_unloading_follow_bekker(parts, soil, backend):
    """A link pressed quasi-statically into virgin soil (the load raised in ten steps, each
    one's equilibrium found by bisection on the contact's force, the memory committed at it)
    sinks to Bekker's z = (W / (A k))^(1/n) (A the chain's ground area per link, k = k_c / b
    + k_phi with b the track's width; heavy clay, whose Bekker curve is steeper than the
    rigid road's there, as the rigid road: z = W / (A k_r)) to 1e-6; unloaded to W / 2 it
    springs back along the unloading line z_max - (p_max - p) / k_e, and the soil keeps
    z_max."""
    m = model(parts, backend, terrain__kind="soil", terrain__soil=soil)
    G = m.ground
    A = G.area * len(m.ground_pts)
    W = 5e3  # N, about a link's share of the vehicle's weight under a roller

    def force(z: float) -> float:
        return m.evaluate(*one_link(m, z), 0.0).per_kind[GROUND, 0, 1]

    def equilibrium(weight: float) -> float:
        lo, hi = -1e-3, 0.5
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if force(mid) < weight else (lo, mid)
        force(0.5 * (lo + hi))
        m.commit()
        return 0.5 * (lo + hi)

    for w in np.linspace(W / 10, W, 10):
        z = equilibrium(w)
    z_exact = plate_sinkage(W / A, G.k, G.n, G.k_r)
    assert z == pytest.approx(z_exact, rel=1e-6)  # a static equilibrium: exact but bisection
    z_max = G.z_max.max()
    assert z_max == pytest.approx(z_exact, rel=1e-6)
    z2 = equilibrium(W / 2)
    p_max = virgin_pressure(z_max, G.k, G.n, G.k_r)
    k_e = max(G.k_u, p_max / z_max)  # the line never springs back above the surface
    assert z2 == pytest.approx(z_max - (p_max - W / 2 / A) / k_e, rel=1e-6)
    assert G.z_max.max() == z_max  # the unloading leaves the memory alone


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("soil", ("sandy_loam", "heavy_clay"))
def test_plate_sheared_at_constant_pressure_follows_janosi_hanamoto(parts, soil, backend):
    """A link held at a fixed sinkage (so a fixed pressure p) and dragged along X at 0.2 m/s
    resists with A (c + p tan phi)(1 - exp(-j / K)) at shear displacement j = v t (at most
    the cap, terrain.shear_cap K), every step, to 1e-9; lifted off the ground its shear
    displacement resets."""
    m = model(parts, backend, terrain__kind="soil", terrain__soil=soil)
    G = m.ground
    A = G.area * len(m.ground_pts)
    z, v, dt = 0.01, 0.2, 1e-3
    p = virgin_pressure(z, G.k, G.n, G.k_r)
    x = 0.5
    for k in range(1, 200):
        links, wheels = one_link(m, z, x=x, v=(v, 0.0, 0.0))
        cf = m.evaluate(links, wheels, dt)
        m.commit()
        j = min(v * dt * k, G.shear_cap)
        tau = (G.cohesion + p * G.tan_phi) * (1 - np.exp(-j / G.K))
        assert cf.per_kind[GROUND, 0, 1] == pytest.approx(p * A, rel=1e-9)
        assert cf.per_kind[GROUND, 0, 0] == pytest.approx(-tau * A, rel=1e-9)
        x += v * dt
    links, wheels = one_link(m, -0.05)  # lifted: no contact, the shear forgotten
    m.evaluate(links, wheels, dt)
    m.commit()
    assert not np.any(G.shear)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_following_link_meets_the_rut(parts, backend):
    """Link 0 pressed 2 cm into virgin sandy loam and lifted away leaves a rut: link 1 set
    down on the same spot touches the soil only below the rut's rebound, z_max - p_max / k_e,
    and carries the unloading line's pressure there, not Bekker's; beside the rut (a cell
    further along X) the soil is virgin."""
    m = model(parts, backend, terrain__kind="soil", terrain__soil="sandy_loam")
    G = m.ground
    A = G.area * len(m.ground_pts)
    links, wheels = one_link(m, 0.02, x=0.5)
    m.evaluate(links, wheels, 0.0)
    m.commit()
    p_max = virgin_pressure(0.02, G.k, G.n, G.k_r)
    rut = 0.02 - p_max / max(G.k_u, p_max / 0.02)
    for z, expected in ((rut - 1e-5, 0.0), (0.5 * (rut + 0.02), 0.5 * p_max), (0.02, p_max)):
        links, wheels = one_link(m, z, x=0.5)
        R, V = links.R.copy(), links.v
        R[[0, 1]] = R[[1, 0]]  # link 1 in link 0's place, link 0 far above
        f = m.evaluate(dataclasses.replace(links, R=R, v=V), wheels, 0.0).per_kind[GROUND]
        assert f[0, 1] == 0.0
        assert f[1, 1] == pytest.approx(expected * A, rel=1e-9, abs=1e-9)
    links, wheels = one_link(m, 0.015, x=0.5 + 0.034)  # beside the rut (half the grousers'
    # spacing, more than a cell): virgin soil
    f = m.evaluate(links, wheels, 0.0).per_kind[GROUND, 0, 1]
    assert f == pytest.approx(virgin_pressure(0.015, G.k, G.n, G.k_r) * A, rel=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_reversed_shear_unloads_then_starts_afresh(parts, backend):
    """Dragged forwards by j1 = 2 K, then back: the shear stress falls linearly from
    tau(j1) to zero over terrain.shear_unloading K of reversed travel, then builds again
    along Janosi-Hanamoto from zero in the opposite direction (a hysteresis loop: the
    reversal does work, where an elastic tau(j) would give it back)."""
    m = model(parts, backend, terrain__kind="soil", terrain__soil="sandy_loam")
    G = m.ground
    A = G.area * len(m.ground_pts)
    z, v = 0.01, 0.5
    dt = G.shear_back / (50.5 * v)  # the unloading ends mid-step: no round-off tie
    p = virgin_pressure(z, G.k, G.n, G.k_r)
    tau = lambda j: (G.cohesion + p * G.tan_phi) * (1 - np.exp(-j / G.K))  # noqa: E731
    x, j1 = 0.5, 2 * G.K
    steps = round(j1 / (v * dt))
    for sign, n in ((1.0, steps), (-1.0, 2 * steps)):
        for k in range(1, n + 1):
            links, wheels = one_link(m, z, x=x, v=(sign * v, 0.0, 0.0))
            fx = m.evaluate(links, wheels, dt).per_kind[GROUND, 0, 0]
            m.commit()
            x += sign * v * dt
            back = k * v * dt
            if sign > 0:
                expected = -tau(back) * A
            elif back < G.shear_back:
                expected = -tau(j1) * (1 - back / G.shear_back) * A
            else:  # afresh, the other way, from the step where the shear reached zero
                k0 = int(np.ceil(G.shear_back / (v * dt)))
                expected = tau(min((k - k0) * v * dt, G.shear_cap)) * A
            assert fx == pytest.approx(expected, rel=1e-6, abs=1e-9 * tau(j1) * A), (sign, k)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_raised_rigid_profile_is_the_flat_road_shifted(parts, tmp_path, backend):
    """A measured profile of constant height H ahead of the vehicle (flat under it, rising
    over 1 m): a link at height H + y there has the flat road's contact forces of the link
    at y, every kind and moment (to 1e-9)."""
    H = 0.05
    csv = tmp_path / "raised.csv"
    csv.write_text("x,right,left\n-100,0,0\n10,0,0\n11,0.05,0.05\n100,0.05,0.05\n")
    flat = model(parts, backend)
    raised = model(parts, backend, terrain__kind="profile", terrain__profile__file=str(csv))
    assert raised.ground.kind == RIGID
    rng = np.random.default_rng(1)
    for _ in range(5):
        links, wheels = one_link(flat, rng.uniform(0, 2e-3), x=20.0,
                                 v=rng.normal(size=3) * 0.1)
        up = dataclasses.replace(links, R=links.R + [0.0, H, 0.0])
        a = flat.evaluate(links, wheels, 2.5e-4)
        b = raised.evaluate(up, wheels, 2.5e-4)
        scale = np.abs(a.per_kind).max()
        assert scale > 0
        assert np.allclose(a.per_kind, b.per_kind, rtol=0, atol=1e-9 * scale)
        assert np.allclose(a.moments, b.moments, rtol=0, atol=1e-9 * scale)


def test_an_inclined_profile_pushes_along_its_normal(parts, tmp_path):
    """On a plane h = a x the resting link's normal force is along (-a, 1, 0) / sqrt(1 + a^2)
    (no slip, so no friction): F_x / F_y = -a."""
    a = 0.1
    csv = tmp_path / "incline.csv"
    csv.write_text("x,right,left\n-100,0,0\n10,0,0\n100,9,9\n")
    m = model(parts, terrain__kind="profile", terrain__profile__file=str(csv))
    links, wheels = one_link(m, 0.0, x=20.0)
    R = links.R.copy()
    c, s = 1 / np.sqrt(1 + a * a), a / np.sqrt(1 + a * a)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # the link tilted onto the plane
    A = links.A.copy()
    A[0] = rot
    R[0] = rot @ (-m.ground_pts[0] * [0, 1, 0]) + [20.0, a * 10 - 1e-3, 1.0]  # 1 mm in
    f = m.evaluate(dataclasses.replace(links, R=R, A=A), wheels, 0.0).per_kind[GROUND, 0]
    assert f[1] > 0
    assert f[0] / f[1] == pytest.approx(-a, rel=1e-9)


@pytest.mark.parametrize("kind, soil, case", [("iso8608", "sandy_loam", "forward"),
                                              ("iso8608", "sandy_loam", "bump"),
                                              ("soil", "sandy_loam", "forward"),
                                              ("soil", "heavy_clay", "bump")])
def test_the_kernel_computes_the_numpy_terrain(parts, kind, soil, case):
    """Random link states over an ISO 8608 class-E road and over soil (sandy loam; heavy
    clay, on the loading curve's cap), with and without the bump: ten steps, each one's
    memory committed, states moving on and shear displacements beyond the cap: the compiled
    kernel's forces and the soil's pending and committed memory equal the numpy model's (to
    1e-9 of the largest force, 1e-12 m)."""
    changes = {"terrain__kind": kind, "terrain__iso8608__road_class": "E",
               "terrain__soil": soil, "case__name": case}
    ref, fast = model(parts, "numpy", **changes), model(parts, "numba", **changes)
    rng = np.random.default_rng(7)
    nl, nw = 2 * ref.n, 2 * ref.n_side
    if kind == "soil":
        assert ref.ground.kind == SOIL
        j = np.random.default_rng(4).normal(0, 0.08, ref.ground.shear[..., :2].shape)
        j_max = np.linalg.norm(j, axis=-1) * np.random.default_rng(5).uniform(1, 1.3, nl * 9
                                                                                ).reshape(nl, 9)
        for g in (ref.ground, fast.ground):  # the same random memory in both
            g.z_max[:] = np.random.default_rng(3).uniform(0, 0.02, g.z_max.shape)
            g.shear[..., :2], g.shear[..., 2] = j, j_max
    x0 = 2.0 if case == "bump" else rng.uniform(ref.ground.x_range[0] + 3, 8.0)
    R = np.zeros((nl, 3))
    R[:, 0] = x0 + rng.uniform(0, 3.0, nl)
    R[:, 1] = rng.uniform(-0.03, 0.03, nl) - ref.ground_pts[0, 1]
    R[:, 2] = np.where(np.arange(nl) < ref.n, 1.0, -1.0) + rng.uniform(-0.2, 0.2, nl)
    A = np.array([_rotation(t) for t in rng.normal(0, 0.05, (nl, 3))])
    V = rng.normal(0, 0.3, (nl, 3))
    W = np.zeros((nw, 3))
    W[:, 1] = 200.0
    eye = np.broadcast_to(np.eye(3), (nw, 3, 3)).copy()
    wheels = BodyStates(W, eye, np.zeros((nw, 3)), np.zeros((nw, 3)))
    dt = 2.5e-3  # long steps: the shear displacements move by millimetres a step
    for _ in range(10):
        links = BodyStates(R, A, V, rng.normal(0, 1.0, (nl, 3)))
        a = ref.evaluate(links, wheels, dt)
        b = fast.evaluate(links, wheels, dt)
        scale = np.abs(a.per_kind).max()
        assert scale > 0
        for name in ("per_kind", "moments", "link_force", "link_torque", "ground_points"):
            assert np.allclose(getattr(a, name), getattr(b, name), rtol=0,
                               atol=1e-9 * scale), name
        ground = a.per_kind[CONTACT_KINDS.index("ground")]
        assert np.allclose(b.ground_points.sum(1), ground, rtol=0, atol=1e-12 * scale)
        if kind == "soil":
            g, h = ref.ground, fast.ground
            assert np.array_equal(g.pending_cell, h.pending_cell)
            on = g.pending_cell >= 0
            assert np.allclose(g.pending_sinkage[on], h.pending_sinkage[on], rtol=0,
                               atol=1e-12)
            assert np.allclose(g.pending_shear, h.pending_shear, rtol=0, atol=1e-12)
            ref.commit()
            fast.commit()
            assert np.allclose(g.z_max, h.z_max, rtol=0, atol=1e-12)
            assert np.all(np.linalg.norm(g.shear[..., :2], axis=-1) <= g.shear_cap + 1e-15)
        R = R + V * dt


def test_the_rigid_path_on_a_zero_profile_is_the_flat_road(parts, tmp_path):
    """The flat road (the paper's contact path, kept unchanged) and the terrain's rigid
    path on a profile of zero height everywhere: the same forces and moments on random link
    states (to 1e-12 of the largest): two codes, one road."""
    csv = tmp_path / "zero.csv"
    csv.write_text("x,right,left\n-100,0,0\n100,0,0\n")
    flat = model(parts, "numpy")
    zero = model(parts, "numpy", terrain__kind="profile", terrain__profile__file=str(csv))
    assert zero.ground.kind == RIGID
    rng = np.random.default_rng(11)
    nl = 2 * flat.n
    for _ in range(5):
        links, wheels = one_link(flat, 0.0)
        R = links.R.copy()
        R[:, 0] = rng.uniform(-1, 4, nl)
        R[:, 1] = rng.uniform(-2e-3, 2e-3, nl) - flat.ground_pts[0, 1]
        A = np.array([_rotation(t) for t in rng.normal(0, 0.03, (nl, 3))])
        states = BodyStates(R, A, rng.normal(0, 0.2, (nl, 3)), rng.normal(0, 0.5, (nl, 3)))
        a = flat.evaluate(states, wheels, 2.5e-4)
        b = zero.evaluate(states, wheels, 2.5e-4)
        scale = np.abs(a.per_kind).max()
        assert scale > 0
        assert np.allclose(a.per_kind, b.per_kind, rtol=0, atol=1e-12 * scale)
        assert np.allclose(a.moments, b.moments, rtol=0, atol=1e-12 * scale)


def _rotation(th: np.ndarray) -> np.ndarray:
    """The rotation matrix of the rotation vector th (Rodrigues)."""
    a = np.linalg.norm(th)
    k = th / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K
