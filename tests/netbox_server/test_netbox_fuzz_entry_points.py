"""Hypothesis on every listener of a real box (RDT and gauge UDP, TCP, HTTP, the control
endpoint, on 127.0.0.1): random and near-valid input is answered or dropped and counted,
nothing is logged at ERROR, and the box still answers a valid request afterwards.
bench/soak_fuzz.py runs the same targets with 10^5 examples each."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from tests.netbox_server.netbox_fuzz import LIVE_TARGETS
from tests.protocol.protocol_fuzz import run_fuzz

EXAMPLES = 200


@pytest.mark.parametrize("make", LIVE_TARGETS, ids=lambda m: m.__name__)
def test_listener_survives_random_input_and_still_answers(make: Callable[[], Any]) -> None:
    with make() as target:
        run_fuzz(target, EXAMPLES)
        assert target.alive()
    t = target.tally
    assert t.examples >= EXAMPLES // 2
    assert 0 < t.rejected < t.inputs  # the mix reaches both outcomes
