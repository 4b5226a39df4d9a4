"""prob-mu's own picture, drawn through the ``vvbench_plot_result`` hook from a ``prob-boxes`` certificate."""

import math

import pytest
from matplotlib.colors import to_rgba

from vvbench import Parameter, Result
from vvbench_plugins.probmu.plot import COLOURS, boxes_figure, most_split
from vvbench_plugins.probmu import vvbench_plot_result

PNG = b"\x89PNG\r\n\x1a\n"


class Toy:
    """Two parameters: an angle ``phi`` (rad, shown in deg) and a gain ``k`` without display metadata."""

    id = "toy"
    parameters = (Parameter("phi", 0.0, -math.pi, math.pi, "rad", display_unit="deg", display_scale=180 / math.pi),
                  Parameter("k", 1.0, 0.0, 2.0))


# the 4 leaves of splitting phi at 0, then its upper half at pi/2 and the lower half along k at 1
# (splits along phi 1 + 1 + 2 + 2, along k 1 + 1 + 0 + 0: the default projection is (phi, k))
BOXES = [[[-math.pi, 0.0], [0.0, 1.0], "good"], [[-math.pi, 1.0], [0.0, 2.0], "undecided"],
         [[0.0, 0.0], [math.pi / 2, 2.0], "bad"], [[math.pi / 2, 0.0], [math.pi, 2.0], "good"]]
CERT = {"kind": "prob-boxes", "version": 1, "parameters": ["phi", "k"], "ranges": [[-math.pi, math.pi], [0.0, 2.0]],
        "boxes": BOXES, "history": [[0.0, 0.0, 1.0, 1], [0.5, 0.25, 0.5, 3], [1.0, 0.25, 0.5, 4]]}


def test_the_hook_draws_a_png_of_a_prob_mu_result(tmp_path):
    r = Result(certificate=CERT)
    path = vvbench_plot_result(problem=Toy(), analyzer="prob-mu", result=r, path=tmp_path / "boxes.png")
    assert path == tmp_path / "boxes.png"
    assert path.read_bytes()[:8] == PNG and path.stat().st_size > 1000


def test_the_hook_leaves_other_results_alone(tmp_path):
    target = tmp_path / "x.png"
    assert vvbench_plot_result(problem=Toy(), analyzer="montecarlo", result=Result(certificate=CERT),
                               path=target) is None
    assert vvbench_plot_result(problem=Toy(), analyzer="prob-mu", result=Result(), path=target) is None
    assert vvbench_plot_result(problem=Toy(), analyzer="prob-mu", result=Result(certificate={"kind": "dg-boxes"}),
                               path=target) is None
    assert not target.exists()


def test_the_axes_come_from_the_parameter_metadata():
    assert most_split(CERT) == ("phi", "k")
    fig = boxes_figure(CERT, Toy.parameters)
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("phi [deg]", "k")
    assert ax.get_xlim() == pytest.approx((-180.0, 180.0), rel=1e-14) and ax.get_ylim() == (0.0, 2.0)
    # one rectangle per leaf, in degrees along phi; undecided drawn last (over the others)
    got = sorted((round(p.get_x(), 9), round(p.get_y(), 9), round(p.get_width(), 9), p.get_facecolor()[:3])
                 for p in ax.patches)
    want = sorted((round(math.degrees(lo[0]), 9), lo[1], round(math.degrees(hi[0] - lo[0]), 9),
                   to_rgba(COLOURS[s])[:3]) for lo, hi, s in BOXES)
    assert got == want
    assert ax.patches[-1].get_facecolor()[:3] == to_rgba(COLOURS["undecided"])[:3]
    # without the problem's metadata the physical values, labelled by name
    bare = boxes_figure(CERT).axes[0]
    assert bare.get_xlabel() == "phi" and bare.get_xlim() == pytest.approx((-math.pi, math.pi), rel=1e-14)


def test_a_projection_on_an_unknown_parameter_is_refused():
    expected = r"parameter 'theta' is not in the certificate; expected one of \['phi', 'k'\]"
    with pytest.raises(ValueError, match=expected):
        boxes_figure(CERT, Toy.parameters, params=("theta",))
    with pytest.raises(ValueError, match=r"need a prob-mu Result or its 'prob-boxes' certificate, got 'dg-boxes'"):
        boxes_figure({"kind": "dg-boxes"})
