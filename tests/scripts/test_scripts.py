"""Each script imported and run small."""

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def load(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_link_modes_writes_table_figures_and_vtu(tmp_path, capsys):
    assert load("link_modes").main(["--mesh", "coarse", "--n", "6", "--out", str(tmp_path)]) == 0
    for f in ("modes.json", "link.vtu", "fig12_mesh.png", "fig13_modes.png"):
        assert (tmp_path / f).stat().st_size > 0
    data = json.loads((tmp_path / "modes.json").read_text())
    assert len(data["consistent_hz"]) == 6
    assert "Table I" in capsys.readouterr().out
    assert not list(tmp_path.glob("*.part"))


def test_link_modes_bad_mesh_exits_2(tmp_path, capsys):
    assert load("link_modes").main(["--mesh", "huge", "--out", str(tmp_path)]) == 2
    assert "mesh = 'huge'" in capsys.readouterr().err


@pytest.mark.parametrize("repeat", [1])
def test_bench_writes_json(tmp_path, repeat):
    out = tmp_path / "bench.json"
    out.write_text(json.dumps({"vehicle": {"kept": True}}))
    assert load("bench").main(["--meshes", "coarse", "--n", "4", "--repeat", str(repeat),
                               "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["vehicle"] == {"kept": True}  # other sections are merged, not lost
    row = data["fe_link"]["coarse"]
    assert row["n_elements"] > 0 and row["mesh_s"] >= 0 and row["modes4_s"] > 0


def test_forward_motion_small(tmp_path):
    out = tmp_path / "fm"
    assert load("forward_motion").main(["--t-end", "0.01", "--out", str(out),
                                        "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["steps"] == 40
    assert (out / "postproc_summary.json").is_file()
    assert len(list((out / "figures").glob("fig*.png"))) >= 8 + 8


def test_bench_vehicle_small(tmp_path):
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--vehicle-t-end", "0.01", "--halving-t-end",
                               "0.12", "--out", str(out)]) == 0
    v = json.loads(out.read_text())["vehicle"]
    assert v["completed"] and v["wall_s"] > 0 and 0 < v["contact_share"] < 1
    assert len(v["step_halving"]["runs"]) == 2
    assert 0 < v["record_every_step_share"] < 1
    for key in ("link50_peak_stress_change", "median_link_peak_stress_change"):
        assert set(v["step_halving"][key]) == {"element_865_pin_region",
                                               "element_834_shoe_plate",
                                               "element_1354_max_shear"}


def test_bench_postproc_small(tmp_path):
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--postproc-steps", "50", "--out", str(out)]) == 0
    pp = json.loads(out.read_text())["postproc"]
    assert pp["duhamel_recursive_all_s"] > 0 and pp["speed_ratio_recursive_over_simpson"] > 0


def test_docs_results_md_is_generated_from_the_schema(tmp_path):
    """docs/results.md documents every dataset and attribute of both files: it is the output
    of scripts/write_docs.py (run it after changing trackchain/io/schema.py)."""
    from trackchain.io.schema import PostprocRecord, RunRecord, attribute_names, datasets

    out = tmp_path / "results.md"
    assert load("write_docs").main(["--out", str(out)]) == 0
    committed = (SCRIPTS.parent / "docs" / "results.md").read_text()
    assert out.read_text() == committed
    for cls in (RunRecord, PostprocRecord):
        for path, _ in datasets(cls):
            assert f"| `{path}` |" in committed
        for _, name, _ in attribute_names(cls):
            assert f"| `{name}` |" in committed


def test_bench_flexible_small(tmp_path):
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--flexible-t-end", "0.005", "--out",
                               str(out)]) == 0
    f = json.loads(out.read_text())["flexible"]
    runs = f["runs"]
    assert {"rigid", "flexible_45_55", "flexible_all"} <= set(runs)
    assert runs["flexible_all"]["flexible_links"] == 84
    assert runs["flexible_45_55_free_free_basis"]["modes_per_link"] == 10
    assert all(r["completed"] for r in runs.values())


def test_compare_coupled_small(tmp_path):
    """The comparison runs, writes its JSON and figure; its baseline differs from the
    decoupled run far less than the coupled run does (nothing but numerics changed)."""
    out = tmp_path / "cmp"
    assert load("compare_coupled").main(["--t-end", "0.02", "--out", str(out),
                                         "--no-progress"]) == 0
    c = json.loads((out / "compare.json").read_text())
    assert (out / "compare.png").stat().st_size > 0
    cpl, base = c["coupled_vs_decoupled"], c["baseline_vs_decoupled"]
    assert cpl["coupled"] and not base["coupled"]
    assert set(cpl["elements"]) == {"element_865_pin_region", "element_834_shoe_plate",
                                    "element_1354_max_shear"}
    assert base["link_trajectory"]["max_diff_m"] < cpl["link_trajectory"]["max_diff_m"]


def test_compare_coupled_refuses_a_rigid_link(tmp_path, capsys):
    assert load("compare_coupled").main(["--link", "60", "--out", str(tmp_path),
                                         "--no-progress"]) == 2
    assert "link = 60" in capsys.readouterr().err


def test_ensemble_small(tmp_path):
    """The ensemble writes its JSON and figure; the ranking is reproducible for a fixed seed,
    a seeded perturbation changes the run (below 1e-3 relative this early), and one of size 0
    is the plain run, bit for bit, whose summary.json reports the same ranking."""
    import numpy as np

    from trackchain.app.jobs import checked_params
    from trackchain.model.coupling import Runner
    from trackchain.model.simulate import Perturbation, perturb_initial_state, run
    from trackchain.params import load_params
    from trackchain.postproc.ranking import contact_ranking
    from trackchain.postproc.run_summary import run_summary
    from trackchain.topology import CONTACT_KINDS

    ens = load("ensemble")
    a, b = tmp_path / "a", tmp_path / "b"
    small = ["--t-end", "0.03", "--no-progress"]
    assert ens.main(["--runs", "2", "--seed", "1", "--out", str(a), *small]) == 0
    data = json.loads((a / "ensemble.json").read_text())
    assert (a / "ensemble.png").stat().st_size > 0
    assert not list(a.glob("*.part"))
    assert data["complete"] and [r["seed"] for r in data["runs"]] == [1, 2]
    assert data["settings"]["size_m"] == 1e-9 and data["settings"]["t_end"] == 0.03
    first, second = data["runs"]
    for m in data["runs"]:
        assert m["completed"] and m["wall_s"] > 0
        assert np.linalg.norm(m["shift_m"]) == pytest.approx(1e-9)
        assert set(m["ranking"]["per_kind"]) == set(CONTACT_KINDS)
        assert sum(m["ranking"]["largest_wheel_kind"].values()) == 84
    assert data["spread"]["runs"] == 2
    assert set(data["spread"]["per_kind"]) == set(CONTACT_KINDS)
    # the same seed again: the same ranking and per-link peaks, bit for bit
    assert ens.main(["--runs", "1", "--seed", "1", "--out", str(b), *small]) == 0
    again = json.loads((b / "ensemble.json").read_text())["runs"][0]
    assert again["ranking"] == first["ranking"]
    assert again["per_link_peak_N"] == first["per_link_peak_N"]
    # another seed: another run, close to it
    p1, p2 = (np.array(list(m["per_link_peak_N"].values())) for m in (first, second))
    assert not np.array_equal(p1, p2)
    assert np.allclose(p1, p2, rtol=1e-3, atol=1e-3)
    # size 0 (and seed 0) is no perturbation: the plain run, also without every-step records
    params = load_params()
    plain = run(params, t_end=0.03, progress=False)
    ranking = contact_ranking(plain.record.contact.force_peak, plain.record.kinds,
                              link_numbers=plain.record.contact.link_number,
                              reference_link=50)
    zero = ens.run_member(checked_params(params, 0.03, None, None, ""), 1, 0.0, False)
    assert zero["ranking"] == ranking and zero["shift_m"] == [0.0, 0.0, 0.0]
    assert Perturbation(0, 1e-9).null and not Perturbation(1, 1e-9).null
    s = run_summary(plain.record, plain.steps, plain.wall_split())
    assert s["contact_ranking"] == ranking
    # the shift: every moving body's initial position, the same vector
    r = Runner(params)
    shift = perturb_initial_state(r, Perturbation(1, 1e-9))
    import exudyn as exu

    q0 = r.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial)[r.coord]
    assert np.allclose(q0[:, :3] - shift, 0.0, atol=1e-15)
    assert np.array_equal(shift, first["shift_m"])


def test_write_docs_publishes_a_reproduction(tmp_path):
    """The committed paper reproduction is a reproduce folder's report with its figures, the
    links pointing at the copies."""
    run = tmp_path / "run"
    (run / "figures").mkdir(parents=True)
    (run / "figures" / "fig06_chassis_velocity.png").write_bytes(b"png")
    (run / "report.md").write_text("# r\n\n![fig06](figures/fig06_chassis_velocity.png)\n")
    docs = tmp_path / "docs"
    out = load("write_docs").publish_reproduction(run, docs)
    assert out.read_text() == "# r\n\n![fig06](paper-reproduction/fig06_chassis_velocity.png)\n"
    assert (docs / "paper-reproduction" / "fig06_chassis_velocity.png").read_bytes() == b"png"


def test_bench_tolerance_and_floor_small(tmp_path):
    """The tolerance study compares each run with the tightest one (itself: no change) and
    names the loosest within the bounds; the floor reports (a), (b), (c) and a/b."""
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--tolerance-t-end", "0.005", "--floor-t-end",
                               "0.005", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    tol = data["tolerance"]
    ref = tol["runs"]["1e-07"]
    assert ref["chassis_speed_change"] == 0 and ref["link50_path_max_difference_m"] == 0
    assert ref["within_bounds"] and tol["loosest_within_bounds"] >= 1e-7
    fl = data["floor"]
    assert fl["ratio_a_over_b"] == pytest.approx(fl["a_full_wall_s_per_simulated_s"]
                                                 / fl["b_contact_frozen_wall_s_per_simulated_s"],
                                                 rel=1e-2)


def test_bench_coupling_small(tmp_path):
    """The coupling study runs both couplings at their steps, compares each with the finest
    run and itself under halving, and the final configuration names the packaged settings
    with the whole run's figure."""
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--coupling-t-end", "0.004",
                               "--coupling-full-t-end", "0.004", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    c = data["coupling"]
    assert set(c["runs"]) == {"lagged 0.000125", "lagged 0.00025", "lagged 0.0005",
                              "implicit 0.00025", "implicit 0.0005", "implicit 0.001"}
    assert all(r["completed"] and r["newton_iterations_per_step"] >= 1
               for r in c["runs"].values())
    assert "against_finest" not in c["runs"]["lagged 0.000125"]
    assert set(c["step_halving_5e-4_against_2.5e-4"]) == {"lagged", "implicit"}
    final = data["final_configuration"]
    assert final["contact_coupling"] == "lagged" and final["dt_s"] == 2.5e-4
    assert final["whole_run"]["wall_s_per_simulated_s"] > 0


def test_stress_routes_small(tmp_path, capsys):
    """A 0.02 s run (link 50 recorded every step) on the coarse mesh with a quick reference
    (60 modes and the static rest): every route reported against it; with all 60 modes the
    corrected route is the reference itself."""
    from trackchain.app.jobs import checked_params, simulate_job
    from trackchain.params import load_params

    run = tmp_path / "run"
    simulate_job(checked_params(load_params(), 0.02, None), run, progress=False)
    mod = load("stress_routes")
    assert mod.main([str(run), "--mesh", "coarse", "--reference-modes", "60", "--counts",
                     "5,60", "--convergence", "20,40"]) == 0
    s = json.loads((run / "stress_routes.json").read_text())
    assert s["reference"]["method"] == "60 modes and the static rest"
    assert set(s["reference"]["fewer_modes"]) == {"20", "40"}
    assert set(s["routes"]) == {"modal_5", "corrected_5", "modal_60", "corrected_60"}
    for e in s["routes"]["corrected_60"]["named_error"].values():
        assert abs(e) < 1e-9
    assert (run / "stress_routes.png").stat().st_size > 0
    assert mod.main([str(run), "--link", "30"]) == 2  # not recorded at every step
    assert "--record-links" in capsys.readouterr().err


def test_integrator_damping_small(tmp_path, capsys):
    """A 0.02 s run (link 50 recorded every step): the ten modes' response integrated by
    Exudyn at the run's step and at a fortieth of it, against the exact one: the finer step
    is the closer, and within 1 % at the named elements (the paper run's measured bound)."""
    from trackchain.app.jobs import checked_params, simulate_job
    from trackchain.params import load_params

    run = tmp_path / "run"
    simulate_job(checked_params(load_params(), 0.02, None), run, progress=False)
    out = tmp_path / "integrator.json"
    assert load("integrator_damping").main([str(run), "--substeps", "1,40", "--rho", "0.6",
                                            "--out", str(out)]) == 0
    s = json.loads(out.read_text())
    coarse, fine = s["cases"]
    assert (coarse["substeps"], fine["substeps"]) == (1, 40)
    assert fine["largest_named_error_pct"] < 1.0
    assert fine["largest_named_error_pct"] < coarse["largest_named_error_pct"]
    assert all(a > b for a, b in zip(coarse["algorithmic_damping"],
                                     fine["algorithmic_damping"]))
    assert load("integrator_damping").main([str(run), "--link", "30"]) == 2
    assert "--record-links" in capsys.readouterr().err


def test_coupled_stress_small(tmp_path, capsys):
    """A 0.02 s ffrf run (links 49-51 flexible, recorded every step): every route of the
    coupled comparison reported; moving the pin loads from the whole bores onto the joint
    markers' interface nodes changes the stress far from the bores (shoe plate, rail web)
    less than next to them (pin region; Saint-Venant); a link without every-step records
    refused, naming --record-links."""
    from trackchain.app.jobs import checked_params, simulate_job
    from trackchain.params import load_params

    run = tmp_path / "run"
    simulate_job(checked_params(load_params(), 0.02, None, "ffrf", "49-51", "49-51"), run,
                 progress=False)
    mod = load("coupled_stress")
    assert mod.main([str(run), "--reference-modes", "60"]) == 0
    s = json.loads((run / "coupled_stress.json").read_text())
    assert set(s["peak_Pa"]) == {"full-FE reference", "reference, interface loads",
                                 "basis, exact", "coupled (ffrf run)"}
    assert s["basis_vectors"] == 22 and s["steps"] == 81
    # ten free-free modes: the first ten are the whole free-free part
    assert s["free_part_vs_free_modes_exact_pct"] == pytest.approx(
        s["free_part_vs_ten_modes_exact_pct"], abs=1e-9)
    far = s["interface_vs_bore_loads_pct"]
    near = abs(far.pop("element_865_pin_region"))
    assert near > 1.0 and all(abs(v) < near for v in far.values())
    assert (run / "coupled_stress.png").stat().st_size > 0
    assert mod.main([str(run), "--link", "60"]) == 2
    assert "--record-links" in capsys.readouterr().err
    # the run's summary states what its integrator does to the ten free-free modes
    fi = json.loads((run / "summary.json").read_text())["flexible_integrator"]
    assert fi["omega_h"][-1] == pytest.approx(2 * 3.14159265 * 2352.8 * 2.5e-4, rel=1e-3)
    assert fi["spectral_radius"] == 0.6 and not fi["modal_response_faithful"]
    assert fi["algorithmic_damping"][-1] > fi["algorithmic_damping"][0] > 0


def test_ensemble_stress_small(tmp_path):
    """The stress ensemble on Dask writes its statistics, convergence and figure; its
    median over two runs is that of the per-run values it lists."""
    import numpy as np

    out = tmp_path / "ens"
    assert load("ensemble_stress").main(["--runs", "2", "--sizes", "1,2", "--workers", "2",
                                         "--t-end", "0.03", "--out", str(out)]) == 0
    data = json.loads((out / "ensemble_stress.json").read_text())
    assert data["used"] == 2 and data["seeds"] == [0, 1] and not data["failed"]
    assert (out / "ensemble_ratios.png").stat().st_size > 0
    conv = data["convergence"]["ratio"]
    assert conv["sizes"] == [1, 2]
    for name, rows in conv["named"].items():
        per_run = [np.median(m["values"]["named"][name]["ratio"]) for m in data["members"]]
        assert rows["2"]["median_of_link_medians"] == pytest.approx(np.median(per_run))
        assert rows["1"]["median_of_link_medians"] == pytest.approx(per_run[0])
        assert rows["2"]["change_vs_largest"]["median_of_link_medians"] == 0
    assert data["cost_per_run_s"]["median"] > 0


def test_ensemble_stress_refuses_bad_sizes(tmp_path, capsys):
    assert load("ensemble_stress").main(["--runs", "0", "--out", str(tmp_path)]) == 2
    assert "ensemble = 0" in capsys.readouterr().err


def test_bench_pins_small(tmp_path):
    """Both pin models timed in one run, with Newton's work; the ratio is of their values."""
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--pins-t-end", "0.02", "--pins-repeat", "1",
                               "--out", str(out)]) == 0
    b = json.loads(out.read_text())["pins"]
    assert b["order"] == ["revolute", "bushing"]
    (r,), (s,) = b["runs"]["revolute"], b["runs"]["bushing"]
    assert r["completed"] and s["completed"] and s["newton_iterations_per_step"] > 0
    assert b["bushing_over_revolute"]["wall_s_per_simulated_s"] == pytest.approx(
        s["wall_s_per_simulated_s"] / r["wall_s_per_simulated_s"], abs=2e-3)


def test_pins_study_small(tmp_path, capsys):
    """The study's runs and distributions (two of its configurations; an unknown one is bad
    input). Reference: neither pin model carries a moment
    about the pin axis (a revolute joint none, a bushing of zero torsional stiffness and
    damping none), so the pins' torsion moments are round-off beside their tilt moments."""
    out = tmp_path / "pins.json"
    assert load("pins_study").main(["--runs", "1", "--tilts", "", "--t-end", "0.05",
                                    "--workers", "1", "--only",
                                    "forward revolute,turning bushing",
                                    "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert (tmp_path / "pins.png").stat().st_size > 0
    assert set(d["configurations"]) == {"forward revolute", "turning bushing"}
    for name, c in d["configurations"].items():
        v = c["members"][0]["values"]
        assert v["pin_force_N"]["max"] > 1e3, name
        scale = max(v["pin_tilt_moment_Nm"]["max"], 1e-3 * v["pin_force_N"]["max"])
        assert v["pin_torsion_moment_Nm"]["max"] < 1e-9 * scale, name
        dist = c["distribution"]["pin_force_N.max"]
        assert dist["median"] == dist["min"] == dist["max"] == v["pin_force_N"]["max"]
    assert load("pins_study").main(["--only", "forward spherical", "--out", str(out)]) == 2
    assert "only = 'forward spherical': no such configuration" in capsys.readouterr().err


def test_bench_terrain_small(tmp_path):
    out = tmp_path / "bench.json"
    assert load("bench").main(["--meshes", "--terrain-t-end", "0.01", "--pins-repeat", "1",
                               "--out", str(out)]) == 0
    t = json.loads(out.read_text())["terrain"]["terrains"]
    assert set(t) == {"flat", "iso8608 C", "soil sandy_loam"}
    assert all(r["completed"] and r["contact_ms_per_step"] > 0 for r in t.values())


def test_terrain_study_small(tmp_path, capsys):
    """The static and drawbar runs go through the cluster, the closed forms are attached,
    the figure is written; an unknown soil exits 2."""
    out = tmp_path / "terrain_study.json"
    assert load("terrain_study").main(["--soils", "sandy_loam", "--drawbar-soils",
                                       "sandy_loam", "--shares", "0.1", "--static-t-end",
                                       "0.05", "--drawbar-t-end", "0.05", "--workers", "1",
                                       "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["static"]["sandy_loam"]["run"]["completed"]
    assert d["static"]["sandy_loam"]["bekker"]["sinkage_m"] > 0
    assert d["drawbar"]["sandy_loam"][0]["run"]["completed"]
    assert (tmp_path / "terrain_drawbar.png").is_file()
    assert load("terrain_study").main(["--soils", "peat", "--out", str(out)]) == 2
    assert "peat" in capsys.readouterr().err


def test_terrain_changes_small(tmp_path, capsys):
    out = tmp_path / "changes.json"
    assert load("terrain_changes").main(["--only", "ISO 8608 E", "--runs", "1", "--t-end",
                                         "0.05", "--workers", "1", "--out", str(out)]) == 0
    d = json.loads(out.read_text())["configurations"]["ISO 8608 E"]
    assert d["members"][0]["completed"], d["members"][0]["message"]
    assert d["terrain"]["chassis_vertical_acc_wk_rms"]["per_run"][0] > 0
    assert d["ensemble"]["used"] == 1
    assert (tmp_path / "changes.png").is_file()
    assert load("terrain_changes").main(["--only", "flat", "--runs", "1", "--t-end", "0.05",
                                         "--workers", "1", "--out", str(out), "--merge"]) == 0
    assert list(json.loads(out.read_text())["configurations"]) == ["ISO 8608 E", "flat"]
    assert load("terrain_changes").main(["--only", "mud", "--out", str(out)]) == 2


def test_duty_cycle_study_small(tmp_path, capsys, tiny_duty):
    """restart: the chunked, one-solve and perturbed runs side by side; summary of a tiny
    finished run (its convergence snapshots and cost); a folder without life.json refused."""
    mod = load("duty_cycle_study")
    out = tmp_path / "d.json"
    assert mod.main(["restart", "--t-end", "0.01", "--chunk", "0.005", "--seeds", "1",
                     "--out", str(out)]) == 0
    r = json.loads(out.read_text())["restart"]
    v = r["values"]["chassis_speed_last_0.5s_mps"]
    assert v["chunked"] != v["one_solve"]  # the restart changes the run after one chunk
    run = tiny_duty[1]
    assert mod.main(["summary", str(run), "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data) == {"restart", "summary"}
    seg = data["summary"]["segments"]["flat-m0"]
    assert seg["completed"] and len(seg["convergence"]["counted_s"]) == 4
    assert len(seg["convergence"]["median_link_damage_per_km"]) == 4
    assert set(data["summary"]["segments"]) == {"flat-m0", "rough-m0"}
    assert (run / "report.html").is_file() and (run / "figures" / "hot_spots.png").is_file()
    # the typical link's life at a named element: 1 / the links' mean damage per km
    import numpy as np

    life = json.loads((run / "life.json").read_text())
    npz = np.load(run / "life.npz")
    for d in life["named"].values():
        e = int(d["location"].split("element ")[1].split(" ")[0])
        with np.errstate(divide="ignore"):
            want = 1.0 / np.mean(1.0 / npz["life_km"][0, :, e].astype(float))
        got = d["life_km_chain_mean"]["median"]  # None in JSON: infinite (no damage)
        assert (got is None) if np.isinf(want) else got == pytest.approx(want, rel=1e-5)
    assert mod.main(["summary", str(tmp_path), "--out", str(out)]) == 2
    assert "life.json" in capsys.readouterr().err
    # length: a run of one segment (here its one member: the pooled series is the member's)
    assert mod.main(["length", str(run), "--out", str(out)]) == 2  # two segments
    assert "flat, rough" in capsys.readouterr().err
    one = tmp_path / "one"
    shutil.copytree(run / "segments" / "flat-m0", one / "segments" / "flat-m0")
    assert mod.main(["length", str(one), "--block", "0.01", "--out", str(out)]) == 0
    length = json.loads(out.read_text())["length"]
    conv = seg["convergence"]
    assert length["members"] == 1 and length["counted_s"] == conv["counted_s"]
    assert length["pooled"]["median_link"] == pytest.approx(conv["median_link_damage_per_km"])
    assert mod.main(["length", str(one), "--block", "0", "--out", str(out)]) == 2
    assert "--block 0" in capsys.readouterr().err


def test_link_quadratic_study_refuses_bad_input(tmp_path, capsys):
    link_quadratic_study = load("link_quadratic_study")
    assert link_quadratic_study.main(["--meshes", "q1,q2", "--out", str(tmp_path / "a.json")]) == 2
    assert "meshes" in capsys.readouterr().err
    assert link_quadratic_study.main(["--fillet", "0.01", "--out", str(tmp_path / "b.json")]) == 2
    assert "link.quadratic.fillet_radius" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_link_quadratic_study_small(tmp_path, capsys):
    link_quadratic_study = load("link_quadratic_study")
    cfg = tmp_path / "coarse.toml"
    cfg.write_text("[link.quadratic]\nelement_size = 0.015\nq1 = 0.012\nq2 = 0.01\nq3 = 0.008\n")
    out = tmp_path / "lq.json"
    assert link_quadratic_study.main(["--config", str(cfg), "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    assert [m["name"] for m in res["meshes"]] == ["q1", "q2", "q3"]
    assert set(res["cases"]) == {"ground", "roller", "tension", "sprocket"}
    assert len(res["cases"]["ground"]["hot_spots"]) == 10


def test_link_quadratic_study_draws_the_hot_spots(tmp_path):
    link_quadratic_study = load("link_quadratic_study")
    out = tmp_path / "spots.png"
    assert link_quadratic_study.main(["--figure", str(out)]) == 0  # the committed study JSONs
    assert out.stat().st_size > 10_000


def test_patch_route_study_refuses_bad_input(tmp_path, capsys):
    with pytest.raises(SystemExit):
        load("patch_route_study").main([str(tmp_path), "--peaks", "0"])
    assert "--peaks 0" in capsys.readouterr().err


@pytest.mark.slow
def test_patch_route_study_small(tmp_path):
    """A 0.02 s run on a coarse filleted mesh: the study's peaks solved directly."""
    from trackchain.app.jobs import checked_params, simulate_job
    from trackchain.params import load_params, with_changes

    run = tmp_path / "run"
    p = with_changes(load_params(), link__quadratic__element_size=0.015,
                     link__quadratic__q1=0.012)
    simulate_job(checked_params(p, 0.02, None), run, progress=False)
    out = tmp_path / "pr.json"
    res = load("patch_route_study").main([str(run), "--mesh", "q1", "--peaks", "2",
                                          "--modes", "5,10", "--submodels", "1",
                                          "--out", str(out)])
    assert len(res["interpolation"]["peaks"]) == 2
    assert json.loads(out.read_text())["link"] == 50
    assert res["interpolation"]["peak_error"]["max_abs"] < 0.5
    assert set(res["dynamic"]["named"]) == set(res["paper_mesh"])  # the same three names
    assert len(res["dynamic"]["hot_spots"]) == 10
    assert res["dynamic"]["by_place"]["grouser-to-plate fillet"]["in_patch_zone"]
    sub = res["submodels"][0]
    assert "skipped" in sub or (len(sub["MPa"]) == 2 and sub["factor_on_global"] > 0)


def test_patch_route_study_refuses_bad_links(tmp_path, capsys):
    with pytest.raises(SystemExit):
        load("patch_route_study").main([str(tmp_path), "--every-link", "--links", "3"])
    assert "--links '3'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        load("patch_route_study").main([str(tmp_path), "--every-link", "--seeds", "0,1"])
    assert "--seeds '0,1'" in capsys.readouterr().err


@pytest.mark.slow
def test_patch_route_study_every_link_small(tmp_path):
    """A 0.02 s run on a coarse filleted mesh, links 49-51 screened, link 50 also counted at
    every node: the screen's places and hot spots are the every-node count's."""
    from trackchain.app.jobs import checked_params, simulate_job
    from trackchain.params import load_params, with_changes

    run = tmp_path / "run"
    p = with_changes(load_params(), link__quadratic__element_size=0.015,
                     link__quadratic__q1=0.012)
    simulate_job(checked_params(p, 0.02, None), run, progress=False)
    out = tmp_path / "pe.json"
    res = load("patch_route_study").main([str(run), "--mesh", "q1", "--every-link",
                                          "--links", "49,51", "--modes", "10",
                                          "--seeds", "1", "--fatigue-share", "0",
                                          "--cache", str(tmp_path / "basis.pkl"),
                                          "--out", str(out)])
    assert sorted(json.loads(out.read_text())["links"]) == ["49", "50", "51"]
    check = res["check"][0]
    assert check["link"] == 50 and check["same_hot_spots"]
    for row in check["places"].values():
        assert abs(row["peak_dynamic_change"]) < 1e-6
        assert abs(row["largest_static_change"]) < 1e-6
    assert res["summary"]["links"] == 3
    assert res["summary"]["most_damaged"] is not None
    ens = res["ensemble"]
    assert ens["members"] == [0, 1]
    for row in ens["named"].values():
        assert row["ratio_pooled"]["n"] == 6  # three links, two members
    for row in check["places"].values():  # share 0: every damage is the every-node one
        assert row["damage_dynamic_change"] == pytest.approx(0.0, abs=1e-6)
    # the kept basis read again: the same link 50, the default share
    again = load("patch_route_study").main([str(run), "--mesh", "q1", "--every-link",
                                            "--links", "50,50", "--modes", "10",
                                            "--cache", str(tmp_path / "basis.pkl"),
                                            "--out", str(out)])
    assert again["wall_s"]["basis_and_modes"] == res["wall_s"]["basis_and_modes"]
    assert again["links"]["50"]["named_dynamic_Pa"] == res["links"]["50"]["named_dynamic_Pa"]
