from threadpoolctl import threadpool_limits

# The matrices here are small (<= 100): BLAS threads only spin, and slow small
# LU solves by up to 60x when the cores are busy (see harness/isolation.py).
threadpool_limits(limits=1)


# Under pytest-xdist (``-n auto --dist loadfile``) each file goes to one worker whole, in the order
# below.  These two take about a third of the suite (prob-mu's loop-2 run; the checkers on whole
# campaigns): dealt out by count of tests, as xdist does by default, the first started last and
# ran alone at the end.  The others keep their order.
FIRST = ("tests/plugins/test_probmu.py", "tests/plugins/test_dg_validate.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(FIRST)))
