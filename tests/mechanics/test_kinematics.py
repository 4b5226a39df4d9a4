"""Rigid-body kinematics: the cross-product matrix and the transport of twists."""

import numpy as np

from vvbench.mechanics import skew, tau


def test_skew_is_the_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), rtol=1e-15)


def test_tau_composes_and_transports():
    a, b = np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.5, 2.0])
    np.testing.assert_allclose(tau(a) @ tau(b), tau(a + b), atol=1e-15)
    # rigid motion of one body: v_P = v_Q + w x (P - Q), and w is the same at P and Q
    r = b  # r = P - Q
    vq, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 2.0])
    out = tau(r) @ np.concatenate([vq, w])
    np.testing.assert_allclose(out, np.concatenate([vq + np.cross(w, r), w]), atol=1e-15)
