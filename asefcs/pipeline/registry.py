"""The registry of ``asefcs run``: every stage, listed once, in the order of the data flow (DESIGN.md).

A stage is a module-level :class:`~.stages.Stage` of one of the stage modules; to add one, write it there
and list it here after the stages it requires (the registry refuses anything else).
"""

from __future__ import annotations

from .envelopestage import envelope_stage
from .fcsstages import (
    design_stage,
    mimo_design_stage,
    mimo_simulate_stage,
    mimo_survey_stage,
    mimo_verify_stage,
    simulate_stage,
    survey_stage,
    verify_stage,
)
from .flight import FLIGHT
from .flighttest import flight_test_stage, mimo_flight_test_stage
from .fomstages import fom_stage, rombuild_stage
from .romstages import analyze_stage, flutter_stage, rom_stage
from .stages import Registry

#: The stages of ``asefcs run`` and the shared sections they read.
STAGES = Registry(
    shared=(FLIGHT,),
    stages=(
        fom_stage,
        rombuild_stage,
        rom_stage,
        analyze_stage,
        flutter_stage,
        design_stage,
        survey_stage,
        simulate_stage,
        verify_stage,
        flight_test_stage,
        envelope_stage,
        mimo_design_stage,
        mimo_survey_stage,
        mimo_simulate_stage,
        mimo_verify_stage,
        mimo_flight_test_stage,
    ),
)
