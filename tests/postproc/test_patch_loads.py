"""The contact points' record: the compiled step (kernels.patch_step, what a run records)
equals the numpy definition (patch_loads.patch_record) on random states; one contact a rail
has no spread, two have half their distance."""

import numpy as np

from trackchain.kinematics import rotation_from_ep
from trackchain.postproc.kernels import patch_step
from trackchain.postproc.patch_loads import PATCH_NAMES, patch_record, rail_contacts


def test_the_compiled_step_is_the_numpy_record():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(30, 7))
    rows = np.array([4, 7, 11, 2, 29])
    gpt = rng.normal(0, 1e3, (5, 9, 3))
    rails = np.zeros((5, 2, 6))
    fn, x = rng.uniform(1e3, 2e4, (5, 2)), rng.uniform(-0.1, 0.1, (5, 2))
    rails[..., 0], rails[..., 1], rails[..., 2] = fn, fn * x, fn * x * x
    rails[..., 3:] = rng.normal(0, 1e4, (5, 2, 3))
    rails[2, 1] = 0.0  # a rail without contact
    out, ref = np.zeros((5, len(PATCH_NAMES))), np.zeros((5, len(PATCH_NAMES)))
    patch_step(q, rows, gpt, rails, out)
    patch_record(rotation_from_ep(q[rows, 3:]), gpt, rails, ref)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    xs, spread, F = rail_contacts(ref)
    np.testing.assert_allclose(xs[rails[..., 0] > 0], x[rails[..., 0] > 0], atol=1e-15)
    assert np.all(spread < 1e-6) and xs[2, 1] == 0 and not F[2, 1].any()


def test_two_wheels_on_a_rail_have_half_their_distance_as_spread():
    rails = np.zeros((1, 2, 6))
    for xk in (-0.05, 0.03):  # two equal contacts
        rails[0, 0, :3] += [1e4, 1e4 * xk, 1e4 * xk * xk]
    out = np.zeros((1, len(PATCH_NAMES)))
    patch_record(np.eye(3)[None], np.zeros((1, 9, 3)), rails, out)
    x, spread, _ = rail_contacts(out)
    assert np.isclose(x[0, 0], -0.01) and np.isclose(spread[0, 0], 0.04)
