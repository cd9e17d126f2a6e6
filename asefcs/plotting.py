"""Every figure of asefcs is written by :func:`save_figure`: matplotlib's object API (``Figure``) on the
Agg canvas, written atomically as PNG.

Library code uses no pyplot and selects no backend, so it changes no global state of matplotlib: a
figure belongs to its caller and is freed with it.
"""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .fileio import atomic_write

#: Resolution of every PNG (dots per inch).
DPI = 150
#: zlib level of the PNGs: 1 rather than PIL's default 6 saves a figure 14 % faster for a file 6 % larger (measured
#: on a 4-panel figure of 80 curves at 150 dpi: 0.49 s against 0.56 s of CPU, 1.23 MB against 1.16 MB).
PNG_COMPRESS_LEVEL = 1


def save_figure(figure: Figure, path: str | os.PathLike, *, dpi: int = DPI) -> Path:
    """Render ``figure`` to a PNG at ``path`` (write, then rename), cropped to what it draws."""
    FigureCanvasAgg(figure)
    with atomic_write(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=dpi, bbox_inches="tight", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return Path(path)


#: ``arrowprops`` of a label's leader line that starts at the middle of the label's right, bottom or left side.
#: Without ``patchA`` matplotlib starts it at the label's centre and clips it to the label's box by bisecting the
#: curve in Python at every draw: a third of the time of the survey's figures, for the same line.
LEADER_FROM_RIGHT = {"relpos": (1.0, 0.5), "patchA": None}
LEADER_FROM_BOTTOM = {"relpos": (0.5, 0.0), "patchA": None}
LEADER_FROM_LEFT = {"relpos": (0.0, 0.5), "patchA": None}

#: Line styles cycled after every 20 colours, so that up to 80 curves of one plot are told apart.
LINE_STYLES = ("-", "--", "-.", ":")


def curve_styles(n: int) -> list[dict]:
    """Matplotlib keyword arguments (``color``, ``ls``) for ``n`` curves of one plot, no two alike: the 20 colours
    of ``tab20`` (pairs of a dark and a light shade), then the same colours dashed, dash-dotted, dotted."""
    colours = colormaps["tab20"].colors
    return [{"color": colours[k % 20], "ls": LINE_STYLES[(k // 20) % len(LINE_STYLES)]} for k in range(n)]


def spread(values, gap: float, lo: float | None = None, hi: float | None = None) -> list[float]:
    """Positions for labels at ``values`` (one coordinate), in the same order, at least ``gap`` apart and each as
    near its value as that allows: sorted labels closer than ``gap`` form a cluster centred on its members' mean,
    and clusters that then overlap merge, until none do; then the labels are pushed inside [``lo``, ``hi``] where
    given (keeping the gap, as long as the range holds them all)."""
    order = sorted(range(len(values)), key=lambda k: values[k])

    def start(cluster: list[int]) -> float:
        return sum(values[order[k]] for k in cluster) / len(cluster) - 0.5 * gap * (len(cluster) - 1)

    clusters: list[list[int]] = []  # runs of ``order`` placed together
    for k in range(len(order)):
        clusters.append([k])
        while len(clusters) > 1 and start(clusters[-2]) + gap * len(clusters[-2]) > start(clusters[-1]):
            clusters[-2:] = [clusters[-2] + clusters[-1]]
    sorted_places = [start(c) + j * gap for c in clusters for j in range(len(c))]
    if lo is not None:
        for k in range(len(sorted_places)):
            sorted_places[k] = max(sorted_places[k], lo if k == 0 else sorted_places[k - 1] + gap)
    if hi is not None:
        for k in reversed(range(len(sorted_places))):
            sorted_places[k] = min(sorted_places[k], hi if k == len(sorted_places) - 1 else sorted_places[k + 1] - gap)
    placed = [0.0] * len(values)
    for k, p in zip(order, sorted_places):
        placed[k] = p
    return placed
