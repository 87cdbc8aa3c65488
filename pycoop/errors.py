"""Exceptions of pycoop; each subclasses a built-in so callers may catch either."""

__all__ = ["ScenarioError", "SingularConfigurationError", "LibraryMismatchError", "ModelCacheError",
           "SimulationDiverged", "NumericalOverflowError"]


class ScenarioError(ValueError):
    """A scenario file or override is malformed; the message names the key and the file."""


class SingularConfigurationError(ValueError):
    """A Jacobian or the closure is (near) singular at the requested state."""


class LibraryMismatchError(RuntimeError):
    """The compiled library does not match this package's manifest."""


class ModelCacheError(RuntimeError):
    """A model folder cannot be written, locked or replaced; the message names the folder."""


class SimulationDiverged(RuntimeError):
    """A closed-loop run stopped early; ``time`` (s) and ``cause`` say when and why."""

    def __init__(self, message, time=None, cause=None, result=None):
        super().__init__(message)
        self.time, self.cause, self.result = time, cause, result


class NumericalOverflowError(OverflowError):
    """A result is not finite although every input was (e.g. a torque of 1e308); the message
    names the function and the output. The runtime's status for it is PYCOOP_ERR_OVERFLOW."""
