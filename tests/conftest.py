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
