"""Exception hierarchy of pfcmc.

Every error raised for bad user input is a :class:`ConfigError` whose message
names the field, the offending value and what is allowed. Library code never
uses ``assert`` or bare ``Exception`` for user input.

    PfcmcError
    +-- ConfigError       bad parameter / study file value (field, value, allowed)
    +-- GeometryError     invalid or degenerate geometry (polygons, windows)
    +-- DepositionError   the rigid-body stage could not produce the window asked for
    +-- MeshError         geometry could not be meshed / nothing connects top to bottom
    +-- SolverError       singular or non-finite FEM system
    +-- StudyError        study runner / store problems
"""
from __future__ import annotations

from typing import Any


class PfcmcError(Exception):
    """Base class of every error pfcmc raises on purpose."""


class ConfigError(PfcmcError, ValueError):
    """A parameter value is not allowed.

    Parameters
    ----------
    field : str
        Dotted name of the parameter (``"gradation.passing"``).
    value : Any
        The value received.
    allowed : str
        Human description of what is allowed (``"> 0"``, ``"one of {...}"``).
    hint : str, optional
        Extra advice.
    problems : list of (field, value, allowed), optional
        Every problem found when one input had several (the first is the one above).
    """

    def __init__(self, field: str, value: Any, allowed: str, hint: str | None = None,
                 problems: list | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.hint = hint
        #: every (field, value, allowed) found when one input had several problems (the first is above)
        self.problems = list(problems) if problems else [(field, value, allowed)]
        msg = f"{field} = {value!r} is not allowed: expected {allowed}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class GeometryError(PfcmcError, ValueError):
    """Invalid, empty or degenerate geometry."""


class DepositionError(PfcmcError, RuntimeError):
    """The deposition stage could not deliver (e.g. pile too short for the window)."""


class MeshError(PfcmcError, RuntimeError):
    """Meshing failed or the mesh carries no load path."""


class SolverError(PfcmcError, RuntimeError):
    """The FEM system is singular, ill-conditioned beyond repair or non-finite."""


class StudyError(PfcmcError, RuntimeError):
    """Study runner or result store problem."""


def check(condition: bool, field: str, value: Any, allowed: str, hint: str | None = None) -> None:
    """Raise :class:`ConfigError` unless ``condition`` holds (validation helper)."""
    if not condition:
        raise ConfigError(field, value, allowed, hint)


def check_keys(values, allowed, where: str) -> None:
    """Raise :class:`ConfigError` naming ``<where>.<key>`` for the first (sorted) key of the mapping
    ``values`` that is not in ``allowed``, with the allowed keys."""
    unknown = sorted(set(values) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", values[unknown[0]], f"one of {sorted(allowed)}")
