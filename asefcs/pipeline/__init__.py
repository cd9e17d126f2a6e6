"""The end-to-end pipeline of ``asefcs run CONFIG`` (issue 8): stages, their cache, and the run.

* :mod:`.config`: the TOML run configuration, its schema and its validation;
* :mod:`.stages`: the stage registry :data:`STAGES`; :mod:`.flight` the shared ``[flight]`` section;
  :mod:`.fomstages` (fom, rombuild), :mod:`.romstages` (rom, analyze, flutter), :mod:`.fcsstages`
  (design, survey, simulate, verify) and :mod:`.flighttest` (flight_test) register the stages;
* :mod:`.cache`: stage outputs keyed by the hash of their inputs; :mod:`.progress`: stderr progress lines;
* :mod:`.runner`: :func:`run_pipeline`, which writes the report (:mod:`asefcs.report`).

A new stage is a module that registers on :data:`STAGES` and is imported here, after the stages it needs.
"""

from . import fomstages  # noqa: F401  (registers [flight], fom, rombuild)
from . import romstages  # noqa: F401  (registers rom, analyze, flutter)
from . import fcsstages  # noqa: F401  (registers design, survey, simulate, verify)
from . import flighttest  # noqa: F401  (registers flight_test)
from .config import RunConfig, Setting, load_run_config, parse_run_config, schema_markdown
from .runner import RunResult, check_stages, run_pipeline
from .stages import STAGES, Registry, Stage, StageInputs, StageOutput

__all__ = [
    "RunConfig",
    "RunResult",
    "Registry",
    "STAGES",
    "Setting",
    "Stage",
    "StageInputs",
    "StageOutput",
    "check_stages",
    "load_run_config",
    "parse_run_config",
    "run_pipeline",
    "schema_markdown",
]
