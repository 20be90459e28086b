from typing import Optional

from ._deorbit import (
    Chaser as Chaser,
    Error as Error,
    ModelError as ModelError,
    RunResult as RunResult,
    Scenario as Scenario,
    ScenarioError as ScenarioError,
    Simulation as Simulation,
    SimulationError as SimulationError,
    Trace as Trace,
    __version__ as __version__,
    design as design,
    design_robust as design_robust,
)

def simulate(scenario: Scenario, trace: bool = True, progress: bool = False) -> RunResult: ...
