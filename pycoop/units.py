"""Names and units of the internal-force channels and of the entries of Θ, for reports.

The internal force f (and its error f_d − f) has forces and moments: in the plane two forces
(N) and one moment (N m), in space three of each. Every report names the channel and its unit
instead of one number that mixes them.
"""
from __future__ import annotations

__all__ = ["ForceChannel", "theta_kind", "theta_unit"]

from dataclasses import dataclass


@dataclass(frozen=True)
class ForceChannel:
    """One channel of the internal force.

    Attributes
    ----------
    name : str
        ``"fx"``, ``"fy"``, ``"fz"``, ``"mx"``, ``"my"`` or ``"mz"`` (object frame).
    unit : str
        ``"N"`` or ``"N m"``.
    arm : str
        With more than two arms, the arm whose internal wrench it is part of (``"b"``, ``"c"``, …:
        docs/redundancy.md); ``""`` with two.
    title : str
        In text, e.g. ``"fx"``, ``"b.fx"``.
    label : str
        For figures, e.g. ``"f_x (N)"``, ``"f_x,b (N)"``.
    key : str
        Suffix of summary and sweep column names, e.g. ``"fx_N"``, ``"mz_Nm"``, ``"b_fx_N"``.
    """

    name: str
    unit: str
    arm: str = ""

    @property
    def title(self):
        """The channel's name in text, e.g. ``"fx"``, ``"b.fx"``."""
        return f"{self.arm}.{self.name}" if self.arm else self.name

    @property
    def label(self):
        return f"{self.name[0]}_{self.name[1]}{',' + self.arm if self.arm else ''} ({self.unit})"

    @property
    def key(self):
        return f"{self.arm + '_' if self.arm else ''}{self.name}_{self.unit.replace(' ', '')}"


_THETA_UNITS = {"m": "kg", "mc": "kg m", "I": "kg m^2"}


def theta_kind(name):
    """(body, kind) of an entry of Θ by its name (``Model.theta_names``): kind ``"m"`` (a mass),
    ``"mc"`` (a first moment m·c, planar ``mc`` or spatial ``mcx`` …) or ``"I"`` (an inertia
    entry, planar ``I`` or spatial ``Ixx``, ``Ixy`` …); e.g. ``("object", "I")`` for
    ``"object.Ixy"``."""
    body, entry = name.rsplit(".", 1)
    return body, ("mc" if entry.startswith("mc") else "I" if entry.startswith("I") else entry)


def theta_unit(name):
    """The unit of an entry of Θ by its name: ``"kg"``, ``"kg m"``, ``"kg m^2"`` (``""`` if unknown)."""
    return _THETA_UNITS.get(theta_kind(name)[1], "")
