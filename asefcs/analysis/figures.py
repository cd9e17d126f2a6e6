"""Figures of the open-loop analysis: the paper's Fig. 4 (eigenvalues of N) and Fig. 5 (|AMP_j|),
and Fig. 5b, the impulse response of the top pair, simulated by the Rust kernel (Eq. 13) against
the modal sum of Eq. (15).

Also the damping and frequency of a flutter sweep against altitude or speed. Drawn with matplotlib's
object API and written by :func:`asefcs.plotting.save_figure`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter

from ..plotting import LEADER_FROM_LEFT, curve_styles, save_figure
from .flutter import ALTITUDE, FlutterResult
from .modes import DEFAULT_DAMPING_THRESHOLD, OpenLoopAnalysis
from .residuals import ImpulseCheck, Residuals


def _condition_text(analysis: OpenLoopAnalysis) -> str:
    c = analysis.condition
    if c is None:
        return ""
    where = f"{c.altitude:.0f} m" if c.altitude is not None else f"p∞ = {c.pressure:.0f} Pa, ρ∞ = {c.density:.4g} kg/m³"
    return f" at {where}"


def _signal_unit(name: str) -> str:
    return "m/s²" if name[-2:] in ("ax", "ay", "az") else "rad/s"


def spread(values: np.ndarray, gap: float, low: float, high: float) -> np.ndarray:
    """Positions for labels at ``values`` (sorted ascending) at least ``gap`` apart, kept within [low, high] where
    they fit: the callout column of a crowded plot."""
    out = np.array(values, dtype=float)
    for i in range(1, out.size):
        out[i] = max(out[i], out[i - 1] + gap)
    if out.size and out[-1] > high:
        out[-1] = high
        for i in range(out.size - 2, -1, -1):
            out[i] = min(out[i], out[i + 1] - gap)
    return np.maximum(out, low) if out.size and out[0] < low and out[-1] - out[0] <= high - low else out


def plot_eigenvalues(analysis: OpenLoopAnalysis, path: str | os.PathLike, *, damping_threshold: float = DEFAULT_DAMPING_THRESHOLD) -> Path:
    """Fig. 4: (a) all eigenvalues of N, (b) the upper half-plane around the origin (the lower mirrors it), every
    aeroelastic mode called out with its number, frequency and damping ratio."""
    figure = Figure(figsize=(15, 6.4))
    grid = figure.add_gridspec(1, 2, width_ratios=(1.0, 1.45))
    lam = analysis.eigenvalues
    detail_a = analysis.aeroelastic_modes
    aero_lam = np.array([m.eigenvalue for m in detail_a])
    is_aero = np.isin(lam, aero_lam) | np.isin(lam, np.conj(aero_lam))
    re_min = min((m.eigenvalue.real for m in detail_a), default=-1.0)
    im_max = max((abs(m.eigenvalue.imag) for m in detail_a), default=1.0)
    re_max = max((m.eigenvalue.real for m in detail_a), default=0.0)
    for panel, title in ((0, "(a) All eigenvalues"), (1, "(b) Detail around the origin, upper half-plane")):
        ax = figure.add_subplot(grid[0, panel])
        ax.scatter(lam.real[~is_aero], lam.imag[~is_aero], s=18, facecolors="none", edgecolors="tab:blue", label="fluid")
        ax.scatter(lam.real[is_aero], lam.imag[is_aero], s=36, marker="x", color="tab:red", label="aeroelastic")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.axvline(0.0, color="0.4", lw=0.6)
        ax.set_xlabel("Re λ (1/s)")
        ax.set_ylabel("Im λ (rad/s)")
        ax.set_title(title)
        ax.grid(True, alpha=0.4)
        if panel == 1:
            x_low = 1.2 * min(re_min, -0.05 * im_max)
            x_high = max(0.9 * abs(x_low), 1.3 * re_max)
            y_high = 1.1 * im_max
            ax.set_xlim(x_low, x_high)
            ax.set_ylim(0.0, y_high)
            slope = math.sqrt(1.0 - damping_threshold**2) / damping_threshold
            ray = np.array([0.0, x_low])
            ax.plot(ray, -slope * ray, "k--", lw=0.8, label=f"ζ = {damping_threshold:g}")
            upper = sorted((m for m in detail_a if m.eigenvalue.imag > 0.0), key=lambda m: m.eigenvalue.imag)
            y_text = spread(np.array([m.eigenvalue.imag for m in upper]), 0.043 * y_high, 0.02 * y_high, 0.98 * y_high)
            x_text = 0.12 * x_high
            for m, y in zip(upper, y_text):
                point = (m.eigenvalue.real, m.eigenvalue.imag)
                ax.annotate(
                    f"{m.index}: {m.freq_hz:.2f} Hz, ζ {m.damping:.2g}",
                    point,
                    xytext=(x_text, y),
                    textcoords="data",
                    fontsize=8,
                    va="center",
                    arrowprops={"arrowstyle": "-", "color": "0.55", "lw": 0.6, "shrinkA": 2, "shrinkB": 2, **LEADER_FROM_LEFT},
                )
        ax.legend(loc="lower left", fontsize=8)
    figure.suptitle(f"Aeroelastic open-loop eigenvalues of N (Eq. 12){_condition_text(analysis)}")
    figure.tight_layout()
    return save_figure(figure, path)


def _node_ticks(names) -> tuple[list[float], list[str]]:
    """One tick per sensor node at the middle of its channels (names ``node.channel``, grouped by node)."""
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        groups.setdefault(name.rsplit(".", 1)[0], []).append(i)
    return [float(np.mean(v)) for v in groups.values()], list(groups)


def plot_residual(result: Residuals, mode: int, path: str | os.PathLike) -> Path:
    """Fig. 5: |AMP_j(i, k)| of one mode: (a) 3-D bars as the paper draws them, inputs along x and the sensor nodes
    along y; (b) the same as a map with every input and output named, the largest pairs marked."""
    a = result.analysis
    m = a.mode(mode)
    height = result.magnitude(mode)  # (n_y, n_u)
    n_y, n_u = height.shape
    top = float(height.max()) or 1.0
    figure = Figure(figsize=(17, max(9.0, 0.19 * n_y + 2.0)))
    grid = figure.add_gridspec(1, 2, width_ratios=(1.25, 1.0), wspace=0.45)
    ax = figure.add_subplot(grid[0, 0], projection="3d")
    ax.set_box_aspect((1.0, 2.0, 0.9))
    ax.view_init(elev=28, azim=-58)
    xs, ys = np.meshgrid(np.arange(n_u), np.arange(n_y))
    dz = height.reshape(-1)
    ax.bar3d(xs.reshape(-1) - 0.3, ys.reshape(-1) - 0.3, np.zeros_like(dz), 0.6, 0.6, dz, color=colormaps["viridis"](dz / top), shade=True)
    ax.set_xticks(np.arange(n_u))
    ax.set_xticklabels(a.input_names, rotation=45, ha="right", fontsize=8)
    ticks, nodes = _node_ticks(a.output_names)
    ax.set_yticks(ticks)
    ax.set_yticklabels(nodes, fontsize=8)
    ax.set_xlabel("input (hinge moment)", labelpad=26)
    ax.set_ylabel("output: sensor node (its 6 IMU signals)", labelpad=26)
    ax.zaxis.set_major_formatter(ScalarFormatter(useMathText=True))
    ax.ticklabel_format(axis="z", style="sci", scilimits=(-2, 2))
    ax.zaxis.set_rotate_label(False)
    ax.set_zlabel(f"|AMP_{mode}|", labelpad=6, rotation=90)
    ax.set_title("(a) as in the paper's Fig. 5")
    mp = figure.add_subplot(grid[0, 1])
    image = mp.imshow(height, aspect="auto", cmap="viridis", origin="lower", interpolation="nearest")
    mp.set_xticks(np.arange(n_u))
    mp.set_xticklabels(a.input_names, rotation=45, ha="right", fontsize=8)
    mp.set_yticks(np.arange(n_y))
    mp.set_yticklabels(a.output_names, fontsize=7.5)
    mp.set_xlabel("input (hinge moment)")
    for rank, pair in enumerate(result.ranking(mode, top=3), 1):
        i, k = a.output_names.index(pair.output), a.input_names.index(pair.input)
        mp.text(
            k, i, str(rank), ha="center", va="center", fontsize=8, color="white" if height[i, k] < 0.6 * top else "black", fontweight="bold"
        )
    colorbar = figure.colorbar(image, ax=mp, fraction=0.05, pad=0.02)
    colorbar.set_label(f"|AMP_{mode}| (output unit per N·m·s)")
    mp.set_title("(b) every pair, the three largest numbered")
    best = result.ranking(mode, top=1)[0]
    figure.suptitle(
        f"Time response residual |AMP_{mode}| of {m.kind} mode {mode} ({m.freq_hz:.3g} Hz, ζ = {m.damping:.3g})"
        f"{_condition_text(a)}, Eq. (16); largest: {best.output} due to {best.input}"
    )
    return save_figure(figure, path)


def plot_impulse_check(check: ImpulseCheck, path: str | os.PathLike) -> Path:
    """Fig. 5b: impulse response of (input, output), kernel simulation (Eq. 13) vs modal sum (Eq. 15)."""
    figure = Figure(figsize=(9, 4.8))
    ax = figure.add_subplot(1, 1, 1)
    k = check.mode.index
    ax.plot(check.t, check.simulated, color="tab:blue", lw=2.2, label=r"$Z\,e^{Nt}G$, Rust kernel (Eq. 13)")
    ax.plot(check.t, check.modal_sum, "--", color="tab:orange", lw=1.2, label=r"$\sum_j AMP_j\,e^{\lambda_j t}$ (Eq. 15)")
    ax.plot(
        check.t,
        check.mode_term,
        ":",
        color="tab:red",
        lw=1.4,
        label=rf"mode {k} alone: $2\,\mathrm{{Re}}(AMP_{{{k}}}\,e^{{\lambda_{{{k}}} t}})$",
    )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"{check.output} ({_signal_unit(check.output)} per N·m·s)")
    ax.set_title(f"Impulse response {check.output} / {check.input}: max relative deviation {check.max_error:.1e}")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8)
    figure.tight_layout()
    return save_figure(figure, path)


def plot_flutter(result: FlutterResult, path: str | os.PathLike) -> Path:
    """Damping (%) and frequency (Hz) of the tracked modes against the swept variable, as PNG."""
    label = "altitude (m)" if result.variable == ALTITUDE else "true airspeed (m/s)"
    fig = Figure(figsize=(11, 8))
    ax_z, ax_f = fig.subplots(2, 1, sharex=True)
    for k, (name, style) in enumerate(zip(result.mode_names, curve_styles(len(result.mode_names)))):
        ax_z.plot(result.values, 100.0 * result.damping[:, k], lw=1.2, label=f"{k + 1}: {name}", **style)
        ax_f.plot(result.values, result.freq_hz[:, k], lw=1.2, **style)
    ax_z.axhline(0.0, color="k", lw=0.8)
    if result.flutter is not None:
        for ax, y in ((ax_z, 0.0), (ax_f, result.flutter.freq_hz)):
            ax.plot([result.flutter.value], [y], "ro", ms=7)
        ax_z.set_title(
            f"flutter at {result.flutter.value:.6g} ({label}), {result.flutter.freq_hz:.3g} Hz, "
            f"q = {result.flutter.dynamic_pressure:.4g} Pa"
        )
    else:
        ax_z.set_title(f"no mode crosses zero damping from {result.values[0]:.6g} to {result.values[-1]:.6g} ({label})")
    # Lightly damped modes (0.01-0.1 %) beside well damped ones (a few %): linear up to 0.1 %, logarithmic beyond.
    ax_z.set_yscale("symlog", linthresh=0.1, linscale=1.0)
    lowest = float(np.nanmin(100.0 * result.damping))
    ax_z.set_ylim(bottom=min(-0.02, 1.3 * lowest))
    ax_z.set_ylabel("damping ratio (%), linear below 0.1 %")
    ax_f.set_ylabel("frequency (Hz)")
    ax_f.set_xlabel(label)
    ax_z.legend(fontsize=7.5, ncol=2, loc="center left", bbox_to_anchor=(1.01, 0.0))
    for ax in (ax_z, ax_f):
        ax.grid(True, alpha=0.4)
    fig.tight_layout()
    return save_figure(fig, path)
