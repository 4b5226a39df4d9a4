"""Problems with a closed-form probability of violation, for the tests of probabilistic analyses."""

import numpy as np

from vvbench import LFR, Parameter


class BiproperToy:
    """``(s + k) / (s + 1)``, ``k`` in [0.5, 3]: band norm on [0, 12] is ``max(k, ~1)``, biproper.

    For a bound ``b > 1``, ``P(violation) = P(k > b) = (3 - b) / 2.5`` (uniform).
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "toy"

    def __init__(self, bound):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("k", 1.0, 0.5, 3.0)
        self.lft = LFR.constant([[1.0]]) + (LFR.parameter(self.param) - 1.0) @ plant
        self.parameters = (self.param,)
        self.parameter_names = ("k",)

    def denormalize(self, d):
        return [{"k": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        return (self.param.high - self.bound) / (self.param.high - self.param.low)


class FeedbackToy:
    """``k / (s + 1 - k)`` (``1 / (s + 1)`` in positive feedback with the gain ``k``), ``k`` uniform.

    The pole ``k - 1`` crosses into the right half-plane at ``k = 1``; the band
    norm of a stable point is its DC gain ``k / (1 - k)`` (``k >= 0``), so with
    the bound ``b`` the requirement fails for ``k > b / (1 + b)`` (unstable
    points included): ``P = (high - b / (1 + b)) / (high - low)``.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "feedback-toy"

    def __init__(self, bound, low=-0.5, high=1.5, period=None):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("k", 0.0, low, high, period=period)
        self.lft = (LFR.parameter(self.param) @ plant).feedback(sign=1.0)
        self.parameters = (self.param,)
        self.parameter_names = ("k",)

    def denormalize(self, d):
        return [{"k": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        t = self.bound / (1 + self.bound)
        return (self.param.high - t) / (self.param.high - self.param.low)
