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
    "link_convergence_paper_mesh": {
        "value": {
            "incompatible": {
                "f": [[566.255, 629.229, 901.380, 1263.669, 1424.061, 1430.590, 1633.533, 1924.152,
                       2128.413, 2352.827],
                      [551.535, 615.261, 884.453, 1225.728, 1384.609, 1403.746, 1592.231, 1871.009,
                       2060.084, 2280.858],
                      [543.532, 608.503, 874.869, 1207.109, 1364.404, 1390.568, 1573.887, 1846.164,
                       2029.661, 2246.103]],
                "p": [0.8792, 1.0477, 0.8207, 1.0271, 0.9653, 1.0265, 1.1708,
                      1.0970, 1.1673, 1.0501],
                "error_percent": [6.041, 4.493, 4.525, 6.265, 6.021, 3.827, 4.765, 5.470, 6.142,
                                  6.287],
        },
        "standard": {
            "f": [[591.727, 707.009, 1083.883, 1385.950, 1576.165, 1717.968, 1871.081, 2247.064,
                   2256.732, 2596.745],
                  [559.941, 638.946, 937.975, 1264.417, 1430.508, 1489.528, 1660.840, 1968.356,
                   2104.295, 2383.319],
                  [546.194, 615.334, 890.037, 1218.567, 1377.870, 1414.296, 1592.768, 1873.812,
                   2044.777, 2280.734]],
            "p": [1.2092, 1.5273, 1.6058, 1.4063, 1.4684, 1.6024, 1.6269,
                      1.5597, 1.3568, 1.0569],
            "error_percent": [10.455, 17.289, 25.076, 16.389, 16.919, 24.730, 19.928, 23.108,
                              12.462, 18.801],
        },
        },
        "date": "2026-12-16",
        "reason": "frequencies (Hz) of the paper mesh refined 0, 1, 2 times, fitted order p and "
                  "paper-mesh error against the three-level limit, per formulation "
                  "(benchmarks/link_convergence.json)",
    },
}
