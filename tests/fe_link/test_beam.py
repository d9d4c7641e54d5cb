"""Hex8 beams against beam theory, with the mesh-convergence rate fitted.

References: Timoshenko cantilever tip deflection PL^3/(3EI) + PL/(kappa G A); free-free
Euler-Bernoulli frequencies f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI / (rho A)),
beta_1 L = 4.73004, beta_2 L = 7.85320 (Timoshenko correction < 0.3 % at L/h = 40).
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.mesh import box_mesh

E, NU, RHO = 210e9, 0.3, 7850.0
D = hex8.elasticity_matrix(E, NU)


def richardson(values: list[float], ratio: float = 2.0) -> tuple[float, float]:
    """Observed order p and extrapolated limit from three results on meshes refined by ratio."""
    d1, d2 = values[1] - values[0], values[2] - values[1]
    p = np.log(d1 / d2) / np.log(ratio)
    return p, values[2] + d2 / (ratio**p - 1)


def cantilever_tip(m: int, formulation: str, L=1.0, b=0.1, h=0.1, P=1e3) -> float:
    mesh = box_mesh((L, h, b), (10 * m, m, m))
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, formulation).tocsr()
    x = mesh.nodes
    clamped = np.repeat(x[:, 0] < 1e-12, 3)
    tip = np.nonzero(x[:, 0] > L - 1e-12)[0]
    f = np.zeros(K.shape[0])
    # uniform shear traction P/(b h) on the tip face, consistent (bilinear) nodal shares
    wy = np.where((x[tip, 1] < 1e-12) | (x[tip, 1] > h - 1e-12), 0.5, 1.0) / m
    wz = np.where((x[tip, 2] < 1e-12) | (x[tip, 2] > b - 1e-12), 0.5, 1.0) / m
    f[3 * tip + 1] = P * wy * wz
    free = ~clamped
    u = np.zeros(K.shape[0])
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free])
    return float(np.average(u[3 * tip + 1], weights=wy * wz))


@pytest.mark.parametrize("formulation", ["standard", "incompatible"])
def test_cantilever_tip_deflection_converges_to_timoshenko(formulation):
    L, b, h, P = 1.0, 0.1, 0.1, 1e3
    G, I, A = E / (2 * (1 + NU)), b * h**3 / 12, b * h
    kappa = 10 * (1 + NU) / (12 + 11 * NU)
    ref = P * L**3 / (3 * E * I) + P * L / (kappa * G * A)
    tips = [cantilever_tip(m, formulation) for m in (2, 4, 8)]  # m = 1 is pre-asymptotic
    assert tips[0] < tips[1] < tips[2] < ref * 1.01  # converge from the stiff side
    p, limit = richardson(tips)
    if formulation == "standard":  # locking error ~ h^2
        assert 1.6 < p < 2.6, f"observed convergence order {p:.2f}"
    else:  # no locking: only the clamp and load distribution are left, already within 1.5 %
        assert tips[0] == pytest.approx(ref, rel=0.015)
    assert limit == pytest.approx(ref, rel=0.01)


def free_beam_frequencies(m: int, L=1.0, a=0.025) -> np.ndarray:
    mesh = box_mesh((L, a, a), (20 * m, m, m))
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, "standard")
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, RHO)
    return modal.free_modes(K, M, 6, shift_hz=1.0).frequencies_hz


def test_standard_element_free_beam_frequencies_converge_to_beam_theory():
    L, a = 1.0, 0.025
    I, A = a**4 / 12, a * a
    c = np.sqrt(E * I / (RHO * A)) / (2 * np.pi * L**2)
    ref = np.array([4.73004**2, 7.85320**2]) * c
    runs = [free_beam_frequencies(m) for m in (2, 4, 8)]  # m = 1 is pre-asymptotic
    for f in runs:  # the square section gives degenerate pairs: modes 1, 2 and 3, 4 bending
        np.testing.assert_allclose(f[0], f[1], rtol=1e-6)
    for n, k in enumerate((0, 2)):
        vals = [f[k] for f in runs]
        assert vals[0] > vals[1] > vals[2]  # converge from above
        p, limit = richardson(vals)
        assert 1.6 < p < 2.6, f"mode {k + 1}: observed order {p:.2f}"
        assert limit == pytest.approx(ref[n], rel=0.01)


def pure_bending_error(divisions, formulation: str) -> float:
    """Max nodal error, relative to the tip deflection, of a beam in pure bending.

    Reference (exact 3D elasticity): end moment M about z, curvature k = M / (E I):
    u_x = -k x y, u_y = k (x^2 + nu (y^2 - z^2)) / 2, u_z = k nu y z.
    """
    L, h, b, Mz = 1.0, 0.1, 0.08, 1e4
    mesh = box_mesh((L, h, b), divisions, origin=(0.0, -h / 2, -b / 2))
    x = mesh.nodes
    K = assembly.stiffness_matrix(x, mesh.hexes, D, formulation).tocsr()
    I = b * h**3 / 12
    k = Mz / (E * I)
    exact = np.stack([-k * x[:, 0] * x[:, 1],
                      0.5 * k * (x[:, 0] ** 2 + NU * (x[:, 1] ** 2 - x[:, 2] ** 2)),
                      k * NU * x[:, 1] * x[:, 2]], axis=1).ravel()
    # consistent nodal forces of the traction sigma_xx = -M y / I on the end face x = L
    f = np.zeros(3 * len(x))
    gp, gw = np.polynomial.legendre.leggauss(2)
    tip = np.nonzero(np.abs(x[:, 0] - L) < 1e-12)[0]
    ys, zs = np.unique(x[tip, 1]), np.unique(x[tip, 2])
    for y0, y1 in zip(ys[:-1], ys[1:]):
        for z0, z1 in zip(zs[:-1], zs[1:]):
            for a, wa in zip(gp, gw):
                for c, wc in zip(gp, gw):
                    y = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * a
                    t = -Mz * y / I * wa * wc * 0.25 * (y1 - y0) * (z1 - z0)
                    for yy, ny in ((y0, (1 - a) / 2), (y1, (1 + a) / 2)):
                        for zz, nz in ((z0, (1 - c) / 2), (z1, (1 + c) / 2)):
                            n = tip[np.argmin(np.hypot(x[tip, 1] - yy, x[tip, 2] - zz))]
                            f[3 * n] += t * ny * nz
    root = np.nonzero(x[:, 0] < 1e-12)[0]
    centre = root[np.argmin(np.hypot(x[root, 1], x[root, 2]))]
    side = root[np.argmin(np.hypot(x[root, 1] - x[root, 1].max(), x[root, 2]))]
    fixed = np.concatenate([3 * root, [3 * centre + 1, 3 * centre + 2, 3 * side + 2]])
    free = np.setdiff1d(np.arange(len(f)), fixed)
    u = np.zeros_like(f)
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free])
    return np.abs(u - exact).max() / (0.5 * k * L**2)


@pytest.mark.parametrize("divisions", [(4, 2, 2), (10, 2, 4)])
def test_incompatible_element_is_exact_in_pure_bending(divisions):
    assert pure_bending_error(divisions, "incompatible") < 1e-9
    assert pure_bending_error(divisions, "standard") > 0.05  # the compatible element locks


@pytest.mark.parametrize("m", [1, 2])
def test_incompatible_element_beam_frequencies_on_coarse_meshes(m):
    """Without locking, one element across the section already gives the beam frequencies."""
    L, a = 1.0, 0.025
    mesh = box_mesh((L, a, a), (20 * m, m, m))
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, "incompatible")
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, RHO)
    f = modal.free_modes(K, M, 4, shift_hz=1.0).frequencies_hz
    c = np.sqrt(E * a**4 / 12 / (RHO * a * a)) / (2 * np.pi * L**2)
    np.testing.assert_allclose(f[[0, 2]], np.array([4.73004**2, 7.85320**2]) * c, rtol=0.012)
