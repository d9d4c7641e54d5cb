"""The vehicle's numbering, derived from the parameters (pure Python, no Exudyn).

Bodies (the paper's numbering for 7 lower rollers and 42 links per chain): 1 ground,
2 chassis, then per side (right, then left) its W = 3 + n_rollers wheels in the order
sprocket, idler, lower rollers (rear to front), carrier; then the right chain's L links, then
the left chain's. With W = 10 and L = 42: right wheels 3-12, left wheels 13-22, right links
23-64, left links 65-106.

Joints: wheel joint b holds wheel b on the chassis; link joint k holds links k and k + 1 of one
chain (k from the chain's first link to its last but one); each chain is closed between its
last and first link by a compliant cut joint. With bushing pins (``ring``) every pin is a
joint alike: joint k holds link k and the next link along the chain, the last link's joint
(numbered as that link) the first link: the cut is joint ``last``. Every output that names
a body, link or joint uses these numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

SIDES = ("right", "left")
WHEEL_KINDS = ("sprocket", "idler", "rollers", "carrier")  # order of the wheels on a side
CONTACT_KINDS = ("sprocket", "rollers", "carrier", "idler", "ground", "side_stop")
GROUND = 1
CHASSIS = 2


@dataclass(frozen=True)
class Topology:
    """Numbering of a vehicle with ``n_rollers`` lower rollers per side and
    ``links_per_chain`` links per chain (see the module docstring)."""

    n_rollers: int
    links_per_chain: int
    ring: bool = False  # bushing pins: the cut is a link joint like the others

    @classmethod
    def of(cls, params) -> Topology:
        """The topology of a parameter set (:class:`trackchain.params.Params`)."""
        return cls(params.rollers.count, params.track.links_per_chain, params.pins.bushing)

    @property
    def wheels_per_side(self) -> int:
        return 3 + self.n_rollers

    def wheels(self, side: str) -> dict[str, list[int]]:
        """Body numbers of one side's wheels by kind (``WHEEL_KINDS`` order)."""
        base = 3 + SIDES.index(side) * self.wheels_per_side
        return {"sprocket": [base], "idler": [base + 1],
                "rollers": list(range(base + 2, base + 2 + self.n_rollers)),
                "carrier": [base + 2 + self.n_rollers]}

    def side_wheels(self, side: str) -> list[int]:
        """One side's wheel numbers in order: sprocket, idler, rollers, carrier."""
        return [b for kind in WHEEL_KINDS for b in self.wheels(side)[kind]]

    @cached_property
    def wheel_bodies(self) -> list[int]:
        """All wheel numbers, right side then left (the wheel joints' numbers too)."""
        return [b for side in SIDES for b in self.side_wheels(side)]

    def sprocket(self, side: str) -> int:
        return self.wheels(side)["sprocket"][0]

    def wheel_kind(self, body: int) -> str:
        """``sprocket``, ``idler``, ``rollers`` or ``carrier`` for a wheel's body number."""
        for side in SIDES:
            for kind, numbers in self.wheels(side).items():
                if body in numbers:
                    return kind
        raise KeyError(f"body {body} is not a wheel")

    def links(self, side: str) -> list[int]:
        """One chain's link numbers, along the chain."""
        first = 3 + 2 * self.wheels_per_side + SIDES.index(side) * self.links_per_chain
        return list(range(first, first + self.links_per_chain))

    @cached_property
    def link_bodies(self) -> list[int]:
        """All link numbers, right chain then left (the order of every per-link array)."""
        return self.links("right") + self.links("left")

    @cached_property
    def moving_bodies(self) -> list[int]:
        """Every body but the ground, ascending: 2 ... n_bodies (the order of body arrays)."""
        return list(range(CHASSIS, self.n_bodies + 1))

    @property
    def n_bodies(self) -> int:
        """Bodies including the ground (106 for the paper's vehicle)."""
        return 2 + 2 * self.wheels_per_side + 2 * self.links_per_chain

    def link_joints(self, side: str) -> list[int]:
        """Link joint numbers of one chain: joint k between links k and k + 1 (with
        ``ring`` also the cut, joint ``last``, between the last and the first link)."""
        return self.links(side) if self.ring else self.links(side)[:-1]

    def next_link(self, link: int) -> int:
        """The link after ``link`` along its chain (the first after the last)."""
        chain = self.links(self.side_of_link(link))
        return chain[(chain.index(link) + 1) % len(chain)]

    def rear_joint(self, link: int) -> int | None:
        """The joint at a link's rear pin (link's body 1), None for the cut joint of the
        revolute pins (the chain's first link)."""
        chain = self.links(self.side_of_link(link))
        if link == chain[0]:
            return chain[-1] if self.ring else None
        return link - 1

    def front_joint(self, link: int) -> int | None:
        """The joint at a link's front pin (link's body 0), None for the cut joint of the
        revolute pins (the chain's last link)."""
        return None if (link == self.links(self.side_of_link(link))[-1]
                        and not self.ring) else link

    @cached_property
    def joints(self) -> list[int]:
        """Revolute joint numbers in the order of every per-joint array: the wheel joints,
        then the link joints of the right and the left chain."""
        return self.wheel_bodies + self.link_joints("right") + self.link_joints("left")

    def joint_bodies(self, joint: int) -> tuple[int, int]:
        """The two bodies (body 0, body 1) of a revolute joint: (chassis, wheel) or
        (link k, link k + 1)."""
        if joint in self.wheel_bodies:
            return CHASSIS, joint
        if joint in self.link_joints("right") or joint in self.link_joints("left"):
            return joint, self.next_link(joint)
        raise KeyError(f"joint {joint} does not exist")

    def cut_joint(self, side: str) -> tuple[int, int]:
        """The links a side's cut joint connects: (last link, first link)."""
        links = self.links(side)
        return links[-1], links[0]

    def side_of_link(self, link: int) -> str:
        for side in SIDES:
            if link in self.links(side):
                return side
        raise KeyError(f"body {link} is not a link")

    def pin_joints(self, link: int) -> tuple[str, str]:
        """Names of what holds a link's rear and front pins: ``joint k-1`` and ``joint k``,
        or the side's cut joint at the chain's first and last link."""
        side = self.side_of_link(link)
        cut = f"the {side} cut joint"
        rear, front = self.rear_joint(link), self.front_joint(link)
        return (cut if rear is None else f"joint {rear}",
                cut if front is None else f"joint {front}")

    def parse_links(self, text: str, name: str = "links") -> list[int]:
        """Link numbers of a LINKS text: numbers and ranges ``45-55,60``, ``all``, or ``""``
        (none); ascending, each once. ParameterError naming ``name`` otherwise."""
        from trackchain.errors import ParameterError

        if not isinstance(text, str):
            raise ParameterError(f"{name} = {text!r}: must be a text like '45-55,60' or 'all'")
        if text.strip() == "all":
            return list(self.link_bodies)
        out: set[int] = set()
        for part in filter(None, (p.strip() for p in text.split(","))):
            lo, sep, hi = part.partition("-")
            try:
                a, b = int(lo), int(hi) if sep else int(lo)
            except ValueError:
                raise ParameterError(f"{name} = {text!r}: {part!r} is not a link number or "
                                     "a range a-b (write e.g. '45-55,60' or 'all')") from None
            if not (a <= b and a in self.link_bodies and b in self.link_bodies):
                raise ParameterError(f"{name} = {text!r}: {part!r} must be link numbers in "
                                     f"{self.link_range()}, ascending")
            out.update(range(a, b + 1))
        return sorted(out)

    def chain_neighbours(self, links: list[int]) -> list[int]:
        """``links`` with their neighbours along their chains (across the cut only with
        ``ring``, where it is a joint), ascending."""
        out = set(links)
        for k in links:
            out.update(j for j in (self.rear_joint(k), self.front_joint(k)) if j is not None)
            if self.front_joint(k) is not None:
                out.add(self.next_link(k))
        return sorted(out)

    def recorded_joints(self, links: list[int]) -> list[int]:
        """The link joints at the pins of ``links`` (joint order), recorded with them."""
        return [j for j in self.joints if j in self.link_bodies and (
            j in links or self.next_link(j) in links)]

    def link_range(self) -> str:
        """The allowed link numbers as text, e.g. ``[23, 106]``."""
        return f"[{self.link_bodies[0]}, {self.link_bodies[-1]}]"

    def check_link(self, link: int, name: str = "link") -> int:
        """``link`` if it is a link number, else a ParameterError naming ``name``."""
        from trackchain.errors import ParameterError

        if not (isinstance(link, int) and link in self.link_bodies):
            raise ParameterError(f"{name} = {link!r}: must be a link number in "
                                 f"{self.link_range()}")
        return link
