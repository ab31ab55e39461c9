"""The controller's own Net F/T clients through every fault class of the emulated box, driven
by the pytest plugin's ``netbox`` fixture (netbox_server/pytest_plugin.py): each test injects
one fault and asserts what the client reports (a counted gap, a duplicate, a late answer, a
reconnect, a fail-stop with its reason) against what the box says the fault did."""

from __future__ import annotations

import asyncio
import socket
import struct
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from clients_helpers import LOAD_S, wait_until

from cs8c_client.hardware.gauge_link import GaugeLink
from cs8c_client.hardware.netbox.config import (
    NetBoxAddress,
    RdtClientConfig,
    RecoveryMode,
    RecoveryPolicy,
    TcpClientConfig,
)
from cs8c_client.hardware.netbox.discovery import discover
from cs8c_client.hardware.netbox.rdt_sensor import RdtSensor
from cs8c_client.hardware.netbox.samples_from import sample_from_record
from cs8c_client.hardware.netbox.tcp_sensor import TcpSensor
from cs8c_client.hardware.sensor_health import SensorHealth, SensorState
from netbox_server.emulator import NetBoxEmulator
from netbox_server.faults import (
    Drift,
    GaugeAckDelay,
    GaugeAckDrop,
    HttpDown,
    HttpSlow,
    NoiseBurst,
    RdtDelay,
    RdtDrop,
    RdtDuplicate,
    RdtReorder,
    RdtStall,
    Reboot,
    Saturate,
    StatusBits,
    TcpCut,
    TcpLate,
    TcpReset,
    ThresholdTrip,
)
from protocol import status as st
from protocol.calibration import MINI45_SI_145_5
from protocol.rdt import RdtRecord

# 1000 Hz: a starved test process (a loaded CI machine) is delivered through rather than
# skipped by the box (skip-not-flood starts at 350 overdue datagrams) or lost in the kernel.
pytestmark = [pytest.mark.timeout(60), pytest.mark.netbox(load=LOAD_S, rate=1000)]
RATE = 1000
FAIL_STOP = RecoveryPolicy(mode=RecoveryMode.FAIL_STOP)


def address(box: NetBoxEmulator) -> NetBoxAddress:
    return NetBoxAddress("127.0.0.1", box.rdt_port, box.tcp_port, box.http_port)


def health(sensor: RdtSensor | TcpSensor) -> SensorHealth:
    return sensor.health(time.monotonic())


async def rdt(box: NetBoxEmulator, **config: Any) -> RdtSensor:
    """An RDT client; by default slow to declare the stream lost (1 s), so a starved test
    process does not restart the stream (a restart resets the sequence accounting)."""
    config = {"record_timeout": 1.0, **config}
    sensor = RdtSensor(RdtClientConfig(address(box), **config), MINI45_SI_145_5)
    await sensor.start()
    return sensor


async def more_records(sensor: RdtSensor, n: int = 300) -> None:
    """Let ``n`` more records arrive (so a gap at the end of a fault is seen)."""
    start = health(sensor).received
    assert await wait_until(lambda: health(sensor).received >= start + n, 3.0)


async def quiesce(box: NetBoxEmulator, sensor: RdtSensor) -> int:
    """Stop the box's stream (RDT 0x0000 from another socket) and let the client take in
    what is in flight, so its counts and the box's describe the same datagrams. Returns the
    datagrams the kernel dropped at the client's socket (its buffer overflowed while the
    test process was starved), from /proc/net/udp."""
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.sendto(struct.pack(">HHI", 0x1234, 0, 0), ("127.0.0.1", box.rdt_port))
    udp.close()
    last, deadline = -1, time.monotonic() + 5.0
    while health(sensor).received != last:  # nothing new for 60 ms (held datagrams: 50 ms)
        assert time.monotonic() < deadline, "the stream did not stop"
        last = health(sensor).received
        await asyncio.sleep(0.06)
    starts = [r for r in (await box.seen())["rdt_requests"] if r["command"] != "STOP"]
    return kernel_drops(int(starts[-1]["source"].rsplit(":", 1)[1]))


def kernel_drops(port: int) -> int:
    """Datagrams dropped by the kernel at the IPv4 UDP socket bound to 127.0.0.1:port."""
    try:
        lines = Path("/proc/net/udp").read_text().splitlines()[1:]
    except OSError:
        return 0  # not Linux: assume none
    for line in lines:
        cols = line.split()
        if cols[1] == f"0100007F:{port:04X}":
            return int(cols[-1])
    return 0


async def past(sensor: RdtSensor, box: NetBoxEmulator, fid: int, margin_s: float = 0.02) -> None:
    """Wait until the client holds a record sampled after the fault's window closed."""
    end = (await box.fault(fid))["end_s"]

    def beyond() -> bool:
        s = sensor.newest()
        return s is not None and s.ft_sequence is not None and s.ft_sequence / 7000 > end + margin_s

    assert await wait_until(beyond, 10.0)


async def effects_reach(box: NetBoxEmulator, fid: int, n: int, within: float = 3.0) -> None:
    deadline = time.monotonic() + within
    while (await box.fault(fid))["effects"] < n:
        assert time.monotonic() < deadline, await box.fault(fid)
        await asyncio.sleep(0.005)


# --- RDT: loss, duplication, reordering, delay ------------------------------------------------
@pytest.mark.parametrize(
    ("fault", "n"),
    [
        (RdtDrop(rate=0.1, count=40, seed=3), 40),
        (RdtDuplicate(rate=0.1, count=30, seed=3), 30),
        (RdtReorder(rate=0.1, count=20, seed=3), 20),
        (RdtDelay(rate=0.05, count=10, seed=3, delay=0.02), 10),
    ],
    ids=lambda v: getattr(v, "KIND", ""),
)
async def test_rdt_client_counts_exactly_what_the_fault_did(
    netbox: NetBoxEmulator, fault: Any, n: int
) -> None:
    sensor = await rdt(netbox)
    try:
        fid = await netbox.inject(fault)
        await netbox.wait_for(lambda c: c["faults"]["effects"][fault.KIND] >= n, timeout_s=5.0)
        await more_records(sensor)
        kernel = await quiesce(netbox, sensor)
        h, f = health(sensor), await netbox.fault(fid)
        skipped = (await netbox.counters())["stats"]["records_skipped"]  # the box was late
    finally:
        await sensor.stop()
    assert f["effects"] == n and len(f["indices"]) == n
    other = skipped + kernel  # lost without a fault: the box late, the client's buffer full
    expected = {
        "rdt_drop": (n + other, 0, 0),  # each dropped datagram: one record lost
        "rdt_duplicate": (other, n, 0),  # each copy: one duplicate, nothing lost
        "rdt_reorder": (n + other, 0, n),  # overtaken: counted lost, then arrives late
        "rdt_delay": (n + other, 0, n),  # 20 ms at 1 kHz: ~20 datagrams overtake it
    }[fault.KIND]
    assert (h.lost, h.duplicate, h.out_of_order) == expected
    assert h.state is SensorState.STREAMING and h.reconnects == 0


async def test_a_short_stall_then_a_burst_is_no_gap_and_no_reconnect(
    netbox: NetBoxEmulator,
) -> None:
    sensor = await rdt(netbox)  # a 50 ms stall is not a lost stream
    try:
        fid = await netbox.inject(RdtStall(duration=0.05, then="burst"))
        await effects_reach(netbox, fid, 1)
        await asyncio.sleep(0.08)  # the stall and its burst are over
        await more_records(sensor)
        kernel = await quiesce(netbox, sensor)
        f = await netbox.fault(fid)
        h = health(sensor)
        skipped = (await netbox.counters())["stats"]["records_skipped"]
    finally:
        await sensor.stop()
    assert f["detail"]["burst_datagrams"] >= 40  # 50 ms of records at 1 kHz, sent at once
    assert h.lost == skipped + kernel and h.reconnects == 0 and h.timeouts == 0


@pytest.mark.parametrize("policy", ["reconnect", "fail_stop"])
async def test_a_long_stall_then_a_skip_is_a_lost_stream(
    netbox: NetBoxEmulator, policy: str
) -> None:
    recovery = FAIL_STOP if policy == "fail_stop" else RecoveryPolicy(backoff_initial=0.05)
    sensor = await rdt(netbox, recovery=recovery, record_timeout=0.1)
    try:
        fid = await netbox.inject(RdtStall(duration=0.3, then="skip"))
        if policy == "fail_stop":
            assert await wait_until(lambda: health(sensor).state is SensorState.FAULTED, 2.0)
        await asyncio.sleep(0.35)
        if policy == "reconnect":
            assert await wait_until(lambda: health(sensor).reconnects >= 1, 3.0)
        await more_records(sensor, 100)  # the box streams again after the stall
        # (a client that reconnects restarts the stream: only the fail-stop one is quiesced)
        kernel = await quiesce(netbox, sensor) if policy == "fail_stop" else 0
        f, c = await netbox.fault(fid), await netbox.counters()
        h = health(sensor)
    finally:
        await sensor.stop()
    assert f["effects"] == 1
    assert h.timeouts >= 1
    if policy == "fail_stop":
        assert h.state is SensorState.FAULTED and h.reconnects == 0
        assert h.last_error == "stream silent for more than 0.1 s"
        # No restart: the skipped records (about 0.3 s at 1 kHz) are the gap the client sees.
        skipped = c["stats"]["records_skipped"]
        assert h.lost == skipped + kernel and skipped >= f["detail"]["records_skipped"] > 200
    else:
        assert h.reconnects >= 1 and h.received > 0


# --- TCP: late, cut short, reset ---------------------------------------------------------------
async def tcp(box: NetBoxEmulator, **config: Any) -> TcpSensor:
    cfg = {"io_timeout": 0.1, "recovery": RecoveryPolicy(backoff_initial=0.02), **config}
    sensor = TcpSensor(TcpClientConfig(address(box), **cfg))
    await sensor.start()  # answers 1 (READCALINFO) and 2 (the first READFT)
    return sensor


async def test_a_late_tcp_answer_is_ridden_out_and_discarded(netbox: NetBoxEmulator) -> None:
    sensor = await tcp(netbox)
    try:
        fid = await netbox.inject(TcpLate(indices=[3], delay=0.3))
        first = await sensor.read(time.monotonic())  # answer 3: late, the old sample comes back
        assert first is not None and health(sensor).timeouts == 1
        assert sensor.outstanding == 1 and health(sensor).state is SensorState.STREAMING
        await asyncio.sleep(0.3)
        again = await sensor.read(time.monotonic())  # reads the late answer 3, then answer 4
        assert again is not None and again.received_at > first.received_at
        f = await netbox.fault(fid)
    finally:
        await sensor.stop()
    assert f["effects"] == 1 and f["indices"] == [3]
    assert sensor.late_answers == 1 and health(sensor).reconnects == 0


@pytest.mark.parametrize("fault", [TcpCut(indices=[3], keep=8), TcpReset()], ids=["cut", "reset"])
@pytest.mark.parametrize("policy", ["reconnect", "fail_stop"])
async def test_a_cut_or_reset_tcp_connection_is_reconnected_or_fails_stop(
    netbox: NetBoxEmulator, fault: Any, policy: str
) -> None:
    recovery = FAIL_STOP if policy == "fail_stop" else RecoveryPolicy(backoff_initial=0.02)
    sensor = await tcp(netbox, recovery=recovery)
    try:
        fid = await netbox.inject(fault)
        if isinstance(fault, TcpReset):
            await effects_reach(netbox, fid, 1)  # a timed event: let it happen
        await sensor.read(time.monotonic())  # answer 3: cut / the connection is gone
        h = health(sensor)
        if policy == "reconnect":
            assert await wait_until(lambda: health(sensor).state is SensorState.STREAMING, 3.0)
            assert await sensor.read(time.monotonic()) is not None
        f = await netbox.fault(fid)
        c = await netbox.counters()
    finally:
        await sensor.stop()
    assert f["effects"] == 1
    reason = "connection closed by the box" if isinstance(fault, TcpCut) else "reset"
    assert reason in (h.last_error or "").lower(), h.last_error
    if policy == "fail_stop":
        assert h.state is SensorState.FAULTED
        assert c["stats"]["tcp_connections"] == 1
    else:
        assert health(sensor).reconnects == 1 and c["stats"]["tcp_connections"] == 2


# --- HTTP: slow, down (discovery falls back to TCP READCALINFO) ------------------------------
@pytest.mark.parametrize(
    "fault", [HttpSlow(delay=1.0), HttpDown(duration=2.0)], ids=["slow", "down"]
)
async def test_discovery_falls_back_to_tcp_when_http_is_slow_or_down(
    netbox: NetBoxEmulator, fault: Any
) -> None:
    assert (await discover(address(netbox), timeout_s=0.3)).source == "http"
    fid = await netbox.inject(fault)
    await asyncio.sleep(0.02)
    info = await discover(address(netbox), timeout_s=0.3)
    assert info.source == "tcp"
    assert info.calibration.counts_per_force == MINI45_SI_145_5.counts_per_force
    f = await netbox.fault(fid)
    assert f["effects"] == 1  # one response held (slow) / one outage (down)
    await netbox.clear(fid)
    await asyncio.sleep(0.02)
    assert (await discover(address(netbox), timeout_s=2.0)).source == "http"


# --- the whole box: reboot -----------------------------------------------------------------
async def test_a_reboot_loses_the_stream_and_the_bias_and_both_clients_come_back(
    netbox: NetBoxEmulator,
) -> None:
    rdt_client = await rdt(
        netbox, recovery=RecoveryPolicy(backoff_initial=0.05), record_timeout=0.1
    )
    tcp_client = await tcp(netbox)
    try:
        await tcp_client.bias()
        before = await netbox.counters()
        assert before["device"]["biases"] == 1
        t_inject = time.monotonic()
        fid = await netbox.inject(Reboot(down=0.3))
        await effects_reach(netbox, fid, 1)
        for _ in range(40):  # the TCP client notices on a read: keep reading through it
            await tcp_client.read(time.monotonic())
            await asyncio.sleep(0.02)
        assert await wait_until(lambda: health(rdt_client).reconnects >= 1, 3.0)
        assert await wait_until(lambda: health(tcp_client).reconnects >= 1, 3.0)
        await more_records(rdt_client)
        after = await netbox.counters()
        newest = rdt_client.newest()
        since_power_up = time.monotonic() - t_inject - 0.3  # the box was down for 0.3 s
        sample = await tcp_client.read(time.monotonic())
    finally:
        await rdt_client.stop()
        await tcp_client.stop()
    assert after["stats"]["reboots"] == 1
    assert after["device"]["biases"] == 0  # RAM: gone with the power
    assert sample is not None
    np.testing.assert_allclose(sample.w_S, LOAD_S, atol=0.07)  # unbiased again
    # ft_sequence counts from 0 again at power-up (7000 per second since).
    assert newest is not None and newest.ft_sequence is not None
    assert newest.ft_sequence <= 7000 * (since_power_up + 0.01)
    assert after["device"]["ft_sequence"] <= 7000 * (since_power_up + 0.01)


# --- the gauges and the status word ----------------------------------------------------------
async def test_a_threshold_trip_latches_until_a_client_resets_it(netbox: NetBoxEmulator) -> None:
    sensor = await rdt(netbox)
    try:
        fid = await netbox.inject(ThresholdTrip())

        def latched() -> bool:
            s = sensor.newest()
            return s is not None and bool(s.status & st.LATCHED)

        assert await wait_until(latched, 2.0)
        assert sensor.newest().ok  # type: ignore[union-attr]  # a latch is a healthy word
        udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        udp.sendto(struct.pack(">HHI", 0x1234, 0x41, 0), ("127.0.0.1", netbox.rdt_port))
        udp.close()
        assert await wait_until(lambda: not latched(), 2.0)
        f, seen = await netbox.fault(fid), await netbox.seen()
    finally:
        await sensor.stop()
    assert f["effects"] == 1 and seen["totals"]["latch_resets"] == 1
    assert health(sensor).flagged == 0


@pytest.mark.parametrize(
    "fault",
    [StatusBits(bits="ANALOG_BOARD_ERROR", duration=0.1), Saturate(axis="Fz", duration=0.1)],
    ids=["status_bits", "saturate"],
)
async def test_every_record_with_an_error_bit_is_flagged(
    netbox: NetBoxEmulator, fault: Any
) -> None:
    bad: list[RdtRecord] = []
    sensor = RdtSensor(
        RdtClientConfig(address(netbox), record_timeout=1.0),
        MINI45_SI_145_5,
        on_record=lambda rec, _at: bad.append(rec) if not st.is_healthy(rec.status) else None,
    )
    await sensor.start()
    try:
        fid = await netbox.inject(fault)
        await past(sensor, netbox, fid)
        newest = sensor.newest()
        kernel = await quiesce(netbox, sensor)
        f, c = await netbox.fault(fid), await netbox.counters()
    finally:
        await sensor.stop()
    assert f["effects"] > 50  # ~0.1 s of samples at 1 kHz
    assert health(sensor).flagged == f["effects"] - kernel
    assert len(bad) == health(sensor).flagged  # one record per datagram
    assert newest is not None and newest.ok  # the window closed
    first = sample_from_record(bad[0], MINI45_SI_145_5, 0.0)
    if isinstance(fault, Saturate):
        assert all(r.status & st.SATURATION for r in bad)
        assert first.fault == "error, transducer saturation"
        assert c["device"]["saturated_samples"] == f["effects"]
        rating = MINI45_SI_145_5.max_rating[2] * MINI45_SI_145_5.unit_si[2]
        assert first.w_S[2] == pytest.approx(1.25 * rating)  # 32-bit counts: not clipped
    else:
        assert first.fault == "error, analog board error"


async def test_drift_creeps_and_a_noise_burst_has_its_sigma(netbox: NetBoxEmulator) -> None:
    records: list[RdtRecord] = []
    sensor = RdtSensor(
        RdtClientConfig(address(netbox), record_timeout=1.0),
        MINI45_SI_145_5,
        on_record=lambda rec, _at: records.append(rec),
    )
    await sensor.start()
    try:
        drift = await netbox.inject(Drift(per_s=(0, 0, 20.0, 0, 0, 0), duration=0.2))
        await past(sensor, netbox, drift)
        noise = await netbox.inject(NoiseBurst(sigma=(2.0, 0, 0, 0, 0, 0), duration=0.3))
        await past(sensor, netbox, noise)
        fd, fn = await netbox.fault(drift), await netbox.fault(noise)
    finally:
        await sensor.stop()

    def window(f: dict[str, Any]) -> list[tuple[float, np.ndarray]]:
        """(sample time s since power-up, w_S) of the records inside the fault's window."""
        out = []
        for r in records:
            t = r.ft_sequence / 7000
            if f["start_s"] + 1e-5 <= t < f["end_s"] - 1e-5:  # (the window is rounded to µs)
                out.append((t, MINI45_SI_145_5.counts_to_si(r.counts)))
        return out

    drifted = window(fd)
    assert len(drifted) >= 50 and fd["effects"] >= len(drifted)
    for t, w in drifted:  # the offset is 20 N/s x the time since the window opened
        assert w[2] - LOAD_S[2] == pytest.approx(20.0 * (t - fd["start_s"]), abs=0.003)
    noisy = np.array([w[0] for _, w in window(fn)])
    assert len(noisy) >= 100
    assert 1.6 < float(np.std(noisy)) < 2.4, np.std(noisy)  # >= 100 samples of sigma 2 N
    np.testing.assert_allclose(
        MINI45_SI_145_5.counts_to_si(records[-1].counts), LOAD_S, atol=1e-6
    )  # both windows closed


# --- the gauge link (emulation only): acknowledgements dropped or late ----------------------
@pytest.mark.netbox(source="gauge")
async def test_gauge_acknowledgements_dropped_or_late(netbox: NetBoxEmulator) -> None:
    link = GaugeLink("127.0.0.1", netbox.gauge_port)
    await link.open()
    try:
        drop = await netbox.inject(GaugeAckDrop(indices=[2, 3]))
        late = await netbox.inject(GaugeAckDelay(indices=[5], delay=0.1))
        acked = []
        for k in range(1, 7):
            await link.send(k * 0.004, (0.0, 0.0, float(k), 0.0, 0.0, 0.0))
            acked.append(await link.wait_acked(0.05))
        assert acked == [True, False, False, True, False, True]
        await asyncio.sleep(0.15)
        fd, fl = await netbox.fault(drop), await netbox.fault(late)
        c = await netbox.counters()
    finally:
        link.close()
    assert (fd["effects"], fd["indices"], fl["effects"], fl["indices"]) == (2, [2, 3], 1, [5])
    assert c["stats"]["gauge_samples"] == 6 and c["stats"]["gauge_acks"] == 4
    assert link.acks == 4
