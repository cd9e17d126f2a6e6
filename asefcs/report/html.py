"""The HTML report of a run: one self-contained file, figures embedded as base64 PNG, rendered from the summary.

The page states what the models are (the notes of :mod:`.summary`: the built-in ROM is the
strip-theory example ROM; where FOM results appear, that the FOM's aerodynamics are UVLM, not Euler
CFD), then one section per stage in run order with its tables and figures, then the run time of
every stage. A stage is drawn by its renderer in :data:`SECTIONS`; a stage without one (a stage
added to the registry later) gets a table of its scalar numbers and every figure it wrote, so the
report needs no change to show it. Everything is escaped by Jinja2's autoescape.
"""

from __future__ import annotations

import base64
from collections.abc import Callable
from pathlib import Path

import jinja2

from ..fileio import atomic_write
from . import mimo
from .blocks import interval as _interval
from .blocks import number
from .blocks import table as _table
from .blocks import text as _text
from .blocks import unit as _unit

#: Captions of the figures, by the label a stage gives them.
CAPTIONS = {
    "fig4": "Fig. 4: aeroelastic open-loop eigenvalues of N (Eq. 12)",
    "fig5": "Fig. 5: time response residual |AMP_j| of the ranked mode (Eq. 16)",
    "fig5b": "Impulse response of the top pair: Rust-kernel simulation (Eq. 13) against the modal sum (Eq. 15)",
    "flutter": "Damping and frequency of the tracked aeroelastic modes against altitude (flutter boundary)",
    "fig07": "Fig. 7: controller structure of the design, negative feedback through the surfaces' limits and actuators",
    "fig16": "Fig. 16: control system structure of the design file (Sens, mixers, Filt, Comp, limits, Act, hinge stiffness)",
    "fig17": "Fig. 17: the FCS as one function u = FCS(y, r), called once per sample by the aircraft model",
    "fig06": "Fig. 6: root locus of the bare flexible airframe with actuator",
    "fig08": "Fig. 8: root locus of the designed loop g·K·P",
    "fig09": "Fig. 9: response to an initial deflection in the target mode, open and closed loop",
    "fig10": "Fig. 10: input-to-system sensitivity 1/(1 + L)",
    "fig11": "Fig. 11: compensator frequency response K(jω)",
    "fig12": "Fig. 12: loop transfer function L = K·P with crossovers and margins",
    "fig13": "Fig. 13: sensor response, FCS engaged at the dashed line (ROM)",
    "fig14": "Fig. 14: surface position with the position limit (ROM)",
    "fig15": "Fig. 15: surface rate with the rate limit (ROM)",
    "fig18": "Fig. 18: nose lateral acceleration in the FOM, compiled FCS active from t = 0",
    "fig19": "Fig. 19: aileron position (actuator output) in the FOM, FCS active",
    "fig20": "Fig. 20: aileron rate (actuator output) in the FOM, FCS active; the rate limit acts on the command into the actuator",
    "fig21": "Fig. 21: nose lateral acceleration in the FOM with and without the FCS",
    "fig21b": "ROM against FOM from the same initial deflection, without and with the FCS, with the last 0.3 s drawn large",
    "chart": "Envelope clearance chart: least damping ratio of every point, the envelope's boundary, the 1.15 V_L line, "
    "flutter boundaries FCS off and on, failed and out-of-validity points",
}

_PAGE = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined).from_string("""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>asefcs run report</title>
<style>
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #bbb; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f0f0f0; } td.t, th.t { text-align: left; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: .3em 0; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #444; }
.note { background: #fff7e0; border-left: 4px solid #e0a800; padding: .5em 1em; margin: .8em 0; }
.fail { color: #b00; font-weight: bold; } .pass { color: #070; font-weight: bold; }
</style></head><body>
<h1>asefcs run report</h1>
<p>Configuration <code>{{ s.config }}</code>{% if s.quick %} (<b>--quick</b>: shortened simulations){% endif %}, asefcs {{ s.asefcs_version }},
output <code>{{ s.out }}</code>. Overall: {% if s.passed %}<span class="pass">every stage passed</span>{% else %}<span class="fail">a stage did not pass</span>{% endif %}.</p>
{% for note in s.notes %}<p class="note">{{ note }}</p>
{% endfor %}
{% for section in sections %}<h2 id="{{ section.name }}">{{ section.title }}</h2>
{% for block in section.blocks %}{% if block.kind == "text" %}<p>{{ block.text }}</p>
{% elif block.kind == "table" %}<table><caption>{{ block.caption }}</caption>
<tr>{% for h in block.headers %}<th{% if loop.first %} class="t"{% endif %}>{{ h }}</th>{% endfor %}</tr>
{% for row in block.rows %}<tr>{% for cell in row %}<td{% if loop.first %} class="t"{% endif %}>{{ cell }}</td>{% endfor %}</tr>
{% endfor %}</table>
{% elif block.kind == "figure" %}<figure><img alt="{{ block.label }}" src="data:image/png;base64,{{ block.data }}">
<figcaption>{{ block.caption }}</figcaption></figure>
{% endif %}{% endfor %}{% endfor %}
<h2 id="times">Run time of each stage</h2>
<table><caption>Stage outputs are keyed by a hash of their inputs; a cached stage was computed in an earlier run</caption>
<tr><th class="t">stage</th><th>key</th><th>this run</th><th>compute time (s)</th><th>time in this run (s)</th><th>passed</th></tr>
{% for st in s.stages %}<tr><td class="t">{{ st.name }}</td><td>{{ st.key[:12] }}</td><td>{{ "cached" if st.cached else "computed" }}</td>
<td>{{ "%.2f"|format(st.compute_s) }}</td><td>{{ "%.2f"|format(st.run_s) }}</td><td>{{ "yes" if st.passed else "NO" }}</td></tr>
{% endfor %}<tr><td class="t">total</td><td></td><td></td><td></td><td>{{ "%.2f"|format(s.total_s) }}</td><td></td></tr></table>
</body></html>
""")


def _rom(r: dict) -> list[dict]:
    return [
        _table(
            "ROM",
            ("quantity", "value"),
            [
                ("kind", r["kind"]),
                ("source", r["source"]),
                ("fluid states n_w", r["n_fluid_states"]),
                ("modes n_m", r["n_modes"]),
                ("inputs", ", ".join(r["inputs"])),
                ("sensor nodes", ", ".join(r["sensors"])),
                ("Mach", r["mach"]),
                ("l_ref (m)", r["l_ref_m"]),
            ],
        )
    ]


def _analyze(r: dict) -> list[dict]:
    c = r["condition"]
    where = f"altitude {c['altitude_m']:.0f} m, " if c["altitude_m"] is not None else ""
    blocks = [
        _text(
            f"Flight condition: {where}p∞ {c['p_inf_pa']:.0f} Pa, ρ∞ {c['rho_inf_kg_m3']:.4g} kg/m³, Mach {c['mach']:g}, "
            f"U {c['speed_m_s']:.1f} m/s, q {c['dynamic_pressure_pa']:.0f} Pa. Aeroelastic system "
            f"{'stable' if r['stable'] else 'UNSTABLE'}; fluid ROM {'stable' if r['fluid_stable'] else 'UNSTABLE'} "
            f"(max Re of −H: {number(r['fluid_max_real_part'])} 1/s); {r['n_fluid_modes']} fluid modes, least damping "
            f"{number(r['least_damped_fluid_damping'])}."
        )
    ]
    light = set(r["lightly_damped"])
    blocks.append(
        _table(
            "Aeroelastic modes of N (Eq. 14): damped frequency and damping ratio",
            ("mode", "structural mode", "f (Hz)", "ζ", "Re λ (1/s)", "lightly damped"),
            [(m["index"], m["structural_mode"], m["freq_hz"], m["damping"], m["eigenvalue"][0], m["index"] in light) for m in r["modes"]],
        )
    )
    blocks.append(
        _table(
            f"Residual ranking of mode {r['residual_mode']}, |AMP_{r['residual_mode']}(i,k)| of Eq. (16)",
            ("rank", "input", "output", "|AMP| (output unit per N·m, 1/s)", "phase (deg)"),
            [(p["rank"], p["input"], p["output"], p["amplitude"], p["phase_deg"]) for p in r["residuals"]],
        )
    )
    check = r["impulse_check"]
    if check is not None:
        blocks.append(
            _text(
                f"Eq. (15) modal sum against the Rust-kernel impulse response of {check['output']}/{check['input']}: "
                f"max relative deviation {check['max_relative_error']:.2e}."
            )
        )
    return blocks


def _flutter(r: dict) -> list[dict]:
    lo, hi = r["altitude_range_m"]
    if r["flutter_altitude_m"] is None:
        head = "no flutter in the range" + (" (a mode is unstable at the lowest altitude)" if r["unstable_at_start"] else "")
    else:
        head = (
            f"flutter at {r['flutter_altitude_m']:.0f} m ({r['flutter_altitude_m'] / 0.3048:.0f} ft), {r['flutter_freq_hz']:.3f} Hz, "
            f"q {r['flutter_dynamic_pressure_pa']:.0f} Pa, mode {r['flutter_mode']['index']} ({r['flutter_mode']['name']})"
        )
    return [
        _text(f"Altitude sweep from {lo:.0f} m to {hi:.0f} m at Mach {r['mach']:g}, {r['points']} points: {head}."),
        _table(
            "Damping zero crossings",
            ("mode", "name", "altitude (m)", "f (Hz)", "q (Pa)", "onset"),
            [(c["mode"], c["name"], c["altitude_m"], c["freq_hz"], c["dynamic_pressure_pa"], c["onset"]) for c in r["crossings"]],
            empty="No mode's damping crosses zero in the range.",
        ),
    ]


def _design(r: dict) -> list[dict]:
    req = r["requirements"]
    how = "automatic design" if r["automatic"] else f"compensator {r['compensator'].get('source')}"
    blocks = [
        _text(
            f"{r['input']} → {r['output']}, target mode {r['target_mode']} ({r['target_mode_frequency_hz']:.3f} Hz), "
            f"order-{r['compensator']['order']} compensator ({how}), {r['actuator']} actuator; sample time "
            f"{r['sample_time_s'] * 1e3:g} ms (the design allows for the sampled loop's delay of {r['delay_s'] * 1e3:.3g} ms), "
            f"engaged at {r['engage_time_s']:g} s, rate limit {r['rate_limit_deg_s']:g} deg/s, "
            f"position limit {r['position_limit_deg']:g} deg. Requirements " + ("met." if req.get("met") else "NOT met.")
        )
    ]
    blocks.append(
        _table(
            "Stability margins (MIL-F-9490D: 6 dB, 45 deg); unbounded margins are a dash",
            ("quantity", "value", "required", "met"),
            [
                ("gain margin (dB)", r["gain_margin_db"], req.get("gain_margin_db"), req.get("gain_margin_met")),
                ("phase margin (deg)", r["phase_margin_deg"], req.get("phase_margin_deg"), req.get("phase_margin_met")),
                ("min |1 + L|", r["stability_margin"], None, None),
                ("target damping", r["target_mode_damping_closed"], req.get("damping_target"), req.get("target_met")),
                ("closed loop stable", r["closed_loop_stable"], True, req.get("closed_loop_stable")),
                (
                    "largest loss of damping of another mode",
                    req.get("largest_loss"),
                    f"≤ {req['loss_tolerance']:g}" if "loss_tolerance" in req else None,
                    req.get("no_mode_loses_damping"),
                ),
            ],
        )
    )
    blocks.append(
        _table(
            "Damping of every aeroelastic mode, open and closed loop",
            ("mode", "structural mode", "f open (Hz)", "ζ open", "f closed (Hz)", "ζ closed"),
            [
                (
                    f"{m['mode']}{' (target)' if m['mode'] == r['target_mode'] else ''}",
                    m["structural_mode"],
                    m["freq_hz_open"],
                    m["damping_open"],
                    m["freq_hz_closed"],
                    m["damping_closed"],
                )
                for m in r["modes"]
            ],
        )
    )
    return blocks


def _survey(r: dict) -> list[dict]:
    ic = r["initial_condition_response"]
    unit = _unit(r["output"]) if "output" in r else "output unit"
    return [
        _table(
            "Initial-condition response of Fig. 9 and input sensitivity",
            ("quantity", "open loop", "closed loop"),
            [
                (f"peak output ({unit})", ic["peak_open"], ic["peak_closed"]),
                (f"RMS output ({unit})", ic["rms_open"], ic["rms_closed"]),
                ("peak command (deg)", None, ic["peak_command_deg"]),
                ("peak |1/(1+L)| (dB)", None, r["peak_input_sensitivity_db"]),
            ],
        )
    ]


def _simulate(r: dict) -> list[dict]:
    osc = r["oscillation"]
    return [
        _table(
            "ROM closed loop with limits (Figs. 13-15)",
            ("quantity", "value"),
            [
                ("initial deflection", f"mode {r['ic_mode']} ({r['ic_structural_mode']}), u_m(0) = {r['ic_amplitude']:g}"),
                ("engaged at (s)", r["engage_time_s"]),
                ("simulated until (s)", r["t_end_s"]),
                ("peak surface deflection (deg)", r["peak_deflection_deg"]),
                ("position limit (deg)", r["position_limit_deg"]),
                ("peak surface rate (deg/s)", r["peak_rate_deg_s"]),
                ("rate limit (deg/s)", r["rate_limit_deg_s"]),
                ("rate limit active", _interval(r["rate_limit_active_s"], r["t_end_s"])),
                ("saturation active", _interval(r["saturation_active_s"], r["t_end_s"])),
                (
                    f"{osc['signal']} oscillation amplitude, {osc['window_s']:g} s before engage ({_unit(osc['signal'])})",
                    osc["amplitude_before_engage"],
                ),
                (
                    f"{osc['signal']} oscillation amplitude, {osc['delay_s']:g} s after engage ({_unit(osc['signal'])})",
                    osc["amplitude_after_engage"],
                ),
                ("reduction (before / after)", osc["reduction"]),
                (
                    f"{osc['signal']} oscillation amplitude, last {osc['window_s']:g} s of the run ({_unit(osc['signal'])})",
                    osc["amplitude_at_end"],
                ),
            ],
        )
    ]


def _verify(r: dict) -> list[dict]:
    state = "PASSED" if r["passed"] else "FAILED"
    return [
        _text(
            f"{state}: the compiled generated FCS (design {r['design_hash'][:16]}, library {r['library']}, C header {r['header']}) "
            f"agrees with the Python reference and the kernel to {r['max_rel_error']:.2e} relative (tolerance {r['rtol']:g})."
        ),
        _table(
            "Cases",
            ("case", "against", "samples", "max abs error (signal's unit)", "max rel error", "worst signal", "passed"),
            [
                (c["name"], c["against"], c["n_samples"], c["max_abs_error"], c["max_rel_error"], c["worst_signal"], c["passed"])
                for c in r["cases"]
            ],
        ),
    ]


def _fom(r: dict) -> list[dict]:
    f = r["flow"]
    blocks = [
        _text(
            f"{r['config']} on {r['structure']} ({r['dynamics']} structure), aerodynamics {r['aerodynamics']}: "
            f"U {f['speed_m_s']:.1f} m/s, ρ {f['rho_kg_m3']:.4g} kg/m³, Mach {f['mach']:g}; time step {r['dt_s'] * 1e3:.4g} ms "
            f"(convection rule), wake {r['wake_chords']:g} reference chords. Static equilibrium: CL {number(r['static']['CL'])}, "
            f"tip deflection {number(r['static']['tip_deflection_m'])} m."
        )
    ]
    blocks.append(
        _table(
            "Full-order model",
            ("quantity", "value"),
            [
                ("vortex-lattice panels", r["n_panels"]),
                ("lattice points", r["n_lattice_points"]),
                ("surfaces (chordwise x spanwise)", ", ".join(f"{x['name']} {x['n_chord']}x{x['n_span']}" for x in r["surfaces"])),
                ("structural modes", r["n_modes"]),
                ("structural coordinates", r["n_structural_coordinates"]),
                ("control surfaces", ", ".join(r["inputs"])),
                ("sensor nodes (6 IMU signals each)", ", ".join(r["sensors"])),
            ],
        )
    )
    blocks.append(
        _table(
            "Structural modes (in vacuo)",
            ("mode", "f (Hz)", "symmetry", "kind"),
            [(m["index"], m["freq_hz"], m["symmetry"], m["kind"]) for m in r["modes"]],
        )
    )
    return blocks


def _rombuild(r: dict) -> list[dict]:
    return [
        _table(
            "ROM built from the FOM",
            ("quantity", "value"),
            [
                ("states: full-order linear / ROM", f"{r['full_order_states']} / {r['rom_states']}"),
                ("fluid states (POD + fast lags)", f"{r['fluid_states']} ({r['pod_states']} POD)"),
                ("POD energy retained", r["pod_energy"]),
                ("fluid ROM stable: max Re eig(−H̃)", r["fluid_max_real"]),
                ("Mach", r["mach"]),
                ("modes", ", ".join(f"{n} ({s}, {f:.2f} Hz)" for n, s, f in zip(r["modes"], r["symmetry"], r["freq_hz_in_vacuo"]))),
            ],
        )
    ]


def _flight_test(r: dict) -> list[dict]:
    osc, d, c = r["oscillation"], r["damping"], r["correlation"]
    ident = d["identified"]
    w, wo = r["with_fcs"], r["without_fcs"]
    state = "PASSED" if r["passed"] else "NOT met"
    blocks = [
        _text(
            f"{state}. Scenario: {r['scenario']}; initial deflection {r['ic_amplitude_m'] * 1e3:g} mm (largest nodal translation) "
            f"in mode {r['ic_mode']} ({r['ic_structural_mode']}); {r['t_end_s']:.2f} s in {r['steps']} steps of "
            f"{r['dt_s'] * 1e3:.4g} ms; the FCS is the {r['fcs']} (design {r['fcs_design_hash'][:16]}), engaged at t = 0 through "
            "asefcs_fcs_engage, one call per FOM step, output applied at the next step. The check is this run, the "
            "paper's; the simulate stage's scenario (engaged at 15 s into a large oscillation, rate-limited for seconds) "
            "is not it."
        )
    ]
    blocks.append(
        _table(
            f"{r['signal']} oscillation amplitude {osc['delay_s']:g} s after the FCS takes over ({osc['window_s']:g} s window)",
            ("quantity", "value", "required"),
            [
                (f"without FCS ({_unit(r['signal'])})", osc["amplitude_without_fcs"], None),
                (f"with FCS ({_unit(r['signal'])})", osc["amplitude_with_fcs"], None),
                ("reduction (without / with)", osc["reduction"], f"≥ {osc['min_reduction']:g}"),
            ],
        )
    )
    blocks.append(
        _table(
            f"Damping of the target mode ({d['target_frequency_hz']:.3f} Hz) identified by {d['method']}",
            ("response", "f (Hz)", "ζ identified", "ζ design (continuous ROM loop)"),
            [
                ("FOM without FCS", ident["fom_open"]["freq_hz"], ident["fom_open"]["damping"], d["design_open"]),
                ("ROM without FCS", ident["rom_open"]["freq_hz"], ident["rom_open"]["damping"], d["design_open"]),
                ("FOM with FCS", ident["fom_closed"]["freq_hz"], ident["fom_closed"]["damping"], d["design_closed"]),
                ("ROM with FCS (sampled-data loop)", ident["rom_closed"]["freq_hz"], ident["rom_closed"]["damping"], d["design_closed"]),
                ("FOM against ROM with FCS: relative difference", None, d["fom_closed_vs_rom_closed"], f"≤ {d['tolerance']:g}"),
                ("FOM with FCS against the design: relative difference", None, d["fom_closed_vs_design_closed"], None),
            ],
        )
    )
    lo, hi = d["closed_loop_window_s"]
    blocks.append(
        _text(
            f"Closed-loop identification window {lo:.2f} s to {hi:.2f} s"
            + (
                " (the FCS's limits act within it: the loop is not linear there)."
                if d["limits_active_in_window"]
                else ", after the FCS's rate limit and saturation last acted."
            )
        )
    )
    blocks.append(
        _table(
            "Aileron activity (position: the actuator output u/K_h the FCS applies)",
            ("quantity", "without FCS", "with FCS"),
            [
                ("peak aileron position (deg)", wo["peak_deflection_deg"], w["peak_deflection_deg"]),
                ("peak command after the limits (deg)", None, w["peak_command_deg"]),
                ("peak aileron rate (deg/s)", wo["peak_rate_deg_s"], w["peak_rate_deg_s"]),
                (
                    "rate limit active",
                    _interval(wo["rate_limit_active_s"], r["t_end_s"]),
                    _interval(w["rate_limit_active_s"], r["t_end_s"]),
                ),
                (
                    "saturation active",
                    _interval(wo["saturation_active_s"], r["t_end_s"]),
                    _interval(w["saturation_active_s"], r["t_end_s"]),
                ),
                ("peak hinge rotation of the structure (deg)", wo["peak_hinge_rotation_deg"], w["peak_hinge_rotation_deg"]),
                ("limits: position (deg), rate (deg/s)", r["position_limit_deg"], r["rate_limit_deg_s"]),
            ],
        )
    )
    t = r["run_time_s"]
    blocks.append(
        _table(
            "ROM-FOM agreement and run times",
            ("quantity", "without FCS", "with FCS"),
            [
                (f"correlation of {r['signal']}, ROM against FOM", c["open"], c["closed"]),
                ("FOM run wall time (s)", t["fom_without_fcs"], t["fom_with_fcs"]),
                ("FOM steps per second", r["fom_steps_per_second"]["without_fcs"], r["fom_steps_per_second"]["with_fcs"]),
                ("ROM runs, both (s)", t["rom_both"], None),
            ],
        )
    )
    return blocks


def _envelope(r: dict) -> list[dict]:
    s = r["summary"]
    counts = ", ".join(f"{n} {status}" for status, n in s["statuses"].items())
    tasks = "; ".join(f"{kind}: {c['computed']} computed, {c['reused']} reused, {c['failed']} failed" for kind, c in r["tasks"].items())
    blocks = [_text(f"{s['points']} points: {counts}. Tasks: {tasks}.")]
    rows = []
    for b in s["boundaries"]:
        if "error" in b:
            rows.append((b["label"], b["error"], None, None, None, None, None))
            continue
        for side in ("fcs_off", "fcs_on"):
            f = b[side]
            if f is not None:
                margin = None if f["q_pa"] is None or b["q_limit_pa"] is None else (f["q_pa"] / b["q_limit_pa"]) ** 0.5
                valid = "" if b["in_validity"] else " (out of validity)"
                rows.append(
                    (
                        b["label"] + valid,
                        "FCS off" if side == "fcs_off" else "FCS on",
                        f["q_pa"],
                        f["eas_m_s"],
                        margin,
                        f["freq_hz"],
                        f["mode"],
                    )
                )
    blocks.append(
        _table(
            "Flutter boundaries (V_F / V_L in EAS; at least 1.15 required)",
            ("line", "FCS", "q_F (Pa)", "V_F EAS (m/s)", "V_F / V_L", "f (Hz)", "mode"),
            rows,
        )
    )
    blocks.append(
        _table(
            "Points",
            (
                "Mach",
                "altitude (m)",
                "density",
                "V_E (m/s)",
                "status",
                "least ζ off",
                "least ζ on",
                "GM (dB)",
                "PM (deg)",
                "below ζ 0.015 (on)",
            ),
            [
                (
                    p["mach"],
                    p["altitude_m"],
                    p["density_kg_m3"],
                    p["eas_m_s"],
                    p["status"],
                    p["least_damping_open"],
                    p["least_damping_closed"],
                    p["gain_margin_db"],
                    p["phase_margin_deg"],
                    p["below"],
                )
                for p in r["points"]
            ],
        )
    )
    if r.get("spot_checks"):
        blocks.append(
            _table(
                "FOM spot checks: ERA damping of the point's least-damped mode, FOM against ROM",
                ("Mach", "altitude (m)", "FCS", "mode", "ζ FOM", "ζ ROM", "ζ predicted", "difference", "within 20 %"),
                [
                    (
                        c["mach"],
                        c["altitude_m"],
                        "on" if c["fcs"] else "off",
                        c["mode"],
                        c.get("fom", {}).get("damping"),
                        c.get("rom", {}).get("damping"),
                        c.get("predicted", {}).get("damping"),
                        c.get("damping_difference", c.get("error")),
                        c.get("within_tolerance"),
                    )
                    for c in r["spot_checks"]
                ],
            )
        )
    return blocks


def generic_section(result: dict) -> list[dict]:
    """A stage without a renderer: its scalar numbers as a table."""
    rows = [(k, v) for k, v in result.items() if isinstance(v, (int, float, str, bool)) or v is None]
    return [_table("Numbers", ("quantity", "value"), rows)] if rows else []


#: Renderers of the stages that exist, by stage name.
SECTIONS: dict[str, Callable[[dict], list[dict]]] = {
    "rom": _rom,
    "analyze": _analyze,
    "flutter": _flutter,
    "design": _design,
    "survey": _survey,
    "simulate": _simulate,
    "verify": _verify,
    "fom": _fom,
    "rombuild": _rombuild,
    "flight_test": _flight_test,
    "envelope": _envelope,
}


def _figures(stage: dict) -> list[dict]:
    blocks = []
    for label, path in stage["files"].items():
        if path.endswith(".png"):
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            blocks.append({"kind": "figure", "label": label, "data": data, "caption": CAPTIONS.get(label, label)})
    return blocks


def render_html(summary: dict) -> str:
    """The report page of ``summary`` (:func:`asefcs.report.summary.build_summary`)."""
    sections = []
    for stage in summary["stages"]:
        result = summary["results"][stage["name"]]
        blocks = _renderer(stage["name"], result)(result) + _figures(stage)
        sections.append({"name": stage["name"], "title": f"{stage['name']}: {stage['title']}", "blocks": blocks})
    compared = mimo.side_by_side(summary["results"])
    if compared:
        sections.append({"name": "siso_mimo", "title": "SISO and MIMO designs side by side", "blocks": compared})
    return _PAGE.render(s=summary, sections=sections)


def _renderer(name: str, result: dict) -> Callable[[dict], list[dict]]:
    """The renderer of stage ``name`` (a stage of the second FCS family as its first's); a MIMO design's own, and
    every surface and fed-back signal after the SISO tables of a simulation or flight test with several."""
    base = name.removeprefix(mimo.FAMILY)
    if mimo.is_mimo(result) and base == "design":
        return mimo.design_section
    if mimo.is_mimo(result) and base == "survey":
        return mimo.survey_section
    render = SECTIONS.get(name, SECTIONS.get(base, generic_section))
    if base in ("simulate", "flight_test") and len(result.get("fed_back_signals", {})) > 1:
        where = "ROM" if base == "simulate" else "FOM"
        return lambda r: render(r) + mimo.surface_tables(r, r["t_end_s"], where)
    return render


def write_html(summary: dict, path: str | Path) -> Path:
    """Write the report of ``summary`` to ``path``, atomically."""
    text = render_html(summary)
    with atomic_write(path, "w") as handle:
        handle.write(text)
    return Path(path)
