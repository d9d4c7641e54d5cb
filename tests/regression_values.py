"""Regression values: one table, each entry with the date it was set and the reason.

These are not references (those are analytic or the paper's); they guard against unintended
changes. Change an entry only with a new date and reason.
"""

REGRESSION = {
    "paper_mesh_size": {
        "value": {"n_elements": 1488, "n_nodes": 2485},
        "date": "2026-12-14",
        "reason": "paper mesh at element_size 0.019 m after the Table I calibration",
    },
    "paper_mesh_consistent_hz": {
        "value": [566.255035, 629.228924, 901.37982, 1263.669393, 1424.061054, 1430.589746,
                  1633.532528, 1924.152196, 2128.413365, 2352.826669],
        "rtol": 1e-6,
        "date": "2026-12-14",
        "reason": "link geometry calibrated to Table I (model update in paper_vehicle.toml), "
                  "incompatible hex8",
    },
    "paper_mesh_lumped_hz": {
        "value": [560.984804, 622.710632, 890.135594, 1243.466019, 1398.272751, 1405.803908,
                  1606.539991, 1859.43247, 2106.46046, 2305.196924],
        "rtol": 1e-6,
        "date": "2026-12-14",
        "reason": "as paper_mesh_consistent_hz, row-sum lumped mass",
    },
    "paper_mesh_mass_properties": {
        "value": {"center_of_mass_m": [-0.014821, -0.01661, 0.0],
                  "inertia_diag_kgm2": [0.318106, 0.383013, 0.088]},
        "atol": 2e-6,
        "date": "2026-12-14",
        "reason": "mass properties handed to the vehicle model, after the Table I calibration",
    },
}
