"""Free-free modal analysis (sparse shift-invert) and the classification of mode shapes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

MODE_KINDS = ("torsion", "bending-x", "bending-y", "extension", "other")
N_RIGID = 6


@dataclass(frozen=True)
class Modes:
    """Free-free modes of a body.

    ``frequencies_hz`` (n,) and ``shapes`` (3*n_nodes, n) are the elastic modes, mass-normalised
    (shapes.T @ M @ shapes = I); ``rigid_eigenvalues`` (6,) are the separated rigid-body
    eigenvalues (rad^2/s^2, ideally 0) and ``rigid_shapes`` (3*n_nodes, 6) their vectors.
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    rigid_eigenvalues: np.ndarray
    rigid_shapes: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        """Circular frequencies (n,), rad/s."""
        return 2 * np.pi * self.frequencies_hz


def free_modes(K: sp.spmatrix, M: sp.spmatrix, n_modes: int, shift_hz: float = 10.0) -> Modes:
    """The lowest ``n_modes`` elastic modes of a free body, the six rigid-body modes set apart.

    Shift-invert about -(2 pi shift_hz)^2, so that K - sigma M is positive definite.
    Raises ValueError if the spectrum does not show exactly six near-zero eigenvalues.
    """
    if n_modes < 1:
        raise ValueError(f"n_modes = {n_modes}: must be >= 1")
    k = n_modes + N_RIGID
    sigma = -(2 * np.pi * shift_hz) ** 2
    v0 = np.random.default_rng(0).standard_normal(K.shape[0])  # reproducible (ARPACK's own
    # random start made the modes differ from call to call by 1e-9)
    lam, vec = spla.eigsh(K.tocsc(), k=k, M=M.tocsc(), sigma=sigma, which="LM", v0=v0)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    first_elastic = lam[N_RIGID]
    if first_elastic <= 0 or np.max(np.abs(lam[:N_RIGID])) > 1e-6 * first_elastic:
        raise ValueError("expected exactly six rigid-body modes; eigenvalues "
                         f"{lam[:N_RIGID + 1]} (is the body free and connected?)")
    shapes = vec[:, N_RIGID:]
    shapes = shapes / np.sqrt(np.einsum("ik,ik->k", shapes, M @ shapes))
    big = np.argmax(np.abs(shapes), axis=0)  # sign: the largest component positive
    shapes = shapes * np.sign(shapes[big, np.arange(shapes.shape[1])])
    return Modes(np.sqrt(lam[N_RIGID:]) / (2 * np.pi), shapes, lam[:N_RIGID], vec[:, :N_RIGID])


def section_motions(nodes: np.ndarray, shape: np.ndarray, axis: int = 2,
                    n_slices: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares rigid motion of slices across ``axis``.

    Returns translations (n_slices, 3), rotations (n_slices, 3) (rad per unit mode) about the
    slice centroids, and the residual norm of each slice (n_slices,) (the section's own
    deformation). nodes (n, 3) m; shape (3n,).
    """
    u = shape.reshape(-1, 3)
    s = nodes[:, axis]
    edges = np.linspace(s.min(), s.max() + 1e-12, n_slices + 1)
    idx = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, n_slices - 1)
    t = np.zeros((n_slices, 3))
    th = np.zeros((n_slices, 3))
    res = np.zeros(n_slices)
    for i in range(n_slices):  # a handful of slices: not a hot loop
        sel = idx == i
        r = nodes[sel] - nodes[sel].mean(axis=0)
        A = np.zeros((sel.sum(), 3, 6))
        A[:, :, :3] = np.eye(3)
        A[:, 0, 4], A[:, 0, 5] = r[:, 2], -r[:, 1]  # u = t + theta x r
        A[:, 1, 3], A[:, 1, 5] = -r[:, 2], r[:, 0]
        A[:, 2, 3], A[:, 2, 4] = r[:, 1], -r[:, 0]
        sol, *_ = np.linalg.lstsq(A.reshape(-1, 6), u[sel].ravel(), rcond=None)
        t[i], th[i] = sol[:3], sol[3:]
        res[i] = np.linalg.norm(A.reshape(-1, 6) @ sol - u[sel].ravel())
    return t, th, res


def classify_mode(nodes: np.ndarray, shape: np.ndarray, axis: int = 2) -> str:
    """Kind of a mode of a slender body whose long axis is ``axis`` (the link's z, pin axis).

    The body is cut into slices across the long axis and each slice's rigid motion fitted.
    ``torsion``: slices rotate about the long axis; ``bending-x`` / ``bending-y``: slices
    translate across the long axis, bending about x (deflection along y) or about y
    (deflection along x); ``extension``: slices move along the axis; ``other``: the sections
    deform more than they move (plate, rail or local modes).
    """
    t, th, res = section_motions(nodes, shape, axis)
    others = [i for i in range(3) if i != axis]
    r_gyr = np.sqrt(np.mean(np.sum((nodes[:, others] - nodes[:, others].mean(0)) ** 2, 1)))
    # bending about axis a deflects along the remaining transverse axis b
    energy = {
        "torsion": np.sum((th[:, axis] * r_gyr) ** 2),
        f"bending-{'xyz'[others[0]]}": np.sum(t[:, others[1]] ** 2),
        f"bending-{'xyz'[others[1]]}": np.sum(t[:, others[0]] ** 2),
        "extension": np.sum(t[:, axis] ** 2),
    }
    n_per_slice = len(nodes) / len(t)
    sectional = np.sum(res ** 2) / n_per_slice
    kind = max(energy, key=energy.get)
    return kind if energy[kind] > sectional else "other"
