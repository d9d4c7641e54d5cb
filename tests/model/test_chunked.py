"""The vehicle run in chunks (trackchain.model.chunked): a checkpoint put into a new run of
the same parameters goes on exactly as the first run did (both pin models, soil with its
memory); the chunks' samples are those of one run (every step once, the last at t_end);
what it cannot checkpoint is refused.

References: the same chunked run without the checkpoint; trackchain.model.simulate.run for
the samples' times and the first chunk (the same solve until the first restart)."""

import pickle

import numpy as np
import pytest

from trackchain.model.chunked import ChunkedRun
from trackchain.model.simulate import run
from trackchain.params import ParameterError, load_params, with_changes

P = with_changes(load_params(), simulation__t_end=0.02, simulation__record_links="")


def _go(params, chunk: int, restore_after: int | None = None):
    a = ChunkedRun(params, chunk)
    out = []
    while not a.finished:
        out.append(a.next_chunk())
        if restore_after is not None and len(out) == restore_after:
            cp = pickle.loads(pickle.dumps(a.checkpoint()))
            a = ChunkedRun(params, chunk)
            a.restore(cp)
    return out, a


@pytest.mark.parametrize("case", ["revolute", "bushing", "soil"])
def test_a_restored_checkpoint_goes_on_as_the_run_did(case):
    params = {"revolute": P, "bushing": with_changes(P, pins__model="bushing"),
              "soil": with_changes(P, terrain__kind="soil")}[case]
    a, ra = _go(params, 30)
    b, rb = _go(params, 30, restore_after=1)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.compact, y.compact)
        np.testing.assert_array_equal(x.chassis, y.chassis)
    qa = ra.r.mbs.systemData.GetODE2Coordinates()
    np.testing.assert_array_equal(qa, rb.r.mbs.systemData.GetODE2Coordinates())
    if case == "soil":
        np.testing.assert_array_equal(ra.r.contact.ground.z_max, rb.r.contact.ground.z_max)
        assert ra.r.contact.ground.z_max.max() > 0  # the soil was pressed: the check can fail
    assert np.abs(a[-1].compact).max() > 1e3  # loads: the check can fail


def test_the_chunks_sample_every_step_once_as_one_run():
    out, r = _go(P, 30)
    t = np.concatenate([c.time for c in out])
    rec = run(P, progress=False).record
    np.testing.assert_allclose(t, rec.every_step_loads.time, rtol=0, atol=1e-12)
    # the first chunk is the same solve as the one run's first steps
    np.testing.assert_array_equal(out[0].compact, rec.every_step_loads.components[..., :30])
    assert r.done == r.steps and r.ok


@pytest.mark.parametrize("changes, words", [
    ({"links__model": "ffrf"}, "ffrf"),
    ({"simulation__contact_coupling": "implicit"}, "lagged"),
])
def test_what_a_checkpoint_cannot_hold_is_refused(changes, words):
    with pytest.raises(ParameterError, match=words):
        ChunkedRun(with_changes(P, **changes), 10)


def test_a_checkpoint_of_another_run_length_is_refused():
    a = ChunkedRun(P, 40)
    cp = a.checkpoint()
    b = ChunkedRun(with_changes(P, simulation__t_end=0.03), 40)
    with pytest.raises(ParameterError, match="checkpoint"):
        b.restore(cp)
