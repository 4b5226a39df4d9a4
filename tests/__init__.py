"""The tests of vvbench; each folder mirrors one subpackage (tests/lft tests vvbench.lft, ...).

Every folder is a package, so that test modules are named by their path
(``tests.lft.test_lfr``) and two folders may hold files of the same name under
pytest's default import mode; a folder's helper modules are imported
relatively (``from .points import random_points``).  The harness tests'
plugin and fake problem are the exception: the registry and the isolated
workers import them by top-level name, so tests/harness/conftest.py puts
their folder on ``sys.path``.
"""
