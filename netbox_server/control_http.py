"""The control endpoint: the box's test-control operations (netbox_server/control.py) over
HTTP + JSON on a separate loopback port, off unless asked for (``--control-port``).

For a test in any language, e.g. with curl:

    curl -s -X POST 127.0.0.1:$PORT/faults -d '{"kind": "rdt_drop", "rate": 0.1, "duration": 2}'
    curl -s 127.0.0.1:$PORT/counters
    curl -s -X DELETE 127.0.0.1:$PORT/faults

A bad argument answers 400 with ``{"error": "field=value: allowed ...", "field", "value",
"allowed"}``; an unknown fault id 404. The endpoint always binds 127.0.0.1, whatever the box's
``--host``: it changes the box's behaviour and has no authentication.

`ControlClient` is the other end, used by the Python API for a box in a subprocess.
"""

from __future__ import annotations

import json
import logging
from typing import TYPE_CHECKING, Any

import aiohttp
from aiohttp import web

from common.errors import FieldRangeError
from netbox_server.config import ConfigError
from netbox_server.control import ROUTES, BoxControl

if TYPE_CHECKING:
    from netbox_server.server import NetBoxServer

__all__ = ["ControlClient", "ControlServer"]

log = logging.getLogger("netbox_server.control")


class ControlServer:
    """Serves `BoxControl` for one box."""

    def __init__(self, server: NetBoxServer) -> None:
        self.control = BoxControl(server)
        self._runner: web.AppRunner | None = None
        app = web.Application()
        for op, (method, path) in ROUTES.items():
            app.router.add_route(method, path, self._handler(op))
        self.app = app

    def _handler(self, op: str) -> Any:
        async def handle(request: web.Request) -> web.Response:
            args: Any = {}
            if request.can_read_body:
                try:
                    args = await request.json(loads=json.loads)
                except (json.JSONDecodeError, UnicodeDecodeError) as e:
                    return web.json_response({"error": f"body: a JSON object ({e})"}, status=400)
            try:
                result = await self.control.call(op, args)
            except FieldRangeError as e:
                log.info("control %s refused: %s", op, e)
                body = {"error": str(e), "field": e.field, "value": str(e.value)}
                body["allowed"] = e.allowed
                return web.json_response(body, status=400)
            except KeyError as e:
                return web.json_response({"error": f"no fault with id {e.args[0]}"}, status=404)
            except RuntimeError as e:  # e.g. a reboot while the box is down
                return web.json_response({"error": str(e)}, status=409)
            return web.json_response(result)

        return handle

    async def start(self, host: str, port: int) -> tuple[str, int]:
        self._runner = web.AppRunner(self.app, access_log=None, handle_signals=False)
        await self._runner.setup()
        site = web.TCPSite(self._runner, host, port)
        try:
            await site.start()
        except OSError:
            await self._runner.cleanup()
            self._runner = None
            raise
        server = site._server  # aiohttp has no public "bound address"
        assert server is not None
        sock = (getattr(server, "sockets", None) or [])[0].getsockname()
        return str(sock[0]), int(sock[1])

    async def close(self) -> None:
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None


class ControlError(RuntimeError):
    """The control endpoint answered an error that is not a bad argument."""


class ControlClient:
    """Calls the operations of a box's control endpoint at ``host:port``."""

    def __init__(self, host: str, port: int, *, timeout_s: float = 70.0) -> None:
        self._base = f"http://{host}:{port}"
        self._timeout = aiohttp.ClientTimeout(total=timeout_s)
        self._session: aiohttp.ClientSession | None = None

    async def call(self, op: str, args: dict[str, Any] | None = None) -> Any:
        if op not in ROUTES:
            raise ConfigError("operation", repr(op), "|".join(ROUTES))
        if self._session is None:
            self._session = aiohttp.ClientSession(timeout=self._timeout)
        method, path = ROUTES[op]
        data = None if args is None else json.dumps(args)
        headers = {"Content-Type": "application/json"}
        async with self._session.request(
            method, self._base + path, data=data, headers=headers
        ) as resp:
            text = await resp.text()
            try:
                body = json.loads(text)
            except json.JSONDecodeError:
                raise ControlError(f"{op}: HTTP {resp.status}: {text[:200]!r}") from None
            if resp.status == 400 and isinstance(body, dict) and "field" in body:
                raise ConfigError(body["field"], body["value"], body["allowed"])
            if resp.status == 404:
                raise KeyError(body.get("error") if isinstance(body, dict) else body)
            if resp.status >= 400:
                raise ControlError(f"{op}: HTTP {resp.status}: {body}")
            return body

    async def close(self) -> None:
        if self._session is not None:
            await self._session.close()
            self._session = None
