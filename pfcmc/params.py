"""Parameter objects made of groups: a frozen dataclass whose fields include frozen dataclasses.

:class:`Grouped` gives such a class the two transforms a user needs: :meth:`Grouped.replaced` (a copy
with some fields changed, a group given by its object or by a mapping of the group fields to change)
and :meth:`Grouped.from_dict` (the inverse of :func:`dataclasses.asdict`); :meth:`Grouped.replaced_flat`
takes every field by its own name, for flat configuration files. Unknown fields are a
:class:`pfcmc.errors.ConfigError` naming ``<prefix>.<group>.<field>`` and the fields allowed.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, fields, replace
from typing import ClassVar

from .errors import ConfigError, check_keys


class Grouped:
    """Mixin of a frozen parameter dataclass with group fields (``GROUPS``: field name -> class)."""

    PREFIX: ClassVar[str] = ""
    GROUPS: ClassVar[dict] = {}

    def _coerce_groups(self) -> None:
        """Turn group fields given as mappings into their class; refuse anything else (call from
        ``__post_init__``)."""
        for name, cls in self.GROUPS.items():
            g = getattr(self, name)
            if isinstance(g, Mapping):
                object.__setattr__(self, name, _build(cls, f"{self.PREFIX}.{name}", g))
            elif not isinstance(g, cls):
                raise ConfigError(f"{self.PREFIX}.{name}", type(g).__name__,
                                  f"a {cls.__name__} or a mapping of its fields")

    @classmethod
    def from_dict(cls, d: Mapping):
        """The parameters of ``d`` (the form :func:`dataclasses.asdict` gives, groups as mappings,
        missing fields at their defaults)."""
        return cls().replaced(**d)

    def replaced_flat(self, **changes):
        """:meth:`replaced` with every field named alone, top-level or of a group (field names are
        unique across the groups): the form of flat configuration files (``{h_bridge: 0.08,
        min_angle: 0}``)."""
        owner = {f.name: g for g, cls in self.GROUPS.items() for f in fields(cls)}
        top, grouped = {}, {}
        for k, v in changes.items():
            if k in owner and k not in self.GROUPS:
                grouped.setdefault(owner[k], {})[k] = v
            else:
                top[k] = v
        return self.replaced(**top, **grouped)

    def replaced(self, **changes):
        """A copy with ``changes``: top-level fields by value, a group by its object or by a mapping of
        the group fields to change (the others keep their values)."""
        check_keys(changes, [f.name for f in fields(self)], self.PREFIX)
        kw = {}
        for k, v in changes.items():
            if k in self.GROUPS and isinstance(v, Mapping):
                v = _build(self.GROUPS[k], f"{self.PREFIX}.{k}", {**asdict(getattr(self, k)), **v})
            kw[k] = v
        return replace(self, **kw)


def _build(cls, where: str, values: Mapping):
    """``cls(**values)``, or a ConfigError naming the unknown field."""
    check_keys(values, [f.name for f in fields(cls)], where)
    return cls(**values)
