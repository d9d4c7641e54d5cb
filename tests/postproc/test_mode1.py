"""The paper's "mode 1 (torsion) is hardly excited by the sprocket" (its Fig. 23).

Reference: symmetry. Mode 1 twists the link about its long axis z, antisymmetric across the
link's mid-plane z = 0; a load symmetric across that plane does no work on it. The sprocket
acts on the bushing at z = 0 in the x-y plane, so its mode-1 modal force is zero to
round-off; while the two chains are still mirror images of each other (before the chaotic
impact dynamics have amplified round-off into a left-right asymmetry, which takes about
0.8 s at 20-35 /s), the whole load on the link is symmetric too. Here link 50 meets the
sprocket at 0.4 s instead of the paper's 1.2 s, before that happens.
"""

import numpy as np
import pytest

from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.postproc.pipeline import postprocess_link


@pytest.fixture(scope="module")
def early_engagement():
    p = with_changes(load_params(), track__reference_sprocket_time=0.4)
    post = postprocess_link(run(p, t_end=0.5, progress=False).record, 50, 2)
    assert post.forcing == "every_step"
    return post


def test_the_sprocket_does_not_excite_mode_1(early_engagement):
    q = early_engagement.modal_forces["contact_sprocket"]
    assert np.abs(q[:, 1]).max() > 100  # the engagement loads mode 2 (bending)
    assert np.abs(q[:, 0]).max() < 1e-9 * np.abs(q[:, 1]).max()


def test_while_the_chains_are_symmetric_mode_1_is_hardly_excited(early_engagement):
    post = early_engagement
    q = sum(post.modal_forces[g] for g in ("contact", "joints", "gravity", "inertia",
                                           "centrifugal"))
    on = np.abs(post.modal_forces["contact_sprocket"][:, 1]) > 0  # during the engagement
    assert on.sum() > 100
    ratio = np.abs(q[on, 0]).max() / np.abs(q[on, 1]).max()
    print(f"mode 1 / mode 2 modal force at the engagement: {ratio:.2e}")
    assert ratio < 1e-3
