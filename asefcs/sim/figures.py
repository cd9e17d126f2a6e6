"""Figures of the ROM closed-loop simulation: the paper's Figs. 13-15 (sensor, surface position, surface rate).

Each figure has the whole run and, beside it, a short window just after the FCS engages, where the
individual cycles, the opposite motion of the two surfaces and the rate-limited command can be read. Limit
activity is shaded (intervals closer than :data:`MERGE_GAP_S` joined: a limit that acts on every cycle reads as
one band). A limit far outside the motion is named in a note instead of squeezing the motion to a line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..plotting import NOTE_BOX, save_figure
from .closedloop import LIMIT_TOLERANCE, SimulationResult

#: Limit-activity intervals closer than this are shaded as one (s).
MERGE_GAP_S = 0.05
#: Length of the window after engage drawn at the right (s).
ZOOM_S = 0.4
#: A limit line is drawn when it lies within this factor of the largest value plotted; otherwise a note names it.
LIMIT_IN_VIEW = 1.6


def _intervals(t: np.ndarray, active: np.ndarray) -> list[tuple[float, float]]:
    """Intervals where ``active`` holds, joined across gaps shorter than :data:`MERGE_GAP_S`."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], active.astype(int), [0]])))
    spans = [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]
    merged: list[tuple[float, float]] = []
    for start, stop in spans:
        if merged and start - merged[-1][1] <= MERGE_GAP_S:
            merged[-1] = (merged[-1][0], stop)
        else:
            merged.append((start, stop))
    return merged


def _shade(ax, t: np.ndarray, active: np.ndarray, color: str, label: str) -> None:
    for i, (a, b) in enumerate(_intervals(t, active)):
        ax.axvspan(a, b, color=color, alpha=0.18, lw=0, label=label if i == 0 else None)


def plot_against_limit(
    ax, t: np.ndarray, values: np.ndarray, limit: float, what: str, unit: str, rate_active, saturated, *, surface: str, engage=None
) -> None:
    """``surface``'s ``what`` (position or rate, in ``unit``) against time with its ± ``limit``: the limit lines
    where they are in view (:data:`LIMIT_IN_VIEW`), else a note naming the limit; the intervals where the rate limit
    and the saturation acted shaded; the engage time (s) marked where given."""
    ax.plot(t, values, lw=0.7, color="tab:blue")
    peak = float(np.max(np.abs(values))) or 1.0
    if limit <= LIMIT_IN_VIEW * peak:
        for sign in (1, -1):
            ax.axhline(sign * limit, color="k", ls=":", lw=0.8, label=f"{what} limit" if sign == 1 else None)
    else:
        ax.text(0.01, 0.05, f"{what} limit ±{limit:.3g} {unit} (off this scale)", transform=ax.transAxes, fontsize=7, bbox=NOTE_BOX)
    _shade(ax, t, rate_active, "tab:red", "rate limit active")
    _shade(ax, t, saturated, "tab:orange", "saturation active")
    if engage is not None:
        ax.axvline(engage, color="k", ls="--", lw=0.8, label="engage")
    ax.set_ylabel(f"{surface}\n{what} ({unit})", fontsize=8)
    ax.grid(True, lw=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6, loc="upper right")


def plot_simulation(result: SimulationResult, sensors, out: Path) -> dict[str, str]:
    """Figs. 13-15 of ``result`` as fig13.png, fig14.png, fig15.png in ``out``."""
    t, rate, sat = result.t, result.rate_limit_active(), result.saturation_active()
    engage = result.engage_time if result.engage_time is not None else 0.0
    zoom = (t >= engage) & (t <= engage + ZOOM_S)

    def figure(name: str, title: str, ylabel: str, curves, limit=None, limit_name="") -> str:
        fig = Figure(figsize=(13, 4.4))
        grid = fig.add_gridspec(1, 2, width_ratios=(2.4, 1.0))
        peak = max((float(np.max(np.abs(values))) for _, values in curves), default=0.0) or 1.0
        for panel, mask in ((0, np.ones_like(t, dtype=bool)), (1, zoom)):
            ax = fig.add_subplot(grid[0, panel])
            for label, values in curves:
                ax.plot(t[mask], values[mask], lw=0.8 if panel == 0 else 1.2, label=label)
            if limit is not None and limit <= LIMIT_IN_VIEW * peak:
                for sign in (1, -1):
                    ax.axhline(sign * limit, color="k", ls=":", lw=0.8, label=limit_name if sign == 1 else None)
            _shade(ax, t[mask], rate[mask], "tab:red", "rate limit active")
            _shade(ax, t[mask], sat[mask], "tab:orange", "saturation active")
            if result.engage_time is not None and panel == 0:
                ax.axvline(result.engage_time, color="k", ls="--", lw=0.8, label="engage")
            ax.set(xlabel="time (s)", ylabel=ylabel, title=title if panel == 0 else f"the first {ZOOM_S:g} s after engage")
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=7, loc="upper right")
            if limit is not None and limit > LIMIT_IN_VIEW * peak and panel == 0:
                ax.text(
                    0.01,
                    0.03,
                    f"{limit_name}: ±{limit:.3g} (off this scale)",
                    transform=ax.transAxes,
                    fontsize=8,
                    bbox={"facecolor": "white", "edgecolor": "0.6", "boxstyle": "round"},
                )
        fig.tight_layout()
        return str(save_figure(fig, Path(out) / f"{name}.png"))

    def unit(signal: str) -> str:
        return "m/s²" if signal.rsplit(".", 1)[-1] in ("ax", "ay", "az") else "rad/s"

    pos, rate_deg = np.degrees(result.surface_position), np.degrees(result.surface_rate)
    return {
        "fig13": figure(
            "fig13",
            "Fig. 13: sensor response, FCS engaged at the dashed line",
            ", ".join(f"{s} ({unit(s)})" for s in sensors if s in result.output_names),
            [(s, result.output(s)) for s in sensors if s in result.output_names],
        ),
        "fig14": figure(
            "fig14",
            "Fig. 14: surface position",
            "deflection (deg)",
            [(s, pos[:, i]) for i, s in enumerate(result.surfaces)],
            float(np.degrees(result.position_limit.max())),
            "position limit (deg)",
        ),
        "fig15": figure(
            "fig15",
            "Fig. 15: surface rate",
            "rate (deg/s)",
            [(s, rate_deg[:, i]) for i, s in enumerate(result.surfaces)],
            float(np.degrees(result.rate_limit.max())),
            "rate limit (deg/s)",
        ),
    }


def plot_surfaces(result: SimulationResult, out: Path, name: str = "fig14_15_surfaces") -> str:
    """Figs. 14-15 of every surface on its own row: position with its position limit and rate with its rate limit,
    each shaded where that surface's own rate limit or saturation acted (a MIMO design moves several surfaces,
    each against its own limits)."""
    t, n_s = result.t, len(result.surfaces)
    pos, rate = np.degrees(result.surface_position), np.degrees(result.surface_rate)
    cmd_rate = np.abs(result.command_rate) >= result.rate_limit * (1.0 - LIMIT_TOLERANCE)
    sat = np.abs(result.surface_command) >= result.position_limit * (1.0 - LIMIT_TOLERANCE)
    fig = Figure(figsize=(13, 2.3 * n_s + 0.8))
    axes = fig.subplots(n_s, 2, sharex=True, squeeze=False)
    for i, surface in enumerate(result.surfaces):
        for col, (values, limit, what, unit) in enumerate(
            (
                (pos[:, i], np.degrees(result.position_limit[i]), "position", "deg"),
                (rate[:, i], np.degrees(result.rate_limit[i]), "rate", "deg/s"),
            )
        ):
            ax = axes[i, col]
            plot_against_limit(ax, t, values, limit, what, unit, cmd_rate[:, i], sat[:, i], surface=surface, engage=result.engage_time)
    axes[0, 0].set_title("Fig. 14 per surface: position (actuator output)")
    axes[0, 1].set_title("Fig. 15 per surface: rate")
    for col in range(2):
        axes[-1, col].set_xlabel("time (s)")
    fig.tight_layout()
    return str(save_figure(fig, Path(out) / f"{name}.png"))
