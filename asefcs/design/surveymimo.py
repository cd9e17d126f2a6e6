r"""The survey of a MIMO design at one design point: the counterpart of the SISO survey's Figs. 6-12.

With the loop broken at the surfaces, L_i = T K P_s (n_s x n_s, :func:`asefcs.design.mimocheck.surface_loop`),
and at the fed-back signals, L_o = P_s T K (n_y x n_y), the sensitivities are S = (I + L)⁻¹ and the
complementary sensitivities T = L S = I − S at the plant input and at the plant output (Skogestad &
Postlethwaite, Multivariable Feedback Control, 2nd ed., Sec. 3.3). Drawn:

* ``mimo_poles``: the aeroelastic modes open and closed loop in the s-plane and as damping against frequency,
  with every target's damping;
* ``mimo_sigma``: σ̄ and σ_ min of S and T at the plant input and at the plant output against frequency;
* ``mimo_disk``: the balanced disk margin at the plant input against frequency (every surface perturbed at once;
  python-control ``disk_margins``, Seiler, Packard & Gahinet 2020), with the required α;
* ``mimo_loops``: each surface's loop with the others closed, L_k = 1/S_kk − 1, magnitude and phase, with its
  gain and phase margins (MIL-F-9490D);
* ``mimo_time``: the response to an initial deflection in each target mode's shape, open and closed loop: every
  fed-back signal and every surface's command (the continuous loop, limits inactive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from ..analysis.modes import damping_ratio
from ..plotting import LINE_STYLES, save_figure
from .mimo import MimoPlant, modal_form, modal_response
from .mimocheck import MimoRequirements, evaluate_point, loop_at_a_time, surface_loop

#: Initial modal displacement u_k(0) of the time responses (mass-normalised) and their length (s).
IC_AMPLITUDE = 0.01
T_END = 3.0


@dataclass(frozen=True)
class MimoSurvey:
    """The survey's ``numbers`` (JSON-able) and ``figures`` (label -> file name)."""

    numbers: dict
    figures: dict[str, str]


def sensitivities(plant: MimoPlant, compensator, omega: np.ndarray) -> dict[str, np.ndarray]:
    """S and T at the plant input (surfaces) and output (fed-back signals) at ω (module docstring): name -> (n_ω, n, n)."""
    form = modal_form(compensator.A, compensator.B, compensator.C, compensator.D)
    L_i = surface_loop(plant, form, omega)
    L_o = plant.surface_response(omega) @ plant.allocation @ modal_response(form, omega)
    out = {}
    for where, L in (("input", L_i), ("output", L_o)):
        S = np.linalg.inv(np.eye(L.shape[-1])[None] + L)
        out[f"S_{where}"], out[f"T_{where}"] = S, np.eye(L.shape[-1])[None] - S
    return out


def _peak(omega: np.ndarray, sv: np.ndarray) -> dict:
    k = int(np.argmax(sv))
    return {"peak_db": float(20.0 * np.log10(sv[k])), "at_hz": float(omega[k] / (2.0 * math.pi))}


def mimo_survey(plant: MimoPlant, compensator, requirements: MimoRequirements, out, progress=lambda d, t, w: None) -> MimoSurvey:
    """The survey of the module docstring in ``out``."""
    out = Path(out)
    report = evaluate_point(plant, compensator, requirements)
    omega = plant.frequency_grid(np.concatenate([np.linalg.eigvals(np.asarray(compensator.A)), report.eigenvalues]))
    hz = omega / (2.0 * math.pi)
    progress(0, 5, "closed-loop poles")
    figures = {"mimo_poles": _poles(plant, report, requirements, out)}
    progress(1, 5, "singular values of S and T")
    sens = sensitivities(plant, compensator, omega)
    sv = {name: np.linalg.svd(m, compute_uv=False) for name, m in sens.items()}
    figures["mimo_sigma"] = _sigma(hz, sv, out)
    progress(2, 5, "disk margin")
    loop = control.series(plant.surface_plant(), compensator, control.ss([], [], [], plant.allocation))
    alpha, _, _ = control.disk_margins(loop, omega, skew=0.0, returnall=True)
    figures["mimo_disk"] = _disk(hz, np.asarray(alpha, dtype=float), requirements.disk_margin, out)
    progress(3, 5, "loops with the others closed")
    L_k = loop_at_a_time(surface_loop(plant, compensator, omega))
    figures["mimo_loops"] = _loops(hz, L_k, plant.surfaces, report.loop_margins, out)
    progress(4, 5, "initial-condition responses")
    time_numbers, figures["mimo_time"] = _time(plant, report.closed, requirements.target_names, out)
    worst = int(np.argmin(alpha))
    numbers = {
        "kind": "mimo",
        "altitude_m": plant.condition.altitude,
        "outputs": list(plant.outputs),
        "surfaces": list(plant.surfaces),
        "closed_loop_poles": [
            {"mode": m.index, "structural_mode": m.structural_name, "damping_open": m.damping, "damping_closed": damping_ratio(lam)}
            for m, lam in zip(plant.open_loop.aeroelastic_modes, report.modes_closed)
        ],
        "sigma_max": {name: _peak(omega, s[:, 0]) for name, s in sv.items()},
        "disk_margin": {"alpha": float(alpha[worst]), "at_hz": float(hz[worst]), "required": requirements.disk_margin},
        "loop_margins": {
            surface: {"gain_margin_db": m.gain_margin_db, "phase_margin_deg": m.phase_margin_deg}
            for surface, m in zip(plant.surfaces, report.loop_margins)
        },
        "initial_condition_response": time_numbers,
    }
    return MimoSurvey(numbers, figures)


def _save(fig: Figure, out: Path, name: str) -> str:
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return f"{name}.png"


def _poles(plant: MimoPlant, report, requirements: MimoRequirements, out: Path) -> str:
    fig = Figure(figsize=(13, 5))
    plane, chart = fig.subplots(1, 2)
    targets = dict(requirements.targets)
    for m, lam in zip(plant.open_loop.aeroelastic_modes, report.modes_closed):
        colour = "tab:red" if m.structural_name in targets else "tab:blue"
        f_open, f_closed = m.eigenvalue.imag / (2 * math.pi), lam.imag / (2 * math.pi)
        plane.plot(m.eigenvalue.real, f_open, "x", color=colour, ms=7)
        plane.plot(lam.real, f_closed, "o", mfc="none", color=colour, ms=7)
        chart.annotate("", (f_closed, damping_ratio(lam)), (f_open, m.damping), arrowprops={"arrowstyle": "->", "color": colour, "lw": 0.8})
        chart.plot(f_open, max(m.damping, 1e-5), "x", color=colour, ms=7)
        chart.plot(f_closed, max(damping_ratio(lam), 1e-5), "o", mfc="none", color=colour, ms=7)
        chart.annotate(f"{m.index}", (f_closed, damping_ratio(lam)), textcoords="offset points", xytext=(4, 4), fontsize=7)
    others = [x for x in report.eigenvalues if x.imag > 0 and all(abs(x - y) > 1e-9 for y in report.modes_closed)]
    fmax = 1.2 * max(m.eigenvalue.imag for m in plant.open_loop.aeroelastic_modes) / (2 * math.pi)
    near = [x for x in others if x.imag / (2 * math.pi) < fmax and x.real > -0.6 * fmax * 2 * math.pi]
    plane.plot([x.real for x in near], [x.imag / (2 * math.pi) for x in near], "+", color="0.4", ms=6, label="compensator, actuator, delay")
    for name, zeta in targets.items():
        chart.axhline(zeta, color="tab:red", ls=":", lw=0.8)
        chart.annotate(
            f"target {plant.mode_by_structure(name).index}: ζ {zeta:g}",
            (0.01, zeta),
            xycoords=("axes fraction", "data"),
            textcoords="offset points",
            xytext=(0, 3),
            fontsize=7,
            color="tab:red",
        )
    plane.plot([], [], "kx", label="open loop")
    plane.plot([], [], "ko", mfc="none", label="closed loop")
    plane.plot([], [], "s", color="tab:red", label="target modes")
    plane.set(xlabel="Re λ (1/s)", ylabel="Im λ / 2π (Hz)", title=f"Closed-loop poles at {plant.condition.altitude:.0f} m")
    chart.set(xlabel="frequency (Hz)", ylabel="damping ratio ζ", title="Damping of every aeroelastic mode, open (x) → closed (o)")
    zetas = [z for m, lam in zip(plant.open_loop.aeroelastic_modes, report.modes_closed) for z in (m.damping, damping_ratio(lam))]
    floor = max(1e-5, 0.5 * min(z for z in zetas + list(targets.values()) if z > 0.0))
    chart.set_yscale("log")
    chart.set_ylim(floor, 2.0 * max(zetas + list(targets.values())))
    if min(zetas) <= 0.0:
        chart.text(0.01, 0.02, f"modes with ζ ≤ {floor:.1g} drawn at the bottom", transform=chart.transAxes, fontsize=7)
    for ax in (plane, chart):
        ax.grid(True, lw=0.3)
    plane.legend(fontsize=7, loc="lower left")
    return _save(fig, out, "mimo_poles")


def _sigma(hz: np.ndarray, sv: dict[str, np.ndarray], out: Path) -> str:
    fig = Figure(figsize=(13, 7))
    axes = fig.subplots(2, 2, sharex=True)
    for row, kind in enumerate(("S", "T")):
        for col, where in enumerate(("input", "output")):
            ax, s = axes[row, col], sv[f"{kind}_{where}"]
            ax.semilogx(hz, 20 * np.log10(s[:, 0]), lw=1.0, label="σ̄ (largest)")
            ax.semilogx(hz, 20 * np.log10(np.maximum(s[:, -1], 1e-12)), lw=0.8, ls="--", label="σ (smallest)")
            k = int(np.argmax(s[:, 0]))
            ax.plot(hz[k], 20 * np.log10(s[k, 0]), "kv", ms=5, label=f"peak {20 * np.log10(s[k, 0]):.1f} dB at {hz[k]:.2f} Hz")
            ax.set(title=f"{kind} at the plant {where} ({'surfaces' if where == 'input' else 'fed-back signals'})", ylabel="dB")
            ax.set_ylim(max(-80.0, ax.get_ylim()[0]), None)
            ax.grid(True, which="both", lw=0.3)
            ax.legend(fontsize=7, loc="lower left" if kind == "S" else "upper left")
    for col in range(2):
        axes[1, col].set_xlabel("frequency (Hz)")
    return _save(fig, out, "mimo_sigma")


def _disk(hz: np.ndarray, alpha: np.ndarray, required: float, out: Path) -> str:
    fig = Figure(figsize=(10, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    shown = np.minimum(alpha, 2.0)
    ax.semilogx(hz, shown, lw=1.0, label="balanced disk margin α(ω), all surfaces at once")
    ax.axhline(required, color="tab:red", ls=":", lw=1.0, label=f"required α {required:g}")
    k = int(np.argmin(alpha))
    ax.plot(hz[k], alpha[k], "kv", ms=6, label=f"least α {alpha[k]:.3f} at {hz[k]:.2f} Hz")
    ax.set(xlabel="frequency (Hz)", ylabel="α (clipped at 2)", title="Disk margin at the plant input against frequency", ylim=(0, 2.05))
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, out, "mimo_disk")


def _loops(hz: np.ndarray, L_k: np.ndarray, surfaces, margins, out: Path) -> str:
    fig = Figure(figsize=(12, 7))
    mag, phase = fig.subplots(2, 1, sharex=True)
    for k, surface in enumerate(surfaces):
        m = margins[k]
        gm = "∞" if m.gain_margin_db is None else f"{m.gain_margin_db:.1f} dB"
        pm = "∞" if m.phase_margin_deg is None else f"{m.phase_margin_deg:.0f}°"
        style = {"lw": 0.9 + 0.6 * (k % 2), "ls": LINE_STYLES[k % len(LINE_STYLES)]}
        line = mag.semilogx(hz, 20 * np.log10(np.abs(L_k[:, k])), label=f"{surface}: GM {gm}, PM {pm}", **style)[0]
        wrapped = np.degrees(np.angle(L_k[:, k])) % 360.0 - 360.0
        wrapped[np.flatnonzero(np.abs(np.diff(wrapped)) > 180.0) + 1] = np.nan  # no line across the wrap
        phase.semilogx(hz, wrapped, color=line.get_color(), **style)
    mag.axhline(0.0, color="k", lw=0.6)
    mag.axhline(-6.0, color="k", ls=":", lw=0.6, label="−6 dB")
    for edge in (-180.0 - 45.0, -180.0 + 45.0):
        phase.axhline(edge, color="k", ls=":", lw=0.6)
    phase.axhline(-180.0, color="k", lw=0.6)
    mag.set(ylabel="|L_k| (dB)", title="Each surface's loop with the others closed, L_k = 1/S_kk − 1")
    mag.set_ylim(max(-80.0, mag.get_ylim()[0]), None)
    phase.set(xlabel="frequency (Hz)", ylabel="phase (deg, wrapped to [−360, 0))", ylim=(-360.0, 0.0), yticks=np.arange(-360, 1, 45))
    for ax in (mag, phase):
        ax.grid(True, which="both", lw=0.3)
    mag.legend(fontsize=8, loc="lower left")
    return _save(fig, out, "mimo_loops")


def _time(plant: MimoPlant, closed: control.StateSpace, targets, out: Path) -> tuple[dict, str]:
    t = np.arange(0.0, T_END, 1e-3)
    n_p, n_y, n_u = plant.plant.nstates, plant.n_y, plant.n_u
    rom = plant.system.rom
    fig = Figure(figsize=(4.6 * (n_y + 1), 2.6 * len(targets) + 0.8))
    axes = fig.subplots(len(targets), n_y + 1, sharex=True, squeeze=False)
    numbers = {}
    for row, name in enumerate(targets):
        x0 = np.zeros(n_p)
        x0[plant.structural_states[rom.mode_names.index(name)][1]] = IC_AMPLITUDE
        y_open = control.initial_response(plant.plant, T=t, X0=x0).outputs.reshape(n_y, -1)
        resp = control.initial_response(closed, T=t, X0=np.concatenate([x0, np.zeros(closed.nstates - n_p)])).outputs
        y_closed, commands = resp[:n_y], resp[n_y + n_u :]
        surfaces = plant.allocation @ commands
        mode = plant.mode_by_structure(name).index
        for i, label in enumerate(plant.outputs):
            ax = axes[row, i]
            ax.plot(t, y_open[i], lw=0.6, color="tab:gray", label="open loop")
            ax.plot(t, y_closed[i], lw=0.8, color="tab:blue", label="closed loop")
            ax.set_ylabel("m/s²" if label.endswith(("ax", "ay", "az")) else "rad/s")
            if row == 0:
                ax.set_title(label, fontsize=10)
        axes[row, 0].set_ylabel(f"mode {mode} deflected\n{name}\n\n{axes[row, 0].get_ylabel()}", fontsize=8)
        ax = axes[row, n_y]
        for i, surface in enumerate(plant.surfaces):
            ax.plot(t, np.degrees(surfaces[i]), lw=0.8, ls=LINE_STYLES[i % len(LINE_STYLES)], label=surface)
        ax.set_ylabel("deg")
        if row == 0:
            ax.set_title("surface commands T·c (limits inactive)", fontsize=10)
        for ax in axes[row]:
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=6, loc="upper right")
        numbers[name] = {
            "mode": mode,
            "peak_surface_command_deg": {s: math.degrees(float(np.max(np.abs(surfaces[i])))) for i, s in enumerate(plant.surfaces)},
            "rms_open": {y: float(np.sqrt(np.mean(y_open[i] ** 2))) for i, y in enumerate(plant.outputs)},
            "rms_closed": {y: float(np.sqrt(np.mean(y_closed[i] ** 2))) for i, y in enumerate(plant.outputs)},
        }
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(f"Response to an initial deflection u(0) = {IC_AMPLITUDE:g} in each target mode's shape, continuous loop")
    return numbers, _save(fig, out, "mimo_time")
