"""Fatigue damage per element (docs/link-stress.md section 18): rainflow counting against the
textbook counts, Miner's sum against the analytic damage, the S-N curve's parameters, and
`postprocess --fatigue` on a short run."""

import dataclasses
import json

import h5py
import numpy as np
import pytest

from trackchain.app.cli import main
from trackchain.app.jobs import checked_params, simulate_job
from trackchain.fe_link.stress import principal_stresses, von_mises
from trackchain.io.results import read_postproc
from trackchain.params import (
    ParameterError,
    default_config_path,
    load_params,
    params_from_dict,
    with_changes,
    with_postproc_tables,
)
from trackchain.postproc import fatigue as F


@pytest.fixture(scope="module")
def sn():
    return load_params().fatigue


def analytic_damage(n, amplitude, sn):
    """n cycles of amplitude S (above the cut-off): n / N(S), N = N_ref (S_ref / S)^m."""
    return n / (sn.reference_cycles * (sn.reference_amplitude / amplitude) ** sn.slope)


def counts(history):
    """{range: count} of the rainflow cycles of a history (ranges to 1e-6)."""
    out = {}
    for rng, _, c in F.cycles(history):
        key = round(float(rng), 6)
        out[key] = out.get(key, 0.0) + c
    return out


# --------------------------------------------------------------------------------------------
# Counting
# --------------------------------------------------------------------------------------------
def test_astm_e1049_example_gives_the_standards_counts():
    """Reference: ASTM E1049-85 (2011), section 5.4.4 and its Fig. 6 example, the load
    sequence -2, 1, -3, 5, -1, 3, -4, 4, -2: ranges 3 (one half), 4 (one and a half),
    6 (a half), 8 (one) and 9 (a half)."""
    assert counts([-2, 1, -3, 5, -1, 3, -4, 4, -2]) == {3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0,
                                                        9: 0.5}


def two_level(S1, S2, n1, n2, samples=40):
    """n1 cycles of amplitude S1 (from a peak, ending at a valley: cosines of 40 samples a
    cycle, with a plateau), then n2 of S2 about zero, closed at the first peak's level."""
    high = S1 * np.cos(2 * np.pi * np.linspace(0, n1 - 0.5, int(samples * (n1 - 0.5)) + 1))
    low = S2 * np.cos(2 * np.pi * np.linspace(0, n2 - 0.5, int(samples * (n2 - 0.5)) + 1))
    return np.concatenate([high, np.full(4, -S1), low, np.linspace(-S2, S1, 10)[1:]])


@pytest.mark.parametrize("n1, n2", [(1, 1), (3, 20), (10, 4)])
def test_two_level_block_gives_the_textbook_count(n1, n2):
    """Reference: block loading, n1 cycles of amplitude S1 then n2 of S2 < S1, the history
    closed at its first peak's level (ASTM E1049-85 5.4.4 by hand): rainflow counts n1
    cycles of range 2 S1 (2 n1 half cycles) and n2 full cycles of range 2 S2, the small
    cycles nested in the last large excursion; nothing else."""
    S1, S2 = 200.0, 80.0
    assert counts(two_level(S1, S2, n1, n2)) == {2 * S1: pytest.approx(n1),
                                                 2 * S2: pytest.approx(n2)}


def test_turning_points_do_not_change_the_count():
    """The numpy pre-filter keeps exactly the reversals rainflow counts."""
    import rainflow

    rng = np.random.default_rng(1)
    for _ in range(200):
        x = np.round(rng.normal(size=rng.integers(1, 80)) * 3)  # with plateaus
        ref = [c[:3] for c in rainflow.extract_cycles(x)]
        assert [tuple(c) for c in F.cycles(x)] == [tuple(c) for c in ref]


# --------------------------------------------------------------------------------------------
# Miner's sum
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("amplitude, n", [(150e6, 7), (290e6, 100), (600e6, 3)])
def test_constant_amplitude_gives_the_analytic_damage(sn, amplitude, n):
    """n cycles of a fully reversed sinusoid (from a peak to a peak, 64 samples a cycle):
    D = n / N(S) exactly."""
    t = np.linspace(0.0, n, 64 * n + 1)
    D = F.miner_damage(amplitude * np.cos(2 * np.pi * t), sn)
    assert D == pytest.approx(analytic_damage(n, amplitude, sn), rel=1e-9)
    assert D == pytest.approx(n / F.cycles_to_failure(amplitude, sn), rel=1e-9)


def test_goodman_raises_the_amplitude_of_a_tensile_mean(sn):
    """S_eq = S_a / (1 - S_m / R_m) for S_m > 0; a compressive mean is not credited; with
    ``none`` the mean is ignored."""
    Sa, Sm, n = 200e6, 250e6, 5
    t = np.linspace(0.0, n, 32 * n + 1)
    wave = Sa * np.cos(2 * np.pi * t)
    assert F.miner_damage(Sm + wave, sn) == pytest.approx(
        analytic_damage(n, Sa / (1 - Sm / sn.ultimate_strength), sn), rel=1e-9)
    assert F.miner_damage(-Sm + wave, sn) == pytest.approx(analytic_damage(n, Sa, sn),
                                                           rel=1e-9)
    plain = with_changes(sn, mean_stress_correction="none")
    assert F.miner_damage(Sm + wave, plain) == pytest.approx(analytic_damage(n, Sa, sn),
                                                             rel=1e-9)


def test_two_level_damage_is_the_sum_of_the_blocks(sn):
    """Miner: D = n1 / N(S1) + n2 / N(S2) for the two-level block history."""
    S1, S2, n1, n2 = 300e6, 150e6, 4, 30
    assert F.miner_damage(two_level(S1, S2, n1, n2), sn) == pytest.approx(
        analytic_damage(n1, S1, sn) + analytic_damage(n2, S2, sn), rel=1e-9)


def test_cycles_at_or_below_the_cut_off_do_no_damage(sn):
    t = np.linspace(0.0, 50, 32 * 50 + 1)
    for amplitude in (0.5 * sn.cutoff_amplitude, sn.cutoff_amplitude):
        assert F.miner_damage(amplitude * np.cos(2 * np.pi * t), sn) == 0.0
    above = 1.001 * sn.cutoff_amplitude
    assert F.miner_damage(above * np.cos(2 * np.pi * t), sn) == pytest.approx(
        analytic_damage(50, above, sn), rel=1e-9)
    assert F.miner_damage(np.zeros(10), sn) == 0.0 and F.miner_damage([1.0], sn) == 0.0
    # the same curve without a cut-off damages every cycle
    none = with_changes(sn, cutoff_amplitude=0.0)
    low = 0.5 * sn.cutoff_amplitude
    assert F.miner_damage(low * np.cos(2 * np.pi * t), none) == pytest.approx(
        analytic_damage(50, low, sn), rel=1e-9)


@pytest.mark.parametrize("factor", [0.5, 1.7, 3.0])
def test_scaled_history_scales_the_damage_by_the_factor_to_the_slope(sn, factor):
    """Without the cut-off and the mean stress correction (both break the scaling),
    D(c x) = c^m D(x) for any history."""
    curve = with_changes(sn, cutoff_amplitude=0.0, mean_stress_correction="none")
    x = np.random.default_rng(2).normal(size=2000).cumsum() * 5e6
    assert F.miner_damage(factor * x, curve) == pytest.approx(
        factor**curve.slope * F.miner_damage(x, curve), rel=1e-9)


# --------------------------------------------------------------------------------------------
# Measures and every element
# --------------------------------------------------------------------------------------------
def test_closed_form_principal_stresses_match_the_eigen_solver():
    s = np.random.default_rng(3).normal(size=(5000, 6)) * 1e8
    s[:100, 3:] = 0.0  # principal axes
    s[100:200] = [5e7, 5e7, 5e7, 0, 0, 0]  # hydrostatic: a triple root
    s[200:300] = [1e8, 1e8, -3e7, 0, 0, 0]  # a double root
    s1, s3 = F.principal_extremes(s)
    ref = principal_stresses(s)
    np.testing.assert_allclose(s1, ref[:, 0], rtol=0, atol=1e-6 * 1e8)
    np.testing.assert_allclose(s3, ref[:, 2], rtol=0, atol=1e-6 * 1e8)


def test_signed_measures():
    tension, compression = [1e8, 0, 0, 0, 0, 0], [-1e8, 0, 0, 0, 0, 0]
    s = np.array([tension, compression, [-1e8, 3e7, 3e7, 0, 0, 0], [2e7, 0, 0, 5e7, 0, 0]])
    vm = von_mises(s)
    np.testing.assert_allclose(F.signed_measure(s, "signed_von_mises"),
                               [vm[0], -vm[1], -vm[2], vm[3]])
    np.testing.assert_allclose(F.signed_measure(s, "trace_signed_von_mises"),
                               [vm[0], -vm[1], -vm[2], vm[3]])
    np.testing.assert_allclose(F.signed_measure(s, "max_principal"),
                               principal_stresses(s)[:, 0], atol=1e-3)
    with pytest.raises(ParameterError, match="measure = 'tresca': must be one of"):
        F.signed_measure(s, "tresca")


def test_element_damage_from_modes_in_chunks_is_that_of_the_full_histories(sn):
    """modal_element_damage builds sigma = P sigma_k a few elements at a time; the result is
    element_damage of the whole history, and each element's is miner_damage of its signed
    measure."""
    rng = np.random.default_rng(4)
    n, K, ne = 600, 3, 11
    P = rng.normal(size=(n, K)).cumsum(0) * 0.3
    modes = rng.normal(size=(K, ne, 6)) * 3e7
    stress = np.einsum("tk,kei->tei", P, modes)
    full = F.element_damage(stress, sn)
    chunked = F.modal_element_damage(P, modes, sn, chunk=4)
    for field in dataclasses.fields(full):
        np.testing.assert_allclose(getattr(chunked, field.name), getattr(full, field.name),
                                   rtol=1e-12)
    assert (full.damage > 0).any() and (full.damage_no_cutoff >= full.damage).all()
    e = 5
    assert full.damage[e] == pytest.approx(
        F.miner_damage(F.signed_measure(stress[:, e], sn.measure), sn), rel=1e-12)
    dyn, sta, ratio, ratio_nc = F.link_damage((P, modes), (0.5 * P, modes), sn)
    np.testing.assert_allclose(ratio_nc, F.damage_ratio(dyn.damage_no_cutoff,
                                                        sta.damage_no_cutoff))
    np.testing.assert_allclose(ratio, F.damage_ratio(dyn.damage, sta.damage))
    with pytest.raises(ValueError, match="expected"):
        F.element_damage(stress[:, :, :5], sn)


def test_damage_ratio_marks_where_only_the_dynamic_history_damages():
    r = F.damage_ratio(np.array([2.0, 1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0, 3.0]))
    assert r[0] == 2.0 and np.isinf(r[1]) and np.isnan(r[2]) and r[3] == 0.0


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------
def test_packaged_curve(sn):
    """The defaults of [fatigue] (docs/link-stress.md section 18): 290 MPa at 1e6 cycles, m = 5,
    the cut-off where that line reaches 1e8 cycles, Goodman with R_m = 1000 MPa."""
    assert (sn.reference_amplitude, sn.reference_cycles, sn.slope) == (290e6, 1e6, 5.0)
    assert sn.cutoff_amplitude == pytest.approx(290e6 * (1e6 / 1e8) ** (1 / 5), rel=5e-3)
    assert (sn.measure, sn.mean_stress_correction, sn.ultimate_strength) == (
        "signed_von_mises", "goodman", 1000e6)


@pytest.mark.parametrize("field, value, match", [
    ("slope", 0.5, r"fatigue\.slope = 0\.5: must lie in \[1, 50\]"),
    ("reference_cycles", 0.0, r"fatigue\.reference_cycles = 0\.0: must lie in \[1, 1e\+12\]"),
    ("reference_amplitude", 2e9, r"fatigue\.reference_amplitude = 2000000000\.0: must lie "
     r"in \(0, 1e\+09\]"),
    ("reference_amplitude", -1.0, r"fatigue\.reference_amplitude = -1\.0"),
    ("cutoff_amplitude", 300e6, r"fatigue\.cutoff_amplitude = 300000000\.0: must lie in "
     r"\[0, 2\.9e\+08\]"),
    ("cutoff_amplitude", -1.0, r"fatigue\.cutoff_amplitude = -1\.0"),
    ("ultimate_strength", 0.0, r"fatigue\.ultimate_strength = 0\.0: must lie in \(0, "),
    ("measure", "tresca", r"fatigue\.measure = 'tresca': must be one of signed_von_mises, "
     r"trace_signed_von_mises, max_principal"),
    ("mean_stress_correction", "gerber", r"fatigue\.mean_stress_correction = 'gerber': "
     r"must be one of goodman, none"),
])
def test_bad_curve_is_refused_naming_the_parameter(sn, field, value, match):
    with pytest.raises(ParameterError, match=match):
        with_changes(sn, **{field: value})


def test_fatigue_table_in_a_config_file(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[fatigue]\nslope = 3\ncutoff_amplitude = 0.0\n")
    p = load_params(f)
    assert p.fatigue.slope == 3.0 and p.fatigue.cutoff_amplitude == 0.0
    f.write_text('[fatigue]\nslope = "5"\n')
    with pytest.raises(ParameterError, match=r"fatigue\.slope = '5': must be of type float"):
        load_params(f)
    f.write_text("[fatigue]\nslop = 5.0\n")
    with pytest.raises(ParameterError, match=r"unknown parameter fatigue\.slop"):
        load_params(f)
    assert "[fatigue]" in default_config_path().read_text()


def test_parameters_stored_before_the_fatigue_table_still_read():
    """results.h5 files written before [fatigue] existed take the packaged curve (it does
    not change a run); a complete stored set is left as it is."""
    stored = dataclasses.asdict(load_params())
    del stored["fatigue"]
    assert params_from_dict(with_postproc_tables(stored)) == load_params()
    with pytest.raises(ParameterError, match="missing parameter fatigue"):
        params_from_dict(stored)
    full = dataclasses.asdict(with_changes(load_params(), fatigue__slope=4.0))
    assert params_from_dict(with_postproc_tables(full)).fatigue.slope == 4.0


# --------------------------------------------------------------------------------------------
# postprocess --fatigue
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fatigue")
    simulate_job(checked_params(load_params(), 0.05, None), out, progress=False)
    return out


def test_postprocess_fatigue_command(run_dir, capsys):
    assert main(["postprocess", str(run_dir), "--modes", "4", "--fatigue",
                 "--no-progress"]) == 0
    printed = json.loads(capsys.readouterr().out)
    s = json.loads((run_dir / "postproc_summary.json").read_text())
    f = s["fatigue"]
    sn = load_params().fatigue
    assert printed["fatigue"]["elements"] == f["elements"]
    assert f["sn_curve"]["slope"] == sn.slope and f["forcing"] == "every_step"
    assert f["duration_s"] == pytest.approx(0.05)
    assert set(f["elements"]) == set(s["elements"])
    with h5py.File(run_dir / "postproc.h5") as h:
        assert h["fatigue/damage_dynamic"].shape == h["elements/peak_von_mises_dynamic"].shape
        assert h["fatigue/damage_ratio"].attrs["meaning"]
    pp = read_postproc(run_dir / "postproc.h5")
    fr = pp.fatigue
    assert pp.info.summary["fatigue"] == f
    assert f["max_dynamic"]["element"] == int(np.argmax(fr.damage_dynamic))
    assert f["max_dynamic"]["damage_dynamic"] == fr.damage_dynamic.max()
    no_cut = with_changes(sn, cutoff_amplitude=0.0)
    for j, (name, e) in enumerate(zip(pp.picks.names, pp.picks.elements)):
        # the named elements' stored stress histories give the same damage
        for kind, stress in (("dynamic", pp.picks.stress_dynamic),
                             ("static", pp.picks.stress_static)):
            x = F.signed_measure(stress[:, j], sn.measure)
            for curve, key in ((sn, "damage"), (no_cut, "damage_no_cutoff")):
                assert f["elements"][str(name)][f"{key}_{kind}"] == pytest.approx(
                    F.miner_damage(x, curve), rel=1e-8, abs=1e-300)
        assert f["elements"][str(name)]["element"] == e
        d = f["elements"][str(name)]
        assert d["damage_no_cutoff_dynamic"] > 0 and d["damage_no_cutoff_static"] > 0
    assert main(["figures", str(run_dir), "--no-progress"]) == 0
    names = {p.name for p in (run_dir / "figures").glob("*.png")}
    assert {"fatigue_ratio_map.png", "fatigue_damage_scatter.png", "ratio_map.png"} <= names
    # without --fatigue: no fatigue group, no fatigue figures
    assert main(["postprocess", str(run_dir), "--modes", "4", "--force",
                 "--no-progress"]) == 0
    assert read_postproc(run_dir / "postproc.h5").fatigue is None
    assert "fatigue" not in json.loads((run_dir / "postproc_summary.json").read_text())
    assert main(["figures", str(run_dir), "--no-progress"]) == 0
    assert not list((run_dir / "figures").glob("fatigue_*.png"))


def test_a_misshapen_fatigue_group_is_refused(run_dir, tmp_path, capsys):
    import shutil

    assert main(["postprocess", str(run_dir), "--modes", "2", "--fatigue", "--force",
                 "--no-progress"]) == 0
    bad = tmp_path / "postproc.h5"
    shutil.copy(run_dir / "postproc.h5", bad)
    with h5py.File(bad, "a") as h:
        del h["fatigue/damage_static"]
    from trackchain.errors import FileFormatError

    with pytest.raises(FileFormatError, match="missing dataset fatigue/damage_static"):
        read_postproc(bad)
