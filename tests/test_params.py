"""The parameter file: the paper's values, validation with messages that name the parameter."""

import json
from pathlib import Path

import pytest

from trackchain.fe_link.link import paper_reference
from trackchain.params import (
    ParameterError,
    default_config_path,
    load_params,
    with_changes,
)

SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference" / "paper-tables.json"


def test_packaged_file_holds_the_papers_link():
    p = load_params()
    ref = paper_reference()["vehicle"]
    g = p.link.geometry
    assert p.link.mass == ref["link_mass_kg"]
    assert g.pitch == ref["link_pitch_m"]
    assert g.width == ref["link_width_m"]
    assert g.plate_length == ref["shoe_plate_length_m"]
    assert g.grouser_count == 3
    assert len(g.grouser_x) * 3 == ref["ground_points_per_link"]


@pytest.mark.skipif(not SHARED.is_file(), reason="shared/ reference not beside the checkout")
def test_packaged_paper_tables_match_the_shared_reference():
    assert paper_reference() == json.loads(SHARED.read_text())


def test_unknown_key_is_refused(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(default_config_path().read_text().replace("pitch = 0.175", "pich = 0.175"))
    with pytest.raises(ParameterError, match=r"unknown parameter link\.geometry\.pich"):
        load_params(f)


@pytest.mark.parametrize("field, value, match", [
    ("plate_thickness", -0.01, r"link\.geometry\.plate_thickness = -0\.01: must be a finite"),
    ("width", 0.0, r"link\.geometry\.width = 0\.0"),
    ("pitch", 0.25, r"link\.geometry\.pitch = 0\.25: must lie in \(0, 0\.1989\)"),
    ("rear_bore_radius", 0.05, r"link\.geometry\.rear_bore_radius"),
    ("grouser_count", 0, r"link\.geometry\.grouser_count = 0"),
    ("rail_center_z", 0.3, r"rail_center_z \+ rail_offset \+ rail_width/2"),
    ("grouser_spacing", 0.2, r"grouser_spacing"),
])
def test_out_of_range_geometry_is_refused(field, value, match):
    with pytest.raises(ParameterError, match=match):
        with_changes(load_params().link.geometry, **{field: value})


def test_wrong_type_is_refused(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(default_config_path().read_text().replace("grouser_count = 3",
                                                           "grouser_count = 3.5"))
    with pytest.raises(ParameterError, match=r"link\.geometry\.grouser_count = 3\.5"):
        load_params(f)


def test_negative_mass_and_bad_material(tmp_path):
    text = default_config_path().read_text()
    for old, new, match in [("mass = 18.7", "mass = -1.0", r"link\.mass"),
                            ("poisson_ratio = 0.3", "poisson_ratio = 0.5",
                             r"link\.material\.poisson_ratio = 0\.5: must lie in \[0, 0\.5\)")]:
        f = tmp_path / "p.toml"
        f.write_text(text.replace(old, new))
        with pytest.raises(ParameterError, match=match):
            load_params(f)


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="no such file"):
        load_params(tmp_path / "none.toml")
    f = tmp_path / "bad.toml"
    f.write_text("[link\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(f)


def test_unknown_mesh_name():
    with pytest.raises(ParameterError, match=r"mesh = 'medium': must be one of coarse, paper"):
        load_params().link.mesh.get("medium")


def test_parameters_are_frozen():
    g = load_params().link.geometry
    with pytest.raises(AttributeError):
        g.pitch = 0.2  # type: ignore[misc]


def test_a_partial_file_is_an_overlay_on_the_packaged_vehicle(tmp_path):
    """Reference: the packaged file. A file with one key changes that key only (before
    2026-12-16 the keys it left out fell back to uncalibrated dataclass defaults)."""
    f = tmp_path / "p.toml"
    f.write_text("[chassis]\nmass = 12000\n")
    p, ref = load_params(f), load_params()
    assert p.chassis.mass == 12000.0
    assert p == with_changes(ref, chassis__mass=12000.0)
    assert p.link == ref.link  # the calibrated link geometry, not a second default


def test_no_dataclass_field_has_a_default():
    """One source of defaults: the packaged TOML file."""
    import dataclasses

    from trackchain.params import Params

    def walk(cls):
        for f in dataclasses.fields(cls):
            assert f.default is dataclasses.MISSING, f"{cls.__name__}.{f.name}"
            assert f.default_factory is dataclasses.MISSING, f"{cls.__name__}.{f.name}"
            if dataclasses.is_dataclass(f.type) or isinstance(f.type, str):
                import typing

                hint = typing.get_type_hints(cls)[f.name]
                if dataclasses.is_dataclass(hint):
                    walk(hint)

    walk(Params)


def test_an_incomplete_parameter_set_is_refused():
    import dataclasses

    from trackchain.params import params_from_dict

    data = dataclasses.asdict(load_params())
    del data["sprocket"]["teeth"]
    with pytest.raises(ParameterError, match=r"missing parameter sprocket\.teeth"):
        params_from_dict(data)


def test_a_table_given_as_a_value_is_refused(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("chassis = 3\n")
    with pytest.raises(ParameterError, match=r"chassis: must be a table"):
        load_params(f)


@pytest.mark.parametrize("overlay", ["", "[rollers]\ncount = 5\n[drive]\nspeed = -7.25\n"])
def test_to_toml_loads_back_to_identical_parameters(tmp_path, overlay):
    from trackchain.params import to_toml

    src = tmp_path / "in.toml"
    src.write_text(overlay)
    p = load_params(src)
    out = tmp_path / "out.toml"
    out.write_text(to_toml(p, "a header\nof two lines"))
    assert load_params(out) == p
    import tomllib

    assert tomllib.loads(out.read_text())["rollers"]["count"] == p.rollers.count


def test_params_command_prints_the_resolved_file(tmp_path, capsys):
    from trackchain.app.cli import main

    f = tmp_path / "p.toml"
    f.write_text("[chassis]\nmass = 12000\n")
    assert main(["params", "--config", str(f)]) == 0
    out = tmp_path / "resolved.toml"
    out.write_text(capsys.readouterr().out)
    assert load_params(out) == load_params(f)
    assert "mass = 12000.0" in out.read_text()


def test_to_toml_round_trips_any_valid_value():
    """Property: for any valid float and integer values, to_toml writes text that reads back
    to the same parameters, to the bit (shortest repr of each float)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from trackchain.params import to_toml

    ref = load_params()

    @settings(max_examples=60, deadline=None)
    @given(mass=st.floats(1.0, 1e6, allow_subnormal=False),
           tol=st.floats(1e-12, 1e-4), teeth=st.integers(3, 99),
           name=st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]),
                        max_size=20))
    def check(mass, tol, teeth, name):
        p = with_changes(ref, name=name, chassis__mass=mass, simulation__newton_tolerance=tol,
                         sprocket__teeth=teeth)
        import tomllib

        from trackchain.params import params_from_dict

        data = tomllib.loads(to_toml(p))
        assert params_from_dict(data) == p

    check()


def test_records_fall_on_steps_at_a_fixed_interval():
    """output_dt a whole multiple of dt, t_end of both: refused with the nearest values;
    --dt picks the record interval nearest to 1 ms that divides the run."""
    from trackchain.app.jobs import checked_params

    p = load_params()
    with pytest.raises(ParameterError, match=r"simulation.t_end = 3.5: must be a whole "
                       r"multiple of simulation.dt = 0.0003 \(nearest: 3.4998, 3.5001\)"):
        checked_params(p, None, 3e-4)
    with pytest.raises(ParameterError, match=r"simulation.output_dt = 0.001: must be a whole "
                       r"multiple of simulation.dt = 0.0003"):
        with_changes(p, simulation__dt=3e-4, simulation__t_end=3.6)
    q = checked_params(p, None, 4e-4)
    assert (q.simulation.dt, q.simulation.output_dt) == (4e-4, 8e-4)
    assert checked_params(p, 3.6, 3e-4).simulation.output_dt == pytest.approx(9e-4)


def test_contact_gaps_name_their_choices():
    """links.contact_gaps: "frame" (the default, today's) or "elastic"; anything else is
    refused naming both, and a stored run without the key reads as "frame"."""
    from trackchain.params import with_postproc_tables

    assert load_params().links.contact_gaps == "frame"
    with pytest.raises(ParameterError, match=r"links\.contact_gaps = 'surface': must be one "
                       r"of frame, elastic"):
        with_changes(load_params(), links__contact_gaps="surface")
    assert with_changes(load_params(), links__contact_gaps="elastic").links.contact_gaps == \
        "elastic"
    old = {"links": {"model": "rigid"}}
    assert with_postproc_tables(old)["links"]["contact_gaps"] == "frame"
