"""pycoop: closed-chain dynamics and hybrid force/motion control of two arms carrying an object.

``import pycoop`` needs numpy and the compiled library only (loaded on first use); CasADi
is imported only by ``pycoop generate``.
"""
from ._version import __version__  # noqa: F401

from .errors import (LibraryMismatchError, ScenarioError, SimulationDiverged,  # noqa: E402
                     SingularConfigurationError)
from .scenario import Scenario, builtin_scenarios, load_scenario  # noqa: E402
from .model import Model  # noqa: E402

__all__ = ["Model", "Scenario", "load_scenario", "builtin_scenarios", "ScenarioError",
           "SingularConfigurationError", "LibraryMismatchError", "SimulationDiverged",
           "__version__"]
from .simulation import SimResult, simulate  # noqa: E402

from .controller import Controller, ControllerError  # noqa: E402

__all__ += ["simulate", "SimResult", "Controller", "ControllerError"]
