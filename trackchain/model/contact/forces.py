"""All contact forces of the vehicle at once, vectorised over links and wheels (pure numpy).

Kinds (index into ``trackchain.topology.CONTACT_KINDS``): sprocket (bushing on the three
tooth surfaces), rollers (lower rollers on the rails, surface and edge), carrier, idler
(rails), ground (nine grouser points, Coulomb friction 0.1 / 0.01 in the link frame),
side_stop (flanges of every wheel on the link's lateral position). For each kind the force
on every link and its point of application are returned, and the resultant forces and
torques on links and wheels.
"""

from __future__ import annotations

import numpy as np

from trackchain.fe_link.link import MassProperties
from trackchain.fe_link.mesh import ground_point_targets
from trackchain.model.contact import laws as law
from trackchain.model.contact.states import BodyStates, ContactForces, cross
from trackchain.model.layout import Layout
from trackchain.params import Params
from trackchain.road import bump_profile
from trackchain.terrain import FLAT, RIGID, Ground, build_ground
from trackchain.terrain.profile import profile_height
from trackchain.terrain.soil import shear_step, soil_pressure
from trackchain.topology import CONTACT_KINDS, Topology

BACKENDS = ("numpy", "numba")  # ContactModel's evaluations: vectorised numpy, compiled


def vehicle_ground(params: Params, layout: Layout) -> Ground:
    """The [terrain] of ``params`` under this vehicle (:func:`trackchain.terrain.
    build_ground`): its grouser points' footprint at t = 0 (the pins' X range), the road's
    zero stretch from the footprint's rear to the front idler's ground contact, 2n links of
    nine points; refuses
    (ParameterError) a measured profile the run would leave or that is not flat under it."""
    x = layout.pins[:, 0]
    return build_ground(params, (float(x.min()), float(x.max())),
                        (float(x.min()), float(layout.idler[0])),
                        2 * params.track.links_per_chain, 3 * params.link.geometry.grouser_count)


class ContactModel:
    """Contact of two chains of n links with their wheels.

    Links are ordered right chain then left chain (2n); wheels per side in the order sprocket,
    idler, rollers (rear to front), carrier (10 per side, 20 in all: paper bodies 3-22).
    ``backend`` (one of ``BACKENDS``): "numpy" evaluates with numpy (the reference), "numba"
    with the compiled kernel of :mod:`trackchain.model.contact.kernel` (the same laws and
    pairs, equal to round-off, about 30 times faster a call).
    """

    def __init__(self, params: Params, link_props: MassProperties, layout: Layout,
                 backend: str = "numpy") -> None:
        if backend not in BACKENDS:
            raise ValueError(f"contact backend {backend!r}: must be one of "
                             f"{', '.join(BACKENDS)}")
        self.backend = backend
        g = params.link.geometry
        self.p = params
        self.n = params.track.links_per_chain
        self.com = link_props.center_of_mass
        self.ground_pts = ground_point_targets(g) - self.com  # (9, 3) body frame
        self.rail_z = np.array([-g.rail_center_z, g.rail_center_z])
        self.rail_half = g.pitch / 2 + g.boss_half_size
        self.rail_top = g.rail_top
        self.bushing = g.bushing_radius
        self.pin_rear = np.array([-g.pitch / 2, 0.0, 0.0])
        top = Topology.of(params)
        wheels = top.side_wheels("right")  # sprocket, idler, rollers, carrier
        self.n_side = len(wheels)
        info = {"sprocket": (0.0, params.sprocket.mass),
                "idler": (params.idler.radius, params.idler.mass),
                "rollers": (params.rollers.radius, params.rollers.mass),
                "carrier": (params.carrier.radius, params.carrier.mass)}
        kinds = [top.wheel_kind(b) for b in wheels]
        self.wheel_radius = np.array([info[k][0] for k in kinds])
        # mass of a solid disc's rim against tangential pushes, I / r^2 = m / 2 (kg)
        self.wheel_rim_mass = 0.5 * np.array([info[k][1] for k in kinds])
        self.link_mass = link_props.mass
        self.wheel_kind = np.array([CONTACT_KINDS.index(k) for k in kinds])  # per side wheel
        self.R_sprocket = params.sprocket.pitch_radius(g.pitch)
        # tooth phase: a gap sits on a pin of the initial sprocket wrap
        rel = layout.pins - layout.sprocket
        on = np.abs(np.hypot(rel[:, 0], rel[:, 1]) - self.R_sprocket) < 1e-6
        k = int(np.nonzero(on)[0][0]) if on.any() else 0
        self.tooth_phase = float(np.arctan2(rel[k, 1], rel[k, 0]))
        self.sprocket_half_width = params.sprocket.width / 2 + g.rail_center_z
        bump = params.bump()  # the road: flat (Y = 0), or with the bump case's bump
        self.bump = None if bump is None else (bump.height, bump.length,
                                               float(layout.idler[0]) + bump.start)
        # the ground ([terrain]): its profile, and the soil's memory (commit() once a step)
        self.ground = vehicle_ground(params, layout)
        self._kernel = None  # the compiled kernel (backend "numba"), built once
        if backend == "numba":
            self.kernel()

    def commit(self) -> None:
        """After the step whose forces were last evaluated: the soil's memory takes what that
        evaluation left pending (:meth:`trackchain.terrain.Ground.commit`; no-op off soil).
        Called once a step by the coupling; the Jacobians' evaluations leave it alone."""
        self.ground.commit()

    def kernel(self):
        """The compiled kernel of this model (:mod:`trackchain.model.contact.kernel`), built
        (and compiled or loaded from numba's cache) at the first call."""
        if self._kernel is None:
            from trackchain.model.contact.kernel import ContactKernel

            self._kernel = ContactKernel(self)
        return self._kernel

    # ------------------------------------------------------------------------------------
    def evaluate(self, links: BodyStates, wheels: BodyStates, dt: float = 0.0
                 ) -> ContactForces:
        """Contact forces for link states (2n: right chain, left chain) and wheel states (20),
        all global. Both sides are evaluated together (arrays (2, n, ...)).

        ``dt`` (s): the step over which the forces will be held (0: none). The friction's
        regularisation speed is then raised where needed to keep the lagged friction stable:
        below it friction is a damper mu F_n / v_reg, which an explicit step of dt resolves
        only while mu F_n dt / (v_reg m) <= 1 (m the pair's effective mass), so
        v_reg >= mu F_n dt / m. Without this floor the wheels chattered about their axles.

        Backend "numba": the same forces from the compiled kernel (equal to round-off)."""
        if self.backend == "numba":
            return self.kernel().evaluate(links, wheels, dt, self.bump)
        n = self.n
        L = BodyStates(*(a.reshape((2, n) + a.shape[1:]) for a in (links.R, links.A, links.v,
                                                                      links.w)))
        ns = self.n_side
        W = BodyStates(*(a.reshape((2, ns) + a.shape[1:]) for a in (wheels.R, wheels.A,
                                                                       wheels.v, wheels.w)))
        per_kind = np.zeros((len(CONTACT_KINDS), 2, n, 3))
        moment = np.zeros((len(CONTACT_KINDS), 2, n, 3))
        wf = np.zeros((2, ns, 3))
        wt = np.zeros((2, ns, 3))
        points = np.zeros((2, n, len(self.ground_pts), 3))
        rails = np.zeros((2, n, 2, 6))
        self._ground(L, per_kind, moment, dt, points)
        self._rails(L, W, per_kind, moment, wf, wt, dt, rails)
        self._sprocket(L, W, per_kind, moment, wf, wt)
        per_kind = per_kind.reshape(len(CONTACT_KINDS), 2 * n, 3)
        moment = moment.reshape(len(CONTACT_KINDS), 2 * n, 3)
        return ContactForces(per_kind, moment, per_kind.sum(0), moment.sum(0),
                             wf.reshape(-1, 3), wt.reshape(-1, 3), links.R,
                             points.reshape(2 * n, -1, 3), rails.reshape(2 * n, 2, 6))

    def jacobians(self, links: BodyStates, wheels: BodyStates, dt: float,
                  base: ContactForces):
        """The derivatives of each link's contact forces with respect to its own state about
        ``links`` (forces ``base``), the wheels held:
        :class:`trackchain.model.contact.jacobian.LinkJacobians` (the implicit coupling).
        Backend "numba": the same forward differences compiled (one call)."""
        from trackchain.model.contact.jacobian import EPS, LinkJacobians, link_jacobians

        if self.backend == "numba":
            return LinkJacobians(self.kernel().jacobians(links, wheels, dt, self.bump, base,
                                                         EPS))
        return link_jacobians(lambda L: self.evaluate(L, wheels, dt), links, base)

    # ------------------------------------------------------------------------------------
    def _ground(self, L: BodyStates, per_kind, moment, dt: float, points) -> None:
        """Nine grouser points of every link within reach of the road (Y = 0, or the bump
        case's profile: height and normal under each point, ``bump_profile``); each point's
        force also into ``points`` (2, n, 9, 3)."""
        if self.ground.kind != FLAT:
            return self._ground_terrain(L, per_kind, moment, dt, points)
        c = self.p.contact
        reach = np.linalg.norm(self.ground_pts, axis=1).max()
        above = L.R[..., 1]
        if self.bump is not None:
            above = above - bump_profile(L.R[..., 0], *self.bump)[0]
        si, li = np.nonzero(above < reach)
        if not len(si):
            return
        A, r, x, v = self._grouser_points(L, si, li)
        if self.bump is None:
            delta, ddot = -x[..., 1], -v[..., 1]
            ex = _flat_unit(A[..., 0])[:, None]
            ez = _flat_unit(A[..., 2])[:, None]
        else:
            delta, nrm = law.ground_gap(x, *bump_profile(x[..., 0], *self.bump))
            ddot = -np.sum(v * nrm, -1)
            ex = _tangent_unit(A[:, None, :, 0], nrm)
            ez = _tangent_unit(A[:, None, :, 2], nrm)
        fn = law.kelvin_voigt(delta, ddot, c.ground.stiffness, c.ground.damping)
        slip = np.stack([np.sum(v * ex, -1), np.sum(v * ez, -1)], -1)
        v_reg = self._stable_regularisation(c.ground.friction_longitudinal * fn.sum(1),
                                            self.link_mass, dt)
        ft = law.coulomb(slip, fn, np.array([c.ground.friction_longitudinal,
                                              c.ground.friction_lateral]),
                         v_reg[:, None, None])
        f = ft[..., :1] * ex + ft[..., 1:] * ez
        if self.bump is None:
            f[..., 1] += fn
        else:
            f += fn[..., None] * nrm
        k = CONTACT_KINDS.index("ground")
        points[si, li] = f
        per_kind[k, si, li] = f.sum(1)
        moment[k, si, li] = cross(r, f).sum(1)

    def _grouser_points(self, L: BodyStates, si: np.ndarray, li: np.ndarray):
        """The links (si, li)'s rotations (m, 3, 3) and their grouser points' arms from the
        centre of mass, positions and velocities (m, 9, 3), global."""
        A, R, vl, wl = L.A[si, li], L.R[si, li], L.v[si, li], L.w[si, li]
        r = np.swapaxes(A @ self.ground_pts.T, -1, -2)  # (m, 9, 3) arms from CoM
        return A, r, R[:, None] + r, vl[:, None] + cross(wl[:, None], r)

    def height(self, x: np.ndarray, z: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ground's undisturbed height (m) and slopes dh/dx, dh/dz at ground points (x, z)
        (any shape, m): the terrain's profile plus the bump case's bump."""
        G = self.ground
        h, hx, hz = profile_height(x, z, G.px, G.ph, G.z_inner)
        if self.bump is not None:
            hb, sb = bump_profile(x, *self.bump)
            h, hx = h + hb, hx + sb
        return h, hx, hz

    def _ground_terrain(self, L: BodyStates, per_kind, moment, dt: float, points) -> None:
        """The grouser points on a rigid profile (Kelvin-Voigt normal, Coulomb friction, as
        the flat road) or on the soil (Bekker-Wong pressure with memory over each point's
        share of the ground, Janosi-Hanamoto shear along its shear displacement); the soil's
        new memory is left pending in the ground (``commit``)."""
        G, c = self.ground, self.p.contact
        reach = np.linalg.norm(self.ground_pts, axis=1).max()
        above = L.R[..., 1] - self.height(L.R[..., 0], L.R[..., 2])[0]
        si, li = np.nonzero(above < reach)
        if G.soil:
            G.pending_shear[:] = 0.0
            G.pending_cell[:] = -1
        if not len(si):
            return
        A, r, x, v = self._grouser_points(L, si, li)
        h, hx, hz = self.height(x[..., 0], x[..., 2])
        cn = 1.0 / np.sqrt(1.0 + hx**2 + hz**2)
        nrm = np.stack([-hx * cn, cn, -hz * cn], -1)
        delta = (h - x[..., 1]) * cn  # the normal distance below the tangent plane
        ddot = -np.sum(v * nrm, -1)
        ex = _tangent_unit(A[:, None, :, 0], nrm)
        ez = _tangent_unit(A[:, None, :, 2], nrm)
        slip = np.stack([np.sum(v * ex, -1), np.sum(v * ez, -1)], -1)
        if G.kind == RIGID:
            fn = law.kelvin_voigt(delta, ddot, c.ground.stiffness, c.ground.damping)
            v_reg = self._stable_regularisation(c.ground.friction_longitudinal * fn.sum(1),
                                                self.link_mass, dt)
            ft = law.coulomb(slip, fn, np.array([c.ground.friction_longitudinal,
                                                  c.ground.friction_lateral]),
                             v_reg[:, None, None])
        else:
            rows = si * self.n + li  # the links' flat indices
            cells = G.cells(x[..., 0], x[..., 2])
            z_max = np.where(cells >= 0, G.z_max.reshape(-1)[np.maximum(cells, 0)], 0.0)
            p_el = soil_pressure(delta, z_max, G.k, G.n, G.k_u, G.k_r)
            on = p_el > 0
            p = np.where(on, np.maximum(p_el + G.damping * ddot, 0.0), 0.0)
            fn = p * G.area
            # the shear displacement: kept while the point is in the soil (below the
            # undisturbed surface, pressed or hovering in its rut), reset when it leaves it;
            # beyond the cap the soil flows and keeps no more; a reversal unloads the shear
            # linearly over shear_back and then starts afresh (Ground, docs/model.md)
            prev = G.shear[rows]
            inside = (delta > 0)[..., None]
            j, jn, j_max, factor = shear_step(
                np.where(inside, prev[..., :2] + slip * dt, 0.0),
                np.where(inside[..., 0], prev[..., 2], 0.0), G.shear_cap, G.shear_back)
            tau = np.where(p > 0, (G.cohesion + p * G.tan_phi) * (1.0 - np.exp(-j_max / G.K))
                           * factor, 0.0)
            ft = np.where(jn[..., None] > 0, -(tau * G.area / np.where(jn > 0, jn, 1.0)
                                                )[..., None] * j, 0.0)
            G.pending_shear[rows] = np.concatenate([j, j_max[..., None]], -1)
            npt = len(self.ground_pts)
            flat = (rows[:, None] * npt + np.arange(npt)).reshape(-1)
            G.pending_cell[flat] = cells.reshape(-1)
            G.pending_sinkage[flat] = delta.reshape(-1)
        f = ft[..., :1] * ex + ft[..., 1:] * ez + fn[..., None] * nrm
        k = CONTACT_KINDS.index("ground")
        points[si, li] = f
        per_kind[k, si, li] = f.sum(1)
        moment[k, si, li] = cross(r, f).sum(1)

    def _rails(self, L: BodyStates, W: BodyStates, per_kind, moment, wf, wt, dt: float,
               rails) -> None:
        """Idler, rollers and carrier on both rails of every link, surface and edge contact;
        each link rail's contact sums also into ``rails`` (2, n, 2, 6)
        (:class:`ContactForces`' rail_contacts).

        The wheel's stiffness and damping are those of the link-wheel pair (the paper states one
        contact condition per pair, the wheel centre in the link frame), shared equally by the
        two rails. Only the pairs within reach are evaluated (gathered into flat arrays)."""
        c = self.p.contact
        k_rail, d_rail = c.wheel.stiffness / 2, c.wheel.damping / 2
        radius_w = self.wheel_radius[1:self.n_side]
        d = W.R[:, None, 1:] - L.R[:, :, None]  # (2, n, w, 3)
        cl = np.einsum("slji,slwj->slwi", L.A, d) + self.com  # wheel centre in link frame
        reach = radius_w + 0.02
        near = (np.abs(cl[..., 0]) < self.rail_half + reach) & (cl[..., 1] > self.rail_top) & (
            cl[..., 1] < self.rail_top + reach)
        if not near.any():
            return
        si, li, wi = np.nonzero(near)
        wj = wi + 1  # wheel index within the side (0 is the sprocket)
        clp = cl[si, li, wi]
        ax = np.einsum("mji,mj->mi", L.A[si, li], W.A[si, wj][:, :, 2])  # wheel axis, link
        radius = radius_w[wi]
        # both rails at once: pair p on rail r is row r * m + p
        m = len(si)
        zr = np.repeat(self.rail_z, m)
        clp2, ax2 = np.tile(clp, (2, 1)), np.tile(ax, (2, 1))
        cj = clp2 + ((zr - clp2[:, 2]) / ax2[:, 2])[:, None] * ax2
        delta, nrm, q = law.circle_on_segment(cj[:, :2], np.tile(radius, 2), self.rail_half,
                                              self.rail_top)
        hit = np.nonzero(delta > 0)[0]
        if len(hit):
            p = hit % m  # the pair of each touching rail
            sp, lp, wp = si[p], li[p], wj[p]
            Ah = L.A[sp, lp]
            q3 = np.concatenate([q[hit], zr[hit, None]], -1) - self.com
            r_l = np.einsum("mij,mj->mi", Ah, q3)  # CoM -> contact point, global
            r_w = L.R[sp, lp] + r_l - W.R[sp, wp]
            v_rel = (L.v[sp, lp] + cross(L.w[sp, lp], r_l)) - (W.v[sp, wp] + cross(
                W.w[sp, wp], r_w))
            n_g = np.einsum("mij,mj->mi", Ah[:, :, :2], nrm[hit])  # rail -> wheel, global
            ddot = np.sum(v_rel * n_g, -1)
            fn = law.kelvin_voigt(delta[hit], ddot, k_rail, d_rail)
            vt = v_rel - ddot[:, None] * n_g
            # the link sees its pair's damper, a wheel's rim the sum over all its pairs
            w_id = sp * self.n_side + wp
            on_wheel = np.bincount(w_id, fn, minlength=2 * self.n_side)[w_id]
            v_reg = np.maximum(
                self._stable_regularisation(c.wheel.friction * fn, self.link_mass, dt),
                self._stable_regularisation(c.wheel.friction * on_wheel,
                                            self.wheel_rim_mass[wp], dt))
            ft = law.coulomb(vt, fn, c.wheel.friction, v_reg[:, None])
            f = -fn[:, None] * n_g + ft  # on the link
            x = q[hit, 0]
            np.add.at(rails, (sp, lp, hit // m), np.concatenate(
                [np.stack([fn, fn * x, fn * x * x], -1), f], -1))
            self._accumulate(per_kind, moment, wf, wt, sp, lp, wp,
                             self.wheel_kind[wp], f, r_l, r_w)
        near_stop = np.abs(clp[:, 1] - self.rail_top - radius) < 0.02
        self._side_stop(L, W, si, li, wj, clp, near_stop, per_kind, moment, wf, wt)

    def _sprocket(self, L: BodyStates, W: BodyStates, per_kind, moment, wf, wt) -> None:
        """Bushing of every link in the tooth gaps of its side's sprocket."""
        c = self.p.contact
        sp = self.p.sprocket
        r_l = L.A @ (self.pin_rear - self.com)  # (2, n, 3) CoM -> bushing
        rel = L.R + r_l - W.R[:, :1]
        u = np.einsum("sli,sij->slj", rel, W.A[:, 0])  # bushing centre, sprocket frame
        rho = np.hypot(u[..., 0], u[..., 1])
        near = (np.abs(rho - self.R_sprocket) < sp.tooth_height + self.bushing) & (
            np.abs(u[..., 2]) < self.sprocket_half_width)
        if not near.any():
            return
        si, li = np.nonzero(near)
        wj = np.zeros_like(si)
        delta, nrm = law.tooth_gap(u[si, li, :2], self.R_sprocket, sp.teeth, self.tooth_phase,
                                   self.bushing, sp.seat_clearance,
                                   np.radians(sp.flank_angle_deg), sp.tooth_height)
        As = W.A[si, 0]
        n_g = np.einsum("mij,mkj->mki", As[:, :, :2], nrm)  # (m, 3, 3) on the bushing
        rl, rw = r_l[si, li], rel[si, li]
        v_rel = (L.v[si, li] + cross(L.w[si, li], rl)) - (W.v[si, 0] + cross(W.w[si, 0], rw))
        ddot = -np.einsum("mi,mki->mk", v_rel, n_g)
        fn = law.kelvin_voigt(delta, ddot, c.wheel.stiffness, c.wheel.damping)
        f = (fn[..., None] * n_g).sum(1)  # on the link
        self._accumulate(per_kind, moment, wf, wt, si, li, wj,
                         CONTACT_KINDS.index("sprocket"), f, rl, rw)
        cl = np.einsum("mji,mj->mi", L.A[si, li], W.R[si, 0] - L.R[si, li]) + self.com
        near_stop = np.abs(rho[si, li] - self.R_sprocket) < 2 * self.bushing
        self._side_stop(L, W, si, li, wj, cl, near_stop, per_kind, moment, wf, wt)

    def _side_stop(self, L, W, si, li, wj, cl, near, per_kind, moment, wf, wt) -> None:
        """Lateral stop on the link's origin relative to the wheel, in the link frame.

        Pairs (si, li, wj) with the wheel centre cl (m, 3) in the link frame."""
        ss = self.p.contact.side_stop
        pen = law.side_stop(-cl[:, 2], ss.clearance) * near  # link origin rel. to wheel
        if not np.any(pen):
            return
        A = L.A[si, li]
        ez = A[:, :, 2]
        r_l = -A @ self.com  # CoM -> link origin
        r_w = L.R[si, li] + r_l - W.R[si, wj]
        v_rel = (L.v[si, li] + cross(L.w[si, li], r_l)) - (W.v[si, wj] + cross(W.w[si, wj],
                                                                                 r_w))
        zdot = np.sum(v_rel * ez, -1)
        mag = ss.stiffness * pen + ss.damping * zdot * (pen != 0)
        mag = np.where(pen * mag > 0, mag, 0.0)  # never pulling
        f = -mag[:, None] * ez
        self._accumulate(per_kind, moment, wf, wt, si, li, wj, CONTACT_KINDS.index("side_stop"), f,
                         r_l, r_w)

    def _stable_regularisation(self, friction_bound: np.ndarray, mass: np.ndarray | float,
                               dt: float) -> np.ndarray:
        """Regularisation speed (m/s) per pair: the parameter's, raised to mu F_n dt / m
        (``friction_bound`` = mu F_n in N, ``mass`` kg, ``dt`` s) so that the lagged friction
        damper is resolved by the step (see :meth:`evaluate`)."""
        v0 = self.p.contact.friction_regularisation
        return np.maximum(v0, friction_bound * (dt / mass))

    def _accumulate(self, per_kind, moment, wf, wt, si, li, wj, k, f, r_l, r_w) -> None:
        """Add pair forces f (m, 3) of the contact kinds k (KINDS indices, per pair or one) on
        links (arms r_l) and their reactions on wheels (arms r_w)."""
        np.add.at(per_kind, (k, si, li), f)
        np.add.at(moment, (k, si, li), cross(r_l, f))
        np.add.at(wf, (si, wj), -f)
        np.add.at(wt, (si, wj), -cross(r_w, f))


def _flat_unit(e: np.ndarray) -> np.ndarray:
    """Unit vectors (n, 3) of e projected on the ground plane (Y removed)."""
    f = e * np.array([1.0, 0.0, 1.0])
    return f / np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-12)


def _tangent_unit(e: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Unit vectors (..., 3) of e projected on the planes of unit normals n (broadcasting)."""
    f = e - np.sum(e * n, -1, keepdims=True) * n
    return f / np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-12)
