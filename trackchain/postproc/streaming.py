"""Every link's stress and fatigue counted as the run goes (the duty cycle's long segments),
free of Exudyn: the loads of each part of a run (a block of steps) are turned into every
element's stresses by the corrected route (as :mod:`trackchain.postproc.every_link`) and
counted into a state that the next part continues, so that a segment's memory does not
grow with its length. Fed the parts of one history, the result is that of the whole history
at once: the modal response (:func:`duhamel_recursive` from the last part's state) to the
last bit, the rainflow counts (:class:`trackchain.postproc.kernels.RainflowState`, the
four-point rule with its residue) to round-off of the ASTM count of the whole;
tests/postproc/test_streaming.py checks it against :func:`every_link.link_results`.

Only the samples at or after ``count_from`` (s) are counted (peaks, rainflow): the start-up
transient of a run is excluded; the modal response runs from the first sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.stress import paper_measure
from trackchain.params import Fatigue
from trackchain.postproc import link_stress as ls
from trackchain.postproc.every_link import ELEMENT_DTYPE, element_chunk, expand
from trackchain.postproc.kernels import RainflowState, stream_peaks_and_damage
from trackchain.postproc.modal_response import duhamel_recursive


@dataclass
class LinkCount:
    """What a link's stream holds between parts: the modal coordinates and rates at the
    last sample (n,), its load components (39,) (None before the first part), the named
    elements' peaks of the paper's measure, dynamic and static (P,) Pa, and per chunk of
    elements the rainflow states of the dynamic (corrected) and static (sigma_qs) histories."""

    P: np.ndarray
    V: np.ndarray
    c_last: np.ndarray | None
    named_dynamic: np.ndarray
    named_static: np.ndarray
    dynamic: list[RainflowState]
    static: list[RainflowState]


class VehicleStream:
    """The counts of links ``links`` (L,) for the stress model ``model`` (the corrected
    route's modes), its named elements ``picks``, the S-N curve ``sn``, steps of ``dt`` s
    (loads held over each step, as the run's every-step loads), counted from ``count_from``
    s, the parts at most ``max_part`` steps long (the element chunk's size follows)."""

    def __init__(self, model: ls.LinkStressModel, picks: dict[str, int], links, sn: Fatigue,
                 dt: float, count_from: float, max_part: int) -> None:
        self.model, self.picks, self.sn, self.dt = model, picks, sn, dt
        self.links = np.asarray(links, int)
        self.count_from = float(count_from)
        ne = model.basis.stresses.shape[1]
        self.ne = ne
        self.chunk = element_chunk(ne, max_part + 1, ELEMENT_DTYPE)
        self.blocks = [np.arange(i, min(i + self.chunk, ne)) for i in range(0, ne, self.chunk)]
        n, p = model.n_modes, len(picks)
        self.counts = [LinkCount(np.zeros(n), np.zeros(n), None, np.zeros(p), np.zeros(p),
                                 [RainflowState(len(b)) for b in self.blocks],
                                 [RainflowState(len(b)) for b in self.blocks])
                       for _ in self.links]
        self.S_st = model.basis.stresses.astype(ELEMENT_DTYPE)  # (39, E, 6)
        self.S_dy = model.stress_modes.astype(ELEMENT_DTYPE)  # (n, E, 6)
        self.measures = [paper_measure(k) for k in picks]
        self.idx = list(picks.values())
        self.samples = 0  # samples fed
        self.counted = 0  # of them counted

    def feed(self, compact: np.ndarray, time_s: np.ndarray) -> None:
        """The next part: every link's compact load components (L, 33, n_t) at the next
        n_t samples ``time_s`` (s) of the run (the first part starts at its first sample)."""
        if compact.shape[0] != len(self.links) or compact.shape[2] != len(time_s):
            raise ValueError(f"compact: shape {compact.shape}, expected ({len(self.links)}, "
                             f"33, {len(time_s)})")
        if len(time_s) == 0:
            return
        mask = np.asarray(time_s) >= self.count_from - 1e-9 * self.dt
        first = int(np.argmax(mask)) if mask.any() else len(mask)
        for li, cnt in enumerate(self.counts):
            self._feed_link(cnt, expand(compact[li].T), first)
        self.samples += len(time_s)
        self.counted += len(time_s) - first

    def _feed_link(self, cnt: LinkCount, c: np.ndarray, first: int) -> None:
        m = self.model
        prev = cnt.c_last is not None
        c_all = np.vstack([cnt.c_last[None], c]) if prev else c
        Q = c_all @ m.W.T
        P, V = duhamel_recursive(self.dt, Q, m.omega, m.zeta, cnt.P, cnt.V, load="held",
                                 compiled=True)
        X = (P - Q / m.omega**2)[int(prev):]  # the new samples' dynamic coefficients
        cnt.P, cnt.V, cnt.c_last = P[-1].copy(), V[-1].copy(), c[-1].copy()
        c, X = c[first:], X[first:]
        if len(c) == 0:
            return
        sta = np.einsum("tm,mei->tei", c, m.basis.stresses[:, self.idx])
        dyn = sta + np.einsum("tm,mei->tei", X, m.stress_modes[:, self.idx])
        for j, f in enumerate(self.measures):
            cnt.named_dynamic[j] = max(cnt.named_dynamic[j], f(dyn[:, j]).max())
            cnt.named_static[j] = max(cnt.named_static[j], f(sta[:, j]).max())
        cT, XT = (np.ascontiguousarray(a.T, dtype=ELEMENT_DTYPE) for a in (c, X))
        for b, sel in enumerate(self.blocks):
            st = self.S_st[:, sel].reshape(len(self.S_st), -1).T @ cT  # sigma_qs (6 e, n_t)
            dy = self.S_dy[:, sel].reshape(len(self.S_dy), -1).T @ XT
            dy += st  # the corrected (dynamic) stress
            stream_peaks_and_damage(st, cnt.static[b], self.sn)
            stream_peaks_and_damage(dy, cnt.dynamic[b], self.sn)

    def result(self) -> StreamResult:
        """Every link's counts so far, as if the histories ended after the last part (the
        state unchanged: the stream can go on)."""
        def gather(kind):
            peak = np.stack([np.concatenate([s.peak for s in getattr(c, kind)])
                             for c in self.counts])
            ended = [[s.ended(self.sn) for s in getattr(c, kind)] for c in self.counts]
            fat = np.stack([np.concatenate([e.counts for e in link]) for link in ended])
            full = np.stack([np.concatenate([e.full for e in link]) for link in ended])
            m = max(e.residue.shape[1] for link in ended for e in link)
            values = np.zeros((len(self.counts), self.ne, m), np.float32)
            lengths = np.zeros((len(self.counts), self.ne), np.int32)
            for li, link in enumerate(ended):
                for sel, e in zip(self.blocks, link):
                    values[li, sel, :e.residue.shape[1]] = e.residue
                    lengths[li, sel] = e.residue_n
            return peak, fat, full, values, lengths

        pd, fd, ffd, rvd, rnd = gather("dynamic")
        ps, fs, ffs, rvs, rns = gather("static")
        return StreamResult(
            links=self.links.copy(), names=tuple(self.picks), elements=np.array(self.idx),
            named_dynamic=np.stack([c.named_dynamic for c in self.counts]),
            named_static=np.stack([c.named_static for c in self.counts]),
            peak_dynamic=pd, peak_static=ps, fatigue_dynamic=fd, fatigue_static=fs,
            full_dynamic=ffd, full_static=ffs, residue_dynamic=rvd, residue_dynamic_n=rnd,
            residue_static=rvs, residue_static_n=rns, counted_s=self.counted * self.dt)


@dataclass(frozen=True)
class StreamResult:
    """Every link's counted stresses: the named elements' peaks (L, P), every element's peak
    von Mises (L, E), its fatigue (L, E, 4) (kernels' columns: Miner's damage, without the
    cut-off, the largest equivalent amplitude, the cycles above the cut-off: the ASTM count
    of the history so far, ended), dynamic and static, over ``counted_s`` s of counted
    history, and each element's rainflow residue (the turning points that close no cycle,
    in single precision: what a history joined after this one continues,
    :func:`trackchain.postproc.kernels.join_residues`)."""

    links: np.ndarray
    names: tuple
    elements: np.ndarray
    named_dynamic: np.ndarray
    named_static: np.ndarray
    peak_dynamic: np.ndarray
    peak_static: np.ndarray
    fatigue_dynamic: np.ndarray
    fatigue_static: np.ndarray
    full_dynamic: np.ndarray  # (L, E, 4): the four-point full cycles' counts among them
    full_static: np.ndarray
    residue_dynamic: np.ndarray  # (L, E, m) float32: each element's rainflow residue, Pa
    residue_dynamic_n: np.ndarray  # (L, E) its length
    residue_static: np.ndarray
    residue_static_n: np.ndarray
    counted_s: float
