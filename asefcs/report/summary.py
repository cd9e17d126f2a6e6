"""The JSON summary of a run (``OUT/summary.json``): every stage's numbers, its cache key and run time.

Schema (``format`` ``asefcs-run-summary``, ``version`` 1):

* ``config``, ``out``, ``quick``, ``asefcs_version``, ``total_s`` (wall time of the stages in this run);
* ``passed``: every stage passed (the design met its requirements, the compiled FCS agreed);
* ``notes``: what the models are (the built-in ROM's strip theory; the FOM's UVLM aerodynamics where
  a stage with FOM results ran), the same sentences the HTML report states;
* ``stages``: one record per stage in run order: ``name``, ``title``, ``key``, ``cached``, ``compute_s``
  (when its output was computed), ``compute_cpu_s`` (its CPU time, children included; None for an output stored
  before it was recorded), ``run_s`` (this run: near zero when cached), ``passed``, ``fom``,
  ``directory`` and ``files`` (label -> absolute path);
* ``results``: the output numbers of each stage, by name (the ``result`` of :mod:`asefcs.pipeline.stages`);
* ``key_numbers``: the headline numbers drawn from ``results`` (target-mode damping open and closed,
  margins, flutter altitude, peak deflection, rate-limit interval, oscillation reduction, verify; from the
  FOM stages the FOM's time step, the flight test's amplitudes with and without the FCS and their ratio,
  the identified target-mode damping open and closed loop (FOM and ROM), the ROM-FOM correlations, peak
  aileron deflection and rate-limit interval of both runs, the FOM run times), for a reader or a CI
  check; a number whose stage did not run is absent.

The HTML report (:mod:`.html`) is rendered from this object alone, so both hold the same numbers.
"""

from __future__ import annotations

import json
from pathlib import Path

from .. import __version__
from ..fileio import atomic_write, jsonable

FORMAT = "asefcs-run-summary"
VERSION = 1

#: What the report says wherever results of the full-order model appear (DESIGN.md, Models).
FOM_NOTE = (
    "The full-order model's aerodynamics are the unsteady vortex-lattice method (UVLM) with a subsonic "
    "compressibility correction, not the Euler CFD of the paper; FOM results are compared with the paper "
    "on that understanding."
)


def key_numbers(results: dict) -> dict:
    """The headline numbers of the module docstring, from the stage results present."""
    out = {}
    design = results.get("design")
    if design is not None:
        out.update(
            {
                "input": design["input"],
                "output": design["output"],
                "target_mode": design["target_mode"],
                "target_mode_frequency_hz": design["target_mode_frequency_hz"],
                "damping_target": design["requirements"].get("damping_target"),
                "target_mode_damping_open": design["target_mode_damping_open"],
                "target_mode_damping_closed": design["target_mode_damping_closed"],
                "gain_margin_db": design["gain_margin_db"],
                "phase_margin_deg": design["phase_margin_deg"],
                "closed_loop_stable": design["closed_loop_stable"],
                "design_met": design["requirements"].get("met"),
            }
        )
    flutter = results.get("flutter")
    if flutter is not None:
        out["flutter_altitude_m"] = flutter["flutter_altitude_m"]
        out["flutter_freq_hz"] = flutter["flutter_freq_hz"]
    analyze = results.get("analyze")
    if analyze is not None:
        out["least_damped_mode"] = analyze["residual_mode"]
        out["best_residual_pair"] = [analyze["residuals"][0]["input"], analyze["residuals"][0]["output"]]
    simulate = results.get("simulate")
    if simulate is not None:
        osc = simulate["oscillation"]
        out.update(
            {
                "peak_deflection_deg": simulate["peak_deflection_deg"],
                "position_limit_deg": simulate["position_limit_deg"],
                "peak_rate_deg_s": simulate["peak_rate_deg_s"],
                "rate_limit_deg_s": simulate["rate_limit_deg_s"],
                "rate_limit_active_s": simulate["rate_limit_active_s"],
                "saturation_active_s": simulate["saturation_active_s"],
                "engage_time_s": simulate["engage_time_s"],
                "oscillation_signal": osc["signal"],
                "oscillation_amplitude_before_engage": osc["amplitude_before_engage"],
                "oscillation_amplitude_after_engage": osc["amplitude_after_engage"],
                "oscillation_amplitude_at_end": osc["amplitude_at_end"],
                "oscillation_reduction": osc["reduction"],
            }
        )
    fom = results.get("fom")
    if fom is not None:
        out.update({"fom_dt_s": fom["dt_s"], "fom_panels": fom["n_panels"], "fom_modes": fom["n_modes"]})
    flight = results.get("flight_test")
    if flight is not None:
        osc, d, ident = flight["oscillation"], flight["damping"], flight["damping"]["identified"]
        out.update(
            {
                "fom_amplitude_without_fcs": osc["amplitude_without_fcs"],
                "fom_amplitude_with_fcs": osc["amplitude_with_fcs"],
                "fom_amplitude_ratio": osc["reduction"],
                "fom_damping_open": ident["fom_open"]["damping"],
                "fom_damping_closed": ident["fom_closed"]["damping"],
                "rom_damping_open_identified": ident["rom_open"]["damping"],
                "rom_damping_closed_identified": ident["rom_closed"]["damping"],
                "fom_vs_rom_damping_difference": d["fom_closed_vs_rom_closed"],
                "fom_vs_design_damping_difference": d["fom_closed_vs_design_closed"],
                "rom_fom_correlation_open": flight["correlation"]["open"],
                "rom_fom_correlation_closed": flight["correlation"]["closed"],
                "fom_peak_deflection_deg_without_fcs": flight["without_fcs"]["peak_deflection_deg"],
                "fom_peak_deflection_deg_with_fcs": flight["with_fcs"]["peak_deflection_deg"],
                "fom_rate_limit_active_s_without_fcs": flight["without_fcs"]["rate_limit_active_s"],
                "fom_rate_limit_active_s_with_fcs": flight["with_fcs"]["rate_limit_active_s"],
                "fom_run_s_without_fcs": flight["run_time_s"]["fom_without_fcs"],
                "fom_run_s_with_fcs": flight["run_time_s"]["fom_with_fcs"],
                "flight_test_passed": flight["passed"],
            }
        )
    verify = results.get("verify")
    if verify is not None:
        out.update({"verify_passed": verify["passed"], "verify_max_rel_error": verify["max_rel_error"], "verify_rtol": verify["rtol"]})
    return out


def build_summary(config, out: Path, records, *, total_s: float) -> dict:
    """The summary object of the module docstring from the run's stage records (:mod:`asefcs.pipeline.runner`)."""
    results = {r.name: r.entry.upstream.result for r in records}
    notes = []
    if "rom" in results:
        notes.append(results["rom"]["note"])
    if any(r.fom for r in records):
        notes.append(FOM_NOTE)
    stages = [
        {
            "name": r.name,
            "title": r.title,
            "key": r.entry.upstream.key,
            "cached": r.cached,
            "compute_s": r.entry.compute_s,
            "compute_cpu_s": r.entry.compute_cpu_s,
            "run_s": r.run_s,
            "passed": r.entry.passed,
            "fom": r.fom,
            "directory": str(r.entry.upstream.directory.resolve()),
            "files": {label: str(r.entry.upstream.path(label).resolve()) for label in r.entry.upstream.files},
        }
        for r in records
    ]
    return jsonable(
        {
            "format": FORMAT,
            "version": VERSION,
            "asefcs_version": __version__,
            "config": str(Path(config.source).resolve()),
            "out": str(Path(out).resolve()),
            "quick": config.quick,
            "passed": all(r.entry.passed for r in records),
            "total_s": total_s,
            "notes": notes,
            "stages": stages,
            "results": results,
            "key_numbers": key_numbers(results),
        }
    )


def write_summary(summary: dict, path: str | Path) -> Path:
    """Write the summary as JSON, atomically."""
    with atomic_write(path, "w") as handle:
        json.dump(summary, handle, indent=2, allow_nan=False)
        handle.write("\n")
    return Path(path)
