"""pytest plugin (entry point ``pytest11``: netbox): the emulated Net F/T box as a fixture.

    async def test_my_client_counts_a_gap(netbox):
        client = MyClient("127.0.0.1", port=netbox.rdt_port)
        await netbox.inject({"kind": "rdt_drop", "indices": [100]})
        ...
        assert client.lost == 1

Fixtures (function scope, ports chosen by the OS on 127.0.0.1):

* ``netbox``: a `NetBoxEmulator` in the test's event loop (async; needs pytest-asyncio);
* ``netbox_process``: the same box in a child process (async);
* ``netbox_blocking``: a `BlockingNetBox` on its own thread, for tests that are not async.

``@pytest.mark.netbox(source="gauge", rate=1000, faults=[...])`` sets a test's box (any
`NetBoxEmulator` keyword). Options (or the same ini keys): ``--netbox-load Fx,Fy,Fz,Tx,Ty,Tz``
(N, N·m; default zero) and ``--netbox-seed N`` (default 0), the default load and fault seed.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable, Iterator
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from netbox_server.emulator import BlockingNetBox, NetBoxEmulator

try:
    import pytest_asyncio

    _async_fixture: Callable[..., Any] = pytest_asyncio.fixture
except ImportError:  # pragma: no cover - the async fixtures need pytest-asyncio
    _async_fixture = pytest.fixture


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("netbox", "emulated ATI Net F/T box (netbox_server)")
    group.addoption(
        "--netbox-load",
        default=None,
        help="default load of the netbox fixtures: Fx,Fy,Fz,Tx,Ty,Tz in N, N·m",
    )
    group.addoption("--netbox-seed", default=None, type=int, help="default fault seed")
    parser.addini("netbox_load", "default load of the netbox fixtures (Fx,...,Tz)", default="")
    parser.addini("netbox_seed", "default fault seed of the netbox fixtures", default="0")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "netbox(**settings): settings of the test's emulated Net F/T box"
    )


def _settings(request: pytest.FixtureRequest) -> dict[str, Any]:
    cfg = request.config
    load = cfg.getoption("netbox_load") or cfg.getini("netbox_load") or None
    seed = cfg.getoption("netbox_seed")
    if seed is None:
        raw = str(cfg.getini("netbox_seed") or "0")
        try:
            seed = int(raw)
        except ValueError:
            raise pytest.UsageError(f"netbox_seed={raw}: allowed an integer") from None
    out: dict[str, Any] = {"seed": seed}
    if load:
        out["load"] = load
    marker = request.node.get_closest_marker("netbox")
    if marker is not None:
        if marker.args:
            raise pytest.UsageError("@pytest.mark.netbox takes keywords only")
        out.update(marker.kwargs)
    return out


def _check_asyncio() -> None:
    if _async_fixture is pytest.fixture:
        raise pytest.UsageError("the netbox fixtures are async: install pytest-asyncio")


@_async_fixture
async def netbox(request: pytest.FixtureRequest) -> AsyncIterator[NetBoxEmulator]:
    """An emulated Net F/T box in the test's event loop."""
    _check_asyncio()
    from netbox_server.emulator import NetBoxEmulator

    async with NetBoxEmulator(**_settings(request)) as box:
        yield box


@_async_fixture
async def netbox_process(request: pytest.FixtureRequest) -> AsyncIterator[NetBoxEmulator]:
    """An emulated Net F/T box in a child process (driven through its control endpoint)."""
    _check_asyncio()
    from netbox_server.emulator import NetBoxEmulator

    async with NetBoxEmulator(**_settings(request), process=True) as box:
        yield box


@pytest.fixture
def netbox_blocking(request: pytest.FixtureRequest) -> Iterator[BlockingNetBox]:
    """An emulated Net F/T box on its own thread and event loop; every call blocks."""
    from netbox_server.emulator import BlockingNetBox

    with BlockingNetBox(**_settings(request)) as box:
        yield box
