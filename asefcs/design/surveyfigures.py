"""The survey's figures (Figs. 6 and 8-12 of section IV.B), drawn from the numbers :mod:`.survey` computes.

Every figure is readable at report size: the modes of a root locus are labelled in a column with leader
lines, so that no two labels overlap and the target mode is picked out in red with its name; the
frequency responses (Figs. 10-12) have a full-range panel beside a panel over the structural band, where
each mode's frequency is a dotted line labelled without overlap; Fig. 12's phase is wrapped to (−180°, 180°],
with its phase crossovers (where the gain margin is read) and gain crossovers (where the phase margin is
read) in the legend.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

from ..plotting import LEADER_FROM_BOTTOM, LEADER_FROM_RIGHT, save_figure, spread
from .loop import LoopPlant, LoopReport

TARGET_COLOUR = "tab:red"


def _save(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    return save_figure(figure, path)


def output_unit(loop: LoopPlant) -> str:
    """The fed-back signal's unit: an acceleration or an angular rate."""
    return "m/s²" if loop.output_mix[-2:] in ("ax", "ay", "az") else "rad/s"


def where(loop: LoopPlant) -> str:
    """The loop and flight condition a figure's subtitle names."""
    c = loop.system.condition
    alt = f"{c.altitude:.0f} m" if c.altitude is not None else f"p∞ = {c.pressure:.0f} Pa"
    return f"{loop.output_mix} / {loop.input_mix}, Mach {loop.system.rom.mach:g}, {alt}"


def _structural_box(loop: LoopPlant) -> tuple[float, float, float]:
    lam = np.array([m.eigenvalue for m in loop.open_loop.aeroelastic_modes])
    y_high = 1.25 * float(np.max(np.abs(lam.imag)))
    x_low = -max(0.35 * y_high, 4.0 * float(np.max(-lam.real)))
    return x_low, 0.15 * abs(x_low), y_high


def _label_poles(ax, loop: LoopPlant, box: tuple[float, float, float, float], *, column: bool) -> None:
    """Label the aeroelastic modes inside ``box``: in a column left of the poles, with leader lines and the
    modes' names (``column``), or beside each pole; labels spread in Im s so that none overlap."""
    x0, x1, y0, y1 = box
    modes = [m for m in loop.open_loop.aeroelastic_modes if x0 <= m.eigenvalue.real <= x1 and y0 <= m.eigenvalue.imag <= y1]
    if not modes:
        return
    gap = 0.034 * (y1 - y0)
    ys = spread([m.eigenvalue.imag for m in modes], gap, lo=y0 + 0.5 * gap, hi=y1 - 0.5 * gap)
    x_text = min(m.eigenvalue.real for m in modes) - 0.06 * (x1 - x0)
    for m, y in zip(modes, ys):
        target = m.index == loop.target
        style = {"color": TARGET_COLOUR, "fontweight": "bold"} if target else {"color": "0.15"}
        if column:
            name = f"{m.index}  {m.structural_name}" if m.structural_name else str(m.index)
            text = f"{name}  (target)" if target else name
            ax.annotate(
                text,
                (m.eigenvalue.real, m.eigenvalue.imag),
                xytext=(x_text, y),
                textcoords="data",
                ha="right",
                va="center",
                fontsize=8,
                arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.6, "shrinkA": 2, "shrinkB": 3, **LEADER_FROM_RIGHT},
                **style,
            )
        else:
            dx = 0.025 * (x1 - x0)
            ax.annotate(
                str(m.index), (m.eigenvalue.real, m.eigenvalue.imag), xytext=(m.eigenvalue.real + dx, y), fontsize=9, va="center", **style
            )


def plot_root_locus(
    loop: LoopPlant,
    report: LoopReport | None,
    locus: tuple[np.ndarray, np.ndarray, np.ndarray],
    gain_label: str,
    reference: float,
    path: Path,
    title: str,
) -> Path:
    """Figs. 6 and 8: ``locus`` = (open-loop poles, zeros, one row of poles per gain) of :func:`.survey.root_locus`,
    over the structural modes and in detail around the target; the ray of damping ratio ``reference``; with
    ``report``, the design point (g = 1)."""
    poles, zeros, loci = locus
    x_low, x_high, y_high = _structural_box(loop)
    span = 2.5 * reference * loop.target_omega
    boxes = {
        "(a) structural modes": (x_low, x_high, -0.05 * y_high, y_high),
        f"(b) detail around the target, mode {loop.target}": (-span, 0.25 * span, 0.85 * loop.target_omega, 1.15 * loop.target_omega),
    }
    figure = Figure(figsize=(15, 7.5))
    slope = math.sqrt(1.0 - reference**2) / reference
    for k, (ax, (name, box)) in enumerate(zip(figure.subplots(1, 2), boxes.items())):
        x0, x1, y0, y1 = box
        # branches are drawn as points: the eigenvalues of each gain come unsorted
        ax.plot(loci[1:].real.ravel(), loci[1:].imag.ravel(), ".", color="tab:blue", ms=1.6, label="locus")
        ax.plot(poles.real, poles.imag, "x", color="tab:red", ms=8, label="open-loop poles (g = 0)")
        ax.plot(zeros.real, zeros.imag, "o", mfc="none", color="k", ms=7, label="zeros")
        if report is not None:
            cl = report.closed_analysis.eigenvalues
            ax.plot(cl.real, cl.imag, "s", color="tab:green", ms=6, label="design, g = 1")
        _label_poles(ax, loop, box, column=k == 0)
        ray = np.array([0.0, x0])
        ax.plot(ray, -slope * ray, "k--", lw=0.7, label=f"ζ = {reference:g}")
        ax.plot(ray, slope * ray, "k--", lw=0.7)
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.axvline(0.0, color="0.4", lw=0.6)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title(name)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.grid(True, alpha=0.4)
    figure.axes[1].legend(loc="upper right", fontsize=8)
    figure.suptitle(f"{title}\n{where(loop)}, {gain_label}")
    return _save(figure, path)


def plot_initial_condition(loop: LoopPlant, ic, path: Path) -> Path:
    """Fig. 9: ``ic`` (:class:`.survey.InitialConditionResponse`), the output open and closed loop and the command."""
    m = loop.target_mode
    figure = Figure(figsize=(10, 7))
    ax = figure.add_subplot(2, 1, 1)
    ax.plot(ic.t, ic.y_open, color="tab:red", lw=1.0, label=f"open loop (mode {m.index}: ζ = {m.damping:.4f})")
    ax.plot(ic.t, ic.y_closed, color="tab:blue", lw=1.2, label="closed loop")
    ax.set_ylabel(f"{loop.output_mix} ({output_unit(loop)})")
    ax.set_title(
        f"Fig. 9: initial-condition response, u(0) = {ic.amplitude:g} in the shape of mode {m.index} ({m.freq_hz:.3g} Hz)\n{where(loop)}"
    )
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8)
    ax2 = figure.add_subplot(2, 1, 2, sharex=ax)
    ax2.plot(ic.t, np.degrees(ic.u_closed), color="tab:green", lw=1.0)
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel(f"surface command {loop.input_mix} (deg)")
    ax2.grid(True, alpha=0.4)
    return _save(figure, path)


def _band(loop: LoopPlant) -> tuple[float, float]:
    """The structural band (Hz) of the detail panels: the aeroelastic modes' frequencies, widened by a fifth."""
    f = [m.freq_hz for m in loop.open_loop.aeroelastic_modes if m.freq_hz > 0.0] or [loop.target_mode.freq_hz]
    return min(f) / 1.2, max(f) * 1.2


def _mark_modes(ax, loop: LoopPlant, band: tuple[float, float], *, labels: bool) -> None:
    """Dotted lines at the aeroelastic modes' frequencies (the target's red); ``labels``: their numbers on top,
    spread in log frequency so that none overlap, with a leader to its line where a label had to move."""
    modes = [m for m in loop.open_loop.aeroelastic_modes if band[0] <= m.freq_hz <= band[1]]
    for m in modes:
        target = m.index == loop.target
        ax.axvline(m.freq_hz, color=TARGET_COLOUR if target else "0.55", ls="-" if target else ":", lw=0.9 if target else 0.8)
    if not labels or not modes:
        return
    log_lo, log_hi = math.log10(band[0]), math.log10(band[1])
    gap = 0.032 * (log_hi - log_lo)
    places = spread([math.log10(m.freq_hz) for m in modes], gap, lo=log_lo + 0.5 * gap, hi=log_hi - 0.5 * gap)
    for m, x in zip(modes, places):
        target = m.index == loop.target
        ax.annotate(
            str(m.index),
            (m.freq_hz, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(10**x, 1.045),
            textcoords=("data", "axes fraction"),
            ha="center",
            fontsize=8,
            color=TARGET_COLOUR if target else "0.25",
            fontweight="bold" if target else "normal",
            annotation_clip=False,
            arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.5, "shrinkA": 0, "shrinkB": 0, **LEADER_FROM_BOTTOM},
        )


def _response_axes(figure: Figure, rows: int):
    """Per row: the full-range axes and the structural-band axes beside it."""
    grid = figure.add_gridspec(rows, 2, width_ratios=(1.0, 1.35))
    axes = []
    for r in range(rows):
        full = figure.add_subplot(grid[r, 0], sharex=axes[0][0] if axes else None)
        detail = figure.add_subplot(grid[r, 1], sharex=axes[0][1] if axes else None)
        axes.append((full, detail))
    return axes


def _draw_response(axes, loop: LoopPlant, f: np.ndarray, value: np.ndarray, band: tuple[float, float], top_row: bool) -> None:
    full, detail = axes
    for ax in (full, detail):
        ax.semilogx(f, value, color="tab:blue", lw=1.1)
        ax.grid(True, which="both", alpha=0.4)
    full.axvspan(*band, color="0.9", zorder=0, label="structural band (right)")
    detail.set_xlim(*band)
    detail.xaxis.set_major_locator(LogLocator(subs=(1.0, 1.5, 2.0, 3.0, 5.0, 7.0)))
    detail.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    detail.xaxis.set_minor_formatter(NullFormatter())
    _mark_modes(detail, loop, band, labels=top_row)


def plot_sensitivity(loop: LoopPlant, grid: np.ndarray, S: np.ndarray, path: Path) -> Path:
    """Fig. 10: |S_i| = |1/(1 + L)| over the whole grid and over the structural band."""
    f = grid / (2 * math.pi)
    band = _band(loop)
    figure = Figure(figsize=(14, 5.2))
    ((full, detail),) = _response_axes(figure, 1)
    _draw_response((full, detail), loop, f, 20 * np.log10(np.abs(S)), band, top_row=True)
    full.set_ylabel("|S_i| = |1/(1 + L)| (dB)")
    for ax in (full, detail):
        ax.set_xlabel("frequency (Hz)")
    full.legend(fontsize=8, loc="lower left")
    full.set_title("(a) whole frequency grid", fontsize=10)
    detail.set_title(f"(b) structural band; dotted: mode frequencies, red: the target, mode {loop.target}", fontsize=10, pad=22)
    figure.suptitle(f"Fig. 10: input to system sensitivity\n{where(loop)}")
    return _save(figure, path)


def plot_bode(loop: LoopPlant, grid: np.ndarray, H: np.ndarray, report: LoopReport | None, path: Path, title: str, ylabel: str) -> Path:
    """Figs. 11 (K, ``report`` None) and 12 (L = K P with its crossovers and margins): magnitude and phase over the
    whole grid and over the structural band; the phase wrapped to (−180°, 180°], drawn without its jumps."""
    f = grid / (2 * math.pi)
    band = _band(loop)
    phase = np.degrees(np.angle(H))
    phase[1:][np.abs(np.diff(phase)) > 180.0] = np.nan  # no vertical line where the phase wraps
    figure = Figure(figsize=(14, 8))
    (mag_full, mag_detail), (ph_full, ph_detail) = _response_axes(figure, 2)
    _draw_response((mag_full, mag_detail), loop, f, 20 * np.log10(np.abs(H)), band, top_row=True)
    _draw_response((ph_full, ph_detail), loop, f, phase, band, top_row=False)
    mag_full.set_ylabel(f"{ylabel} (dB)")
    ph_full.set_ylabel("phase (deg), wrapped")
    ph_full.set_yticks(np.arange(-180, 181, 90))
    for ax in (ph_full, ph_detail):
        ax.set_xlabel("frequency (Hz)")
    subtitle = where(loop)
    if report is not None:
        m = report.margins
        for ax in (mag_full, mag_detail):
            ax.axhline(0.0, color="k", lw=0.8)
            crossings = np.array(m.gain_crossovers_rad_s) / (2 * math.pi)
            ax.plot(
                crossings, np.zeros(len(crossings)), "o", color="tab:orange", ms=5, label="gain crossover |L| = 1: phase margin read here"
            )
        for ax in (ph_full, ph_detail):
            ax.axhline(180.0, color="k", lw=0.6)
            ax.axhline(-180.0, color="k", lw=0.6)
        for k, w in enumerate(m.phase_crossovers_rad_s):
            for ax in (mag_full, mag_detail, ph_full, ph_detail):
                ax.axvline(
                    w / (2 * math.pi),
                    color="tab:purple",
                    ls="--",
                    lw=0.7,
                    label="phase crossover ∠L = ±180°: gain margin read here" if k == 0 else None,
                )
        gm = "∞" if m.gain_margin_db is None else f"{m.gain_margin_db:.1f} dB"
        pm = "∞" if m.phase_margin_deg is None else f"{m.phase_margin_deg:.1f}°"
        subtitle += f"; GM {gm}, PM {pm} (all crossovers); min |1 + L| = {m.stability_margin:.2f}"
        mag_detail.legend(fontsize=8, loc="lower left")
    mag_full.legend(fontsize=8, loc="lower center")
    mag_full.set_title("(a) whole frequency grid", fontsize=10)
    mag_detail.set_title(f"(b) structural band; dotted: mode frequencies, red: the target, mode {loop.target}", fontsize=10, pad=22)
    figure.suptitle(f"{title}\n{subtitle}")
    return _save(figure, path)
