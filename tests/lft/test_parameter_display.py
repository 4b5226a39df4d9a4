"""The display metadata of a Parameter: unit, scale, label; kept by restrict and replace; validated."""

import math
from dataclasses import replace

import pytest

import vvbench
from vvbench.lft import Parameter


def test_the_benchmark_angle_is_shown_in_degrees():
    theta = vvbench.problem("req2/grid72@optimal").parameters[-1]
    assert theta.name == "theta" and theta.unit == "rad" and theta.label == "theta [deg]"
    assert theta.display(math.pi / 4) == pytest.approx(45.0, rel=1e-15)
    assert list(theta.display([-math.pi, math.pi])) == pytest.approx([-180.0, 180.0], rel=1e-15)
    # a quantity without display metadata is shown as it is, in its own unit
    mass = vvbench.problem("req2/grid72@optimal").parameters[0]
    assert mass.label == "mB [kg]" and mass.display(1000.0) == 1000.0
    assert Parameter("k", 0.0, -1.0, 1.0).label == "k"


def test_restrict_and_replace_keep_the_display_metadata_and_it_hashes():
    a = Parameter("a", 0.0, -math.pi, math.pi, "rad", "tan4", display_unit="deg", display_scale=180 / math.pi)
    sub, _, _ = a.restrict(0.0, 1.0)
    assert (sub.display_unit, sub.display_scale, sub.label) == ("deg", 180 / math.pi, "a [deg]")
    assert replace(a, nominal=0.5).label == "a [deg]"
    assert a.with_repetitions(3).display(1.0) == a.display(1.0)
    same = Parameter("a", 0.0, -math.pi, math.pi, "rad", "tan4", display_unit="deg", display_scale=180 / math.pi)
    assert hash(a) == hash(same) and a == same and a != replace(a, display_unit="grad", display_scale=200 / math.pi)
    with pytest.raises(AttributeError):
        a.display_scale = 2.0  # frozen


@pytest.mark.parametrize("scale", [0.0, -1.0, math.inf, math.nan, "2", True])
def test_a_bad_display_scale_is_refused_in_one_line(scale):
    with pytest.raises(ValueError, match=r"parameter 'a': display_scale .* must be a finite positive number") as e:
        Parameter("a", 0.0, -1.0, 1.0, "rad", display_unit="deg", display_scale=scale)
    assert "\n" not in str(e.value)


def test_a_scale_without_a_display_unit_or_a_unit_that_is_no_string_is_refused():
    with pytest.raises(ValueError, match=r"parameter 'a': display_scale 1000.0 needs a display_unit"):
        Parameter("a", 0.0, -1.0, 1.0, "m", display_scale=1000.0)
    with pytest.raises(ValueError, match=r"parameter 'a': display_unit 3 must be a str"):
        Parameter("a", 0.0, -1.0, 1.0, "m", display_unit=3)
    # a new unit at scale 1 is allowed: the same numbers under another name (rad/s shown as "rad s^-1")
    assert Parameter("a", 0.0, -1.0, 1.0, "rad/s", display_unit="rad s^-1").label == "a [rad s^-1]"
