"""``netbox-server`` / ``python -m netbox_server``: run one emulated Net F/T box.

Precedence: flags > TOML file (--config) > defaults. When every listener is up, exactly one
line goes to stdout: ``netbox-server ready rdt=HOST:PORT tcp=HOST:PORT http=HOST:PORT
gauge=HOST:PORT`` (then ``control=127.0.0.1:PORT`` with ``--control-port``). Statistics go
to stderr through logging. SIGINT/SIGTERM stop it (exit 0); a bad flag or a port that cannot
be bound gives one error line naming the flag (exit 2).
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import logging
import signal
import sys
from collections.abc import Sequence
from typing import Any

from common.errors import FieldRangeError
from common.realtime import DEFAULT_PRIORITY, RealtimeRequest, apply_realtime, parse_cpus
from netbox_server.config import (
    GAUGE_PORT_DEFAULT,
    HTTP_PORT_DEFAULT,
    PACE_US_MAX,
    PACE_US_MIN,
    RDT_PORT_DEFAULT,
    SOURCES,
    TCP_PORT_DEFAULT,
    ConfigError,
    ServerConfig,
    load_toml,
)
from netbox_server.server import BindError, NetBoxServer

PROG = "netbox-server"
BOX_PRIORITY = DEFAULT_PRIORITY - 10  # below the controller: its tick comes first
REALTIME_FLAGS = ("realtime", "rt_priority", "cpu")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Emulated ATI Net F/T box (Mini45).")
    a = p.add_argument
    a("--host", help="address to bind (default 127.0.0.1)")
    a("--rdt-port", type=int, help=f"RDT UDP port (default {RDT_PORT_DEFAULT}; 0 = free port)")
    a("--tcp-port", type=int, help=f"TCP command port (default {TCP_PORT_DEFAULT})")
    a("--http-port", type=int, help=f"HTTP port (default {HTTP_PORT_DEFAULT})")
    a("--gauge-port", type=int, help=f"gauge-link UDP port (default {GAUGE_PORT_DEFAULT})")
    a("--source", choices=SOURCES, help="wrench source (default static)")
    a("--load", help="static load Fx,Fy,Fz,Tx,Ty,Tz in N, N·m (sensor frame)")
    a("--noise", help="Gaussian noise sigma: F (N) | F,T (N, N·m) | six values")
    a("--profile", help="CSV file of t,Fx,Fy,Fz,Tx,Ty,Tz (s, N, N·m) for --source profile")
    a("--loop", dest="profile_loop", action="store_true", default=None, help="loop the profile")
    a("--rate", type=int, help="initial RDT output rate comrdtrate, Hz (1..7000, default 7000)")
    a("--buffer-size", type=int, help="initial comrdtbsiz, records per datagram (1..40)")
    a("--filter", dest="filter_code", type=int, help="initial setuserfilter code (0..12)")
    a("--seed", type=int, help="noise seed (default 0)")
    a("--stats-interval", type=float, help="seconds between stats lines on stderr (0 = off)")
    a(
        "--timerfd",
        dest="timerfd",
        action="store_true",
        default=None,
        help="pace RDT at the record period on a Linux timerfd (one wake-up per record, "
        "143 us at 7000 Hz; most CPU); not with --pace-us",
    )
    a(
        "--pace-us",
        dest="pace_us",
        type=int,
        help=f"RDT pacing tick in us on a Linux timerfd ({PACE_US_MIN}..{PACE_US_MAX}): each "
        "tick sends the records due; 0 = asyncio's ms timers (default)",
    )
    a(
        "--realtime",
        action="store_true",
        default=None,
        help="SCHED_FIFO (below the controller's), memory locked, where the OS allows it; what "
        "is refused is said in one line on stderr",
    )
    a(
        "--rt-priority",
        type=int,
        default=None,
        help=f"--realtime priority (1..99, default {BOX_PRIORITY})",
    )
    a("--cpu", default=None, help='--realtime: run on these CPUs ("0", "0,2")')
    a(
        "--faults",
        help="TOML fault scenario: faults the box commits on purpose, times in s after start "
        "(netbox_server/faults/scenario.py)",
    )
    a(
        "--control-port",
        type=int,
        help="serve the control endpoint (HTTP + JSON: inject faults, set the load, read the "
        "counters) on 127.0.0.1:PORT, 0 = free port (default off)",
    )
    a("--config", help="TOML file with the same settings (flags override it)")
    a("--log-level", default="INFO", help="logging level for stderr (default INFO)")
    return p


def config_from_args(args: argparse.Namespace) -> ServerConfig:
    values: dict[str, Any] = {}
    if args.config:
        values.update(load_toml(args.config))
    skip = {"config", "log_level", *REALTIME_FLAGS}
    values.update({k: v for k, v in vars(args).items() if v is not None and k not in skip})
    return ServerConfig().with_values(values)


async def _serve(config: ServerConfig) -> None:
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    try:
        async with NetBoxServer(config) as srv:
            # Start-up objects (numpy, aiohttp, construct...) never die: move them out of the
            # collector's reach, so a full collection does not stall the loop (~20 ms seen).
            gc.collect()
            gc.freeze()
            print(srv.ready_line(), flush=True)
            await stop.wait()
            logging.getLogger("netbox_server").info("stopping; stats %s", srv.stats.line())
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.remove_signal_handler(sig)


def realtime_request(args: argparse.Namespace) -> RealtimeRequest | None:
    """The box's --realtime request (None without the flag); FieldRangeError names the flag."""
    if not args.realtime:
        return None
    cpus = None if args.cpu is None else parse_cpus(args.cpu, field_name="--cpu")
    priority = BOX_PRIORITY if args.rt_priority is None else args.rt_priority
    if not 1 <= priority <= 99:
        raise FieldRangeError("--rt-priority", priority, "1..99")
    return RealtimeRequest(priority, cpus)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=args.log_level.upper(),
        stream=sys.stderr,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    try:
        config = config_from_args(args)
        request = realtime_request(args)
        if request is not None:
            logging.getLogger(PROG).info("%s", apply_realtime(request).line(f"{PROG} realtime"))
        asyncio.run(_serve(config))
    except (ConfigError, BindError, FieldRangeError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
