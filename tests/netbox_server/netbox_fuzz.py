"""Fuzz targets for the box's real listeners: RDT and gauge UDP, TCP commands, HTTP.

Each target owns a real NetBoxServer on 127.0.0.1 (OS-chosen ports) in its own event loop; the
loop runs while an example is checked (so a run is deterministic and single-threaded), with
real sockets on both sides. Per example the invariant is: the box answers or drops, and counts
what it dropped (its stats account for every input); no ERROR record or traceback is logged.
`alive()` then checks that the box still answers a valid request.

Shared by tests/netbox_server/test_netbox_fuzz_entry_points.py and bench/soak_fuzz.py.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import logging
import socket
from collections.abc import Awaitable, Callable
from types import TracebackType
from typing import Any, TypeVar

from hypothesis import strategies as st

from netbox_server.faults.spec import FAULT_KINDS
from netbox_server.server import NetBoxServer
from netbox_server.stats import ServerStats
from protocol import gauge, rdt, tcp
from tests.netbox_server.netbox_harness import config
from tests.protocol.protocol_fuzz import (
    Tally,
    answer_size,
    cgi_queries,
    chunks,
    expected_framing,
    gauge_datagrams,
    loopback_guard,
    rdt_datagrams,
    tcp_streams,
)

T = TypeVar("T")
TIMEOUT_S = 3.0  # per example: an input that makes the box hang fails the example
RDT_INPUT_DROPS = ("wrong_length", "bad_header", "unknown_command", "malformed", "rdt_backlog")
GAUGE_INPUT_DROPS = ("gauge_malformed", "gauge_backlog")


class ErrorRecords(logging.Handler):
    """Collects every record at ERROR or above, and any record carrying a traceback."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.levelno >= logging.ERROR or record.exc_info or record.stack_info:
            self.records.append(record)


class LiveBox:
    """A NetBoxServer with its own event loop, run only inside `run`."""

    def __init__(self, **values: Any) -> None:
        self.loop = asyncio.new_event_loop()
        self.server = NetBoxServer(config(**values))
        self.errors = ErrorRecords()
        self._loggers = [logging.getLogger(n) for n in ("", "aiohttp", "asyncio")]
        self.loop.run_until_complete(self.server.start())

    @property
    def stats(self) -> ServerStats:
        return self.server.stats

    def address(self, name: str) -> tuple[str, int]:
        return self.server.addresses[name]

    def run(self, coro: Awaitable[T]) -> T:
        return self.loop.run_until_complete(asyncio.wait_for(coro, TIMEOUT_S))

    def __enter__(self) -> LiveBox:
        root = self._loggers[0]
        root.addHandler(self.errors)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        loop = self.loop
        try:
            loop.run_until_complete(self.server.close())
            # As asyncio.run does: cancel what is left (aiohttp's handlers of connections
            # closed by the shutdown) and let it finish before closing the loop.
            left = asyncio.all_tasks(loop)
            for task in left:
                task.cancel()
            if left:
                loop.run_until_complete(asyncio.gather(*left, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
        finally:
            loop.close()
            self._loggers[0].removeHandler(self.errors)

    def assert_no_errors_logged(self) -> None:
        assert not self.errors.records, [r.getMessage() for r in self.errors.records[:3]]


async def until(predicate: Callable[[], bool]) -> None:
    """Let the loop run until ``predicate()`` (bounded by LiveBox.run's timeout)."""
    while not predicate():  # noqa: ASYNC110 (the stats are plain counters, no event)
        await asyncio.sleep(0)


# -- RDT over UDP -----------------------------------------------------------------------------
class RdtUdpTarget:
    """Datagrams to the box's RDT port; each is either a request or a counted drop."""

    name = "rdt udp server"

    def __init__(self) -> None:
        self.tally = Tally()
        # 100 Hz: a fuzzed start command streams, but lightly.
        self.box = LiveBox(rate=100)
        self.addr = self.box.address("rdt")
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)

    def __enter__(self) -> RdtUdpTarget:
        self.box.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.sock.close()
        self.box.__exit__(None, None, None)

    def strategy(self) -> st.SearchStrategy[Any]:
        return st.lists(rdt_datagrams(loopback_only=True), min_size=1, max_size=4)

    def _processed(self) -> int:
        s = self.box.stats
        return s.rdt_requests + sum(s.drops[r] for r in RDT_INPUT_DROPS)

    def _dropped(self) -> int:
        s = self.box.stats
        return sum(s.drops[r] for r in RDT_INPUT_DROPS) + s.drops["rejected"]

    def check(self, example: list[bytes]) -> None:
        before, dropped = self._processed(), self._dropped()
        for data in example:
            self.sock.sendto(loopback_guard(data), self.addr)
        self.box.run(until(lambda: self._processed() >= before + len(example)))
        assert self._processed() == before + len(example)
        self.tally.inputs += len(example)
        self.tally.rejected += self._dropped() - dropped
        self._drain()
        self.box.assert_no_errors_logged()

    def _drain(self) -> None:
        try:
            while True:
                self.sock.recv(65536)
        except BlockingIOError:
            pass

    def alive(self) -> bool:
        """A fresh client asks for one record and gets record 1."""
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        client.bind(("127.0.0.1", 0))
        client.setblocking(False)

        async def one() -> bytes:
            loop = asyncio.get_running_loop()
            await loop.sock_sendto(
                client,
                rdt.encode_request(rdt.RdtRequest(rdt.RdtCommand.START_REALTIME, 1)),
                self.addr,
            )
            return await loop.sock_recv(client, 65536)

        try:
            (rec,) = rdt.decode_datagram(self.box.run(one()))
        finally:
            client.close()
        return rec.rdt_sequence == 1


# -- TCP commands -----------------------------------------------------------------------------
class TcpServerTarget:
    """A byte stream split at random points, on one connection: the box answers every whole
    command before any garbage, then closes (counted) on garbage."""

    name = "tcp command server"

    def __init__(self) -> None:
        self.tally = Tally()
        self.box = LiveBox(load=(1.0, 2.0, 3.0, 0.1, 0.2, 0.3))
        self.addr = self.box.address("tcp")

    def __enter__(self) -> TcpServerTarget:
        self.box.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.box.__exit__(None, None, None)

    def strategy(self) -> st.SearchStrategy[Any]:
        return tcp_streams()

    async def _exchange(self, parts: list[bytes], expect: int, garbage: bool) -> bytes:
        # A raw socket, not asyncio streams: after the box closes on garbage, bytes we still
        # send make its kernel answer with a reset, and a StreamReader then raises without
        # returning the answers already received; recv() returns them first.
        loop = asyncio.get_running_loop()
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:
            await loop.sock_connect(sock, self.addr)
            for part in parts:
                try:
                    await loop.sock_sendall(sock, part)
                except OSError:  # the box closed on garbage: stop sending
                    break
                await asyncio.sleep(0)  # let the box read this part on its own
            data = b""
            while garbage or len(data) < expect:
                try:
                    chunk = await loop.sock_recv(sock, 4096)
                except ConnectionResetError:
                    break
                if not chunk:
                    break
                data += chunk
            return data
        finally:
            sock.close()

    def check(self, example: tuple[bytes, list[int]]) -> None:
        stream, cuts = example
        want = expected_framing(stream)
        s = self.box.stats
        before = (s.tcp_commands, s.tcp_disconnected_garbage, s.tcp_open)
        expect = answer_size(want.commands)
        garbage = want.error is not None
        data = self.box.run(self._exchange(chunks(stream, cuts), expect, garbage))
        assert len(data) == expect, (len(data), expect)
        # every answer starts with the 0x1234 header, in command order
        off = 0
        for cmd in want.commands:
            assert data[off : off + 2] == b"\x12\x34"
            off += answer_size([cmd])
        self.box.run(until(lambda: s.tcp_open == before[2]))
        assert s.tcp_commands - before[0] == len(want.commands)
        assert s.tcp_disconnected_garbage - before[1] == int(garbage)
        self.tally.inputs += 1
        self.tally.rejected += int(garbage)
        self.tally.note("commands", len(want.commands))
        self.box.assert_no_errors_logged()

    def alive(self) -> bool:
        async def one() -> bytes:
            reader, writer = await asyncio.open_connection(*self.addr)
            writer.write(tcp.encode_command(tcp.ReadFT()))
            data = await reader.readexactly(tcp.READFT_RESPONSE_SIZE)
            writer.close()
            await writer.wait_closed()
            return data

        # Decodes (0x1234 header); the values are whatever fuzzed bias/transform writes left.
        tcp.decode_readft_response(self.box.run(one()))
        return True


# -- HTTP -------------------------------------------------------------------------------------
PATHS = [
    "/netftapi2.xml",
    "/netftcalapi.xml",
    "/comm.cgi",
    "/setting.cgi",
    "/config.cgi",
    "/moncon.cgi",
    "/",
    "/comm.htm",
    "/nosuch",
]
METHODS = [b"GET"] * 6 + [b"POST", b"PUT", b"DELETE", b"OPTIONS", b"get", b"G T"]
VERSIONS = [b"HTTP/1.1"] * 4 + [b"HTTP/1.0"] * 2 + [b"HTTP/9.9", b"HTTP/1", b"", b"http/1.1"]
HEADER_NAMES = [b"Host"] * 3 + [b"Accept", b"Content-Length", b"Transfer-Encoding", b"Connection"]
HEADER_NAMES += [b"Expect", b"Upgrade", b"X-Junk", b"Bad Name", b""]
_NO_LF = st.binary(max_size=24).map(lambda b: b.replace(b"\n", b""))


@st.composite
def http_targets(draw: st.DrawFn) -> bytes:
    kind = draw(st.integers(0, 5))
    if kind <= 2:  # a page with a CGI-style query
        _page, query = draw(cgi_queries())
        path = draw(st.sampled_from(PATHS))
        q = query.encode("utf-8", "surrogateescape") if query else b""
        return path.encode() + (b"?" + q if q or draw(st.booleans()) else b"")
    if kind == 3:  # the index of an XML page
        value = draw(st.sampled_from([b"0", b"15", b"16", b"1_0", b"%D9%A3", b"-1", b"x"]))
        return b"/netftapi2.xml?index=" + value
    if kind == 4:  # percent-encoding junk and non-ASCII in the path
        return b"/" + draw(st.sampled_from([b"%zz", b"%", b"%FF", b"\xff", b"a%00b", b"../x"]))
    return draw(st.one_of(_NO_LF, st.just(b"/" + b"a" * 9000)))


def mostly(common: list[bytes], junk: st.SearchStrategy[bytes]) -> st.SearchStrategy[bytes]:
    """One of ``common`` four times in five, else ``junk``."""
    return st.integers(0, 4).flatmap(lambda k: junk if k == 0 else st.sampled_from(common))


@st.composite
def http_requests(draw: st.DrawFn) -> bytes:
    """One request in three well formed (a page, valid CGI pairs); else a request line and
    headers with random parts, never an empty line before the blank line that ends the head
    (values never hold LF), so the box sees exactly one request."""
    if draw(st.integers(0, 2)) == 0:
        page, query = draw(cgi_queries(mode=2))
        path = draw(st.sampled_from([f"/{page}?{query}", "/netftapi2.xml?index=3", "/"]))
        version = draw(st.sampled_from([b"HTTP/1.1", b"HTTP/1.0"]))
        return b"GET " + path.encode() + b" " + version + b"\r\nHost: box\r\n\r\n"
    method = draw(mostly(METHODS, _NO_LF))
    target = draw(http_targets()).replace(b"\n", b"").replace(b" ", b"%20")
    version = draw(mostly(VERSIONS, _NO_LF))
    line = method + b" " + target + (b" " + version if version else b"")
    values = mostly([b"box", b"0", b"5", b"chunked", b"100-continue", b"close"], _NO_LF)
    headers = draw(
        st.lists(st.tuples(mostly(HEADER_NAMES, _NO_LF), values | st.just(b"v" * 9000)), max_size=4)
    )
    head = [line] + [n + b": " + v for n, v in headers]
    return b"\r\n".join(h if h.strip(b"\r") else b"X" for h in head) + b"\r\n\r\n"


def settings_of(server: NetBoxServer) -> tuple[object, ...]:
    """Everything a CGI write can change on the box (a refused write must leave it as is)."""
    dev = server.device
    assert dev is not None
    mon = dev.monitor
    return (
        repr(dev.slots),
        repr(dev.net_settings),
        repr(mon.conditions),
        mon.master_enable,
        dev.active_slot,
        dev.filter.code,
        dev.rdt_rate,
        dev.buffer_size,
        dev.rdt_enabled,
        dev.peak_logging,
        dev.bias_counts16(),
    )


async def read_response(reader: asyncio.StreamReader) -> tuple[int, bytes]:
    """Status and body of one response (1xx interim answers skipped)."""
    while True:
        head = await reader.readuntil(b"\r\n\r\n")
        status = int(head.split(b" ", 2)[1])
        if status >= 200:
            break
    length = 0
    for line in head.split(b"\r\n")[1:]:
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value)
    return status, await reader.readexactly(length)


class HttpServerTarget:
    """One raw request per connection to the box's aiohttp server: any answer but a 5xx, and
    every 4xx counted (http_rejected by the box's handlers, http_malformed by the parser)."""

    name = "http server"

    def __init__(self) -> None:
        self.tally = Tally()
        self.box = LiveBox()
        self.addr = self.box.address("http")

    def __enter__(self) -> HttpServerTarget:
        self.box.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.box.__exit__(None, None, None)

    def strategy(self) -> st.SearchStrategy[Any]:
        return http_requests()

    async def _exchange(self, request: bytes) -> tuple[int, bytes]:
        reader, writer = await asyncio.open_connection(*self.addr, limit=1 << 20)
        try:
            writer.write(request)
            with_error: list[BaseException] = []
            try:
                await writer.drain()
            except ConnectionError as e:  # refused mid-request (overlong line): answer is queued
                with_error.append(e)
            return await read_response(reader)
        finally:
            writer.close()
            await asyncio.gather(writer.wait_closed(), return_exceptions=True)

    def check(self, example: bytes) -> None:
        s = self.box.stats
        before = (s.http_requests, s.http_rejected, s.http_malformed)
        settings = settings_of(self.box.server)
        status, _body = self.box.run(self._exchange(example))
        assert status < 500, (status, example[:200])
        if status >= 400:  # refused: nothing applied
            assert settings_of(self.box.server) == settings, example[:200]
        seen = s.http_requests - before[0] + s.http_malformed - before[2]
        refused = s.http_rejected - before[1] + s.http_malformed - before[2]
        assert seen >= 1  # the answer we read was counted
        if status >= 400:
            assert refused >= 1
            self.tally.rejected += 1
        self.tally.inputs += 1
        self.tally.note(f"{status // 100}xx")
        self.box.assert_no_errors_logged()

    def alive(self) -> bool:
        async def one() -> tuple[int, bytes]:
            reader, writer = await asyncio.open_connection(*self.addr)
            writer.write(b"GET /netftapi2.xml HTTP/1.1\r\nHost: box\r\n\r\n")
            try:
                return await read_response(reader)
            finally:
                writer.close()
                await writer.wait_closed()

        status, body = self.box.run(one())
        return status == 200 and b"<netft>" in body


# -- gauge link -------------------------------------------------------------------------------
class GaugeUdpTarget:
    """Datagrams to the gauge port of a box fed by the gauge link: taken or counted."""

    name = "gauge udp receiver"

    def __init__(self) -> None:
        self.tally = Tally()
        self.box = LiveBox(source="gauge")
        self.addr = self.box.address("gauge")
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))

    def __enter__(self) -> GaugeUdpTarget:
        self.box.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.sock.close()
        self.box.__exit__(None, None, None)

    def strategy(self) -> st.SearchStrategy[Any]:
        return st.lists(gauge_datagrams(), min_size=1, max_size=4)

    def _processed(self) -> int:
        s = self.box.stats
        return s.gauge_samples + sum(s.drops[r] for r in GAUGE_INPUT_DROPS)

    def check(self, example: list[bytes]) -> None:
        s = self.box.stats
        before, dropped = self._processed(), sum(s.drops[r] for r in GAUGE_INPUT_DROPS)
        for data in example:
            self.sock.sendto(data, self.addr)
        self.box.run(until(lambda: self._processed() >= before + len(example)))
        assert self._processed() == before + len(example)
        self.tally.inputs += len(example)
        self.tally.rejected += sum(s.drops[r] for r in GAUGE_INPUT_DROPS) - dropped
        self.box.assert_no_errors_logged()

    def alive(self) -> bool:
        """A valid sample (Fz = 50 N) is taken and read back over TCP READFT."""
        taken = self.box.stats.gauge_samples
        sample = gauge.GaugeSample(1, 0.0, (0.0, 0.0, 50.0, 0.0, 0.0, 0.0))
        self.sock.sendto(gauge.encode_gauge(sample), self.addr)
        self.box.run(until(lambda: self.box.stats.gauge_samples > taken))

        async def readft() -> tuple[tcp.ReadFTResponse, tcp.CalInfoResponse]:
            reader, writer = await asyncio.open_connection(*self.box.address("tcp"))
            writer.write(tcp.encode_command(tcp.ReadFT()) + tcp.encode_command(tcp.ReadCalInfo()))
            ft = tcp.decode_readft_response(await reader.readexactly(16))
            cal = tcp.decode_calinfo_response(await reader.readexactly(24))
            writer.close()
            await writer.wait_closed()
            return ft, cal

        ft, cal = self.box.run(readft())
        fz_n = ft.counts[2] * cal.scale_factors[2] / cal.counts_per_force
        return abs(fz_n - 50.0) < 0.1


# -- control endpoint (the fixture's fault injection over HTTP + JSON) -------------------------
_FIELDS = sorted({f.name for k in FAULT_KINDS.values() for f in dataclasses.fields(k)} - {"at"})
_JSON_LEAF = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.sampled_from([10**400, -(10**400), 2**63, 2**32]),  # beyond a float, a u64, a u32
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["Fz", "ANALOG_BOARD_ERROR", "skip", "burst", "rdt_drop"]),
)
_JSON = st.recursive(
    _JSON_LEAF,
    lambda inner: (
        st.lists(inner, max_size=8) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


@st.composite
def fault_bodies(draw: st.DrawFn) -> bytes:
    """A near-valid fault table (a known kind, known fields, any JSON values) or junk."""
    how = draw(st.sampled_from(["table", "table", "table", "json", "bytes"]))
    if how == "bytes":
        return draw(st.binary(max_size=64))
    if how == "json":
        return json.dumps(draw(_JSON)).encode()
    table: dict[str, Any] = {"kind": draw(st.sampled_from([*FAULT_KINDS, "meteor", 3]))}
    for name in draw(st.lists(st.sampled_from(_FIELDS), max_size=4, unique=True)):
        table[name] = draw(_JSON)
    table["at"] = 1000.0  # armed far ahead: nothing acts on the fuzzed box; cleared after
    return json.dumps(table).encode()


class ControlEndpointTarget:
    """Fault tables POSTed to the control endpoint: armed (200) or refused with the field
    named (400), never a 5xx or an ERROR record; every armed fault is cleared again."""

    name = "control endpoint"

    def __init__(self) -> None:
        self.tally = Tally()
        self.box = LiveBox(control_port=0)
        self.addr = self.box.address("control")

    def __enter__(self) -> ControlEndpointTarget:
        self.box.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.box.__exit__(None, None, None)

    def strategy(self) -> st.SearchStrategy[Any]:
        return fault_bodies()

    async def _call(self, method: str, path: str, body: bytes = b"") -> tuple[int, bytes]:
        reader, writer = await asyncio.open_connection(*self.addr)
        try:
            head = f"{method} {path} HTTP/1.1\r\nHost: box\r\nContent-Length: {len(body)}\r\n"
            writer.write(head.encode() + b"Connection: close\r\n\r\n" + body)
            await writer.drain()
            return await read_response(reader)
        finally:
            writer.close()
            await asyncio.gather(writer.wait_closed(), return_exceptions=True)

    def check(self, example: bytes) -> None:
        status, body = self.box.run(self._call("POST", "/faults", example))
        assert status in (200, 400), (status, example[:200], body[:200])
        answer = json.loads(body)
        if status == 400:
            assert answer["error"], answer
            self.tally.rejected += 1
        else:
            assert answer["id"] >= 1 and answer["effects"] == 0, answer
        cleared, _ = self.box.run(self._call("DELETE", "/faults"))
        assert cleared == 200
        self.tally.inputs += 1
        self.box.assert_no_errors_logged()

    def alive(self) -> bool:
        status, body = self.box.run(self._call("GET", "/counters"))
        return status == 200 and json.loads(body)["up"] is True


LIVE_TARGETS: list[Callable[[], Any]] = [
    RdtUdpTarget,
    TcpServerTarget,
    HttpServerTarget,
    GaugeUdpTarget,
    ControlEndpointTarget,
]
