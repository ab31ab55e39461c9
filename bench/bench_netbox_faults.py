"""Benchmark: what the fault layer costs the box at 7000 Hz RDT with no fault active.

Two boxes in the same run, in alternating rounds (so the shared machine's load falls on both):
"off" is a plain `netbox-server`; "on" has the fault layer attached with a pending fault on
every path (RDT, TCP, HTTP, gauge link, device: a drop, a late answer, a slow response, a
dropped acknowledgement, status bits and a drift, all scheduled an hour ahead, so every hook is
consulted on every wake-up and every sample but none acts) and its control endpoint up. Each
round streams RDT at 7000 Hz to a loopback receiver and measures the box's CPU (psutil).
Prints per-round figures, the mean CPU of each and the ratio. Target (issue 15): the layer
costs <= 5 % of the box's CPU. Then, in this process, the per-sample and per-wake-up cost of the
hooks alone (the device's sample path with and without a pending device fault, the RDT batch
path with and without pending RDT faults), which the shared machine's noise cannot hide.

    PYTHONPATH=. .venv/bin/python bench/bench_netbox_faults.py [--seconds 10] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import psutil

from netbox_server.process import EPHEMERAL_PORT_ARGS, parse_ready_line

ROOT = Path(__file__).resolve().parents[1]
PENDING = """
[[fault]]
kind = "rdt_drop"
at = 3600
rate = 0.5
[[fault]]
kind = "tcp_late"
at = 3600
delay = 0.1
[[fault]]
kind = "http_slow"
at = 3600
[[fault]]
kind = "gauge_ack_drop"
at = 3600
[[fault]]
kind = "status_bits"
at = 3600
bits = ["ANALOG_BOARD_ERROR"]
[[fault]]
kind = "drift"
at = 3600
per_s = [0, 0, 1, 0, 0, 0]
"""


def start_box(extra: list[str]) -> tuple[subprocess.Popen[str], dict[str, tuple[str, int]]]:
    cmd = [
        sys.executable, "-m", "netbox_server", *EPHEMERAL_PORT_ARGS, "--stats-interval", "0",
        "--rate", "7000", "--load", "1,2,3,0.1,0.2,0.3", "--noise", "0.05",
        "--log-level", "WARNING", *extra,
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    assert p.stdout is not None
    return p, parse_ready_line(p.stdout.readline())


def stream_round(extra: list[str], seconds: float) -> dict[str, float]:
    """One box, one stream of `seconds`: its CPU % of a core and the delivery."""
    p, addrs = start_box(extra)
    proc = psutil.Process(p.pid)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    effects = 0
    try:
        s.sendto(struct.pack(">HHI", 0x1234, 2, 0), addrs["rdt"])
        s.recv(2048)
        time.sleep(0.5)  # past the start-up transient
        s.setblocking(False)
        try:
            while True:
                s.recv(2048)
        except BlockingIOError:
            pass
        s.settimeout(2.0)
        cpu0, t0 = proc.cpu_times(), time.perf_counter()
        received = 0
        while time.perf_counter() - t0 < seconds:
            s.recv(2048)
            received += 1
        elapsed = time.perf_counter() - t0
        cpu1 = proc.cpu_times()
        s.sendto(struct.pack(">HHI", 0x1234, 0, 0), addrs["rdt"])
        if "control" in addrs:
            host, port = addrs["control"]
            with urllib.request.urlopen(f"http://{host}:{port}/counters", timeout=5) as r:
                effects = sum(json.loads(r.read())["faults"]["effects"].values())
    finally:
        p.terminate()
        p.wait(timeout=10)
        s.close()
    cpu_s = cpu1.user + cpu1.system - cpu0.user - cpu0.system
    return {
        "cpu": cpu_s / elapsed * 100,
        "us_per_record": cpu_s / received * 1e6,
        "delivered": received / (7000 * elapsed) * 100,
        "effects": effects,
    }


def micro() -> None:
    """ns per call of the 7 kHz paths, hooks off vs pending faults (none active)."""
    from netbox_server.device import NetBoxDevice
    from netbox_server.faults.armed import ArmedFault
    from netbox_server.faults.device import DeviceFaultPath
    from netbox_server.faults.rdt import RdtFaultPath
    from netbox_server.faults.spec import Drift, RdtDrop, StatusBits
    from netbox_server.sources import StaticSource

    n = 100_000

    def device_ns(pending: bool) -> float:
        dev = NetBoxDevice(StaticSource((1, 2, 3, 0.1, 0.2, 0.3), (0.05,) * 6), epoch=0.0)
        if pending:
            path = DeviceFaultPath((145.0, 145.0, 290.0, 5.0, 5.0, 5.0))
            path.add(ArmedFault.arm(1, Drift(at=3600.0), 0.0, 0))
            path.add(ArmedFault.arm(2, StatusBits(at=3600.0), 0.0, 0))
            dev.faults = path
        t0 = time.perf_counter()
        for k in range(1, n + 1):
            dev.sample_seq(k)
        return (time.perf_counter() - t0) / n * 1e9

    def rdt_ns(pending: bool) -> float:
        path = RdtFaultPath()
        path.add(ArmedFault.arm(1, RdtDrop(at=3600.0, rate=0.5), 0.0, 0))
        batch = [(struct.pack(">I", k) + bytes(32), ("127.0.0.1", 1)) for k in range(7)]
        m = n // 7
        t0 = time.perf_counter()
        for _ in range(m):
            out = path.outgoing(batch, 1.0) if pending else batch
        assert len(out) == 7
        return (time.perf_counter() - t0) / m * 1e9

    for name, fn in (("device sample", device_ns), ("RDT wake-up (7 datagrams)", rdt_ns)):
        offs, ons = [], []
        for _ in range(7):  # interleaved, best of 7: the machine's noise hits both alike
            offs.append(fn(False))
            ons.append(fn(True))
        off, on = min(offs), min(ons)
        print(
            f"  {name}: {off:7.0f} ns hooks off, {on:7.0f} ns with pending faults "
            f"({on - off:+.0f} ns)"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="per round and box")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    fd, path = tempfile.mkstemp(suffix=".toml")
    with os.fdopen(fd, "w") as fh:
        fh.write(PENDING)
    on_args = ["--faults", path, "--control-port", "0"]
    runs: dict[str, list[dict[str, float]]] = {"off": [], "on": []}
    try:
        for k in range(args.rounds):
            order = ["off", "on"] if k % 2 == 0 else ["on", "off"]
            for name in order:
                r = stream_round(on_args if name == "on" else [], args.seconds)
                runs[name].append(r)
                print(
                    f"round {k + 1} {name:3s}: box CPU {r['cpu']:5.1f} % of a core, "
                    f"{r['us_per_record']:5.1f} us per record, delivered {r['delivered']:6.2f} %,"
                    f" fault effects {r['effects']:.0f}",
                    flush=True,
                )
    finally:
        os.unlink(path)

    def mean(name: str, key: str) -> float:
        return statistics.mean(r[key] for r in runs[name])

    off, on = mean("off", "cpu"), mean("on", "cpu")
    off_r, on_r = mean("off", "us_per_record"), mean("on", "us_per_record")
    print(f"RDT 7000 Hz, {args.rounds} rounds x {args.seconds:g} s per box (machine shared)")
    print(f"  fault layer off: box CPU {off:.1f} % of a core, {off_r:.1f} us per record (mean)")
    print(
        f"  fault layer on, no fault active: box CPU {on:.1f} % of a core, "
        f"{on_r:.1f} us per record (mean)"
    )
    print(
        f"  cost of the layer: {(on - off) / off * 100:+.1f} % of the box's CPU, "
        f"{(on_r - off_r) / off_r * 100:+.1f} % per record (target <= 5 %)"
    )
    print("the hooks alone, in this process (interleaved, best of 7):")
    micro()
    return 0


if __name__ == "__main__":
    sys.exit(main())
