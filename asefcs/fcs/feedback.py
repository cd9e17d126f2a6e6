"""The signals an FCS feeds back: e = M_y y, its output mixer M_y (a gain, docs/fcs.md) over its sensors y.

A SISO design feeds back its one sensor (M_y = 1); a MIMO design (:meth:`asefcs.fcs.model.Fcs.mimo`) its output
mixes, e.g. ``nose.ay`` and ``wingtip_left.az-wingtip_right.az`` over the sensors ``nose.ay``, ``wingtip_left.az``,
``wingtip_right.az``. Each fed-back signal is labelled by its mix written as the mixer's text
(:mod:`asefcs.fcs.mixer`), so that the simulation and the flight test name the signals the design names.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def mix_label(row: np.ndarray, names: Sequence[str]) -> str:
    """The text of the mix ``row`` over ``names``: ``[1, -1]`` over (a, b) is ``"a-b"``, ``[0.5]`` is ``"0.5*a"``."""
    terms = []
    for coefficient, name in zip(row, names):
        if coefficient == 0.0:
            continue
        sign = "-" if coefficient < 0.0 else "+"
        size = abs(float(coefficient))
        terms.append(f"{sign}{name}" if size == 1.0 else f"{sign}{size:g}*{name}")
    text = "".join(terms)
    return text[1:] if text.startswith("+") else text


def fed_back_signals(fcs) -> tuple[tuple[str, ...], np.ndarray]:
    """(labels, M_y): the fed-back signals of ``fcs`` (an :class:`~asefcs.fcs.model.Fcs` or its discrete form), each
    a row of M_y (n_e x n_y) over ``fcs.sensors``, labelled by :func:`mix_label`."""
    block = fcs.blocks["output_mixer"]
    rows = np.asarray(block.realisation()[3] if hasattr(block, "realisation") else block.D, dtype=float)
    return tuple(mix_label(row, fcs.sensors) for row in rows), rows
