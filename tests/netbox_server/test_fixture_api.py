"""The box as a test fixture: the plugin's fixtures, the Python API in process and as a child
process, the control endpoint from outside Python, the ``--faults`` scenario file, the log of
what the box saw, and repeatable faults at a seed."""

from __future__ import annotations

import asyncio
import json
import logging
import os
import socket
import struct
import subprocess
import sys
import textwrap
import urllib.error
import urllib.request
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import aiohttp
import numpy as np
import pytest

from netbox_server.config import ConfigError
from netbox_server.emulator import NetBoxEmulator
from netbox_server.faults import HttpDown, RdtDrop, TcpLate
from netbox_server.process import EPHEMERAL_PORT_ARGS, parse_ready_line
from netbox_server.sources import Profile
from protocol.calibration import MINI45_SI_145_5
from protocol.rdt import decode_datagram

ROOT = Path(__file__).resolve().parents[2]
LOAD = (1.5, -2.25, 10.0, 0.125, -0.0625, 0.03125)
pytestmark = pytest.mark.timeout(60)


async def stream(box: NetBoxEmulator, n: int, *, quiet_s: float = 0.3) -> list[Any]:
    """Ask for ``n`` records (RDT 0x0002, sample count n); the records that arrive (until
    record n, or ``quiet_s`` without one)."""
    loop = asyncio.get_running_loop()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    sock.connect(("127.0.0.1", box.rdt_port))
    records = []
    try:
        await loop.sock_sendall(sock, struct.pack(">HHI", 0x1234, 2, n))
        while True:
            try:
                data = await asyncio.wait_for(loop.sock_recv(sock, 2048), quiet_s)
            except TimeoutError:
                return records
            records.extend(decode_datagram(data))
            if records[-1].rdt_sequence >= n:
                return records
    finally:
        sock.close()


async def wrench_now(box: NetBoxEmulator) -> np.ndarray:
    (rec,) = await stream(box, 1, quiet_s=1.0)
    return MINI45_SI_145_5.counts_to_si(rec.counts)


def test_the_plugin_is_registered_through_its_pytest11_entry_point() -> None:
    plugins = {ep.name: ep.value for ep in entry_points(group="pytest11")}
    assert plugins.get("netbox") == "netbox_server.pytest_plugin"


@pytest.mark.netbox(load=LOAD)
async def test_the_load_is_set_ramped_and_played_at_run_time(netbox: NetBoxEmulator) -> None:
    np.testing.assert_allclose(await wrench_now(netbox), LOAD, atol=1e-6)
    await netbox.set_wrench((1, 2, 3, 0, 0, 0))
    np.testing.assert_allclose(await wrench_now(netbox), (1, 2, 3, 0, 0, 0), atol=1e-6)
    # a ramp long enough that the stream, started right after, sees most of it even on a
    # loaded machine (over 50 ms it once began after the ramp had ended)
    await netbox.ramp((1, 2, 13, 0, 0, 0), over_s=0.3)
    fz = [MINI45_SI_145_5.counts_to_si(r.counts)[2] for r in await stream(netbox, 3500)]
    assert fz[0] < 10.0 and fz[-1] == pytest.approx(13.0, abs=1e-6)  # 0.5 s at 7 kHz
    assert np.all(np.diff(fz) >= -1e-9) and any(10.5 < x < 12.5 for x in fz)  # a straight line
    rows = np.array([[0.0] * 6, [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]])
    await netbox.play_profile(Profile(t=np.array([0.0, 0.2]), w_S=rows))
    first = await wrench_now(netbox)
    await asyncio.sleep(0.25)  # the profile's last row is held once it has played
    np.testing.assert_allclose(await wrench_now(netbox), rows[1], atol=1e-6)
    assert 0.0 <= first[2] < 5.0  # it starts from its first row when handed to the box


@pytest.mark.netbox(load=LOAD, rate=1000)
async def test_a_box_in_a_child_process_offers_the_same_operations(
    netbox_process: NetBoxEmulator,
) -> None:
    box = netbox_process
    assert box.pid is not None and box.pid != os.getpid()
    fid = await box.inject({"kind": "rdt_drop", "indices": [2, 4]})
    assert [r.rdt_sequence for r in await stream(box, 6)] == [1, 3, 5, 6]
    assert (await box.fault(fid))["indices"] == [2, 4]
    with pytest.raises(ConfigError, match=r"^rate=2: allowed a probability 0..1$"):
        await box.inject({"kind": "rdt_drop", "rate": 2})
    with pytest.raises(KeyError):
        await box.clear(99)
    # What the box saw: a CGI write (accepted and refused) and a bias over RDT.
    async with aiohttp.ClientSession() as http:
        base = f"http://127.0.0.1:{box.http_port}"
        async with http.get(f"{base}/setting.cgi?setuserfilter=2", allow_redirects=False) as r:
            assert r.status == 302
        async with http.get(f"{base}/comm.cgi?comrdtrate=0", allow_redirects=False) as r:
            assert r.status == 400
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.sendto(struct.pack(">HHI", 0x1234, 0x42, 0), ("127.0.0.1", box.rdt_port))
    udp.close()
    seen = await box.wait_for(lambda c: c["device"]["biases"] == 1) and await box.seen()
    writes = [(w["page"], w["query"], w["status"]) for w in seen["cgi_writes"]]
    assert writes == [("setting.cgi", "setuserfilter=2", 302), ("comm.cgi", "comrdtrate=0", 400)]
    assert [b["via"] for b in seen["biases"]] == ["rdt"]
    await box.reboot(down_s=0.1)
    c = await box.counters()
    assert c["stats"]["reboots"] == 1 and c["device"]["biases"] == 0 and c["up"]
    assert await box.clear() == 1


def _http(base: str, method: str, path: str, body: Any = None) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method)
    try:
        with urllib.request.urlopen(req, timeout=5) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_a_test_in_any_language_drives_the_box_over_its_control_endpoint(tmp_path: Path) -> None:
    scenario = tmp_path / "faults.toml"
    scenario.write_text('seed = 5\n[[fault]]\nkind = "rdt_drop"\nrate = 0.5\nduration = 60\n')
    proc = subprocess.Popen(
        [sys.executable, "-m", "netbox_server", *EPHEMERAL_PORT_ARGS, "--control-port", "0",
         "--faults", str(scenario), "--stats-interval", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        addrs = parse_ready_line(proc.stdout.readline())
        host, port = addrs["control"]
        assert host == "127.0.0.1" and list(addrs) == ["rdt", "tcp", "http", "gauge", "control"]
        base = f"http://127.0.0.1:{port}"
        status, faults = _http(base, "GET", "/faults")
        assert status == 200 and [(f["fault"]["kind"], f["seed"]) for f in faults] == [
            ("rdt_drop", 5)
        ]
        status, err = _http(base, "POST", "/faults", {"kind": "tcp_late", "delay": 99})
        assert status == 400
        assert (err["field"], err["allowed"]) == ("delay", "a number > 0 and <= 10 (s)")
        status, armed = _http(
            base, "POST", "/faults", {"kind": "status_bits", "bits": ["ANALOG_BOARD_ERROR"]}
        )
        assert status == 200 and armed["id"] == 2
        status, counters = _http(base, "GET", "/counters")
        assert counters["faults"]["injected"] == {"rdt_drop": 1, "status_bits": 1}
        assert _http(base, "DELETE", "/faults") == (200, {"cleared": 2})
        assert _http(base, "DELETE", "/faults", {"id": 7})[0] == 404
    finally:
        proc.terminate()
        _, stderr = proc.communicate(timeout=10)
    assert proc.returncode == 0
    assert "fault #1 rdt_drop injected: at=0.0 duration=60.0 rate=0.5" in stderr
    assert "fault #2 status_bits injected" in stderr


def test_a_bad_scenario_file_names_the_fault_and_field_and_exits_2(tmp_path: Path) -> None:
    scenario = tmp_path / "faults.toml"
    scenario.write_text('[[fault]]\nkind = "saturate"\naxis = "Fw"\n')
    r = subprocess.run(
        [sys.executable, "-m", "netbox_server", *EPHEMERAL_PORT_ARGS, "--faults", str(scenario)],
        capture_output=True, text=True, cwd=ROOT, timeout=30, check=False,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert r.returncode == 2 and r.stdout == ""
    assert "fault[1].axis='Fw': allowed Fx|Fy|Fz|Tx|Ty|Tz or 0..5" in r.stderr
    assert str(scenario) in r.stderr


async def test_the_same_seed_drops_the_same_datagrams_in_any_process() -> None:
    async def run(seed: int, process: bool) -> tuple[list[int], list[int]]:
        async with NetBoxEmulator(
            rate=1000, seed=seed, faults=[RdtDrop(rate=0.1)], process=process
        ) as box:
            got = [r.rdt_sequence for r in await stream(box, 300)]
            (f,) = await box.faults()
        missing = sorted(set(range(1, 301)) - set(got))
        return missing, f["indices"]

    missing, dropped = await run(9, process=False)
    assert missing == dropped and 15 < len(dropped) < 45  # exactly the box's, ~10 %
    assert await run(9, process=True) == (missing, dropped)  # another process, same choice
    other, _ = await run(10, process=False)
    assert other != missing


async def test_every_injected_fault_is_logged_and_counted(
    netbox: NetBoxEmulator, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.WARNING, "netbox_server")
    a = await netbox.inject(TcpLate(delay=0.1, duration=0.05))
    b = await netbox.inject({"kind": "noise_burst", "sigma": 0.5, "duration": 0.05, "seed": 4})
    await asyncio.sleep(0.1)
    lines = [r.getMessage() for r in caplog.records if r.name == "netbox_server.faults"]
    assert (
        lines[0]
        == "fault #1 tcp_late injected: at=0.0 duration=0.05 delay=0.1 (from +0.000 s for 0.050 s)"
    )
    assert lines[1].startswith("fault #2 noise_burst injected: at=0.0 duration=0.05 sigma=[0.5, ")
    assert lines[2:] == [
        "fault #1 tcp_late window closed: 0 effect(s)",
        f"fault #2 noise_burst window closed: {(await netbox.fault(b))['effects']} effect(s)",
    ]
    c = await netbox.counters()
    assert c["faults"]["injected"] == {"tcp_late": 1, "noise_burst": 1}
    assert (await netbox.fault(a))["end_s"] is not None


README_TEST = "test_readme_example.py"


def test_the_readme_example_runs_as_written_with_the_plugin_options(tmp_path: Path) -> None:
    """The five-line example in README.md, run by pytest in a fresh directory (the plugin
    comes from the package's entry point), with the default load and seed options."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("```python\n", text.index("## Testing your own Net F/T client"))
    example = text[start + len("```python\n") : text.index("```\n", start + 10)]
    (tmp_path / README_TEST).write_text(example)
    (tmp_path / "test_options.py").write_text(
        textwrap.dedent(
            """
            def test_options(netbox_blocking):
                assert netbox_blocking.box.config.load == (0.0, 0.0, 10.0, 0.0, 0.0, 0.0)
                assert netbox_blocking.box.config.seed == 3
            """
        )
    )
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "-p", "no:hypothesispytest", "--netbox-load", "0,0,10,0,0,0", "--netbox-seed", "3"],
        capture_output=True, text=True, cwd=tmp_path, timeout=60, check=False,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 passed" in r.stdout


async def test_faults_outlive_a_reboot(netbox: NetBoxEmulator) -> None:
    """The new transports after a reboot get the same faults: a drop still drops, an HTTP
    outage stays an outage until its window closes."""
    await netbox.inject(RdtDrop(indices=[2]))
    down = await netbox.inject(HttpDown(duration=0.8))
    await asyncio.sleep(0.02)
    await netbox.reboot(down_s=0.05)
    assert [r.rdt_sequence for r in await stream(netbox, 3)] == [1, 3]
    url = f"http://127.0.0.1:{netbox.http_port}/netftapi2.xml"
    async with aiohttp.ClientSession(timeout=aiohttp.ClientTimeout(total=2)) as http:
        with pytest.raises(aiohttp.ClientConnectionError):
            async with http.get(url):
                pass
        await asyncio.sleep(0.8)  # the window has closed
        async with http.get(url) as r:
            assert r.status == 200
    assert (await netbox.counters())["stats"]["reboots"] == 1
    assert (await netbox.fault(down))["effects"] == 1
