"""The report of a MIMO design (docs/mimo.md): its sections, its headline numbers, and a SISO and a MIMO design side by
side when one run flies both (the second family of FCS stages, :mod:`asefcs.pipeline.mimostages`)."""

from __future__ import annotations

from .blocks import interval, table, text, unit

#: The prefix of the second family of FCS stages (asefcs.pipeline.mimostages.FAMILY).
FAMILY = "mimo_"


def is_mimo(result: dict) -> bool:
    return result.get("kind") == "mimo"


def design_point(design: dict, altitude_m: float | None) -> dict:
    """The design point of a MIMO design nearest ``altitude_m`` (the first when None)."""
    if altitude_m is None:
        return design["points"][0]
    return min(design["points"], key=lambda p: abs(p["altitude_m"] - altitude_m))


def design_key_numbers(design: dict) -> dict:
    """The headline numbers of a MIMO design: every target's damping open and closed at the first design point, the
    worst margins over the design points, whether every requirement was met."""
    point, worst = design["points"][0], design["worst"]
    return {
        "kind": "mimo",
        "inputs": design["inputs"],
        "outputs": design["outputs"],
        "surfaces": design["surfaces"],
        "order": design["order"],
        "design_altitudes_m": [p["altitude_m"] for p in design["points"]],
        "targets": {
            name: {k: t[k] for k in ("mode", "damping_target", "damping_open", "damping_closed")}
            for name, t in point["requirements"]["targets"].items()
        },
        "target_mode": design["target_mode"],
        "gain_margin_db": worst["gain_margin_db"],
        "phase_margin_deg": worst["phase_margin_deg"],
        "disk_margin_alpha": worst["disk_margin_alpha"],
        "disk_margin_frequency_hz": worst["disk_margin_frequency_hz"],
        "largest_loss": worst["largest_loss"],
        "design_met": design["met"],
        "design_wall_s": design["design_wall_s"],
        "design_cpu_s": design["design_cpu_s"],
    }


def channel_key_numbers(results: dict) -> dict:
    """Every surface's peak deflection and rate (ROM simulation and FOM flight with the FCS) and every fed-back signal's
    amplitude reduction (FOM), where the stages ran."""
    out = {}
    simulate, flight = results.get("simulate"), results.get("flight_test")
    if simulate is not None and "per_surface" in simulate:
        out["rom_per_surface"] = simulate["per_surface"]
    if flight is not None and "per_surface" in flight:
        out["fom_per_surface"] = {name: s["with_fcs"] for name, s in flight["per_surface"].items()}
        out["fom_reduction"] = {name: s["reduction"] for name, s in flight["fed_back_signals"].items()}
        if "targets" in flight:
            out["fom_target_damping"] = {
                t["structural_mode"]: {
                    "mode": t["mode"],
                    "fom_closed": t["damping"]["identified"]["fom_closed"]["damping"],
                    "rom_closed": t["damping"]["identified"]["rom_closed"]["damping"],
                    "fom_closed_vs_rom_closed": t["damping"]["fom_closed_vs_rom_closed"],
                }
                for t in flight["targets"]
            }
    return out


# -- sections ----------------------------------------------------------------------------------------------------
def design_section(r: dict) -> list[dict]:
    req = r["requirements"]
    altitudes = ", ".join(f"{p['altitude_m']:.0f} m" for p in r["points"])
    blocks = [
        text(
            f"MIMO: {' + '.join(r['inputs'])} → {' + '.join(r['outputs'])} (surfaces {', '.join(r['surfaces'])}), one "
            f"{r['order']}-state compensator designed at {altitudes} at once "
            f"(structured multi-model tuning, docs/mimo.md) in {r['design_wall_s']:.1f} s ({r['design_cpu_s']:.1f} s CPU); sample "
            f"time {r['sample_time_s'] * 1e3:g} ms (delay {r['delay_s'] * 1e3:.3g} ms in the loop plant), rate limit "
            f"{r['rate_limit_deg_s']:g} deg/s, position limit {r['position_limit_deg']:g} deg on every surface. "
            f"Requirements {'met at every design point' if r['met'] else 'NOT met'}: targets "
            + ", ".join(f"{name} ζ ≥ {zeta:g}" for name, zeta in req["targets"].items())
            + f"; loss of damping ≤ max({req['loss_tolerance']:g}, {req['relative_loss']:g} ζ open); {req['gain_margin_db']:g} dB / "
            f"{req['phase_margin_deg']:g} deg loop at a time with the others closed; disk margin α ≥ {req['disk_margin_alpha']:g}."
        )
    ]
    rows = []
    for p in r["points"]:
        q = p["requirements"]
        gms = [m["gain_margin_db"] for m in p["loop_margins"] if m["gain_margin_db"] is not None]
        pms = [m["phase_margin_deg"] for m in p["loop_margins"] if m["phase_margin_deg"] is not None]
        rows.append(
            (
                f"{p['altitude_m']:.0f} m",
                *(t["damping_closed"] for t in q["targets"].values()),
                f"{q['worst_loss']:.2g} (mode {q['worst_loss_mode']}) / {q['worst_loss_allowed']:.2g}",
                min(gms) if gms else None,
                min(pms) if pms else None,
                _disk_margin(p["disk_margin"]),
                p["closed_loop_stable"],
                q["met"],
            )
        )
    names = list(r["points"][0]["requirements"]["targets"])
    blocks.append(
        table(
            "Every design point: target damping, worst loss of damping, least margins over the surfaces, disk margin",
            ("altitude", *(f"ζ {n}" for n in names), "worst loss / allowed", "GM (dB)", "PM (deg)", "disk α (at)", "stable", "met"),
            rows,
        )
    )
    point = r["points"][0]
    blocks.append(
        table(
            f"Damping of every aeroelastic mode at {point['altitude_m']:.0f} m, open and closed loop",
            ("mode", "structural mode", "f open (Hz)", "ζ open", "f closed (Hz)", "ζ closed", "target"),
            [
                (
                    m["mode"],
                    m["structural_mode"],
                    m["freq_hz_open"],
                    m["damping_open"],
                    m["freq_hz_closed"],
                    m["damping_closed"],
                    m["damping_target"],
                )
                for m in point["modes"]
            ],
        )
    )
    blocks.append(
        table(
            f"Loop at a time at each surface with the others closed, at {point['altitude_m']:.0f} m (MIL-F-9490D)",
            ("surface", "GM (dB)", "PM (deg)", "phase crossovers (Hz)"),
            [
                (m["surface"], m["gain_margin_db"], m["phase_margin_deg"], ", ".join(f"{f:.2f}" for f in m["phase_crossovers_hz"]))
                for m in point["loop_margins"]
            ],
        )
    )
    return blocks


def _disk_margin(disk: dict) -> str:
    """α and the frequency where it is least; an unstable closed loop has α 0 and no such frequency."""
    where = " (the closed loop is unstable)" if disk["frequency_hz"] is None else f" ({disk['frequency_hz']:.2f} Hz)"
    return f"{disk['alpha']:.3f}{where}"


def survey_section(r: dict) -> list[dict]:
    dm = r["disk_margin"]
    return [
        text(
            f"At {r['altitude_m']:.0f} m: balanced disk margin at the plant input α {dm['alpha']:.3f} at {dm['at_hz']:.2f} Hz "
            f"(required {dm['required']:g})."
        ),
        table(
            "Peak singular value of S and T at the plant input (surfaces) and output (fed-back signals)",
            ("function", "peak σ̄ (dB)", "at (Hz)"),
            [(name, v["peak_db"], v["at_hz"]) for name, v in r["sigma_max"].items()],
        ),
        table(
            "Response to an initial deflection in each target mode (continuous loop): peak surface command (deg)",
            ("initial deflection", *r["surfaces"]),
            [
                (f"mode {v['mode']} ({name})", *(v["peak_surface_command_deg"][s] for s in r["surfaces"]))
                for name, v in r["initial_condition_response"].items()
            ],
        ),
    ]


def surface_tables(r: dict, t_end: float, where: str) -> list[dict]:
    """Every surface's activity and every fed-back signal's amplitudes of a ``simulate`` or ``flight_test`` result."""
    blocks = []
    surfaces = r.get("per_surface", {})
    flight = where == "FOM"
    if surfaces:
        rows = []
        for name, s in surfaces.items():
            w = s["with_fcs"] if flight else s
            rows.append(
                (
                    name,
                    w["peak_deflection_deg"],
                    w["peak_command_deg"],
                    w["peak_rate_deg_s"],
                    interval(w["rate_limit_active_s"], t_end),
                    interval(w["saturation_active_s"], t_end),
                )
            )
        blocks.append(
            table(
                f"Every surface with the FCS ({where}): peak position (actuator output), peak command after the limits, peak "
                "rate, and when its own rate limit and saturation acted",
                ("surface", "peak position (deg)", "peak command (deg)", "peak rate (deg/s)", "rate limit active", "saturation active"),
                rows,
            )
        )
    signals = r.get("fed_back_signals", {})
    if signals and flight:
        blocks.append(
            table(
                f"Every fed-back signal's amplitude {r['oscillation']['delay_s']:g} s after the FCS takes over (FOM)",
                ("signal", "without FCS", "with FCS", "reduction"),
                [(name, s["amplitude_without_fcs"], s["amplitude_with_fcs"], s["reduction"]) for name, s in signals.items()],
            )
        )
    elif signals:
        blocks.append(
            table(
                "Every fed-back signal's amplitude before engage and after it (ROM)",
                ("signal", "before engage", "after engage", "reduction", "at the end"),
                [
                    (name, s["amplitude_before_engage"], s["amplitude_after_engage"], s["reduction"], s["amplitude_at_end"])
                    for name, s in signals.items()
                ],
            )
        )
    if flight and "targets" in r:
        blocks.append(
            table(
                "Damping of every target mode, each from a flight started in its own shape (ERA on the first fed-back signal)",
                ("target mode", "ζ FOM open", "ζ FOM closed", "ζ ROM closed", "ζ design closed", "FOM vs ROM", "met"),
                [
                    (
                        f"{t['mode']} ({t['structural_mode']})",
                        t["damping"]["identified"]["fom_open"]["damping"],
                        t["damping"]["identified"]["fom_closed"]["damping"],
                        t["damping"]["identified"]["rom_closed"]["damping"],
                        t["damping"]["design_closed"],
                        t["damping"]["fom_closed_vs_rom_closed"],
                        t["damping"].get("met"),
                    )
                    for t in r["targets"]
                ],
            )
        )
    return blocks


# -- SISO and MIMO side by side -------------------------------------------------------------------------------------
def side_by_side(results: dict) -> list[dict]:
    """The comparison of the run's SISO design (the FCS stages) and MIMO design (the second family), or [] when the
    run did not fly both."""
    siso, mimo = results.get("design"), results.get(FAMILY + "design")
    if siso is None or mimo is None or is_mimo(siso) or not is_mimo(mimo):
        return []
    point = design_point(mimo, mimo.get("flight_altitude_m"))
    siso_modes = {m["structural_mode"]: m for m in siso["modes"]}
    blocks = [
        text(
            f"SISO: {siso['input']} → {siso['output']}, order {siso['compensator']['order']}, target mode {siso['target_mode']}. "
            f"MIMO: {' + '.join(mimo['inputs'])} → {' + '.join(mimo['outputs'])}, order {mimo['order']}, targets "
            + ", ".join(f"{t['mode']} ({t['structural_mode']}) ζ ≥ {t['damping_target']:g}" for t in mimo["target_modes"])
            + f"; the MIMO numbers at its design point {point['altitude_m']:.0f} m."
        ),
        table(
            "Damping of every aeroelastic mode: open loop, SISO and MIMO closed loop (ROM)",
            ("mode", "structural mode", "f (Hz)", "ζ open", "ζ SISO", "ζ MIMO"),
            [
                (
                    m["mode"],
                    m["structural_mode"],
                    m["freq_hz_open"],
                    m["damping_open"],
                    siso_modes.get(m["structural_mode"], {}).get("damping_closed"),
                    m["damping_closed"],
                )
                for m in point["modes"]
            ],
        ),
    ]
    gms = [m["gain_margin_db"] for m in point["loop_margins"] if m["gain_margin_db"] is not None]
    pms = [m["phase_margin_deg"] for m in point["loop_margins"] if m["phase_margin_deg"] is not None]
    blocks.append(
        table(
            "Margins (MIMO: the least over its surfaces, loop at a time with the others closed; disk margin all at once)",
            ("quantity", "SISO", "MIMO", "required"),
            [
                ("gain margin (dB)", siso["gain_margin_db"], min(gms) if gms else None, "≥ 6"),
                ("phase margin (deg)", siso["phase_margin_deg"], min(pms) if pms else None, "≥ 45"),
                (
                    "disk margin α at the plant input",
                    None,
                    point["disk_margin"]["alpha"],
                    f"≥ {mimo['requirements']['disk_margin_alpha']:g}",
                ),
                ("requirements met", siso["requirements"].get("met"), mimo["met"], None),
            ],
        )
    )
    for stage, where in (("simulate", "ROM simulation"), ("flight_test", "FOM flight test")):
        a, b = results.get(stage), results.get(FAMILY + stage)
        if a is None or b is None:
            continue
        rows = []
        for label, r in (("SISO", a), ("MIMO", b)):
            for name, s in r.get("per_surface", {}).items():
                w = s["with_fcs"] if stage == "flight_test" else s
                rows.append(
                    (
                        f"{label}: {name}",
                        w["peak_deflection_deg"],
                        w["peak_rate_deg_s"],
                        interval(w["rate_limit_active_s"], r["t_end_s"]),
                        interval(w["saturation_active_s"], r["t_end_s"]),
                    )
                )
        blocks.append(
            table(
                f"Peak deflection and rate of every surface with the FCS, {where}",
                ("design: surface", "peak position (deg)", "peak rate (deg/s)", "rate limit active", "saturation active"),
                rows,
            )
        )
    a, b = results.get("flight_test"), results.get(FAMILY + "flight_test")
    if a is not None and b is not None:
        rows = []
        for label, r in (("SISO", a), ("MIMO", b)):
            for name, s in r.get("fed_back_signals", {r["signal"]: r["oscillation"]}).items():
                rows.append((f"{label}: {name} ({unit(name)})", s["amplitude_without_fcs"], s["amplitude_with_fcs"], s["reduction"]))
        blocks.append(
            table(
                f"FOM amplitude reduction of every fed-back signal {a['oscillation']['delay_s']:g} s after the FCS takes over",
                ("design: signal", "without FCS", "with FCS", "reduction"),
                rows,
            )
        )
        rows = [
            (
                "SISO",
                a["ic_mode"],
                a["damping"]["identified"]["fom_closed"]["damping"],
                a["damping"]["identified"]["rom_closed"]["damping"],
                a["damping"]["fom_closed_vs_rom_closed"],
            )
        ]
        for t in b.get("targets", []):
            ident = t["damping"]["identified"]
            rows.append(
                (
                    "MIMO",
                    t["mode"],
                    ident["fom_closed"]["damping"],
                    ident["rom_closed"]["damping"],
                    t["damping"]["fom_closed_vs_rom_closed"],
                )
            )
        blocks.append(
            table(
                "Identified damping of the target modes with the FCS (ERA), FOM against ROM",
                ("design", "mode", "ζ FOM", "ζ ROM", "relative difference"),
                rows,
            )
        )
    return blocks
