"""Physical parameter values of a user to the normalized values of the blocks.

A parameter block of an :class:`~vvbench.lft.LFR` takes values in
``[-1, 1]``; users give physical values (a mass in kg, an angle in rad) by
name.  These helpers check the names and turn the values into normalized
ones with each :class:`~vvbench.lft.Parameter`'s own map
(:meth:`Parameter.normalize`, which also refuses a value outside its range);
a name not given takes its nominal value.
"""

from __future__ import annotations

from typing import Iterable, Mapping, Sequence

import numpy as np

from .parameters import Parameter


def _check_names(values: Mapping, names: Sequence[str]) -> None:
    unknown = [k for k in values if k not in names]
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; expected names among {list(names)}")


def normalized_point(parameters: Mapping[str, Parameter], names: Sequence[str],
                     values: Mapping[str, float] | None = None, *, strict: bool = True) -> dict[str, float]:
    """Normalized values of the blocks ``names`` at one point of physical ``values``.

    Parameters
    ----------
    parameters : mapping of str to Parameter
        The physical definition of each block.
    names : sequence of str
        The parameter blocks, in order.
    values : mapping of str to float, optional
        Physical values by name; a missing name takes its nominal value.
    strict : bool
        Whether a name that is not a block is an error (else it is ignored).

    Returns
    -------
    dict of str to float
    """
    values = dict(values or {})
    if strict:
        _check_names(values, names)
    out = {}
    for n in names:
        if n not in parameters:
            raise ValueError(f"block {n!r} has no physical parameter; give normalized values")
        p = parameters[n]
        out[n] = p.normalize(values.get(n, p.nominal))
    return out


def normalized_points(parameters: Mapping[str, Parameter], names: Sequence[str], values) -> np.ndarray:
    """Normalized values of the blocks ``names`` at a batch of physical points.

    Parameters
    ----------
    parameters : mapping of str to Parameter
    names : sequence of str
    values : dict, sequence of dicts or pandas DataFrame
        A dict of scalars is one point, a dict of 1-D arrays of one length
        (or a DataFrame, one column per name) is a batch, and a sequence of
        dicts stacks their points.  ``None`` is the nominal point.

    Returns
    -------
    (N, len(names)) ndarray
    """
    if hasattr(values, "to_dict") and hasattr(values, "columns"):
        values = {c: values[c].to_numpy() for c in values.columns}
    if values is None:
        values = {}
    if isinstance(values, Mapping):
        _check_names(values, names)
        arrs = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in values.items()}
        sizes = {a.shape for a in arrs.values()}
        if len(sizes) > 1 or any(len(s) != 1 for s in sizes):
            raise ValueError(f"parameter values must be scalars or 1-D arrays of one length, got shapes {sizes}")
        N = next(iter(sizes))[0] if sizes else 1
        cols = []
        for n in names:
            p = parameters.get(n)
            if p is None:
                raise ValueError(f"block {n!r} has no physical parameter")
            v = arrs.get(n, np.full(N, p.nominal))
            cols.append(np.atleast_1d(p.normalize(v)))
        return np.stack(cols, axis=1) if cols else np.zeros((N, 0))
    if isinstance(values, Iterable) and not isinstance(values, (str, bytes)):
        values = list(values)
        odd = next((v for v in values if not (v is None or isinstance(v, Mapping))), None)
        if odd is not None:
            raise ValueError(f"parameter values must be a dict, a sequence of dicts or a DataFrame; the "
                             f"sequence holds {odd!r} (a {type(odd).__name__}), not a dict of parameter values")
        rows = [normalized_points(parameters, names, v) for v in values]
        if not rows:
            raise ValueError("an empty sequence of parameter points")
        return np.vstack(rows)
    raise ValueError(f"parameter values must be a dict, a sequence of dicts or a DataFrame, "
                     f"got {type(values).__name__}")
