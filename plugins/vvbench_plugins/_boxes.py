"""Split trees of the parameter box, shared by ``mu-lmi`` and ``mu-bnb``.

A node is a dict with ``"ranges"`` (``{name: (lo, hi)}``); a split node adds
``"split"`` (a parameter name), ``"at"`` (the split point) and two
``"children"``; a bounded leaf holds ``"certificate"``.  :func:`tree` gives
the ``"dg-boxes"`` certificate's tree, which :mod:`.dgcheck` rebuilds from
the full box and the split points alone.
"""

from __future__ import annotations


def halve(node, name):
    """Split the leaf ``node`` in two at the middle of parameter ``name``; return the children."""
    lo, hi = node["ranges"][name]
    at = 0.5 * (lo + hi)
    node["split"], node["at"] = name, at
    node["children"] = [{"ranges": dict(node["ranges"], **{name: part})} for part in ((lo, at), (at, hi))]
    return node["children"]


def partition(node, names, depth):
    """Halve every leaf along each parameter of ``names``, ``depth`` times: ``2**(depth len(names))`` leaves."""
    for _ in range(depth):
        for name in names:
            for leaf in list(leaves(node)):
                halve(leaf, name)
    return node


def leaves(node):
    """The leaves under ``node``, left to right."""
    if "children" in node:
        for c in node["children"]:
            yield from leaves(c)
    else:
        yield node


def tree(node):
    """The ``"dg-boxes"`` certificate tree: splits down to ``{"leaf": certificate}``."""
    if "children" in node:
        return {"split": node["split"], "at": node["at"], "children": [tree(c) for c in node["children"]]}
    return {"leaf": node["certificate"]}
