"""Values remembered per object identity: the in-process caches keyed on a wrist (or a pair of them).

A Wrist is costly to compare by value and is used as it is, so per-wrist work (its kernels,
whether its model compiles, its payload copies) is remembered under the objects' ids. Each
entry keeps its objects alive, so an id cannot be reused by another object while the entry
stands; the oldest entry is dropped beyond the size bound.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")

MEMO_SIZE = 64
"""Entries each cache keeps [-] (a sweep over more wrists recomputes the oldest)."""


class IdentityMemo(Generic[V]):
    """A FIFO-bounded map from (objects by identity, extra hashable key) to a value."""

    def __init__(self, size: int = MEMO_SIZE) -> None:
        """An empty cache of at most ``size`` entries."""
        self._size = size
        self._entries: dict[tuple[Hashable, ...], tuple[tuple[object, ...], V]] = {}

    def remembered(
        self,
        owners: tuple[object, ...],
        compute: Callable[[], V],
        extra: tuple[Hashable, ...] = (),
        valid: Callable[[V], bool] | None = None,
    ) -> V:
        """The value stored for ``owners`` (the same objects) and ``extra``, else ``compute()`` stored.

        Args:
            owners: The objects the value belongs to, matched by identity.
            compute: Makes the value when none is stored (or the stored one is not ``valid``).
            extra: Further hashable parts of the key (a payload, a thread id).
            valid: Whether a stored value still holds (None: always).
        """
        key = (*(id(o) for o in owners), *extra)
        seen = self._entries.get(key)
        if (
            seen is not None
            and all(a is b for a, b in zip(seen[0], owners, strict=True))
            and (valid is None or valid(seen[1]))
        ):
            return seen[1]
        value = compute()
        self.store(owners, value, extra)
        return value

    def store(self, owners: tuple[object, ...], value: V, extra: tuple[Hashable, ...] = ()) -> None:
        """Remember ``value`` for ``owners`` and ``extra`` (dropping the oldest entry beyond the bound)."""
        key = (*(id(o) for o in owners), *extra)
        self._entries.pop(key, None)
        if len(self._entries) >= self._size:
            self._entries.pop(next(iter(self._entries)))
        self._entries[key] = (owners, value)

    def clear(self) -> None:
        """Forget every entry."""
        self._entries.clear()
