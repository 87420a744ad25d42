"""The project's co-simulation master again, in Python on fmpy alone.

`cosim.run(scenario, out_dir)` reads the scenario JSON of `harness run`
(scenarios/README.md), runs it with the same algorithm (cosim/src/algorithm/mod.rs) and
writes the same CSV files; `python/run_scenario.py` is the command line.
"""

from .expr import ExprError, TimeExpr
from .master import Outcome, ScenarioError, Simulation, SimulationError, run

__all__ = ["ExprError", "Outcome", "ScenarioError", "Simulation", "SimulationError", "TimeExpr", "run"]
