"""The compiled per-element kernels (trackchain.postproc.kernels).

References: the ``rainflow`` package's ASTM E1049-85 count with Miner's sum
(trackchain.postproc.fatigue.element_damage), numpy's von Mises and signed measures, and
the record route of the load components (pipeline.link_loads, link_stress.load_components).
"""

import dataclasses

import numpy as np
import pytest

from trackchain.fe_link.stress import von_mises
from trackchain.params import FATIGUE_MEASURES, load_params
from trackchain.postproc.fatigue import element_damage, signed_measure
from trackchain.postproc.kernels import element_peaks_and_damage, element_rows

SN = load_params().fatigue


def _histories(seed: int, n_t: int = 3000, ne: int = 7) -> np.ndarray:
    """Random stress histories (n_t, ne, 6) Pa: a mean, slow and fast parts, plateaus."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n_t)[:, None, None]
    s = (rng.normal(0, 80e6, (1, ne, 6)) + rng.normal(0, 150e6, (1, ne, 6))
         * np.sin(2 * np.pi * rng.uniform(1, 5, (1, ne, 6)) * t)
         + rng.normal(0, 40e6, (n_t, ne, 6)))
    s[100:140] = s[100]  # a plateau
    return s


@pytest.mark.parametrize("measure", FATIGUE_MEASURES)
@pytest.mark.parametrize("correction", ["goodman", "none"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_count_equals_the_rainflow_package(measure, correction, seed):
    sn = dataclasses.replace(SN, measure=measure, mean_stress_correction=correction)
    s = _histories(seed)
    ref = element_damage(s, sn)
    peak, res = element_peaks_and_damage(element_rows(s), sn)
    for j, name in enumerate(("damage", "damage_no_cutoff", "peak_amplitude",
                              "damaging_cycles")):
        want = getattr(ref, name)
        assert want.max() > 0, name  # the histories do damage: the check can fail
        np.testing.assert_allclose(res[:, j], want, rtol=1e-12, atol=0, err_msg=name)
    np.testing.assert_allclose(peak, von_mises(s).max(0), rtol=1e-14)


@pytest.mark.parametrize("measure", FATIGUE_MEASURES)
def test_counted_scalar_of_each_state(measure):
    """The counted scalar's value and sign (the sign rule without eigenvalues) against
    numpy's closed form, on random tensors and on the edges: hydrostatic, uniaxial tension
    and compression, pure shear, plane states. Each tensor is an element whose history goes
    from zero to it: one half cycle of range |x| and mean x / 2, whose Goodman amplitude
    tells the sign of x."""
    rng = np.random.default_rng(5)
    s = rng.normal(0, 1e8, (4000, 6))
    s[:500, 3:] = 0
    s[500:510] = [1e8, 1e8, 1e8, 0, 0, 0]
    s[510:520] = [-1e8, -1e8, -1e8, 0, 0, 0]
    s[520:530] = [-1e8, 0, 0, 0, 0, 0]
    s[530:540] = [1e8, 0, 0, 0, 0, 0]
    s[540:550] = [1e6, 0, 0, 1e8, 0, 0]  # near pure shear (at pure shear s1 + s3 = 0: a tie
    # that either sign resolves, by rounding, in both implementations)
    hist = np.stack([np.zeros_like(s), s])  # (2, n, 6)
    sn = dataclasses.replace(SN, measure=measure, cutoff_amplitude=0.0,
                             mean_stress_correction="goodman")
    x = signed_measure(s, measure)
    assert (x < 0).sum() > 100 and (x > 0).sum() > 100  # both signs occur
    _, res = element_peaks_and_damage(element_rows(hist), sn)
    np.testing.assert_allclose(res[:, 2], element_damage(hist, sn).peak_amplitude,
                               rtol=1e-12)
