import subprocess
import sys

from vvbench.harness.seeds import derive_seed


def test_seed_depends_on_each_name_and_repetition():
    seeds = {derive_seed(p, a, r) for p in ("p1", "p2") for a in ("a1", "a2") for r in (0, 1)}
    assert len(seeds) == 8 and all(0 <= s < 2**32 for s in seeds)


def test_seed_is_the_same_in_another_process():
    # Python's hash() is salted per process; the derived seed must not be.
    code = "from vvbench.harness.seeds import derive_seed; print(derive_seed('p', 'a', 3))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout) == derive_seed("p", "a", 3)
