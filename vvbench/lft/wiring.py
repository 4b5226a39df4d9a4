"""Wiring of uncertain systems: concatenation and named-signal interconnection.

Each function builds one :class:`~vvbench.lft.LFR` from several: their
inputs and outputs are stacked (:func:`hstack`, :func:`vstack`, on
:func:`~vvbench.lft.lfr.append`, which the operators of ``LFR`` use too) or wired through named vector signals (:func:`interconnect`),
and their blocks are merged by name, so that a parameter that appears in
several systems keeps one block whose repetitions add up.  Every connection is
exact, a closed loop of constant matrices (the connection-matrix form of Zhou,
Doyle and Glover, *Robust and Optimal Control*, 1996, sec. 10.2, and of
``connect`` in the Robust Control Toolbox).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .lfr import LFR, append, lift


def hstack(systems: Sequence) -> LFR:
    """``[H1, H2, ...]``: the outputs add up, inputs are concatenated."""
    systems = [lift(s) for s in systems]
    p = {s.shape[0] for s in systems}
    if len(p) != 1:
        raise ValueError(f"hstack needs systems with the same number of outputs, got {sorted(p)}")
    (p,) = p
    H = append(*systems)
    return H._map_outputs(np.hstack([np.eye(p)] * len(systems)))


def vstack(systems: Sequence) -> LFR:
    """``[H1; H2; ...]``: the inputs are shared, outputs are concatenated."""
    systems = [lift(s) for s in systems]
    m = {s.shape[1] for s in systems}
    if len(m) != 1:
        raise ValueError(f"vstack needs systems with the same number of inputs, got {sorted(m)}")
    (m,) = m
    H = append(*systems)
    return H._map_inputs(np.vstack([np.eye(m)] * len(systems)))


def interconnect(
    systems: Sequence[tuple[object, Sequence[tuple[str, int]], Sequence[tuple[str, int]]]],
    connections: Mapping[str, Sequence[tuple[str, object]]],
    inputs: Sequence[tuple[str, int]],
    outputs: Sequence[tuple[str, Sequence[tuple[str, object]]]],
) -> LFR:
    """Interconnect systems through named vector signals, each system used once.

    Parameters
    ----------
    systems : sequence of (system, inputs, outputs)
        ``inputs`` and ``outputs`` list ``(signal name, size)``; the sizes add
        up to the system's shape.  Output signal names must be unique.
    connections : mapping
        For each input signal of a system, the list of ``(source, gain)``
        whose sum drives it; a source is an output signal or an external
        input, a gain a scalar or a matrix.
    inputs : sequence of (str, int)
        The external inputs, in order.
    outputs : sequence of (str, sources)
        The external outputs, each the sum of ``(source, gain)`` terms.

    Returns
    -------
    LFR
        The interconnection.  Each system appears once, so each of its
        parameters keeps its repetitions (no duplication by the wiring).

    Notes
    -----
    This is the ``append`` and connection-matrix form of ``connect`` in the
    Robust Control Toolbox, done exactly on the LFR matrices.
    """
    lifted, in_sig, out_sig = _system_signals(systems)
    ext = _external_inputs(inputs, out_sig)
    po = sum(k for _, k in out_sig.values())
    mo = sum(k for _, _, k in in_sig)
    mr = sum(k for _, k in ext.values())
    H = append(*lifted)
    known_inputs = {name for name, _, _ in in_sig}
    stray = [k for k in connections if k not in known_inputs]
    if stray:
        raise ValueError(f"connections name unknown system inputs {stray}")
    Q = np.zeros((mo, po))
    R = np.zeros((mo, mr))
    for name, row0, k in in_sig:
        _fill(Q, R, row0, k, connections.get(name, ()), name, out_sig, ext)
    S_rows, T_rows = [], []
    for name, sources in outputs:
        k = _output_size(name, sources, out_sig, ext)
        S = np.zeros((k, po))
        T = np.zeros((k, mr))
        _fill(S, T, 0, k, sources, name, out_sig, ext)
        S_rows.append(S)
        T_rows.append(T)
    return H._interconnect(Q, R, np.vstack(S_rows), np.vstack(T_rows))


def _system_signals(systems):
    """The lifted systems, their input signals ``(name, column, size)`` in order, and their
    output signals ``name -> (row, size)`` (unique names)."""
    lifted = []
    out_sig: dict[str, tuple[int, int]] = {}
    in_sig: list[tuple[str, int, int]] = []
    po = mo = 0
    for sys, ins, outs in systems:
        s = lift(sys)
        if sum(k for _, k in ins) != s.shape[1] or sum(k for _, k in outs) != s.shape[0]:
            raise ValueError(
                f"signals {list(ins)} -> {list(outs)} do not match a system of shape {s.shape}"
            )
        for name, k in ins:
            in_sig.append((name, mo, k))
            mo += k
        for name, k in outs:
            if name in out_sig:
                raise ValueError(f"output signal {name!r} is produced twice")
            out_sig[name] = (po, k)
            po += k
        lifted.append(s)
    return lifted, in_sig, out_sig


def _external_inputs(inputs, out_sig):
    """External input signals ``name -> (column, size)``, distinct from every other signal."""
    ext: dict[str, tuple[int, int]] = {}
    mr = 0
    for name, k in inputs:
        if name in out_sig or name in ext:
            raise ValueError(f"external input {name!r} clashes with another signal")
        ext[name] = (mr, k)
        mr += k
    return ext


def _gain(g, rows, cols, what):
    """A connection gain as a ``rows x cols`` matrix (a scalar: times the identity)."""
    G = np.asarray(g, dtype=float)
    if G.ndim == 0:
        if rows != cols:
            raise ValueError(f"a scalar gain on {what} needs equal sizes, got {rows} <- {cols}")
        return G * np.eye(rows)
    if G.shape != (rows, cols):
        raise ValueError(f"gain on {what} must be {(rows, cols)}, got {G.shape}")
    return G


def _fill(Qm, Rm, row0, k, sources, what, out_sig, ext):
    """Add the ``(source, gain)`` terms driving rows ``row0 : row0 + k``: a system output's
    into ``Qm``, an external input's into ``Rm``."""
    for src, g in sources:
        if src in out_sig:
            c0, kk = out_sig[src]
            Qm[row0 : row0 + k, c0 : c0 + kk] += _gain(g, k, kk, f"{what} <- {src}")
        elif src in ext:
            c0, kk = ext[src]
            Rm[row0 : row0 + k, c0 : c0 + kk] += _gain(g, k, kk, f"{what} <- {src}")
        else:
            raise ValueError(f"unknown signal {src!r} feeding {what}")


def _output_size(name, sources, out_sig, ext):
    """Size of an external output, from its first source (its gain's rows if a matrix)."""
    for src, g in sources:
        kk = out_sig[src][1] if src in out_sig else ext[src][1] if src in ext else None
        if kk is None:
            raise ValueError(f"unknown signal {src!r} in output {name!r}")
        G = np.asarray(g, dtype=float)
        return G.shape[0] if G.ndim == 2 else kk
    raise ValueError(f"output {name!r} has no source")
