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
def vvbench_check_certificate(problem, result):
    """Check the certificate of an upper bound; the extension point for checkers.

    Called by the harness, in an isolated process of its own, for every
    result (and every per-member result) that carries both an
    ``upper_bound`` and a ``certificate``.  A checker recognises the
    certificates it knows, typically by ``result.certificate["kind"]`` (for
    instance D-G scalings of a mu upper bound, checked by an LMI feasibility
    test at each frequency), and returns ``None`` for the others so that the
    next checker is asked.  Checkers should be independent of the analyzer
    that produced the certificate: a method does not certify itself.

    Parameters
    ----------
    problem : vvbench problem
        The problem (a member problem for a per-member result).
    result : vvbench.Result
        The result whose ``upper_bound`` the certificate should prove.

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
