"""Figures of the simulated flight test in the full-order model: the paper's Figs. 18-21, and the ROM against the FOM."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..plotting import save_figure


def _axes(title: str, ylabel: str):
    fig = Figure(figsize=(8, 4))
    ax = fig.add_subplot(1, 1, 1)
    ax.set(title=title, xlabel="time (s)", ylabel=ylabel)
    ax.grid(True, lw=0.3)
    return fig, ax


def _save(fig, ax, path: Path) -> str:
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_figure(fig, path)
    return path.name


def plot_flight_test(
    t: np.ndarray, series: dict, out: Path, *, signal: str, surfaces, position_limit: float, rate_limit: float
) -> dict[str, str]:
    """fig18-fig21 and fig21b in ``out``. ``series``: ``fom_open``/``fom_closed`` (signal), ``rom_open``/``rom_closed``,
    ``deflection_open``/``deflection_closed`` and ``rate_closed`` (n_t x surfaces, rad and rad/s)."""
    files = {}
    fig, ax = _axes(f"Fig. 18: {signal} in the FOM, FCS active from t = 0", f"{signal} (m/s²)")
    ax.plot(t, series["fom_closed"], lw=0.8, label="FOM, compiled FCS")
    files["fig18"] = _save(fig, ax, out / "fig18.png")
    for fig_id, title, ylabel, key, limit, limit_name in (
        (
            "fig19",
            "Fig. 19: aileron position in the FOM, FCS active",
            "deflection (deg)",
            "deflection_closed",
            position_limit,
            "position limit",
        ),
        ("fig20", "Fig. 20: aileron rate in the FOM, FCS active", "rate (deg/s)", "rate_closed", rate_limit, "rate limit"),
    ):
        fig, ax = _axes(title, ylabel)
        for k, name in enumerate(surfaces):
            ax.plot(t, np.degrees(series[key][:, k]), lw=0.8, label=name)
        if np.max(np.abs(series[key])) > 0.5 * limit:  # the limit lines only where the signal comes near them
            for sign in (1, -1):
                ax.axhline(sign * math.degrees(limit), color="k", ls=":", lw=0.8, label=limit_name if sign == 1 else None)
        files[fig_id] = _save(fig, ax, out / f"{fig_id}.png")
    fig, ax = _axes(f"Fig. 21: {signal} in the FOM with and without the FCS", f"{signal} (m/s²)")
    ax.plot(t, series["fom_open"], lw=0.8, color="tab:gray", label="without FCS")
    ax.plot(t, series["fom_closed"], lw=0.8, color="tab:blue", label="with FCS")
    files["fig21"] = _save(fig, ax, out / "fig21.png")
    files["fig21b"] = _overlay(t, series, signal, out / "fig21b.png")
    return files


#: Length of the zoomed windows of the ROM-FOM overlay (s): a few cycles of the structural modes.
ZOOM_S = 0.3


def _overlay(t: np.ndarray, series: dict, signal: str, path: Path) -> str:
    """ROM against FOM, without and with the FCS: the whole run, and the last :data:`ZOOM_S` seconds drawn large
    enough to see how well the two agree (their correlation over the run in the title)."""
    fig = Figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(2.3, 1.0))
    zoom = t >= t[-1] - ZOOM_S
    for row, (loop, label) in enumerate((("open", "without FCS"), ("closed", "with FCS"))):
        fom, rom = series[f"fom_{loop}"], series[f"rom_{loop}"]
        corr = float(np.corrcoef(fom, rom)[0, 1])
        whole = fig.add_subplot(grid[row, 0])
        whole.plot(t, fom, lw=0.8, label=f"FOM, {label}")
        whole.plot(t, rom, lw=0.8, ls="--", label=f"ROM, {label}")
        whole.axvspan(t[zoom][0], t[-1], color="0.85", lw=0, label="zoomed at right")
        whole.set(ylabel=f"{signal} (m/s²)", title=f"ROM against FOM, {label}: correlation {corr:.5f}")
        whole.grid(True, lw=0.3)
        whole.legend(fontsize=7, loc="upper right")
        detail = fig.add_subplot(grid[row, 1])
        detail.plot(t[zoom], fom[zoom], lw=1.2, marker=".", ms=2, label="FOM")
        detail.plot(t[zoom], rom[zoom], lw=1.2, ls="--", label="ROM")
        detail.set(title=f"last {ZOOM_S:g} s", ylabel=f"{signal} (m/s²)")
        detail.grid(True, lw=0.3)
        detail.legend(fontsize=7, loc="upper right")
    whole.set_xlabel("time (s)")
    detail.set_xlabel("time (s)")
    fig.tight_layout()
    save_figure(fig, path)
    return path.name


def plot_mimo_flight(t: np.ndarray, series: dict, out: Path, *, fcs, signals) -> dict[str, str]:
    """The flight test of a design with several fed-back signals and surfaces: every fed-back signal without and with
    the FCS (fig18_signals), and every surface's position and rate with its own limits, shaded where its command moved
    at the rate limit or sat at the position limit (fig19_20_surfaces)."""
    from ..sim.closedloop import LIMIT_TOLERANCE
    from ..sim.figures import plot_against_limit

    n_e = len(signals)
    fig = Figure(figsize=(10, 2.6 * n_e + 0.6))
    axes = fig.subplots(n_e, 1, sharex=True, squeeze=False)[:, 0]
    for i, (ax, label) in enumerate(zip(axes, signals)):
        ax.plot(t, series["fed_back_open"][:, i], lw=0.7, color="tab:gray", label="without FCS")
        ax.plot(t, series["fed_back_closed"][:, i], lw=0.7, color="tab:blue", label="with FCS")
        ax.set_ylabel(f"{label}\n(m/s²)" if label.endswith(("ax", "ay", "az")) else label, fontsize=8)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title("Fed-back signals in the FOM without and with the compiled FCS (active from t = 0)")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    files = {"fig18_signals": save_figure(fig, out / "fig18_signals.png").name}

    dt = float(t[1] - t[0])
    surfaces, n_s = list(fcs.surfaces), len(fcs.surfaces)
    fig = Figure(figsize=(13, 2.2 * n_s + 0.8))
    axes = fig.subplots(n_s, 2, sharex=True, squeeze=False)
    command = series["command"]
    for i, name in enumerate(surfaces):
        rate_limit, position_limit = float(fcs.rate_limit[i]), float(fcs.position_limit[i])
        rate_active = np.abs(np.diff(command[:, i], prepend=0.0) / dt) >= rate_limit * (1.0 - LIMIT_TOLERANCE)
        saturated = np.abs(command[:, i]) >= position_limit * (1.0 - LIMIT_TOLERANCE)
        for col, (values, limit, what, unit) in enumerate(
            (
                (series["deflection_closed"][:, i], position_limit, "position", "deg"),
                (series["rate_closed"][:, i], rate_limit, "rate", "deg/s"),
            )
        ):
            plot_against_limit(axes[i, col], t, np.degrees(values), math.degrees(limit), what, unit, rate_active, saturated, surface=name)
    axes[0, 0].set_title("Surface position in the FOM, FCS active (actuator output)")
    axes[0, 1].set_title("Surface rate in the FOM, FCS active")
    for col in range(2):
        axes[-1, col].set_xlabel("time (s)")
    fig.tight_layout()
    files["fig19_20_surfaces"] = save_figure(fig, out / "fig19_20_surfaces.png").name
    return files
