"""HTTP interface of the box (aiohttp.web): the XML pages and the four CGI write pages.

A successful CGI write answers ``302 Found`` with Location back to the page's form (served, so
a client that follows redirects gets a 200); a bad value answers 400 with a body naming the
field and the allowed range, and nothing is changed (every pair is validated before any is
applied). Unknown paths are 404 (aiohttp's router). Queries are read raw (percent-encoded) and
decoded once by protocol.cgi: aiohttp's ``query_string`` is already decoded once.

Counting (stats line): ``http`` = responses to requests that reached the app, ``http_rejected``
= those answered 4xx/5xx (bad CGI value, bad ``?index=``, unknown path), ``http_malformed`` =
requests aiohttp's parser refused (bad request line, header, URL...; answered 400 by aiohttp).
aiohttp reports those only through its server logger, as "Error handling request" with a
traceback at ERROR; `BadRequestLog` turns each into one WARNING line and a count.

Faults (netbox_server/faults/http.py): with a fault path attached every response first waits
the live ``http_slow`` delay; ``http_down`` is `pause()` (the listener closed: connections are
refused, a request on a connection kept alive is answered 503 and closed) and `resume()`.
"""

from __future__ import annotations

import asyncio
import html
import logging
import sys
import urllib.parse
from collections.abc import Awaitable, Callable
from typing import Any

from aiohttp import web
from aiohttp.http_exceptions import HttpProcessingError

from netbox_server.device import NetBoxDevice
from netbox_server.faults.http import HttpFaultPath
from netbox_server.pages import apply_cgi, render_netftapi2, render_netftcalapi
from netbox_server.seen import BoxLog
from netbox_server.stats import ServerStats
from protocol.cgi import parse_int_field
from protocol.errors import FieldValueError, RemoteProtocolError

log = logging.getLogger("netbox_server.http")
_XML = "text/xml"
_REASON_MAX = 160  # characters of aiohttp's parser message kept in the one-line warning
Handler = Callable[[web.Request], Awaitable[web.StreamResponse]]
_FORMS = {
    "setting.cgi": "setting.htm",
    "comm.cgi": "comm.htm",
    "config.cgi": "config.htm",
    "moncon.cgi": "moncon.htm",
}


def _index(request: web.Request, limit: int) -> int:
    """``?index=N`` of an XML page (-1 when absent or empty: the active slot / calibration)."""
    pairs = urllib.parse.parse_qsl(
        request.rel_url.raw_query_string, keep_blank_values=True, errors="surrogateescape"
    )
    raw = next((v for k, v in pairs if k == "index"), "")
    if raw == "":
        return -1
    try:
        return parse_int_field("index", raw, 0, limit - 1)
    except FieldValueError as e:
        log.info("%s from %s rejected: %s", request.path, request.remote, e)
        raise web.HTTPBadRequest(text=f"{e}\n") from None


def _one_line(exc: HttpProcessingError) -> str:
    # aiohttp's message spans lines (the bad bytes, then a caret under them); keep the words.
    words = " ".join(w for w in str(exc.message).split() if w != "^")
    return words if len(words) <= _REASON_MAX else words[: _REASON_MAX - 3] + "..."


class BadRequestLog(logging.LoggerAdapter[logging.Logger]):
    """The logger handed to aiohttp's request handlers.

    A record carrying an `HttpProcessingError` (aiohttp's parser refused the request) becomes
    one WARNING line on ``netbox_server.http`` and ``stats.http_malformed += 1``; every other
    record (a crash in a handler: a bug) passes through unchanged, traceback included.
    """

    def __init__(self, stats: ServerStats) -> None:
        super().__init__(logging.getLogger("aiohttp.server"), None)
        self._stats = stats

    def log(self, level: int, msg: object, *args: object, **kwargs: Any) -> None:
        exc_info = kwargs.get("exc_info")
        exc = sys.exc_info()[1] if exc_info is True else exc_info
        if isinstance(exc, tuple):
            exc = exc[1]
        if isinstance(exc, HttpProcessingError):
            self._stats.http_malformed += 1
            peer = args[0] if args else "?"  # aiohttp passes request.remote
            log.warning(
                "bad HTTP request from %s: %s %s (%s)",
                peer,
                exc.code,
                _one_line(exc),
                type(exc).__name__,
            )
            return
        super().log(level, msg, *args, **kwargs)


class HttpServer:
    """Serves netftapi2.xml, netftcalapi.xml and the CGI pages for one device."""

    def __init__(
        self,
        device: NetBoxDevice,
        clock: Callable[[], float],
        stats: ServerStats,
        *,
        seen: BoxLog | None = None,
    ) -> None:
        self._device = device
        self._clock = clock
        self._stats = stats
        self._seen = seen
        self._runner: web.AppRunner | None = None
        self._site: web.TCPSite | None = None
        self._bound: tuple[str, int] | None = None
        #: The fault path (set by the fault injector); None: no fault layer.
        self.faults: HttpFaultPath | None = None
        self.down = False
        app = web.Application(middlewares=[self._fault_middleware])
        app.on_response_prepare.append(self._count_response)
        app.router.add_get("/netftapi2.xml", self._netftapi2)
        app.router.add_get("/netftcalapi.xml", self._netftcalapi)
        for page, form in _FORMS.items():
            app.router.add_get(f"/{page}", self._cgi_handler(page, form))
            app.router.add_get(f"/{form}", self._form_handler(form))
        app.router.add_get("/", self._form_handler("index.htm"))
        self.app = app

    async def start(self, host: str, port: int) -> tuple[str, int]:
        self._runner = web.AppRunner(
            self.app, access_log=None, handle_signals=False, logger=BadRequestLog(self._stats)
        )
        await self._runner.setup()
        try:
            self._bound = await self._listen(host, port)
        except OSError:
            await self._runner.cleanup()
            self._runner = None
            raise
        if self.down:  # (fault http_down) bound, to keep the port, then closed again
            await self.pause()
        return self._bound

    async def _listen(self, host: str, port: int) -> tuple[str, int]:
        assert self._runner is not None
        site = web.TCPSite(self._runner, host, port)
        await site.start()
        self._site = site
        server = site._server  # aiohttp has no public "bound address"
        assert server is not None
        sockets = getattr(server, "sockets", None) or []
        sock = sockets[0].getsockname()
        return str(sock[0]), int(sock[1])

    async def pause(self) -> None:
        """Fault http_down: stop listening (new connections are refused)."""
        self.down = True
        if self._site is not None:
            site, self._site = self._site, None
            await site.stop()

    async def resume(self) -> None:
        """Listen again on the same address."""
        self.down = False
        if self._site is None and self._runner is not None and self._bound is not None:
            await self._listen(*self._bound)

    async def close(self) -> None:
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None
            self._site = None

    @web.middleware
    async def _fault_middleware(self, request: web.Request, handler: Handler) -> web.StreamResponse:
        if self.down:  # a connection kept alive from before the listener closed
            return web.Response(status=503, text="down\n", headers={"Connection": "close"})
        faults = self.faults
        if faults is not None:
            delay = faults.delay(self._clock())
            if delay > 0.0:
                await asyncio.sleep(delay)
        return await handler(request)

    async def _count_response(self, request: web.Request, response: web.StreamResponse) -> None:
        self._stats.http_requests += 1
        if response.status >= 400:
            self._stats.http_rejected += 1

    async def _netftapi2(self, request: web.Request) -> web.Response:
        index = _index(request, len(self._device.slots))
        body = render_netftapi2(self._device, index, self._clock())
        return web.Response(body=body, content_type=_XML)

    async def _netftcalapi(self, request: web.Request) -> web.Response:
        index = _index(request, len(self._device.calibrations))
        return web.Response(body=render_netftcalapi(self._device, index), content_type=_XML)

    def _cgi_handler(self, page: str, form: str) -> Handler:
        async def handler(request: web.Request) -> web.StreamResponse:
            query = request.rel_url.raw_query_string
            now = self._clock()
            try:
                apply_cgi(self._device, page, query, now)
            except RemoteProtocolError as e:  # FieldValueError included: names the field
                log.info("%s from %s rejected: %s", page, request.remote, e)
                if self._seen is not None:
                    self._seen.cgi_write(now, page, query, 400, request.remote)
                return web.Response(status=400, text=f"{e}\n")
            if self._seen is not None:
                self._seen.cgi_write(now, page, query, 302, request.remote)
            return web.Response(status=302, headers={"Location": f"/{form}"}, text="Found\n")

        return handler

    def _form_handler(self, form: str) -> Handler:
        async def handler(request: web.Request) -> web.StreamResponse:
            title = html.escape(form)
            body = (
                f"<html><head><title>Net F/T {title}</title></head><body>"
                f"<h1>Net F/T emulator: {title}</h1>"
                '<p>Settings: <a href="/netftapi2.xml">netftapi2.xml</a>, '
                '<a href="/netftcalapi.xml">netftcalapi.xml</a></p></body></html>'
            )
            return web.Response(text=body, content_type="text/html")

        return handler
