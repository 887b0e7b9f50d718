"""``FrozenValue``: the base of the small immutable values the host makes on every tick.

A compiled ``@dataclass(frozen=True)`` is built by the dataclass's generated ``__init__``,
which is interpreted code (about 2.5 us, and the motion loop makes some 40 000 of them in
a default run); a ``FrozenValue`` subclass sets its attributes in its own ``__init__``,
compiled to C (under 0.1 us). It compares, hashes, prints, copies and pickles as the
frozen dataclass it replaces. The attributes are declared ``Final``: mypy rejects an
assignment, and the compiled build makes them read-only.
"""

from __future__ import annotations

from typing import ClassVar


class FrozenValue:
    FIELDS: ClassVar[tuple[str, ...]] = ()
    """The attribute names, in the constructor's order (what a dataclass's fields were)."""

    def _values(self) -> tuple[object, ...]:
        return tuple([getattr(self, name) for name in type(self).FIELDS])

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, FrozenValue)
        return self._values() == other._values()

    def __hash__(self) -> int:
        return hash(self._values())

    def __repr__(self) -> str:
        inner = ", ".join(f"{name}={getattr(self, name)!r}" for name in type(self).FIELDS)
        return f"{type(self).__qualname__}({inner})"

    def __reduce__(self) -> tuple[object, ...]:
        return type(self), self._values()
