"""The compiled body states (model/contact/state_kernel.py) against the numpy reference they replace
(coupling.predict_positions, kinematics.rotation_from_ep and omega_global): bit for bit, on
random coordinates and on a short vehicle run."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.kinematics import omega_global, rotation_from_ep
from trackchain.model.contact.state_kernel import body_states
from trackchain.model.coupling import Runner, predict_positions
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 2.5e-4, 1e-3]))
def test_states_are_the_numpy_ones_bit_for_bit(seed, h):
    rng = np.random.default_rng(seed)
    q, qt, qtt = rng.normal(size=(3, 105, 7)) * np.array([1.0, 1.0, 100.0])[:, None, None]
    qq = predict_positions(q, qt, qtt, h) if h else q
    ref = (qq[:, :3], rotation_from_ep(qq[:, 3:]), qt[:, :3], omega_global(qq[:, 3:],
                                                                          qt[:, 3:]))
    for a, b in zip(ref, body_states(q, qt, qtt, h)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_runner_states_use_the_backend(backend):
    r = Runner(load_params(), backend=backend)
    s = r.body_states(2.5e-4)
    q, qt, qtt = r.current_coordinates()
    qq = predict_positions(q, qt, qtt, 2.5e-4)
    np.testing.assert_array_equal(s.A, rotation_from_ep(qq[:, 3:]))
    np.testing.assert_array_equal(s.R, qq[:, :3])


def test_a_short_run_is_bit_identical_with_either_state_path(monkeypatch):
    """With the numba contact, the compiled states change nothing: the run equals one whose
    states come from numpy (the contact kernel kept)."""
    p = with_changes(load_params(), simulation__contact_backend="numba",
                     simulation__record_links="")
    a = run(p, t_end=0.02, progress=False).record
    import trackchain.model.contact.state_kernel as sk

    def numpy_states(q, qt, qtt, h):
        qq = predict_positions(q, qt, qtt, h) if h else q
        return (qq[:, :3], rotation_from_ep(qq[:, 3:]), qt[:, :3],
                omega_global(qq[:, 3:], qt[:, 3:]))

    monkeypatch.setattr(sk, "body_states", numpy_states)
    b = run(p, t_end=0.02, progress=False).record
    np.testing.assert_array_equal(a.bodies.position, b.bodies.position)
    np.testing.assert_array_equal(a.contact.force_global, b.contact.force_global)
