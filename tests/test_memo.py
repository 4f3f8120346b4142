"""The in-process identity caches (wristdyn._memo.IdentityMemo) behind the per-wrist kernels and checks."""

from __future__ import annotations

import pytest

from wristdyn._memo import IdentityMemo


class _Owner:
    """A stand-in for a wrist: compared by identity only."""


@pytest.mark.nojit
def test_values_are_remembered_per_identity_and_extra_key() -> None:
    """The same object (and extra key) hits; an equal-looking other object or another extra key computes anew."""
    memo: IdentityMemo[int] = IdentityMemo()
    calls: list[int] = []

    def compute(v: int) -> int:
        calls.append(v)
        return v

    a, b = _Owner(), _Owner()
    assert memo.remembered((a,), lambda: compute(1)) == 1
    assert memo.remembered((a,), lambda: compute(2)) == 1  # a hit: not computed
    assert memo.remembered((b,), lambda: compute(3)) == 3
    assert memo.remembered((a,), lambda: compute(4), extra=(2.5,)) == 4
    assert memo.remembered((a, b), lambda: compute(5)) == 5
    assert memo.remembered((b, a), lambda: compute(6)) == 6  # order matters
    assert calls == [1, 3, 4, 5, 6]


@pytest.mark.nojit
def test_a_stored_none_is_a_hit_and_an_invalid_value_is_recomputed() -> None:
    """None is a value like any other (no recomputation); a value ``valid`` rejects is replaced."""
    memo: IdentityMemo[int | None] = IdentityMemo()
    a, calls = _Owner(), []
    for _ in range(3):
        memo.remembered((a,), lambda: calls.append(0))  # type: ignore[func-returns-value]
    assert len(calls) == 1
    assert memo.remembered((a,), lambda: 7, valid=lambda v: v is not None) == 7
    assert memo.remembered((a,), lambda: 8, valid=lambda v: v == 7) == 7


@pytest.mark.nojit
def test_the_oldest_entry_is_dropped_beyond_the_bound_and_entries_keep_owners_alive() -> None:
    """At most ``size`` entries, oldest dropped first; an entry holds its owner, so ids are never reused under it."""
    memo: IdentityMemo[int] = IdentityMemo(size=2)
    owners = [_Owner(), _Owner(), _Owner()]
    for i, o in enumerate(owners):
        memo.store((o,), i)
    assert memo.remembered((owners[0],), lambda: -1) == -1  # dropped, recomputed (and owners[1] dropped now)
    assert memo.remembered((owners[2],), lambda: -2) == 2
    assert memo.remembered((owners[1],), lambda: -3) == -3
    memo.clear()
    assert memo.remembered((owners[2],), lambda: -4) == -4
