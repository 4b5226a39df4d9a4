"""The initial tuning of the controller."""

import numpy as np

from vvbench.benchmark import Gains, initial_tuning


def test_initial_tuning_is_the_papers():
    g = initial_tuning()
    ref = Gains.named("initial")
    np.testing.assert_allclose(g.Kp, ref.Kp, rtol=1e-4)
    np.testing.assert_allclose([g.Kv[0], g.Kv[2]], [ref.Kv[0], ref.Kv[2]], rtol=1e-4)
    np.testing.assert_allclose([g.w[0], g.w[2]], [ref.w[0], ref.w[2]], rtol=1e-4)
