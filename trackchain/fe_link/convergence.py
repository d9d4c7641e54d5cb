"""The h-convergence study of the link on its own geometry (run by
scripts/link_convergence.py): the paper mesh subdivided (:mod:`trackchain.fe_link.refine`),
modal solvers that fit the refined meshes in memory (:func:`direct_modes`, shift-invert with a
symmetric ordering, up to ~50k dofs; :func:`lobpcg_modes`, LOBPCG with a two-grid
preconditioner built on the exact prolongation, for the 330k dofs of the paper mesh refined
twice), mode matching by MAC (:func:`match_modes`) and the three-level fit
f_h = f_inf + C h^p (:func:`richardson`).
"""

from __future__ import annotations

import resource
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import linear_sum_assignment

from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.link import mass_properties
from trackchain.fe_link.mesh import Mesh, build_link_mesh
from trackchain.fe_link.refine import prolongation, subdivide
from trackchain.params import Link


def element_size_ratio(levels: int) -> float:
    """h / h_0 of a mesh subdivided ``levels`` times."""
    return 0.5 ** levels


# --------------------------------------------------------------------------------------------
# modal solvers for refined meshes
# --------------------------------------------------------------------------------------------
def dof_prolongation(P: sp.spmatrix) -> sp.csr_matrix:
    """Node interpolation P expanded to interleaved x, y, z dofs (3 n_fine, 3 n_coarse)."""
    return sp.kron(P, sp.eye(3), format="csr")


def _shifted(K: sp.spmatrix, M: sp.spmatrix, shift_hz: float) -> tuple[sp.csc_matrix, float]:
    sigma = -(2 * np.pi * shift_hz) ** 2
    return (K - sigma * M).tocsc(), sigma


def _factor(A: sp.csc_matrix):
    """SuperLU of a symmetric positive definite A: minimum degree on A + A^T, no pivoting.

    On the paper mesh refined once (47k dofs): 1.7x less fill and 3x less time than eigsh's
    default (COLAMD on A^T A, which ignores the symmetry).
    """
    return spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})


def _elastic(lam: np.ndarray, vec: np.ndarray, M: sp.spmatrix, n_modes: int) -> modal.Modes:
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    first = lam[modal.N_RIGID]
    if first <= 0 or np.max(np.abs(lam[:modal.N_RIGID])) > 1e-6 * first:
        raise ValueError(f"expected exactly six rigid-body modes; eigenvalues {lam[:7]}")
    shapes = vec[:, modal.N_RIGID:modal.N_RIGID + n_modes]
    shapes = shapes / np.sqrt(np.einsum("ik,ik->k", shapes, M @ shapes))
    return modal.Modes(np.sqrt(lam[modal.N_RIGID:modal.N_RIGID + n_modes]) / (2 * np.pi),
                       shapes, lam[:modal.N_RIGID], vec[:, :modal.N_RIGID])


def direct_modes(K: sp.spmatrix, M: sp.spmatrix, n_modes: int,
                 shift_hz: float = 10.0) -> modal.Modes:
    """As :func:`trackchain.fe_link.modal.free_modes`, with the shifted matrix factored by
    :func:`_factor` (symmetric minimum degree) instead of eigsh's default ordering."""
    A, sigma = _shifted(K, M, shift_hz)
    lu = _factor(A)
    op = spla.LinearOperator(A.shape, matvec=lu.solve, dtype=float)
    lam, vec = spla.eigsh(K.tocsc(), k=n_modes + modal.N_RIGID, M=M.tocsc(), sigma=sigma,
                          which="LM", OPinv=op)
    return _elastic(lam, vec, M, n_modes)


class TwoGrid:
    """Symmetric two-grid V-cycle for A = K - sigma M on a mesh refined once.

    Pre- and post-smoothing by Chebyshev polynomials of D^-1 A (D the 3x3 nodal blocks of A)
    over [lambda_max / 30, 1.1 lambda_max]; coarse correction with the Galerkin matrix
    P^T A P, P the exact trilinear interpolation from the parent mesh, factored by SuperLU.
    """

    def __init__(self, A: sp.spmatrix, P: sp.spmatrix, degree: int = 3):
        self.A = A.tocsr()
        self.P = P.tocsr()
        self.PT = self.P.T.tocsr()
        self.degree = degree
        n = A.shape[0] // 3
        blocks = np.empty((n, 3, 3))
        for i in range(3):
            for j in range(3):
                blocks[:, i, j] = np.asarray(
                    self.A[np.arange(i, 3 * n, 3), np.arange(j, 3 * n, 3)]).ravel()
        L = np.linalg.cholesky(blocks)
        Linv = np.linalg.inv(L)  # D^-1 = Linv^T Linv
        idx = np.arange(3 * n).reshape(n, 3)
        rows = np.repeat(idx, 3, axis=1).ravel()
        cols = np.tile(idx, (1, 3)).ravel()
        self.Linv = sp.csr_matrix((Linv.ravel(), (rows, cols)), shape=A.shape)
        self.LinvT = self.Linv.T.tocsr()
        sym = spla.LinearOperator(A.shape, dtype=float,
                                  matvec=lambda x: self.Linv @ (self.A @ (self.LinvT @ x)))
        lmax = spla.eigsh(sym, k=1, which="LA", tol=1e-3, return_eigenvectors=False)[0]
        self.lmax, self.lmin = 1.1 * lmax, 1.1 * lmax / 30.0
        self.coarse = _factor((self.PT @ self.A @ self.P).tocsc())

    def _dinv(self, r: np.ndarray) -> np.ndarray:
        return self.LinvT @ (self.Linv @ r)

    def _smooth(self, b: np.ndarray, x: np.ndarray | None) -> np.ndarray:
        theta = 0.5 * (self.lmax + self.lmin)
        delta = 0.5 * (self.lmax - self.lmin)
        sigma = theta / delta
        rho = 1.0 / sigma
        r = self._dinv(b if x is None else b - self.A @ x)
        x = np.zeros_like(b) if x is None else x.copy()
        d = r / theta
        for k in range(self.degree):
            x += d
            if k == self.degree - 1:
                break
            r = r - self._dinv(self.A @ d)
            rho_new = 1.0 / (2.0 * sigma - rho)
            d = rho_new * rho * d + (2.0 * rho_new / delta) * r
            rho = rho_new
        return x

    def __call__(self, b: np.ndarray) -> np.ndarray:
        x = self._smooth(b, None)
        x = x + self.P @ self.coarse.solve(np.asarray(self.PT @ (b - self.A @ x)))
        return self._smooth(b, x)

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator(self.A.shape, matvec=self, matmat=self, dtype=float)


def lobpcg_modes(K: sp.spmatrix, M: sp.spmatrix, X0: np.ndarray, P: sp.spmatrix,
                 rigid: np.ndarray, n_converged: int, shift_hz: float = 10.0,
                 rtol: float = 1e-7, maxiter: int = 300,
                 degree: int = 3) -> tuple[modal.Modes, dict]:
    """The lowest X0.shape[1] elastic modes by LOBPCG, the rigid modes ``rigid`` (3n, 6)
    deflated as constraints, preconditioned by :class:`TwoGrid` on A = K - sigma M.

    X0 (3n, k): start vectors (the parent mesh's modes interpolated by P, dofs). Converged
    when the relative residuals ||K x - lam M x|| / (lam ||M x||) of the lowest
    ``n_converged`` modes are <= rtol (eigenvalue error of order rtol^2); the remaining
    columns are guard vectors (their residuals are in the info). Raises RuntimeError if not
    converged in ``maxiter`` iterations.
    """
    A, _ = _shifted(K, M, shift_hz)
    pre = TwoGrid(A, P, degree)
    K, M = K.tocsr(), M.tocsr()
    X0 = X0 / np.sqrt(np.einsum("ik,ik->k", X0, M @ X0))
    # scipy's tolerance is absolute, on ||K x - lam M x|| of M-normalised x: scale it by the
    # smallest lam ||M x|| of the start vectors
    lam0 = np.einsum("ik,ik->k", X0, K @ X0)
    scale = np.min(lam0 * np.linalg.norm(M @ X0, axis=0))
    lam, X, hist = spla.lobpcg(K, X0, B=M, M=pre.operator(), Y=rigid, tol=rtol * scale,
                               maxiter=maxiter, largest=False, retResidualNormsHistory=True)
    order = np.argsort(lam)
    lam, X = lam[order], X[:, order]
    X = X / np.sqrt(np.einsum("ik,ik->k", X, M @ X))
    MX = M @ X
    res = np.linalg.norm(K @ X - MX * lam, axis=0) / (lam * np.linalg.norm(MX, axis=0))
    if np.any(res[:n_converged] > rtol):
        raise RuntimeError(f"LOBPCG did not converge in {maxiter} iterations: relative "
                           f"residuals {res[:n_converged]}")
    rig = np.linalg.eigvals(np.linalg.solve(rigid.T @ (M @ rigid), rigid.T @ (K @ rigid)))
    modes = modal.Modes(np.sqrt(lam) / (2 * np.pi), X, np.sort(rig.real), rigid)
    info = {"iterations": len(hist), "relative_residuals": res,
            "smoother_lambda_max": pre.lmax}
    return modes, info


# --------------------------------------------------------------------------------------------
# the h-convergence study
# --------------------------------------------------------------------------------------------
def assemble(mesh: Mesh, D: np.ndarray, density: float, formulation: str,
             chunk: int = 16384) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """K and the consistent M of ``mesh``, assembled in chunks of elements (bounded memory)."""
    K = M = None
    for i in range(0, mesh.n_elements, chunk):
        h = mesh.hexes[i:i + chunk]
        k = assembly.stiffness_matrix(mesh.nodes, h, D, formulation)
        m = assembly.mass_matrix(mesh.nodes, h, density)
        K, M = (k, m) if K is None else (K + k, M + m)
    return K.tocsr(), M.tocsr()


def mac_matrix(A: np.ndarray, B: np.ndarray, W: sp.spmatrix | None = None) -> np.ndarray:
    """Modal assurance criterion (na, nb) of the columns of A and B, weighted by W (e.g. a
    mass matrix): (a^T W b)^2 / ((a^T W a) (b^T W b))."""
    WA = A if W is None else W @ A
    WB = B if W is None else W @ B
    num = (WA.T @ B) ** 2
    return num / np.outer(np.einsum("ik,ik->k", A, WA), np.einsum("ik,ik->k", B, WB))


def match_modes(ref: np.ndarray, cand: np.ndarray, W: sp.spmatrix | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """For each column of ``ref``, the column of ``cand`` of the same shape: the assignment
    maximising the summed MAC (Hungarian). Returns the indices (n_ref,) and their MAC."""
    C = mac_matrix(ref, cand, W)
    rows, cols = linear_sum_assignment(-C)
    idx = cols[np.argsort(rows)]
    return idx, C[np.arange(ref.shape[1]), idx]


def richardson(f: np.ndarray, ratio: float = 2.0) -> dict:
    """Fit f_h = f_inf + C h^p through the last three levels (rows of f, (n_levels, n_modes),
    element size dividing by ``ratio`` per level).

    Returns order p, limit f_inf and C (per mode, for h of the first of the three levels = 1)
    and whether the three values are monotone; p and f_inf are NaN where they are not (the
    differences change sign and no such fit exists).
    """
    f = np.asarray(f, float)
    if len(f) < 3:
        raise ValueError("a Richardson fit needs three levels")
    f0, f1, f2 = f[-3], f[-2], f[-1]
    d1, d2 = f0 - f1, f1 - f2
    with np.errstate(divide="ignore", invalid="ignore"):
        q = d1 / d2
        ok = q > 0
        p = np.where(ok, np.log(np.where(ok, q, 1.0)) / np.log(ratio), np.nan)
        lim = np.where(ok, f2 - d2 / (ratio ** p - 1.0), np.nan)
    return {"order": p, "limit": lim, "C": f0 - lim, "monotone": ok}


def _peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # KiB on Linux


def convergence_study(link: Link, mesh_name: str = "paper", levels: int = 2,
                      n_modes: int = 10, formulation: str | None = None, n_guard: int = 3,
                      direct_max_dofs: int = 60000, rtol: float = 1e-7,
                      log=None) -> dict:
    """h-convergence of the free-free consistent-mass frequencies of the link meshed at
    ``mesh_name``, refined 0..levels times by :func:`subdivide` (same geometry, same density:
    the one that gives the unrefined mesh the link's mass).

    Levels with at most ``direct_max_dofs`` dofs are solved by shift-invert
    (:func:`direct_modes`); larger ones by :func:`lobpcg_modes`, started from and
    preconditioned with the level below. ``n_modes + n_guard`` modes are computed per level
    and the first ``n_modes`` of the unrefined mesh followed through the levels by their
    mass-weighted MAC on the original nodes (which every level shares, same indices) against
    the level below. With three or more levels, :func:`richardson` on the last three.
    """
    formulation = link.mesh.formulation if formulation is None else formulation
    log = log or (lambda *_: None)
    base = build_link_mesh(link.geometry, link.mesh.get(mesh_name))
    props = mass_properties(base, link.mass)
    D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
    k = n_modes + n_guard
    n0 = base.n_nodes
    rows = []
    mesh, prev, prev_shapes, M0 = base, None, None, None
    freqs, macs, idxs = [], [], []
    for level in range(levels + 1):
        t = time.perf_counter()
        if level > 0:
            P = dof_prolongation(prolongation(mesh))
            mesh = subdivide(mesh, 1)
        K, M = assemble(mesh, D, props.density, formulation)
        t_asm = time.perf_counter() - t
        t = time.perf_counter()
        info = {}
        if K.shape[0] <= direct_max_dofs or prev is None:
            method = "shift-invert (SuperLU, MMD on A+A^T)"
            modes = direct_modes(K, M, k)
        else:
            method = "LOBPCG (two-grid preconditioner)"
            modes, info = lobpcg_modes(K, M, P @ prev.shapes, P, assembly.rigid_body_modes(
                mesh.nodes), n_modes, rtol=rtol)
        t_solve = time.perf_counter() - t
        del K
        shapes0 = modes.shapes[:3 * n0]
        if level == 0:
            M0 = M[:3 * n0, :3 * n0]
            idx, mac = np.arange(n_modes), np.ones(n_modes)
            kinds = [modal.classify_mode(mesh.nodes, modes.shapes[:, j]) for j in range(n_modes)]
        else:
            idx, mac = match_modes(prev_shapes, shapes0, M0)
        del M
        f = modes.frequencies_hz[idx]
        freqs.append(f)
        macs.append(mac)
        idxs.append(idx)
        prev_shapes = shapes0[:, idx]
        vol = mass_properties(mesh, link.mass).volume
        row = {"level": level, "h_ratio": element_size_ratio(level),
               "n_elements": mesh.n_elements, "n_nodes": mesh.n_nodes,
               "n_dofs": 3 * mesh.n_nodes, "volume_m3": vol, "method": method,
               "assemble_s": t_asm, "solve_s": t_solve, "peak_rss_gb": _peak_rss_gb(),
               "frequencies_hz": f, "frequencies_by_order_hz": modes.frequencies_hz,
               "index_in_level": idx, "mac_to_previous_level": mac}
        if info:
            worst = float(np.max(info["relative_residuals"][idx]))
            if worst > rtol:  # a mode matched to a guard vector that has not converged
                raise RuntimeError(f"level {level}: matched mode residual {worst} > {rtol}")
            row["lobpcg_iterations"] = info["iterations"]
            row["lobpcg_max_relative_residual"] = worst
        rows.append(row)
        log(f"{formulation} level {level}: {mesh.n_elements} elements, {3 * mesh.n_nodes} "
            f"dofs, {method}: assembly {t_asm:.1f} s, solve {t_solve:.1f} s, "
            f"peak RSS {row['peak_rss_gb']:.2f} GB; f = {np.round(f, 1)}")
        # for the next level's start vectors, the level's modes in the matched order first
        rest = np.setdiff1d(np.arange(k), idx)
        prev = modal.Modes(modes.frequencies_hz[np.r_[idx, rest]],
                           modes.shapes[:, np.r_[idx, rest]], modes.rigid_eigenvalues,
                           modes.rigid_shapes)
    F = np.array(freqs)
    out = {"mesh": mesh_name, "formulation": formulation, "n_modes": n_modes,
           "density_kg_m3": props.density, "mass_kg": link.mass, "kinds": kinds,
           "levels": rows, "frequencies_hz": F}
    if len(F) >= 3:
        fit = richardson(F)
        out["fit"] = {"levels_used": [len(F) - 3, len(F) - 2, len(F) - 1],
                      "order": fit["order"], "limit_hz": fit["limit"],
                      "monotone_decreasing": np.all(np.diff(F, axis=0) < 0, axis=0),
                      "base_error": F[0] / fit["limit"] - 1.0,
                      # sensitivity of the limit to the order: the same extrapolation with
                      # p = 1 (crack-front and re-entrant-edge singularities, 2 alpha ~ 1)
                      # and p = 2 (smooth eigenfunctions, trilinear elements)
                      "limit_if_order_1_hz": F[-1] - (F[-2] - F[-1]),
                      "limit_if_order_2_hz": F[-1] - (F[-2] - F[-1]) / 3.0}
    return out


def refined_link(link, levels: int, mesh_name: str = "paper"):
    """The :class:`trackchain.fe_link.link.LinkFE` of the link meshed at ``mesh_name`` and
    subdivided ``levels`` times (same geometry and density; node sets and picks carried by
    :func:`subdivide`), named ``<mesh_name>-r<levels>``."""
    from trackchain.fe_link.link import LinkFE

    base = build_link_mesh(link.geometry, link.mesh.get(mesh_name))
    props = mass_properties(base, link.mass)
    mesh = subdivide(base, levels)
    D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
    K, M = assemble(mesh, D, props.density, link.mesh.formulation)
    return LinkFE(f"{mesh_name}-r{levels}", mesh, D, K, M, mass_properties(mesh, link.mass))
