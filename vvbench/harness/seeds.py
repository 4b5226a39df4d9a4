"""Seeds derived from names, so that a run is reproducible alone."""

from __future__ import annotations

import hashlib


def derive_seed(problem_id: str, analyzer: str, repetition: int) -> int:
    """The seed of repetition ``repetition`` of ``analyzer`` on ``problem_id``.

    SHA-256 of the three, not Python's ``hash()``, which is salted per
    process (``PYTHONHASHSEED``) and would give another seed on every run.
    The seed fits in 32 bits so that every NumPy generator, the legacy
    ``np.random.seed`` included, accepts it.

    Examples
    --------
    >>> derive_seed("req1@optimal", "monte-carlo", 0)
    1891497499
    """
    key = f"{problem_id}\x1f{analyzer}\x1f{int(repetition)}".encode()
    return int.from_bytes(hashlib.sha256(key).digest()[:4], "big")
