"""Every link of a run on the patch route (docs/link-stress.md section 22), free of Exudyn:
each link's corrected and quasi-static stress at the surface nodes of the filleted link, the
largest peak at every place of the link, its ten hot spots and its fatigue, computed at the
nodes a bound cannot rule out instead of at all of them.

The bound. Von Mises is a seminorm of the stress tensor, so over a window w of steps a
node's stress sum_j c_j(t) S_j + sum_k X_k(t) Phi_k (the quasi-static basis and the
corrected route's modal part) has a von Mises stress of at most its value at the window's
anchor step a plus B_w = sum_j max_w |c_j(t) - c_j(a)| vm(S_j) + sum_k max_w |X_k(t) -
X_k(a)| vm(Phi_k); a node's peak is at most the largest of these over the windows. A node
whose bound is below a value already found exactly at its place (or below the tenth hot
spot) cannot hold that place's peak, and a node whose bound's Goodman amplitude stays at or
below the S-N curve's cut-off takes no damage
(:func:`trackchain.postproc.every_link.fatigue_candidates`'s rule on the bound). So the
places' peaks, the hot spots and every damage with the cut-off are those of all nodes,
exactly (tests/postproc/test_patch_every_link.py checks it against the every-node count);
the damage without the cut-off is counted at the same nodes only. Most surface nodes of the
filleted link can reach the cut-off (the contacts' near fields), so counting all of them
costs what the every-node count costs; ``fatigue_share`` counts only the nodes whose bound
reaches a share of their place's peak (measured, not bounded). On the filleted q2 link the
bound prunes little (section 22: the moving strips change within any window of steps).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.quadratic_convergence import hot_spots, location_name
from trackchain.fe_link.stress import von_mises
from trackchain.params import Fatigue
from trackchain.postproc import link_stress as ls
from trackchain.postproc.every_link import (
    dynamic_coefficients,
    fatigue_candidates,
    link_results,
    spread,
)

WINDOW = 32  # steps a window of the bound (8 ms at the run's 2.5e-4 s)
SEED = 16  # nodes of each place first counted (the largest bounds)
BATCH = 2048  # nodes counted at a time while the bound leaves some in doubt
MARGIN = 1e-4  # the exact histories are single precision: a bound's relative margin
N_SPOTS = 10  # hot spots a link
LOAD = "held"  # every step's load acted unchanged over it (the every-step records)


def window_maxima(a: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """The largest |a| (W, J) over each window of ``window`` rows of a (n_t, J) (the last
    window shorter)."""
    n_t, J = a.shape
    W = -(-n_t // window)
    pad = np.zeros((W * window, J))
    pad[:n_t] = np.abs(a)
    return pad.reshape(W, window, J).max(1)


def anchors(n_t: int, window: int = WINDOW) -> np.ndarray:
    """Each window's anchor step (W,): its middle (the last window's within it)."""
    start = np.arange(0, n_t, window)
    return np.minimum(start + window // 2, n_t - 1)


def window_variation(a: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """The largest |a(t) - a(anchor)| (W, J) over each window of a (n_t, J)."""
    n_t, J = a.shape
    W = -(-n_t // window)
    at = anchors(n_t, window)
    pad = np.repeat(a[at], window, axis=0)
    pad[:n_t] = a - pad[:n_t]
    pad[n_t:] = 0.0  # beyond the end
    return np.abs(pad).reshape(W, window, J).max(1)


def peak_bounds(c: np.ndarray, X: np.ndarray, vm_static: np.ndarray, vm_modes: np.ndarray,
                window: int = WINDOW, S: np.ndarray | None = None,
                Phi: np.ndarray | None = None, chunk: int = 4096
                ) -> tuple[np.ndarray, np.ndarray]:
    """Upper bounds (N,) Pa of each node's quasi-static and corrected peak von Mises over a
    history of basis coefficients c (n_t, J) and dynamic coefficients X (n_t, n), from the
    von Mises of each column's stress vm_static (J, N) and of each mode's vm_modes (n, N).

    Without the stresses: over each window, sum_j max |c_j| vm(S_j) + sum_k max |X_k|
    vm(Phi_k). With the column stresses S (J, N, 6) and mode stresses Phi (n, N, 6) Pa: the
    exact von Mises at each window's anchor plus the same sums of the coefficients' largest
    change from the anchor over the window (tighter where columns cancel, as the two pins'
    opposite forces with their inertia relief), the anchors' stresses in double precision,
    ``chunk`` nodes at a time."""
    if S is None:
        bs = window_maxima(c, window) @ vm_static  # (W, N)
        return bs.max(0), (bs + window_maxima(X, window) @ vm_modes).max(0)
    vs = window_variation(c, window) @ vm_static  # (W, N)
    vd = vs + window_variation(X, window) @ vm_modes
    at = anchors(len(c), window)
    ca, Xa = c[at], X[at]
    N = S.shape[1]
    ub_s, ub_d = np.zeros(N), np.zeros(N)
    for i in range(0, N, chunk):
        sel = slice(i, min(i + chunk, N))
        m = sel.stop - sel.start
        sa = (ca @ S[:, sel].reshape(len(S), -1)).reshape(len(at), m, 6)
        da = sa + (Xa @ Phi[:, sel].reshape(len(Phi), -1)).reshape(len(at), m, 6)
        ub_s[sel] = (von_mises(sa) + vs[:, sel]).max(0)
        ub_d[sel] = (von_mises(da) + vd[:, sel]).max(0)
    return ub_s, ub_d


def subset(model: ls.LinkStressModel, nodes: np.ndarray) -> ls.LinkStressModel:
    """``model`` with only the "elements" (here surface nodes) ``nodes``."""
    basis = dataclasses.replace(model.basis, stresses=model.basis.stresses[:, nodes])
    return dataclasses.replace(model, stress_modes=model.stress_modes[:, nodes], basis=basis)


@dataclass(frozen=True)
class Places:
    """The surface nodes' places: their points (N, 3) m, each one's place index (N,) into
    ``names``, the sharp corners (N,) (singular: no result there) and the patch zones (N,)
    (the contacts' near field: no hot spot there)."""

    points: np.ndarray
    index: np.ndarray
    names: tuple
    sharp: np.ndarray
    patch: np.ndarray

    @classmethod
    def of(cls, link, points, sharp, patch) -> Places:
        names = [location_name(link, x) for x in points]
        order = tuple(sorted(set(names)))
        return cls(points, np.array([order.index(k) for k in names]), order,
                   np.asarray(sharp, bool), np.asarray(patch, bool))

    @property
    def clear(self) -> np.ndarray:
        """The hot spots' nodes: off the sharp corners and the patch zones."""
        return ~(self.sharp | self.patch)


@dataclass(frozen=True)
class ScreenedLink:
    """One link's stresses at the surface nodes: the corrected and quasi-static peaks (N,)
    Pa (NaN where not computed), the fatigue (N, 4) dynamic and static (kernels' columns;
    zero where not counted), the bounds (N,) Pa, which nodes were computed and counted, the
    named points' peaks (P,) Pa of the paper's measure, dynamic and static, and the wall
    time (s)."""

    peak_dynamic: np.ndarray
    peak_static: np.ndarray
    fatigue_dynamic: np.ndarray | None
    fatigue_static: np.ndarray | None
    bound_dynamic: np.ndarray
    bound_static: np.ndarray
    computed: np.ndarray
    counted: np.ndarray
    named_dynamic: np.ndarray
    named_static: np.ndarray
    wall_s: float


def _needed(peak_d, peak_s, computed, places: Places, n_spots: int):
    """Per node the value its bound must reach to hold a result not yet found: its place's
    largest peak so far (dynamic and static; -inf where none computed) and, on the hot
    spots' nodes, at most the n-th hot spot's."""
    ok = computed & ~places.sharp
    need_d = np.full(len(peak_d), -np.inf)
    need_s = need_d.copy()
    for p in range(len(places.names)):
        at = places.index == p
        sel = at & ok
        if sel.any():
            need_d[at], need_s[at] = peak_d[sel].max(), peak_s[sel].max()
    vm = np.where(computed, peak_d, 0.0)
    spots = hot_spots(places.points, vm, ~(places.clear & computed), n_spots)
    h = vm[spots[-1]] if len(spots) == n_spots else -np.inf
    clear = places.clear
    need_d[clear] = np.minimum(need_d[clear], h)
    return need_d, need_s


def screen_link(model: ls.LinkStressModel, points_model: ls.LinkStressModel,
                picks: dict[str, int], c: np.ndarray, dt: float, places: Places,
                sn: Fatigue | None = None, n_spots: int = N_SPOTS, window: int = WINDOW,
                vm_columns: tuple[np.ndarray, np.ndarray] | None = None,
                seed: int = SEED, batch: int = BATCH, fatigue_share: float = 0.0
                ) -> ScreenedLink:
    """A link's :class:`ScreenedLink` from its basis coefficients c (n_t, J) at steps dt s:
    ``model`` the surface nodes' corrected-route model, ``points_model`` the named points'
    (``picks`` their indices), ``places`` the nodes' places; ``vm_columns`` the von Mises of
    model's columns and modes ((J, N), (n, N)), computed if not given. ``fatigue_share``
    0: every node whose bound can reach the cut-off is counted (exact); s > 0: only those
    whose bound also reaches s times their place's peak (the damage's steep S-N curve puts
    each place's largest damage near its largest stress; not a bound: measured on the
    study's every-node checks, docs/link-stress.md section 22)."""
    t0 = time.perf_counter()
    N = model.basis.stresses.shape[1]
    if vm_columns is None:
        vm_columns = column_norms(model)
    X = dynamic_coefficients(model, c, dt)
    ub_s, ub_d = peak_bounds(c, X, *vm_columns, window, model.basis.stresses,
                             model.stress_modes)
    ub_s, ub_d = ub_s * (1 + MARGIN), ub_d * (1 + MARGIN)
    peak_d, peak_s = np.full(N, np.nan), np.full(N, np.nan)
    computed, counted = np.zeros(N, bool), np.zeros(N, bool)
    fat_d = fat_s = None
    work: dict = {}

    def compute(nodes, fatigue):
        r = link_results(subset(model, nodes), c, dt, LOAD, {}, sn if fatigue else None,
                         work=work)
        peak_d[nodes], peak_s[nodes] = r.peak_dynamic, r.peak_static
        computed[nodes] = True
        if fatigue:
            fat_d[nodes], fat_s[nodes] = r.fatigue_dynamic, r.fatigue_static
            counted[nodes] = True

    off = ~places.sharp
    if sn is not None:
        fat_d, fat_s = np.zeros((N, 4)), np.zeros((N, 4))
        take = fatigue_candidates(ub_d, ub_s, sn) & off  # the nodes that can reach the cut-off
        if fatigue_share == 0 and take.any():  # counted first: their peaks come with them
            compute(np.flatnonzero(take), True)
    first = []
    for p in range(len(places.names)):
        at = np.flatnonzero((places.index == p) & off & ~computed)
        first.extend(at[np.argsort(-ub_d[at])[:seed]].tolist())
    if first:
        compute(np.array(sorted(first)), False)
    while True:
        need_d, need_s = _needed(peak_d, peak_s, computed, places, n_spots)
        todo = np.flatnonzero(off & ~computed & ((ub_d >= need_d) | (ub_s >= need_s)))
        if not len(todo):
            break
        compute(np.sort(todo[np.argsort(-ub_d[todo])[:batch]]), False)
    if sn is not None and fatigue_share > 0:  # of them, those that reach the share
        need = np.zeros(N)
        for p in range(len(places.names)):
            at = places.index == p
            if (at & off).any():
                need[at] = fatigue_share * np.nanmax(peak_d[at & off])
        take &= ub_d >= need
        if take.any():
            compute(np.flatnonzero(take), True)
    named = link_results(points_model, c, dt, LOAD, picks)
    return ScreenedLink(peak_d, peak_s, fat_d, fat_s, ub_d, ub_s, computed, counted,
                        named.named_dynamic, named.named_static, time.perf_counter() - t0)


def column_norms(model: ls.LinkStressModel) -> tuple[np.ndarray, np.ndarray]:
    """The von Mises (J, N) of each basis column's and (n, N) of each mode's stress."""
    return von_mises(model.basis.stresses), von_mises(model.stress_modes)


def link_table(r: ScreenedLink, places: Places, n_spots: int = N_SPOTS) -> dict:
    """One link's results by place (JSON-ready): at every place off the sharp corners the
    largest corrected peak, the quasi-static peak there and their ratio, the place's
    largest quasi-static peak, its largest damage (dynamic, and static at the same node)
    and whether the node lies in a patch zone; the hot spots (off the sharp and patch
    zones); how many nodes were computed and counted."""
    pd = np.where(r.computed, r.peak_dynamic, -np.inf)
    ps = np.where(r.computed, r.peak_static, -np.inf)
    out: dict = {"places": {}}
    for p, name in enumerate(places.names):
        sel = np.flatnonzero((places.index == p) & ~places.sharp)
        if not len(sel):
            continue
        i = sel[int(np.argmax(pd[sel]))]
        row = {"peak_dynamic_Pa": float(pd[i]), "peak_static_Pa": float(ps[i]),
               "ratio_dynamic_static": float(pd[i] / ps[i]),
               "largest_static_Pa": float(ps[sel].max()), "node": int(i),
               "in_patch_zone": bool(places.patch[i])}
        if r.fatigue_dynamic is not None:
            k = sel[int(np.argmax(r.fatigue_dynamic[sel, 0]))]
            row.update(damage_dynamic=float(r.fatigue_dynamic[k, 0]),
                       damage_static=float(r.fatigue_static[k, 0]), damage_node=int(k))
        out["places"][name] = row
    spots = hot_spots(places.points, np.where(r.computed, r.peak_dynamic, 0.0),
                      ~(places.clear & r.computed), n_spots)
    out["hot_spots"] = [{"node": int(i), "where": places.names[places.index[i]],
                         "peak_dynamic_Pa": float(r.peak_dynamic[i]),
                         "peak_static_Pa": float(r.peak_static[i])} for i in spots]
    out["computed_nodes"], out["counted_nodes"] = int(r.computed.sum()), int(r.counted.sum())
    out["wall_s"] = r.wall_s
    return out


MOST_DAMAGED = 10  # rows of the every-link fatigue table


def summary(tables: dict[int, dict], named: dict[int, tuple], names: tuple, places: Places,
            reference_link: int = 50) -> dict:
    """Over the links (``tables``: link -> :func:`link_table`; ``named``: link -> the named
    points' (dynamic, static) peaks (P,)): per place and per named point the distribution of
    the peaks and of the dynamic/static ratio, the share of links where the static stress is
    below the dynamic one (the static approach not conservative) and the reference link's
    values; the most damaged links and where (place names and points)."""
    links = sorted(tables)
    out: dict = {"links": len(links), "places": {}, "named": {}}
    for place in places.names:
        rows = [tables[k]["places"][place] for k in links if place in tables[k]["places"]]
        if not rows:
            continue
        ratio = np.array([r["ratio_dynamic_static"] for r in rows])
        d = {"peak_dynamic_Pa": spread([r["peak_dynamic_Pa"] for r in rows]),
             "peak_static_Pa": spread([r["peak_static_Pa"] for r in rows]),
             "ratio_dynamic_static": spread(ratio),
             "static_not_conservative_share": float(np.mean(ratio > 1)),
             "in_patch_zone_share": float(np.mean([r["in_patch_zone"] for r in rows]))}
        if reference_link in tables and place in tables[reference_link]["places"]:
            d["reference_link"] = tables[reference_link]["places"][place]
        out["places"][place] = d
    dyn = np.array([named[k][0] for k in links])
    sta = np.array([named[k][1] for k in links])
    for j, name in enumerate(names):
        ratio = dyn[:, j] / sta[:, j]
        out["named"][name] = {"peak_dynamic_Pa": spread(dyn[:, j]),
                              "peak_static_Pa": spread(sta[:, j]),
                              "ratio_dynamic_static": spread(ratio),
                              "static_not_conservative_share": float(np.mean(ratio > 1))}
    rows = sorted(((r["damage_dynamic"], k, p) for k in links
                   for p, r in tables[k]["places"].items() if "damage_dynamic" in r),
                  key=lambda row: -row[0])
    out["most_damaged"] = []
    for d, k, p in rows[:MOST_DAMAGED]:
        r = tables[k]["places"][p]
        out["most_damaged"].append({
            "link": k, "where": p, "damage_dynamic": d, "damage_static": r["damage_static"],
            "point_m": places.points[r["damage_node"]].tolist(),
            "in_patch_zone": bool(places.patch[r["damage_node"]])})
    comp = [tables[k]["computed_nodes"] for k in links]
    out["computed_nodes"] = spread(comp)
    out["counted_nodes"] = spread([tables[k]["counted_nodes"] for k in links])
    out["surface_nodes"] = len(places.points)
    out["wall_s_per_link"] = spread([tables[k]["wall_s"] for k in links])
    return out


def ensemble_summary(members: dict[int, tuple[dict, dict]], names: tuple, places: Places
                     ) -> dict:
    """Over the ensemble's members (``members``: seed -> (tables, named) of
    :func:`summary`'s arguments): per place and per named point the ratio's median over the
    links in each member and its spread over the members, the ratio over every link of every
    member (pooled), the share of them where the static stress is below the dynamic one; each
    member's most damaged link and place."""
    seeds = sorted(members)
    per = {k: summary(*members[k], names, places) for k in seeds}
    out: dict = {"members": seeds, "places": {}, "named": {}}
    for key, group in (("places", places.names), ("named", names)):
        for name in group:
            if not all(name in per[k][key] for k in seeds):
                continue
            if key == "places":
                pooled = [members[k][0][li]["places"][name]["ratio_dynamic_static"]
                          for k in seeds for li in members[k][0]
                          if name in members[k][0][li]["places"]]
            else:
                j = names.index(name)
                pooled = [members[k][1][li][0][j] / members[k][1][li][1][j] for k in seeds
                          for li in members[k][1]]
            medians = [per[k][key][name]["ratio_dynamic_static"]["median"] for k in seeds]
            out[key][name] = {"ratio_median_per_member": spread(medians),
                              "ratio_pooled": spread(pooled),
                              "static_not_conservative_share": float(np.mean(
                                  np.array(pooled) > 1))}
    out["most_damaged_per_member"] = {str(k): per[k]["most_damaged"][:1] for k in seeds}
    return out


__all__ = ["Places", "ScreenedLink", "column_norms", "ensemble_summary", "link_table",
           "peak_bounds", "screen_link", "summary", "window_maxima"]
