"""The blocks the HTML report is made of (a text, a table) and the number formats of its tables."""

from __future__ import annotations

import math


def number(value, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant digits, more where that would round a value to ±1 or 0 that is
    not (a correlation of 0.99997 reads 0.99997, not 1); None is a dash."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        text = f"{value:.{digits}g}"
        while float(text) != value and float(text) in (1.0, -1.0) and digits < 15:
            digits += 1
            text = f"{value:.{digits}g}"
        return text
    return str(value)


def interval(span, t_end: float) -> str:
    if span is None:
        return "never"
    still = " (still at the end of the run)" if span[1] >= t_end - 1e-9 else ""
    return f"{span[0]:.3f} s to {span[1]:.3f} s{still}"


def table(caption: str, headers, rows, empty: str | None = None) -> dict:
    """A table block; a table without rows becomes the sentence ``empty`` (or "caption: none.")."""
    rows = list(rows)
    if not rows:
        return text(empty or f"{caption}: none.")
    return {"kind": "table", "caption": caption, "headers": list(headers), "rows": [[number(c) for c in row] for row in rows]}


def unit(signal: str) -> str:
    """The unit of an IMU signal ``node.channel``: translational accelerations and rotational rates (Eq. 11)."""
    return "m/s²" if signal.rsplit(".", 1)[-1] in ("ax", "ay", "az") else "rad/s"


def text(words: str) -> dict:
    return {"kind": "text", "text": words}
