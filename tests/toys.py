"""Problems with closed-form answers (a worst case, a probability of violation), for the tests of analyses."""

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


class HighPassToy:
    """``(k s + 1) / (s + 1)``, ``k`` in [0.5, 3]: biproper, its gain rising with frequency for ``k > 1``.

    ``|G(jw)|^2 = (k^2 w^2 + 1) / (w^2 + 1)`` is monotone in ``w``, so the band
    norm on [0, 12] is its value at ``w = 12``, and for a bound ``b > 1`` the
    requirement fails iff ``k > k* = sqrt((145 b^2 - 1) / 144)``:
    ``P(violation) = (3 - k*) / 2.5`` (uniform).  A band cover of a box near
    ``k*`` passes the low frequencies and meets the bound at the band's top.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "high-pass-toy"

    def __init__(self, bound):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("k", 1.0, 0.5, 3.0)
        k = LFR.parameter(self.param)
        self.lft = k + (LFR.constant([[1.0]]) - k) @ plant
        self.parameters = (self.param,)
        self.parameter_names = ("k",)

    def denormalize(self, d):
        return [{"k": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        k = np.sqrt((145 * self.bound**2 - 1) / 144)
        return (self.param.high - k) / (self.param.high - self.param.low)


class MimoToy:
    """``R diag((s + k1) / (s + 1), (s + k2) / (s + 1)) R^T``, ``R`` a 30-degree rotation, ``k1, k2``
    uniform in [0.5, 3]: 2x2 and biproper.

    Its singular values are the two diagonal gains (``R`` is orthogonal); on the
    band [0, 12] a gain with ``k > 1`` peaks at ``w = 0`` with value ``k``, one
    with ``k < 1`` stays below 1.  With a bound ``b > 1`` the requirement fails
    iff ``max(k1, k2) > b``: ``P = 1 - ((b - 0.5) / 2.5)^2``.  ``sigma_min`` is
    below the bound wherever one ``k`` is, so violations need a proof of
    ``sigma_max`` (a direction), not of ``sigma_min``.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "mimo-toy"

    def __init__(self, bound):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.parameters = (Parameter("k1", 1.0, 0.5, 3.0), Parameter("k2", 1.0, 0.5, 3.0))
        self.parameter_names = ("k1", "k2")
        c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
        R = np.array([[c, -s], [s, c]])
        diag = None
        for j, p in enumerate(self.parameters):
            e = np.zeros((2, 1))
            e[j] = 1.0
            gain = LFR.constant([[1.0]]) + (LFR.parameter(p) - 1.0) @ plant
            term = LFR.constant(R @ e) @ gain @ LFR.constant((R @ e).T)
            diag = term if diag is None else diag + term
        self.lft = diag

    def denormalize(self, d):
        return [{p.name: float(p.denormalize(x[j])) for j, p in enumerate(self.parameters)}
                for x in np.atleast_2d(d)]

    def truth(self):
        p = self.parameters[0]
        return 1.0 - ((self.bound - p.low) / (p.high - p.low)) ** 2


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


class UnstableLowGainToy:
    """``1 / (s + c)``, ``c`` uniform in ``[-2, 2]``, on the band ``[1, 12]`` rad/s, bound 1.5.

    A stable point (``c > 0``) peaks at the band's lower end with ``1 / sqrt(1 + c^2) < 1``,
    within the bound; an unstable one (``c < 0``) violates the requirement, though its frequency
    response on the band is just as small: ``P(violation) = P(c < 0) = 1/2``.  Points whose
    values test no stability look satisfying there, and only a stability proof that tests a
    point of its box tells them apart.
    """

    norm, band, fixed, is_family, members, id, bound = "hinf", (1.0, 12.0), {}, False, (), "unstable-low-gain-toy", 1.5

    def __init__(self):
        self.param = Parameter("c", 0.0, -2.0, 2.0)
        integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.lft = integ.feedback(LFR.parameter(self.param))
        self.parameters = (self.param,)
        self.parameter_names = ("c",)

    def denormalize(self, d):
        return [{"c": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        return 0.5


class ResonantToy:
    """``k / (s^2 + 2 zeta wn s + wn^2)`` with ``k`` in [1, 2], ``zeta`` in [0.05, 0.2], ``wn = 2``.

    Resonant peak ``k / (wn^2 2 zeta sqrt(1 - zeta^2))`` at ``wn sqrt(1 - 2 zeta^2)``
    (Ogata, *Modern Control Engineering*, 5th ed., sec. 8-2): the worst case is the
    corner ``k = 2``, ``zeta = 0.05``, inside the band [0, 12].
    """

    norm, band, fixed, is_family, members, id, bound = "hinf", (0.0, 12.0), {}, False, (), "toy", None

    def __init__(self):
        k, z = Parameter("k", 1.5, 1.0, 2.0), Parameter("zeta", 0.1, 0.05, 0.2)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])  # integrator 1/s
        # x'' = -4 x - 4 zeta x' + k u as two integrators closed through the parameters
        inner = s.feedback(LFR.parameter(z) * 4.0)
        self.lft = LFR.parameter(k) @ (s @ inner).feedback(LFR.from_statespace(A=np.zeros((0, 0)),
                                                                              B=np.zeros((0, 1)),
                                                                              C=np.zeros((1, 0)),
                                                                              D=[[4.0]]))
        self.parameters = (k, z)
        self.parameter_names = ("k", "zeta")

    def denormalize(self, d):
        return [{p.name: float(p.denormalize(x)) for p, x in zip(self.parameters, row)}
                for row in np.atleast_2d(d)]


class DampedModeToy:
    """``1 / (s^2 + 2 zeta wn s + wn^2)``, ``zeta = 0.005``, the mode's frequency ``wn`` in [1.8, 2.2].

    A lightly damped mode whose frequency moves with the parameter, as the
    benchmark's solar-array modes: the resonant peak ``1 / (wn^2 2 zeta
    sqrt(1 - zeta^2))`` (Ogata, *Modern Control Engineering*, 5th ed., sec.
    8-2) is largest at ``wn = 1.8``: the worst-case gain on [0, 12] is
    ``1 / (3.24 * 0.01 * sqrt(1 - 0.005^2)) = 30.8646``.
    """

    norm, band, fixed, is_family, members, id, bound = "hinf", (0.0, 12.0), {}, False, (), "damped-toy", None
    zeta = 0.005

    def __init__(self):
        wn = Parameter("wn", 2.0, 1.8, 2.2)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])  # integrator 1/s
        W = LFR.parameter(wn)
        self.lft = (s @ s.feedback(W * (2 * self.zeta))).feedback(W @ W)
        self.parameters = (wn,)
        self.parameter_names = ("wn",)

    def truth(self):
        return 1 / (1.8 ** 2 * 2 * self.zeta * np.sqrt(1 - self.zeta ** 2))


class MovingPeakToy:
    """``1 + 2 (b - zeta) wn s / (s^2 + 2 zeta wn s + wn^2)``, ``zeta = 0.05``, ``wn`` uniform in
    [1.8, 2.2] and ``b`` in [0.1, 0.5]: biproper, its peak moving with ``wn``.

    It is ``(s^2 + 2 b wn s + wn^2) / (s^2 + 2 zeta wn s + wn^2)``, and with
    ``x = (wn^2 - w^2)^2``, ``y = 4 wn^2 w^2`` its squared gain is ``(x + b^2 y)
    / (x + zeta^2 y) <= b^2 / zeta^2``, with equality at ``w = wn`` only: the
    band norm on [0, 12] is ``b / zeta`` exactly (``b > zeta``).  With the bound
    ``c`` the requirement fails iff ``b > c zeta``: ``P = (0.5 - c zeta) / 0.4``.
    At one frequency the gain falls off within about ``2 zeta wn = 0.2`` rad/s
    of ``wn``, so no single frequency shows a violation over the whole range
    of ``wn``.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "moving-peak-toy"
    zeta = 0.05

    def __init__(self, bound):
        self.bound = bound
        wn, b = Parameter("wn", 2.0, 1.8, 2.2), Parameter("b", 0.3, 0.1, 0.5)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])  # integrator 1/s
        W = LFR.parameter(wn)
        # the velocity of x'' + 2 zeta wn x' + wn^2 x = u: s / (s^2 + 2 zeta wn s + wn^2)
        velocity = s.feedback(W * (2 * self.zeta)).feedback(W @ W @ s)
        self.lft = LFR.constant([[1.0]]) + ((LFR.parameter(b) - self.zeta) * 2.0) @ W @ velocity
        by_name = {"wn": wn, "b": b}  # in the LFR's order of parameters, as a problem lists them
        self.parameters = tuple(by_name[n] for n, _ in self.lft.parameter_blocks)
        self.parameter_names = tuple(p.name for p in self.parameters)

    def denormalize(self, d):
        return [{p.name: float(p.denormalize(x)) for p, x in zip(self.parameters, row)}
                for row in np.atleast_2d(d)]

    def truth(self):
        return (0.5 - self.bound * self.zeta) / 0.4

    @classmethod
    def gain(cls, wn, b, w):
        """``|g(jw)|`` in closed form: ``sqrt((x + b^2 y) / (x + zeta^2 y))`` (the class docstring)."""
        x, y = (wn**2 - w**2) ** 2, 4.0 * wn**2 * w**2
        return np.sqrt((x + b**2 * y) / (x + cls.zeta**2 * y))


class MimoPeakToy:
    """``diag(g, 0.5)``, ``g`` the moving-peak gain of :class:`MovingPeakToy` (``wn`` in [1.8, 2.2],
    ``b`` in [0.1, 0.5]): 2x2, biproper, ``sigma_max = |g|`` wherever ``|g| > 0.5``, the peak
    moving with ``wn``, and ``sigma_min <= 0.5``, so a violation needs a direction's proof.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "mimo-peak-toy"

    def __init__(self, bound):
        self.bound = bound
        siso = MovingPeakToy(bound)
        e1, e2 = np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]])
        self.lft = LFR.constant(e1) @ siso.lft @ LFR.constant(e1.T) + LFR.constant(0.5 * e2 @ e2.T)
        self.parameters, self.parameter_names = siso.parameters, siso.parameter_names

    @staticmethod
    def gain(wn, b, w):
        """``|g(jw)|``, the top singular value where it exceeds 0.5: :meth:`MovingPeakToy.gain`."""
        return MovingPeakToy.gain(wn, b, w)


class _H2Evaluations:
    """What an H2 analysis reads of a toy problem besides its LFR: physical points and exact values."""

    def denormalize(self, d):
        return [{p.name: float(p.denormalize(x)) for p, x in zip(self.parameters, row)} for row in np.atleast_2d(d)]

    def freqresp(self, values, w):
        return self.lft.freqresp(values, w)

    def h2norm(self, values=None):
        from vvbench.numerics import h2_norm

        sys = self.lft.statespace(values or {})
        return float(h2_norm(sys.A, sys.B, sys.C))


class FirstOrderH2Toy(_H2Evaluations):
    """``b / (s + a)``, ``a`` in ``[a1, a2]``: the H2 norm ``b / sqrt(2 a)`` is largest at ``a = a1``.

    (``int_0^inf b^2 / (w^2 + a^2) dw / pi = b^2 / (2 a)``: Zhou, Doyle & Glover, 1996, sec. 4.4.)
    The worst case over the box is ``b / sqrt(2 a1)``; at every frequency
    the worst point is ``a1`` too, so the frequency-wise bound is exact.
    """

    norm, band, fixed, is_family, members, id, bound = "h2", None, {}, False, (), "h2-toy", None

    def __init__(self, b=2.0, a1=0.5, a2=2.0):
        self.b, self.a = b, Parameter("a", 0.5 * (a1 + a2), a1, a2)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.lft = b * s.feedback(LFR.parameter(self.a))
        self.parameters = (self.a,)
        self.parameter_names = ("a",)
        self.structure = self.lft.structure

    def truth(self):
        return self.b / np.sqrt(2 * self.a.low)


class FilteredFirstOrderH2Toy(_H2Evaluations):
    """``b / ((s + a)(s + 1))``, ``a`` in ``[a1, a2]``: the inputs reach the uncertain state only
    through the filter ``1 / (s + 1)``, as the storage bound of :mod:`vvbench.mu.h2_lmi` needs.

    ``||1 / ((s + p1)(s + p2))||_2^2 = 1 / (2 p1 p2 (p1 + p2))`` (the Lyapunov equation of the
    cascade, Zhou, Doyle & Glover, 1996, sec. 4.4), so the norm ``b / sqrt(2 a (1 + a))`` is
    largest at ``a = a1``.
    """

    norm, band, fixed, is_family, members, id, bound = "h2", None, {}, False, (), "filtered-h2-toy", None

    def __init__(self, b=2.0, a1=0.5, a2=2.0):
        inner = FirstOrderH2Toy(b, a1, a2)
        self.b, self.a = b, inner.a
        self.lft = inner.lft @ LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.parameters = (self.a,)
        self.parameter_names = ("a",)
        self.structure = self.lft.structure

    def truth(self, a=None):
        a = self.a.low if a is None else a
        return self.b / np.sqrt(2 * a * (1 + a))


class FilteredCubicH2Toy(_H2Evaluations):
    """``b / ((s + a^3)(s + 1))``, ``a`` in ``[a1, a2]``: :class:`FilteredFirstOrderH2Toy` with the
    pole at ``a^3``, realized as a product of three copies of ``a`` (a block repeated three times).

    Its parameter loop's ``D11`` is strictly upper triangular (well posed for every ``a``) but
    its norm exceeds 1 on ``[1, 3]`` (2.414): the small-gain test would not show the
    well-posedness that the storage bound proves.  The norm ``b / sqrt(2 c (1 + c))`` with ``c =
    a^3`` (the cascade's Lyapunov equation, as for :class:`FilteredFirstOrderH2Toy`) is largest at
    ``a = a1``: 1 for ``b = 2``, ``a1 = 1``.
    """

    norm, band, fixed, is_family, members, id, bound = "h2", None, {}, False, (), "filtered-cubic-h2-toy", None

    def __init__(self, b=2.0, a1=1.0, a2=3.0):
        self.b, self.a = b, Parameter("a", 0.5 * (a1 + a2), a1, a2)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        a = LFR.parameter(self.a)
        self.lft = (b * s.feedback(a * a * a)) @ LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.parameters = (self.a,)
        self.parameter_names = ("a",)
        self.structure = self.lft.structure

    def truth(self, a=None):
        c = (self.a.low if a is None else a) ** 3
        return self.b / np.sqrt(2 * c * (1 + c))


class IllPosedH2Toy(_H2Evaluations):
    """``b / ((s + f)(s + 1))`` with ``f = 1 + delta / (2 (1 - 2 delta))``, ``delta`` the normalized
    ``a`` in ``[-1, 1]``: the parameter loop (``D11 = 2``) is ill posed at ``delta = 1/2``, and
    ``f`` is negative (an unstable member) just above it, though the centre (``f = 1``) is stable."""

    norm, band, fixed, is_family, members, id, bound = "h2", None, {}, False, (), "ill-posed-h2-toy", None

    def __init__(self, b=2.0):
        self.b, self.a = b, Parameter("a", 0.0, -1.0, 1.0)
        s = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        d = LFR.normalized(self.a)
        f = 1.0 + 0.5 * (d * (1.0 - 2.0 * d).inv())
        self.lft = (b * s.feedback(f)) @ LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.parameters = (self.a,)
        self.parameter_names = ("a",)
        self.structure = self.lft.structure


class DampedModeH2Toy(_H2Evaluations, DampedModeToy):
    """``1 / (s^2 + 2 zeta wn s + wn^2)``, ``zeta = 0.02``, ``wn`` in [1.8, 2.2], as an H2 problem.

    Its squared H2 norm is ``1 / (4 zeta wn^3)`` (the variance of a second-order
    system driven by white noise: Zhou, Doyle & Glover, 1996, sec. 4.4, from
    the Lyapunov equation), largest at ``wn = 1.8``: ``sqrt(1 / (0.08 x
    5.832)) = 1.46385``.  The peaks of the members (width about ``2 zeta wn
    = 0.08``) are narrower than the sweep of the box (0.4), so the
    frequency-wise envelope is much larger than the worst member: the case
    that a branch and bound on ``wn`` has to close.
    """

    norm, id = "h2", "damped-h2-toy"
    zeta = 0.02

    def __init__(self):
        super().__init__()
        self.structure = self.lft.structure

    def truth(self):
        return float(np.sqrt(1 / (4 * self.zeta * 1.8**3)))


class FilteredDampedModeH2Toy(_H2Evaluations):
    """``1 / ((s^2 + 2 zeta wn s + wn^2)(s + 1))``, ``zeta = 0.02``, ``wn`` in [1.8, 2.2]: the damped
    mode of :class:`DampedModeH2Toy` behind the filter ``1 / (s + 1)`` (the structure the storage
    bound of :mod:`vvbench.mu.h2_lmi` needs).

    Its worst case is computed, not known in closed form: the exact norm (the Lyapunov equation,
    :meth:`h2norm`) on 401 values of ``wn``, largest at ``wn = 1.8`` (0.729969).
    """

    norm, band, fixed, is_family, members, id, bound = "h2", None, {}, False, (), "filtered-damped-h2-toy", None

    def __init__(self):
        inner = DampedModeH2Toy()
        self.lft = inner.lft @ LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.parameters = inner.parameters
        self.parameter_names = tuple(p.name for p in self.parameters)
        self.structure = self.lft.structure

    def truth(self):
        p = self.parameters[0]
        return max(self.h2norm({p.name: float(w)}) for w in np.linspace(p.low, p.high, 401))


def _plane_rotation(folded):
    """The plane rotation by ``theta`` as an LFR: on the circle (``'tan4'``, ``sigma I4``) or, folded,
    on ``[-pi/2, pi/2]`` (``'tan2'``, ``I2``); theta declares its period pi either way."""
    import math

    from vvbench.mechanics import rotation_lft

    if folded:
        theta = Parameter("theta", 0.0, -math.pi / 2, math.pi / 2, "rad", "tan2", period=math.pi)
    else:
        theta = Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4", period=math.pi)
    return rotation_lft((0.0, 0.0, 1.0), theta)[0:2, 0:2]


class RotatedH2Toy(_H2Evaluations):
    """``c' R(theta) diag(1 / (s + 1), 3 / (s + 3)) R(theta)'``, filtered by ``1 / (s + 5)^2`` on the
    input and ``1 / (s + 5)`` on the output; ``R`` the plane rotation by ``theta``, ``c`` the unit vector at 30 deg:
    period pi in ``theta`` (``R(theta + pi) = -R(theta)``), as the benchmark's arrays.

    ``c' R(theta)`` is the unit vector at ``30 deg - theta`` and the filters are scalar, so
    ``||G||_2^2 = cos(30 deg - theta)^2 n1^2 + sin(30 deg - theta)^2 n2^2`` with ``n1, n2`` the
    norms of the two filtered modes: the worst case is ``max(n1, n2)``, ``n2`` at theta = -60
    and 120 deg (:meth:`truth`: the Lyapunov equations of the two SISO cascades).

    On the whole circle ``theta`` is a ``'tan4'`` angle (``sigma I4`` per rotation, 8 in all); its
    folded form (``folded``) has ``theta`` on ``[-pi/2, pi/2]`` as a ``'tan2'`` angle (4 in all),
    the same set of systems.  The filters give ``C1 B2 = 0`` and no feedthrough (the storage route).
    """

    norm, band, fixed, is_family, members, bound = "h2", None, {}, False, (), None

    def __init__(self, folded=False):
        R = _plane_rotation(folded)
        modes = LFR.from_statespace(A=np.diag([-1.0, -3.0]), B=np.diag([1.0, 3.0]), C=np.eye(2), D=np.zeros((2, 2)))
        one = LFR.from_statespace(A=-5.0 * np.eye(2), B=np.eye(2), C=np.eye(2), D=np.zeros((2, 2)))
        filt = one @ one
        out = LFR.from_statespace(A=[[-5.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        c = [[np.cos(np.pi / 6), np.sin(np.pi / 6)]]
        self.lft = out @ LFR.constant(c) @ R @ modes @ R.T @ filt
        self.parameters = tuple(self.lft.parameters)
        self.parameter_names = ("theta",)
        self.structure = self.lft.structure
        self.id = "rotated-h2-toy" + ("#folded" if folded else "")
        self.folded = None if folded else RotatedH2Toy(folded=True)

    def truth(self):
        import scipy.linalg

        def norm(k, a):  # k / ((s + a)(s + 5)^3), by its controllability Gramian
            A = np.diag([-a, -5.0, -5.0, -5.0]) + np.diag([1.0, 1.0, 1.0], -1)
            B, C = np.array([[k], [0.0], [0.0], [0.0]]), np.array([[0.0, 0.0, 0.0, 1.0]])
            W = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
            return float(np.sqrt((C @ W @ C.T)[0, 0]))

        return max(norm(1.0, 1.0), norm(3.0, 3.0))


class RotatedGainToy:
    """``e1' R(theta) diag(1, 3) R(theta)' e1 / (s + 1)``, ``R`` the plane rotation by ``theta``,
    uniform on the circle: period pi, with a folded form (``folded``: theta on ``[-pi/2, pi/2]``
    as a ``'tan2'`` angle, 4 channels instead of 8) as :class:`RotatedH2Toy`.

    The band norm on [0, 12] is the DC gain ``cos^2 + 3 sin^2 = 1 + 2 sin(theta)^2``; with the
    bound 2 the requirement fails where ``sin(theta)^2 > 1/2``, on half the circle: ``P = 1/2``.
    """

    norm, band, fixed, is_family, members, bound = "hinf", (0.0, 12.0), {}, False, (), 2.0

    def __init__(self, folded=False):
        R = _plane_rotation(folded)
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        e1 = LFR.constant([[1.0], [0.0]])
        self.lft = e1.T @ R @ LFR.constant(np.diag([1.0, 3.0])) @ R.T @ e1 @ plant
        self.parameters = tuple(self.lft.parameters)
        self.parameter_names = ("theta",)
        self.id = "rotated-gain-toy" + ("#folded" if folded else "")
        self.folded = None if folded else RotatedGainToy(folded=True)

    def denormalize(self, d):
        return [{"theta": float(self.parameters[0].denormalize(x[0]))} for x in np.atleast_2d(d)]

    def freqresp(self, values, w):
        return self.lft.freqresp(values, w)

    def truth(self):
        return 0.5
