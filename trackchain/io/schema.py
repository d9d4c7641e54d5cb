"""The run record and the post-processing record: one description of every dataset.

Each dataset is a field of a small frozen dataclass whose metadata says its shape, unit, frame
and meaning; the groups nest as the HDF5 file does (``RunRecord.contact.force_global`` is the
dataset ``contact/force_global``). The writer, the readers (which check every dataset against
it) and the tables of ``docs/results.md`` all come from these classes. Pure Python and numpy.

Shape symbols: ``n`` records, ``N`` output-step records (postproc.h5's every-link arrays),
``B`` bodies, ``J`` revolute joints, ``K`` contact kinds, ``L`` links, ``M`` elastic modes,
``P`` named elements (picks), ``E`` FE elements, ``S`` static snapshots; digits are fixed
sizes.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from trackchain.errors import FileFormatError

RESULTS_FORMAT = "trackchain-results"
POSTPROC_FORMAT = "trackchain-postproc"
CHUNK_ROWS = 64  # records per chunk of the time-indexed datasets
COMPRESS_ABOVE = 4096  # values: smaller datasets are stored plainly
# version 2 (2026-12-16): records labelled with the time of their state (one more record, at
# t = 0 and t_end), Euler parameters as integrated, a run id; version 1 files are refused.
# version 3 (2026-12-16): the [links] parameters (flexible links) and the flexible/ group.
# version 4 (2026-12-21): the [pins] parameters (bushing pins) and joints/force, joints/moment.
FORMAT_VERSION = 4


@dataclass(frozen=True)
class Spec:
    """Shape (symbols or sizes), unit, frame and meaning of one dataset or attribute."""

    shape: tuple
    unit: str
    frame: str
    meaning: str
    dtype: str = "float"  # float, int, str (stored as bytes), bool, json


def ds(shape: tuple, unit: str, frame: str, meaning: str, dtype: str = "float"):
    """A dataset field of a record group."""
    return field(metadata={"spec": Spec(tuple(shape), unit, frame, meaning, dtype)})


def group():
    """A field holding a group of datasets (a nested record class)."""
    return field(metadata={"group": True})


def attr(unit: str, meaning: str, dtype: str = "float", shape: tuple = ()):
    """An attribute field of a record's ``info``."""
    return field(metadata={"spec": Spec(tuple(shape), unit, "", meaning, dtype)})


# --------------------------------------------------------------------------------------------
# results.h5
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Bodies:
    number: np.ndarray = ds(("B",), "", "", "paper body numbers 2 ... of the moving bodies, the "
                            "order of every body array", "int")
    position: np.ndarray = ds(("n", "B", 3), "m", "global", "centre of mass")
    euler_parameters: np.ndarray = ds(("n", "B", 4), "", "body -> global",
                                      "Euler parameters as integrated (not renormalised: "
                                      "norm(theta) - 1 is the solver's normalisation "
                                      "residual)")
    velocity: np.ndarray = ds(("n", "B", 3), "m/s", "global", "velocity of the centre of mass")
    acceleration: np.ndarray = ds(("n", "B", 3), "m/s^2", "global",
                                  "acceleration of the centre of mass")
    angular_velocity_body: np.ndarray = ds(("n", "B", 3), "rad/s", "body",
                                           "angular velocity, G-bar theta_dot")
    angular_acceleration_body: np.ndarray = ds(("n", "B", 3), "rad/s^2", "body",
                                               "angular acceleration, G-bar theta_ddot")


@dataclass(frozen=True)
class Joints:
    number: np.ndarray = ds(("J",), "", "", "joint numbers: the wheel joints, then the link "
                            "joints of the right and left chains (with bushing pins a "
                            "chain's last link's joint is its cut)", "int")
    body0: np.ndarray = ds(("J",), "", "", "paper number of the joint's body 0 (the force of "
                           "its position multipliers acts on it)", "int")
    body1: np.ndarray = ds(("J",), "", "", "paper number of the joint's body 1", "int")
    u0: np.ndarray = ds(("J", 3), "m", "body 0", "joint point from body 0's centre of mass")
    u1: np.ndarray = ds(("J", 3), "m", "body 1", "joint point from body 1's centre of mass")
    H0: np.ndarray = ds(("J", 3, 3), "", "body 0", "joint frame axes (columns) on body 0")
    H1: np.ndarray = ds(("J", 3, 3), "", "body 1", "joint frame axes (columns) on body 1")
    multipliers: np.ndarray = ds(("n", "J", 5), "N, N m", "global / joint",
                                 "Exudyn's Lagrange multipliers: [0:3] the force on body 0 "
                                 "(global), [3:5] those of z0.x1 = 0 and z0.y1 = 0 (NaN for "
                                 "a bushing)")
    force_local: np.ndarray = ds(("n", "J", 3), "N", "joint frame on body 0",
                                 "Exudyn's ForceLocal (revolute: the force on body 0; "
                                 "bushing: its law's f, the force on body 0 in joint frame 0)")
    torque_local: np.ndarray = ds(("n", "J", 3), "", "", "Exudyn's TorqueLocal (revolute: "
                                  "the raw orientation multipliers, not a moment; bushing: "
                                  "its law's moment m on body 0 in joint frame 0, N m)")
    force: np.ndarray = ds(("n", "J", 3), "N", "global", "the joint's force on body 0 "
                           "(revolute: the position multipliers; bushing: its law's), on "
                           "body 1 the opposite")
    moment: np.ndarray = ds(("n", "J", 3), "N m", "global", "the joint's moment on body 0 "
                            "about body 0's joint point (revolute: reactions.joint_loads of "
                            "the orientation multipliers; bushing: its law's), on body 1 the "
                            "opposite about body 1's joint point")


@dataclass(frozen=True)
class Cut:
    force: np.ndarray = ds(("n", 2, 2, 3), "N", "global", "cut joints' spring-damper forces on "
                           "the last link of each chain: sides right/left, the two pin ends")


@dataclass(frozen=True)
class Contact:
    kinds: np.ndarray = ds(("K",), "", "", "contact kinds: sprocket, rollers, carrier, idler, "
                           "ground, side_stop", "str")
    link_number: np.ndarray = ds(("L",), "", "", "link numbers, right chain then left, the "
                                 "order of every link array", "int")
    force_global: np.ndarray = ds(("n", "K", "L", 3), "N", "global",
                                  "contact force of each kind on each link, held over the "
                                  "step that ended at the record")
    force_link: np.ndarray = ds(("n", "K", "L", 3), "N", "link", "the same in the link frame")
    moment_global: np.ndarray = ds(("n", "K", "L", 3), "N m", "global",
                                   "its moment about the link's centre of mass")
    point_global: np.ndarray = ds(("n", "K", "L", 3), "m", "global",
                                  "point of the resultant's line nearest the centre of mass "
                                  "(NaN without contact)")
    force_peak: np.ndarray = ds(("n", "K", "L"), "N", "", "largest force magnitude of each kind "
                                "on each link over every step of the output interval ending "
                                "at the record (0 for the first record)")


@dataclass(frozen=True)
class Sprocket:
    angle: np.ndarray = ds(("n", 2), "rad", "global Z", "rotation angle of the right and left "
                           "sprocket")


@dataclass(frozen=True)
class FlexibleRecord:
    """The flexible links of an ffrf run (``flexible/`` in results.h5), at every step."""

    time: np.ndarray = ds(("s",), "s", "", "every step's time, t = 0 ... t_end")
    link_number: np.ndarray = ds(("F",), "", "", "the flexible links' numbers", "int")
    frequencies_hz: np.ndarray = ds(("M",), "Hz", "", "frequencies of the reduced basis "
                                    "(the first free_modes are the free-free modes)")
    damping_ratio: np.ndarray = ds(("M",), "", "", "modal damping ratios (Table II / 100)")
    modal_coordinates: np.ndarray = ds(("s", "F", "M"), "kg^0.5 m", "link",
                                       "reduced (mass-normalised) coordinates q of each "
                                       "flexible link, as integrated in the coupled run")
    free_projection: np.ndarray = ds(("Mf", "M"), "", "", "P = Phi_free^T M Phi: the "
                                     "deformation Phi q projected on the free-free modes of "
                                     "the decoupled route is P q")
    free_modal_coordinates: np.ndarray = ds(("s", "F", "Mf"), "kg^0.5 m", "",
                                            "that projection, P q")
    contact_modal_force: np.ndarray = ds(("s", "F", "M"), "N/kg^0.5", "", "modal force of "
                                         "the contact loads held over the step ending at "
                                         "each record")
    bore_displacement_modes: np.ndarray = ds((2, "M", 3), "m/(kg^0.5 m)", "link",
                                             "mean displacement of the rear and front bore's "
                                             "interface nodes (the joint markers) per unit "
                                             "coordinate")
    pick_names: np.ndarray = ds(("P",), "", "", "named elements", "str")
    pick_elements: np.ndarray = ds(("P",), "", "", "their element indices", "int")
    stress_modes_named: np.ndarray = ds(("M", "P", 6), "Pa/(kg^0.5 m)", "link",
                                        "their element-centre stress per unit coordinate of "
                                        "each basis vector")
    stress_named: np.ndarray = ds(("s", "F", "P", 6), "Pa", "link", "element-centre stress "
                                  "of the named elements from the coupled run's coordinates "
                                  "(sigma = sum_k q_k sigma_k; Voigt xx, yy, zz, xy, yz, zx; "
                                  "float32)")


@dataclass(frozen=True)
class EveryStepLoads:
    """Every link's load components at every step (``every_step_loads/`` in results.h5):
    what the reported stress of every link needs (docs/link-stress.md section 19)."""

    time: np.ndarray = ds(("s",), "s", "", "every step's time, t = 0 ... t_end")
    link_number: np.ndarray = ds(("L",), "", "", "link numbers, right chain then left", "int")
    names: np.ndarray = ds(("C",), "", "", "the components: '<set>.<Fx..Mz>' for the five "
                           "loaded node sets (ground, rails, sprocket, rear, front), then "
                           "'omega.x/y/z'", "str")
    components: np.ndarray = ds(("L", "C", "s"), "N, N m, rad/s", "link",
                                "each set's force and moment about the link's centre of "
                                "mass summed over the loads on it (contact held over the "
                                "step ending at the record, joint reactions at it), and the "
                                "body angular velocity; a series per link and component "
                                "(lzf-compressed, one chunk a link)")


# the values of every_step_patches/ (trackchain.postproc.patch_loads)
N_GROUND_POINTS = 9
RAIL_FIELDS = ("x", "spread", "Fx", "Fy", "Fz")
PATCH_NAMES = tuple(f"ground.{k}.F{a}" for k in range(N_GROUND_POINTS) for a in "xyz") + tuple(
    f"rail{r}.{f}" for r in range(2) for f in RAIL_FIELDS)


@dataclass(frozen=True)
class EveryStepPatches:
    """Where each contact load acts on every link at every step (``every_step_patches/`` in
    results.h5; runs from 2026-12-22 on): the patch route's loads (docs/link-stress.md
    section 21, :mod:`trackchain.postproc.patch_loads`)."""

    time: np.ndarray = ds(("s",), "s", "", "every step's time, t = 0 ... t_end")
    link_number: np.ndarray = ds(("L",), "", "", "link numbers, right chain then left", "int")
    names: np.ndarray = ds(("P",), "", "", "the values: 'ground.<k>.F<x|y|z>' each grouser "
                           "point's force, then 'rail<r>.x', '.spread', '.F<x|y|z>' per rail",
                           "str")
    values: np.ndarray = ds(("L", "P", "s"), "N, m", "link",
                            "each grouser point's ground force; each rail's wheel contacts' "
                            "force-weighted station, spread and summed force (held over the "
                            "step ending at the record); single precision, one lzf series "
                            "per link")


@dataclass(frozen=True)
class RunInfo:
    run_id: str = attr("", "unique id of the run (also in summary.json and postproc.h5)", "str")
    completed: bool = attr("", "the run reached t_end", "bool")
    message: str = attr("", "why it stopped, with the time", "str")
    trackchain_version: str = attr("", "version that wrote the file", "str")
    exudyn_version: str = attr("", "Exudyn version of the run", "str")
    links: str = attr("", "link model (rigid, or ffrf: some or all links flexible)", "str")
    dt: float = attr("s", "time step used")
    output_dt: float = attr("s", "interval between records")
    link_mass_kg: float = attr("kg", "link mass")
    link_center_of_mass_m: np.ndarray = attr("m", "link centre of mass in the link frame",
                                             "float", (3,))
    link_inertia_kgm2: np.ndarray = attr("kg m^2", "link inertia about its centre of mass, "
                                         "link frame", "float", (3, 3))
    params: Any = attr("", "the whole parameter set (stored as JSON, `params_json`)", "json")


@dataclass(frozen=True)
class RunRecord:
    """The records of a vehicle run (``results.h5``), output step first."""

    info: RunInfo
    time: np.ndarray = ds(("n",), "s", "", "time of the state each record holds")
    bodies: Bodies = group()
    joints: Joints = group()
    cut: Cut = group()
    contact: Contact = group()
    sprocket: Sprocket = group()
    # the every-step records of the analysed links (simulation.record_links): the same
    # layout under ``every_step/``, its bodies, joints and links a subset; None if not kept
    every_step: RunRecord | None = field(default=None, metadata={"sub_record": True})
    # an ffrf run's flexible links (``flexible/``); None for rigid links
    flexible: FlexibleRecord | None = field(default=None, metadata={"sub_record": True})
    # every link's load components at every step (``every_step_loads/``); None if not kept
    every_step_loads: EveryStepLoads | None = field(default=None,
                                                    metadata={"sub_record": True})
    # where the contact loads act on every link at every step (``every_step_patches/``)
    every_step_patches: EveryStepPatches | None = field(default=None,
                                                        metadata={"sub_record": True})

    @property
    def params(self):
        """The parameters of the run (:class:`trackchain.params.Params`)."""
        return self.info.params

    @property
    def topology(self):
        from trackchain.topology import Topology

        return Topology.of(self.params)

    def body_row(self, body: int) -> int:
        """Index of paper body ``body`` in the body arrays."""
        return int(np.flatnonzero(self.bodies.number == body)[0])

    def link_index(self, link: int) -> int:
        """Index of link ``link`` in the link arrays."""
        return int(np.flatnonzero(self.contact.link_number == link)[0])

    def joint_index(self, joint: int) -> int:
        return int(np.flatnonzero(self.joints.number == joint)[0])

    @property
    def kinds(self) -> list[str]:
        return [str(k) for k in self.contact.kinds]


# --------------------------------------------------------------------------------------------
# postproc.h5
# --------------------------------------------------------------------------------------------
def _modal(meaning: str):
    return ds(("n", "M"), "N/kg^0.5", "", meaning)


@dataclass(frozen=True)
class ModalForces:
    contact: np.ndarray = _modal("modal force of all contact loads (Q = Phi^T f)")
    joints: np.ndarray = _modal("of both joint reactions (Eq. 55-57)")
    gravity: np.ndarray = _modal("of gravity (zero for free-free modes)")
    inertia: np.ndarray = _modal("of the rigid-body inertia field (Eq. 28; zero likewise)")
    centrifugal: np.ndarray = _modal("of the centrifugal field (Eq. 35)")
    contact_sprocket: np.ndarray = _modal("of the sprocket contact alone")
    contact_rollers: np.ndarray = _modal("of the lower rollers' contact")
    contact_carrier: np.ndarray = _modal("of the carrier roller's contact")
    contact_idler: np.ndarray = _modal("of the idler's contact")
    contact_ground: np.ndarray = _modal("of the ground contact")
    contact_side_stop: np.ndarray = _modal("of the side stops")
    joint_rear: np.ndarray = _modal("of the rear joint's reaction")
    joint_front: np.ndarray = _modal("of the front joint's reaction")


@dataclass(frozen=True)
class ModalCoordinates:
    dynamic: np.ndarray = ds(("n", "M"), "kg^0.5 m", "", "modal coordinates, all forces, "
                             "Duhamel with Table II damping")
    static: np.ndarray = ds(("n", "M"), "kg^0.5 m", "", "static approach: (contact + joints + "
                            "gravity) / omega^2")


@dataclass(frozen=True)
class Picks:
    names: np.ndarray = ds(("P",), "", "", "named elements (the paper's 865, 834, 1354)", "str")
    elements: np.ndarray = ds(("P",), "", "", "their element indices in the paper mesh", "int")
    stress_dynamic: np.ndarray = ds(("n", "P", 6), "Pa", "link", "element-centre stress, Voigt "
                                    "xx, yy, zz, xy, yz, zx, dynamic, the reported route "
                                    "(summary stress_route)")
    stress_static: np.ndarray = ds(("n", "P", 6), "Pa", "link", "the same, static: sigma_qs "
                                   "(corrected route) or the paper's static approach")
    stress_modal_dynamic: np.ndarray = ds(("n", "P", 6), "Pa", "link", "the paper's route "
                                          "(the modes of modal_coordinates), dynamic")
    stress_modal_static: np.ndarray = ds(("n", "P", 6), "Pa", "link", "the paper's static "
                                         "approach, P = (contact + joints + gravity) / w^2")
    node_displacement_dynamic: np.ndarray = ds(("n", 3), "m", "link", "displacement of the "
                                               "pin-region node (the paper's 696), dynamic")
    node_displacement_static: np.ndarray = ds(("n", 3), "m", "link", "the same, static")


@dataclass(frozen=True)
class Reactions:
    rear_force_link: np.ndarray = ds(("n", 3), "N", "link", "reaction of the rear joint on the "
                                     "link")
    front_force_link: np.ndarray = ds(("n", 3), "N", "link", "reaction of the front joint")


@dataclass(frozen=True)
class Elements:
    peak_von_mises_dynamic: np.ndarray = ds(("E",), "Pa", "", "peak over time of each "
                                            "element's von Mises stress, dynamic")
    peak_von_mises_static: np.ndarray = ds(("E",), "Pa", "", "the same, static (as "
                                           "picks/stress_static)")
    peak_von_mises_modal_dynamic: np.ndarray = ds(("E",), "Pa", "", "the same, the paper's "
                                                  "route, dynamic")
    peak_von_mises_modal_static: np.ndarray = ds(("E",), "Pa", "", "the paper's static "
                                                 "approach")


@dataclass(frozen=True)
class AllLinks:
    time: np.ndarray = ds(("N",), "s", "", "the output-step records' times (every link is "
                          "post-processed from those, the forcing of all_links)")
    links: np.ndarray = ds(("L",), "", "", "link numbers", "int")
    # (the modal forces by origin of every link are not stored since 2026-12-21: 90 MB of
    # a 3.5 s run; every link's reported stress is every_link/)
    P_dynamic: np.ndarray = ds(("N", "L", "M"), "kg^0.5 m", "", "dynamic modal coordinates "
                               "of every link")
    P_static: np.ndarray = ds(("N", "L", "M"), "kg^0.5 m", "", "static ones")


@dataclass(frozen=True)
class Snapshots:
    kinds: np.ndarray = ds(("S",), "", "", "contact kind of each clamped static snapshot "
                           "(sprocket, idler: the paper's Fig. 21, 22)", "str")
    time: np.ndarray = ds(("S",), "s", "", "time of the record of the kind's largest force "
                          "on the link")
    force_body: np.ndarray = ds(("S", 3), "N", "link", "that force")
    moment_body: np.ndarray = ds(("S", 3), "N m", "link", "its moment about the centre of mass")
    von_mises: np.ndarray = ds(("S", "E"), "Pa", "", "von Mises stress of every element, both "
                               "pin bores clamped")


def _per_element(unit: str, meaning: str):
    return ds(("E",), unit, "", meaning)


@dataclass(frozen=True)
class FatigueRecord:
    """Fatigue damage of every element of the post-processed link (``fatigue/`` in
    postproc.h5, written by ``postprocess --fatigue``; docs/link-stress.md section 18): Miner's
    sum over the rainflow cycles of ``[fatigue] measure`` of the element-centre stress
    history, S-N curve ``[fatigue]`` (in the summary's ``fatigue.sn_curve``), per history
    (``fatigue.duration_s``, the run)."""

    damage_dynamic: np.ndarray = _per_element("", "Miner's damage of the dynamic stress "
                                              "history over the run")
    damage_static: np.ndarray = _per_element("", "the same, static approach")
    damage_ratio: np.ndarray = _per_element("", "damage_dynamic / damage_static (inf: only "
                                            "the dynamic history does damage; NaN: neither)")
    damage_no_cutoff_dynamic: np.ndarray = _per_element(
        "", "Miner's damage with every cycle on the Basquin line (no cut-off), dynamic")
    damage_no_cutoff_static: np.ndarray = _per_element("", "the same, static approach")
    damage_no_cutoff_ratio: np.ndarray = _per_element("", "their ratio, dynamic / static")
    peak_amplitude_dynamic: np.ndarray = _per_element(
        "Pa", "largest equivalent (mean-corrected) amplitude of the counted cycles, dynamic")
    peak_amplitude_static: np.ndarray = _per_element("Pa", "the same, static approach")
    damaging_cycles_dynamic: np.ndarray = _per_element(
        "", "cycles above the cut-off (half cycles count 0.5), dynamic")
    damaging_cycles_static: np.ndarray = _per_element("", "the same, static approach")


@dataclass(frozen=True)
class CorrectedRecord:
    """The corrected (reported) stress history of the post-processed link as coefficients
    (``corrected/`` in postproc.h5, with ``--stress corrected``; docs/link-stress.md section 13):
    sigma(t) = sum_j c_j(t) sigma_j + sum_k (P_k - Q_k / w_k^2)(t) sigma_k, the static
    stresses sigma_j of the load components (fe_link.quasi_static.component_names) and the
    stress modes sigma_k of the first K free-free modes, both recomputed from the FE link."""

    load_components: np.ndarray = ds(("n", "J"), "N, N m, rad^2/s^2", "link", "the loads' "
                                     "generalized components c_j: per node set force and "
                                     "moment about the centre of mass, then the centrifugal "
                                     "coefficients")
    dynamic_part: np.ndarray = ds(("n", "K"), "kg^0.5 m", "", "P_k - Q_k / w_k^2 of the "
                                  "first K free-free modes (Duhamel, extended Table II "
                                  "damping)")


@dataclass(frozen=True)
class ReferenceRecord:
    """The full-FE reference stress of the post-processed link (``reference/`` in
    postproc.h5, written by ``postprocess --reference``; docs/link-stress.md section 13): the
    whole FE model under the same every-step loads, in every mode (or many modes and the
    static rest; summary ``reference.method``)."""

    stress: np.ndarray = ds(("n", "P", 6), "Pa", "link", "element-centre stress of the named "
                            "elements (picks/names)")
    peak_von_mises: np.ndarray = _per_element("Pa", "peak over time of each element's von "
                                              "Mises stress")


def _link_element(unit: str, meaning: str):
    return ds(("L", "E"), unit, "", meaning)


@dataclass(frozen=True)
class EveryLinkRecord:
    """Every link's reported stress from its every-step loads (``every_link/`` in
    postproc.h5; docs/link-stress.md section 19): the corrected route (the dynamic stress)
    and sigma_qs (the static one), the fatigue of each link's stressed elements."""

    links: np.ndarray = ds(("L",), "", "", "link numbers", "int")
    names: np.ndarray = ds(("P",), "", "", "named elements", "str")
    named_peak_dynamic: np.ndarray = ds(("L", "P"), "Pa", "", "peak of the paper's measure "
                                        "of each named element, dynamic")
    named_peak_static: np.ndarray = ds(("L", "P"), "Pa", "", "the same, static (sigma_qs)")
    peak_von_mises_dynamic: np.ndarray = _link_element("Pa", "each element's peak von Mises "
                                                       "stress, dynamic (single precision "
                                                       "histories)")
    peak_von_mises_static: np.ndarray = _link_element("Pa", "the same, static")
    damage_dynamic: np.ndarray = _link_element("", "Miner's damage over the run, dynamic (0 "
                                               "outside the stressed elements)")
    damage_static: np.ndarray = _link_element("", "the same, static")
    damage_no_cutoff_dynamic: np.ndarray = _link_element("", "Miner's damage without the "
                                                         "cut-off, dynamic")
    damage_no_cutoff_static: np.ndarray = _link_element("", "the same, static")


@dataclass(frozen=True)
class PostprocInfo:
    run_id: str = attr("", "run id of the results.h5 this file was computed from", "str")
    link: int = attr("", "the post-processed link", "int")
    forcing: str = attr("", "the loads that drove the link's modal equations: every_step "
                        "(the every-step records) or records (the output-step records)",
                        "str")
    trackchain_version: str = attr("", "version that wrote the file", "str")
    summary: Any = attr("", "postproc_summary.json's content (stored as JSON, "
                        "`summary_json`)", "json")


@dataclass(frozen=True)
class PostprocRecord:
    """The post-processing of one link (``postproc.h5``), output step first."""

    info: PostprocInfo
    time: np.ndarray = ds(("n",), "s", "", "time of each sample of the link's forcing (the "
                          "every-step records' or the output-step records')")
    frequencies_hz: np.ndarray = ds(("M",), "Hz", "", "free-free frequencies of the modes used")
    damping_ratio: np.ndarray = ds(("M",), "", "", "modal damping ratios (Table II / 100)")
    modal_forces: ModalForces = group()
    modal_coordinates: ModalCoordinates = group()
    picks: Picks = group()
    reactions: Reactions = group()
    elements: Elements = group()
    all_links: AllLinks = group()
    snapshots: Snapshots = group()
    # the fatigue damage per element (``fatigue/``, postprocess --fatigue); None without it
    fatigue: FatigueRecord | None = field(default=None, metadata={"sub_record": True})
    # the corrected stress's coefficients (``corrected/``, --stress corrected); None with modal
    corrected: CorrectedRecord | None = field(default=None, metadata={"sub_record": True})
    # the full-FE reference (``reference/``, postprocess --reference); None without it
    reference: ReferenceRecord | None = field(default=None, metadata={"sub_record": True})
    # every link's stresses from every-step loads (``every_link/``); None without them
    every_link: EveryLinkRecord | None = field(default=None, metadata={"sub_record": True})


# --------------------------------------------------------------------------------------------
# Walking the description
# --------------------------------------------------------------------------------------------
def _is_sub_record(f: dataclasses.Field) -> bool:
    return bool(f.metadata.get("sub_record"))


def _is_group(f: dataclasses.Field) -> bool:
    return bool(f.metadata.get("group"))


def datasets(cls: type, prefix: str = "") -> list[tuple[str, Spec]]:
    """Every dataset of record class ``cls`` as (HDF5 path, spec), in declaration order."""
    import typing

    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if f.name == "info" or _is_sub_record(f):
            continue
        path = f"{prefix}{f.name}"
        if _is_group(f):
            out.extend(datasets(hints[f.name], path + "/"))
        else:
            out.append((path, f.metadata["spec"]))
    return out


def attributes(cls: type) -> list[tuple[str, Spec]]:
    """The file attributes of record class ``cls`` (its ``info``) as (name, spec)."""
    import typing

    info = typing.get_type_hints(cls)["info"]
    return [(f.name, f.metadata["spec"]) for f in dataclasses.fields(info)]


def _attr_name(name: str, spec: Spec) -> str:
    """The HDF5 attribute that stores an info field (JSON fields get a ``_json`` suffix)."""
    if name == "params":
        return "params_json"
    return f"{name}_json" if spec.dtype == "json" else name


def attribute_names(cls: type) -> list[tuple[str, str, Spec]]:
    """(info field, HDF5 attribute name, spec) of record class ``cls``."""
    return [(n, _attr_name(n, s), s) for n, s in attributes(cls)]


def build(cls: type, arrays: dict[str, np.ndarray], info: Any, prefix: str = "") -> Any:
    """A record of class ``cls`` from arrays keyed by HDF5 path and its info object."""
    import typing

    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        if _is_sub_record(f):
            continue
        if f.name == "info":
            kwargs["info"] = info
        elif _is_group(f):
            kwargs[f.name] = build(hints[f.name], arrays, None, f"{prefix}{f.name}/")
        else:
            kwargs[f.name] = arrays[f"{prefix}{f.name}"]
    return cls(**kwargs)


def flatten(record: Any) -> dict[str, np.ndarray]:
    """The datasets of a record keyed by HDF5 path (inverse of :func:`build`)."""
    out = {}
    for path, _ in datasets(type(record)):
        obj = record
        for part in path.split("/"):
            obj = getattr(obj, part)
        out[path] = obj
    return out


def check_shapes(cls: type, arrays: dict[str, np.ndarray], where: str) -> dict[str, int]:
    """Check that ``arrays`` holds every dataset of ``cls`` with a consistent shape; returns
    the size of each shape symbol. FileFormatError names ``where`` and the dataset."""
    sizes: dict[str, int] = {}
    for path, spec in datasets(cls):
        if path not in arrays:
            raise FileFormatError(f"{where}: missing dataset {path}")
        shape = np.shape(arrays[path])
        if len(shape) != len(spec.shape):
            raise FileFormatError(f"{where}: dataset {path} has shape {shape}, expected "
                                  f"({', '.join(map(str, spec.shape))})")
        for dim, size in zip(spec.shape, shape):
            expected = dim if isinstance(dim, int) else sizes.setdefault(dim, size)
            if size != expected:
                raise FileFormatError(
                    f"{where}: dataset {path} has shape {shape}, expected "
                    f"({', '.join(str(sizes.get(d, d)) for d in spec.shape)})")
    return sizes


def markdown_table(cls: type) -> str:
    """The Markdown table of the datasets of ``cls`` (docs/results.md)."""
    rows = ["| dataset | shape | unit | frame | meaning |", "|---|---|---|---|---|"]
    for path, s in datasets(cls):
        shape = "(" + ", ".join(map(str, s.shape)) + ("," if len(s.shape) == 1 else "") + ")"
        rows.append(f"| `{path}` | {shape} | {s.unit} | {s.frame} | {s.meaning} |")
    return "\n".join(rows)


def markdown_attributes(cls: type) -> str:
    """The Markdown table of the attributes of ``cls``."""
    rows = ["| attribute | unit | meaning |", "|---|---|---|"]
    for _, name, s in attribute_names(cls):
        rows.append(f"| `{name}` | {s.unit} | {s.meaning} |")
    return "\n".join(rows)


def to_json(value: Any) -> str:
    """JSON text of an info field stored as JSON (parameters: their dataclass dict)."""
    if dataclasses.is_dataclass(value):
        value = dataclasses.asdict(value)
    return json.dumps(value)


def layout_markdown() -> str:
    """docs/results.md: the layout of both files, generated from this module."""
    return f"""# Results files

<!-- generated by `python scripts/write_docs.py` from trackchain/io/schema.py; do not edit -->

A run folder holds `results.h5` (the vehicle run), `summary.json` (its numbers),
`postproc.h5` and `postproc_summary.json` (the post-processing of one link), the figures in
`figures/` and the clamped static snapshots as `static_<kind>.vtu` (ParaView). Both HDF5 files
are written atomically (a file appears complete under its name or not at all), carry the
attributes `format` (`{RESULTS_FORMAT}` or `{POSTPROC_FORMAT}`) and `version`
({FORMAT_VERSION}), and are read back with every dataset below checked: a missing, empty,
truncated or foreign file, a missing or misshapen dataset, or another format version is
refused with one line naming the file and the defect.

Datasets are indexed by record first: one record every `simulation.output_dt` (1 ms), from
t = 0 to t_end, each labelled with the time of the state it holds; the contact loads of a
record are those that acted over the step ending at it (so a record satisfies the equations
of motion). Each dataset also carries its `unit`, `frame` and `meaning` as attributes. The
time-indexed datasets of more than {COMPRESS_ABOVE} values are stored in chunks of
{CHUNK_ROWS} records, gzip-compressed with the shuffle filter.

Shape symbols: `n` records, `B` moving bodies (105: bodies 2-106), `J` revolute joints (102),
`K` contact kinds (6), `L` links (84), `M` elastic modes, `P` named elements (3), `E` FE
elements of the paper mesh (1488), `S` static snapshots (2), `N` the output-step records
(postproc.h5's every-link arrays); the counts in brackets are the paper vehicle's
output-step records.

**Every-step records.** The links of `simulation.record_links` (default `49-51`: the
reference link 50 and its neighbours, `all` allowed) are also recorded at every simulation
step (2.5e-4 s), under `every_step/` with exactly the datasets below (`every_step/time`,
`every_step/bodies/position`, ...). There `B` is those links and their chain neighbours
(48-52), `J` the joints at their pins (48-51), `L` the recorded links (49-51), and `n` the
steps (t = 0 ... t_end, 14 001 for 3.5 s); `cut/force` and `sprocket/angle` are complete.
The post-processor drives a recorded link's modal equations with these every-step loads.

**Flexible links.** A run with `links.model = "ffrf"` also holds, under `flexible/`, the
reduced coordinates of each flexible link at every step and the stresses of its named
elements computed from them (table below): `s` is the steps (t = 0 ... t_end), `F` the
flexible links (`links.flexible`), `M` the reduced basis's vectors (22 with the default
`free-free+attachment` basis), `Mf` its free-free modes (10). The other datasets are those of
a rigid run; a flexible link's `bodies/*` are those of its centre of mass (fixed in its
mean-axis floating frame), its joints' `u0`/`u1` the bore centres.

Frames: `global` (X forward, Y up, Z lateral), `body` (the body's
centroidal frame), `link` (the link frame: x rear pin to front pin, y towards the rails,
z along the pins).

## results.h5

Attributes:

{markdown_attributes(RunRecord)}

Datasets:

{markdown_table(RunRecord)}

Datasets under `flexible/` (ffrf runs only):

{markdown_table(FlexibleRecord)}

Datasets under `every_step_loads/` (every run of this version; link-stress.md section 19):
every link's load components at every step, `s` the steps (t = 0 ... t_end), `C` the 33
components (the five loaded sets' forces and moments, then the angular velocity), one
lzf-compressed series (chunk) per link:

{markdown_table(EveryStepLoads)}

Datasets under `every_step_patches/` (runs from 2026-12-22 on; link-stress.md section 21):
where each contact load acts on every link at every step, `P` the 37 values (the nine
grouser points' forces, each rail's contact station, spread and force), link frame:

{markdown_table(EveryStepPatches)}

## postproc.h5

Attributes:

{markdown_attributes(PostprocRecord)}

Datasets:

{markdown_table(PostprocRecord)}

Datasets under `every_link/` (a run with `every_step_loads/`; link-stress.md section 19):
every link's reported stress from its every-step loads, `L` the links, `E` the elements:

{markdown_table(EveryLinkRecord)}

Datasets under `fatigue/` (`postprocess --fatigue` only; link-stress.md section 18), `E` the
elements; damage per history (the run's `fatigue.duration_s` in the summary), S-N curve
`[fatigue]`:

{markdown_table(FatigueRecord)}

Datasets under `corrected/` (`postprocess --stress corrected`, the default; model.md section
13), `J` the 39 load components, `K` the corrected route's dynamic modes (80 by default):
the reported stress history as coefficients, which `export-vtk` turns back into every
element's stress with the FE link's static stresses and stress modes:

{markdown_table(CorrectedRecord)}

Datasets under `reference/` (`postprocess --reference` only; link-stress.md section 13), the
full-FE reference stress under the same loads:

{markdown_table(ReferenceRecord)}

## summary.json and postproc_summary.json

`summary.json` (written with results.h5, also after a failed run): `run_id`, `t_end`, `dt`,
`output_dt` (the values used), `steps`, `records`, `wall_s` (split into `solver_s`,
`contact_s` the contact evaluation, `coupling_s` reading states and setting loads,
`record_s`), `wall_s_per_simulated_s`, `links`, `completed`, `message`, `steady_speed_mps`
(omega R), `final_chassis_velocity_mps`, `time_to_95pct_s`, `acceleration_phase_mps2`,
`slip_limit_mu_g_mps2`, `max_constraint_residual` (m, link pins), `reference_link` and
`reference_link_peak_contact_force` (per kind: `force_N`, the largest over every step, and
`time_s`, the end of its output interval), `contact_ranking` (the contact-force ranking as a
distribution over the links: per kind the median, 90th percentile and largest of the
per-link peaks, and how many links have each wheel kind as their largest) and `case` (the
manoeuvre's `name`, its `sprocket_speeds_radps`, `reference_link_contact_onsets_s` (per
wheel kind, when each contact episode of the reference link starts), the side stops'
activity (`max_force_N`, `links_touched`, `by_wheel_kind`: link-records with a side-stop
force by the nearest wheel, `first_time_s`); for `turning` these sit in `turning` with the
yaw rate over the last second, the kinematic skid-steer value and their ratio, the forward
speed, turn radius, final heading and lateral displacement; for `bump`, `bump` holds the
bump's X extent, when the right idler, front and rear lower rollers and sprocket reach and
leave it, the chassis' largest and smallest pitch and when, the vertical acceleration peak,
and the ground force peak on the links over the bump against the flat-road peak before it).
`steady_speed_mps` is omega R for the mean of the case's two sprocket speeds.

`postproc_summary.json`: `run_id` (of the results it came from), `link`, `forcing`
(`every_step` or `records`) and `forcing_dt_s` (the spacing of its samples),
`frequencies_hz`, `damping_ratio`, the Newton-Euler residuals of the links of the forcing
record (links 49-51 with every-step forcing, every link with the 1 ms records;
`newton_euler_force_residual_N`, `newton_euler_moment_residual_Nm`, against
`peak_joint_force_N` of the same links), `stress_route` (the reported route: `route`
corrected or modal, its `dynamic_modes`, and what its `static` stress is), `elements` (per
named element, by the reported route: the paper's measure, peak dynamic and static values
and their ratio, and the peak von Mises stresses), with the corrected route also
`elements_paper_route` (the same by the paper's ten-mode route and its static approach) and
`peak_ratio_over_elements_paper_route`, `elements_output_step_forcing` (the paper's route
with the link driven by the 1 ms records, with every-step forcing only: compare it with
`elements_paper_route`), `modal_force_share` (rms share of each force group),
`all_links_peak_modal_ratio`, `peak_ratio_over_elements` (peak dynamic over peak static von
Mises of every element: min, median, max, and `median_stressed` over the elements whose
static peak is above 20 % of the largest), with `--reference` `reference` (`method`,
`modes`, per named element the reference's peak and `error_<route>`, each route's peak over
the reference's minus one, and `over_elements`: per route the median, min and max of peak
over reference over the elements whose reference peak is above 20 % of the largest) and
`static_snapshots` (per kind:
`time_s`, `force_N`, `peak_von_mises_Pa`). With `postprocess --fatigue` also `fatigue`: the
S-N curve used (`sn_curve`: the `[fatigue]` parameters, the stress being the amplitude, and
the counting), `duration_s` of the history the damage is for, per named element
(`elements`) and for the elements of largest dynamic and static damage (`max_dynamic`,
`max_static`): `element` (index), `damage_dynamic`, `damage_static` and
`ratio_dynamic_static` (null where the static damage is zero), the same without the cut-off
(`damage_no_cutoff_*`, `ratio_no_cutoff_dynamic_static`), damage rates and lives per hour
of driving at the run's pace (`damage_rate_*_per_h`, `life_*_h`, null without damage), the
largest equivalent amplitudes and the damaging cycles; then `total_damage_*`,
`elements_damaged` (counts: dynamic, static, both, dynamic only, of all),
`ratio_over_elements` and `ratio_no_cutoff_over_elements` (min, median, max and the number
of the elements where both damages are non-zero) and `wall_s` (the fatigue computation).
"""

