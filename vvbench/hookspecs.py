"""The plugin API of vvbench: every hook a plugin may implement.

A plugin is a module (or any object) with functions marked ``@hookimpl``,
registered through the ``vvbench`` entry-point group::

    [project.entry-points.vvbench]
    my = "my_package.module"

The analyzers shipped with vvbench (``plugins/vvbench_plugins``) register
through this same group, so the host treats its own methods exactly as it
treats anyone's (the pytest/pluggy model).  Extra plugin modules can also be
named with the ``VVBENCH_PLUGINS`` environment variable (comma separated) or
``vvbench -p MODULE``, which is how a plugin under development or a test
suite's analyzers join a campaign without being installed.
"""

from __future__ import annotations

import pluggy

#: Project name of the hooks; entry-point group of the plugins.
PROJECT = "vvbench"

hookspec = pluggy.HookspecMarker(PROJECT)
#: Marker for a plugin's hook implementations (``from vvbench import hookimpl``).
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def vvbench_analyzers():
    """Return the analyzer classes this plugin provides.

    Returns
    -------
    list of type
        Subclasses of :class:`vvbench.Analyzer`, each with a unique
        ``name``.  A class that breaks the contract (not a subclass, no name,
        a name already taken) is reported by ``vvbench list`` and skipped;
        the plugin's other classes and the other plugins still load.
    """


@hookspec(firstresult=True)
def vvbench_check_certificate(problem, result, full):
    """Check the certificate of an upper bound; the extension point for checkers.

    Called by the harness, in an isolated process for each checker, for
    every result (and every per-member result) that carries both an
    ``upper_bound`` and a ``certificate``.  A checker recognises the
    certificates it knows, typically by ``result.certificate["kind"]`` (for
    instance D-G scalings of a mu upper bound, checked by an LMI feasibility
    test at each frequency), and returns ``None`` for the others.  Every
    checker is asked, and a certificate counts as certified only when every
    checker that knows its kind accepts it; two checkers written apart (for
    the D-G kinds ``dgcheck`` and ``dg-validate``) must agree.  Checkers
    should be independent of the analyzer that produced the certificate: a
    method does not certify itself.  (``firstresult`` applies only to a
    direct call of the hook: the harness calls each implementation.)

    A ``"folded"`` certificate (a certificate about the problem on one
    period, :class:`vvbench.certificates.Folded`) never reaches a checker as
    such: the harness checks the fold itself
    (:func:`vvbench.harness.certificates.check_fold`) and asks the checkers
    about the folded problem and the certificate inside.

    Parameters
    ----------
    problem : vvbench problem
        The problem (a member problem for a per-member result).
    result : vvbench.Result
        The result whose ``upper_bound`` the certificate should prove.
    full : bool
        Check every part of the certificate, where the checker would
        otherwise check a sample of a large one (``--full-check``).  An
        implementation that always checks everything need not take it.

    Returns
    -------
    tuple of (bool, str) or None
        ``(True, why)`` if the certificate proves the upper bound,
        ``(False, why)`` if it does not, ``("partial", why)`` if it found
        nothing wrong but cannot check the whole claim (recorded as
        ``checked-partially``, not ``certified``), ``None`` if this checker
        does not know this kind of certificate.  A result's probability
        claim with a certificate is checked the same way.
    """


@hookspec
def vvbench_plot_result(problem, analyzer, result, path):
    """Draw the picture of one result of this plugin's own analyzers; the extension point for figures.

    Called by the leaderboard (:func:`vvbench.harness.leaderboard.report`)
    for every ``ok`` result row, once per implementation: the harness knows
    nothing of a plugin's certificate format, so an analyzer whose result
    has a picture of its own (the boxes of a branch and bound, the scalings
    of a mu bound) draws it here.  An implementation recognises the results
    of the analyzers its plugin provides, by ``analyzer`` (and, if it likes,
    by ``result.certificate["kind"]``), and returns ``None`` for every other
    row.  Figures are placed in the section of the row's problem, captioned
    with the analyzer, the problem and the repetition.

    An implementation that raises, returns a file that is not a PNG, or a
    path outside the figures directory, costs only its own figure: the
    leaderboard shows a one-line note in its place and draws the rest.
    Axis scales and labels of the problem's parameters should come from
    their metadata (:meth:`vvbench.lft.Parameter.display`,
    :attr:`vvbench.lft.Parameter.label`), not from their names.

    Parameters
    ----------
    problem : vvbench problem or None
        The problem of the row, rebuilt from its id (its ``parameters``
        carry the display metadata); ``None`` when the leaderboard cannot
        rebuild it (a problem object of a campaign that is not in the
        catalog and was not handed to the leaderboard).
    analyzer : str
        Name of the analyzer that produced the row.
    result : vvbench.Result
        The result as the row stores it, rebuilt with
        :meth:`vvbench.Result.from_dict`: bounds, witness, ``certificate``,
        probability bounds, evaluations, the row's messages (the harness's
        verdicts included) and the per-member bounds.
    path : pathlib.Path
        Where to write the figure: a ``.png`` file name in the leaderboard's
        figures directory, unique to the row (problem, analyzer, repetition).

    Returns
    -------
    pathlib.Path or None
        The PNG written (normally ``path``), or ``None`` when this
        implementation does not draw this row.
    """
