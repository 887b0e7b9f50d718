"""Exception hierarchy of the host software; every failure a user can see is a ``HostError``."""

from __future__ import annotations


class HostError(Exception):
    """Base of the host's own errors."""


class LinkError(HostError):
    """A bus transaction with a module failed (see host.link for the kinds)."""
