"""The kinds of mechanism, by name: each a module of this package (docs/adding-a-kind.md).

``KINDS`` maps a name to its kind (a ``pycoop.mechanisms.base.Mechanism``); :func:`detect`
tells which kind a raw scenario is, :func:`of` gives the kind of a scenario or a model, and
:func:`require` refuses, naming the kinds that can, what a kind cannot do.
"""
from . import planar, spatial
from .base import CAPABILITIES, Mechanism

__all__ = ["KINDS", "CAPABILITIES", "Mechanism", "detect", "of", "require", "force_channels"]

#: The kinds by name, in the order :func:`detect` asks them (planar, which claims the rest, last).
KINDS = {kind.name: kind for kind in (spatial.KIND, planar.KIND)}


def detect(raw):
    """The kind of a raw (parsed TOML) scenario: the first of ``KINDS`` that claims it."""
    return next(kind for kind in KINDS.values() if kind.claims(raw))


def of(obj):
    """The kind of a ``Scenario``, or of anything with a ``scenario`` (a Model, a run)."""
    scenario = getattr(obj, "scenario", obj)
    kind = getattr(scenario, "mechanism", None)
    if not isinstance(kind, Mechanism):
        raise TypeError(f"expected a Scenario or a Model, got {type(obj).__name__}")
    return kind


def require(obj, capability, what, error=ValueError):
    """Raise ``error`` unless the kind of ``obj`` (a scenario or model) has ``capability``: the
    message names ``what`` asked, the kinds that can and the scenario's own."""
    kind = of(obj)
    if kind.has(capability):
        return kind
    able = [k.name for k in KINDS.values() if k.has(capability)]
    scenario = getattr(obj, "scenario", obj)
    raise error(f"{what}: needs a {' or '.join(able)} scenario, with {CAPABILITIES[capability]}; "
                f"{scenario.source} is {kind.name}")


def force_channels(n_force):
    """The internal wrench's channels of the kind whose wrench has ``n_force`` of them (for a
    result read back without its scenario)."""
    for kind in KINDS.values():
        channels = kind.channels_for(n_force)
        if channels:
            return channels
    sizes = " or ".join(f"{len(k.channels)} ({k.name})" for k in KINDS.values())
    raise ValueError(f"n_force: expected {sizes} force channels (spatial: or 6 per arm after arm a), got {n_force!r}")
