"""Fixtures shared across the test packages."""

import pytest

# a tiny duty cycle: two segments (flat, a class C road) of a few chunks, three links
TINY_DUTY = """
[mission]
name = "tiny"
transient = 0.2
chunk = 0.025
links = "49-51"

[[segment]]
name = "flat"
duration = 0.3
share = 0.6

[[segment]]
name = "rough"
terrain = "iso8608:C"
duration = 0.275
share = 0.4
"""


@pytest.fixture(scope="session")
def tiny_duty(tmp_path_factory):
    """(the duty-cycle file, the folder of its finished uninterrupted run)."""
    from trackchain.app.duty.mission import run_mission

    d = tmp_path_factory.mktemp("duty")
    f = d / "duty.toml"
    f.write_text(TINY_DUTY)
    out = d / "whole"
    assert run_mission(f, out, workers=1, progress=False)["completed"]
    return f, out


@pytest.fixture(scope="session")
def coarse_link():
    """A coarse filleted tet10 link (bulk 15 mm, surfaces 10 mm): (link parameters, the
    assembled :class:`QuadraticLinkFE`); fast, every set present."""
    import dataclasses

    from trackchain.fe_link.quadratic_link import build_quadratic_link
    from trackchain.params import load_params

    link = load_params().link
    link = dataclasses.replace(link, quadratic=dataclasses.replace(
        link.quadratic, element_size=0.015, q1=0.01))
    return link, build_quadratic_link(link, "q1")
