"""The registry of domains: ``domain.name`` in a config names one.

A domain is a class with the face of :class:`domains.rover.RoverDomain` (``defaults``, ``from_config``,
``draw_team``, ``sample_world``, ``play``, ``score``, ``rollout``, ``env``, the layout and counts). The
rover domain is registered as ``rover``; a different world behind the same face is a subclass registered
under its own name (see docs/guide/extending.md).
"""

from __future__ import annotations

from typing import Any

__all__ = ["DOMAINS", "register_domain", "get_domain", "domain_names"]

#: Registered domains by name.
DOMAINS: dict[str, Any] = {}


def register_domain(name: str, cls: Any) -> Any:
    """Register ``cls`` as the domain called ``name`` (replacing one of that name); returns ``cls``."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"domain name: expected an identifier, got {name!r}")
    DOMAINS[name] = cls
    return cls


def _builtin() -> None:
    if "rover" not in DOMAINS:
        from domains.rover import RoverDomain

        DOMAINS["rover"] = RoverDomain


def domain_names() -> tuple[str, ...]:
    """The registered domain names."""
    _builtin()
    return tuple(DOMAINS)


def get_domain(name: str) -> Any:
    """The domain class called ``name``; ValueError naming the registered ones otherwise."""
    _builtin()
    try:
        return DOMAINS[name]
    except (KeyError, TypeError):
        raise ValueError(f"domain.name: {name!r} is not one of {', '.join(DOMAINS)}") from None
