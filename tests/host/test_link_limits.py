"""host.link.limits: the link's retry budgets, written once, taken by both clients alike."""

from __future__ import annotations

import pytest

from host.aio import AsyncProtocolClient
from host.clock import SystemClock
from host.link import DEFAULT_LIMITS, LinkLimits, ProtocolClient
from host.link.limits import link_limits


@pytest.mark.parametrize(("limits", "overrides", "expected"), [
    (None, {}, DEFAULT_LIMITS),
    (None, {"max_rereads": 20}, LinkLimits(max_rereads=20)),
    (LinkLimits(max_resends=7), {"max_rereads": 1}, LinkLimits(max_rereads=1, max_resends=7)),
    (LinkLimits(busy_retry_s=1e-3), {}, LinkLimits(busy_retry_s=1e-3)),
])
def test_limits_by_name_replace_the_given_ones(limits: LinkLimits | None, overrides: dict[str, float],
                                               expected: LinkLimits) -> None:
    assert link_limits(limits, overrides) == expected


def test_an_unknown_limit_is_named() -> None:
    with pytest.raises(TypeError, match="unknown link limit max_retries"):
        link_limits(None, {"max_retries": 3})


class _NoBus:
    def i2c_rdwr(self, *msgs: object) -> None:
        raise AssertionError("no transfer expected")

    def close(self) -> None:
        pass


@pytest.mark.parametrize("make", [
    lambda **kw: ProtocolClient(_NoBus(), 0x10, SystemClock(), **kw),
    lambda **kw: AsyncProtocolClient(_NoBus(), 0x10, **kw),
], ids=["blocking", "asyncio"])
def test_both_clients_hand_their_rules_one_limits_object(make) -> None:  # type: ignore[no-untyped-def]
    client = make(max_busy_retries=100, version=1)
    assert client.limits == LinkLimits(max_busy_retries=100)
    assert client.rules.limits is client.limits and client.version == 1
