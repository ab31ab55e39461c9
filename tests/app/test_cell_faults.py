"""The emulated CS8C keeps the arm safe through every fault class of the box (`--fast`).

The cell is assembled by `cli.wiring.build_cell` (as `cs8c-client run --fast` does) against
the plugin's in-process box (``netbox`` fixture, gauge source), with the sensor over TCP or
RDT. The operator grips the handle and moves the arm in WAIT (biased at 0.1 s); at 1 s a
fault is injected. The run then goes on until the fault is over and the cell is back in WAIT.
Safety, tick by tick from the trace: a tick that holds, and every tick in FAULT, commands
zero velocity, and from a protective stop on the commanded tool tip brakes and stays put; a
fault that makes the readings stale, unhealthy or out of limits ends in a protective stop with
the reason; a connection that is cut or reset makes the cell hold until the client has
reconnected (and stop, as stale, if that takes longer than the stale limit); one the clients
absorb (a partial loss, a duplicate, a late answer that simulated time waits for) stops
nothing. A drift is what the gauges feel: the cell cannot tell it from the hand and follows
it, within the hand-guiding speed (a drift along +z_S would drive the stylus into the
workpiece until the contact force stops the arm).

Note: on simulated time the cell waits for the box to acknowledge each gauge sample
(cs8c_client/hardware/lockstep.py), up to `give_up_s` of wall time per tick; the gauge
acknowledgement test shortens that bound (the sensor's public attribute) so that 40 dropped
acknowledgements take a second rather than forty. The box's time windows are wall-clock
seconds; the cell ticks as fast as it can meanwhile.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cs8c_client.cli.wiring import CellRuntime, RunSettings, build_cell
from cs8c_client.hardware.lockstep import LockstepSensor
from cs8c_client.hardware.netbox import NetBoxAddress
from cs8c_client.teach.modes import Mode
from cs8c_client.telemetry.record import MODE_CODES, column
from netbox_server.emulator import NetBoxEmulator
from netbox_server.faults import (
    Drift,
    Fault,
    GaugeAckDelay,
    GaugeAckDrop,
    HttpDown,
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

pytestmark = [
    pytest.mark.slow,
    pytest.mark.timeout(120),
    pytest.mark.netbox(source="gauge"),
]
INJECT_AT_TICK = 250  # 1.0 s: biased at 0.1 s, the hand lowers the stylus from 0.5 s
V_COLS = [column(f"v_T_cmd_{c}") for c in ("vx_mps", "vy_mps", "vz_mps")]
W_COLS = [column(f"v_T_cmd_{c}") for c in ("wx_radps", "wy_radps", "wz_radps")]
FAULT = MODE_CODES[Mode.FAULT]

# (id, sensor, fault, outcome): "stop: words" a protective stop whose reason has the words;
# "hold" at least one held tick, and a stop only as stale; "none" neither hold nor stop.
CASES: list[tuple[str, str, Fault, str]] = [
    # On simulated time the cell waits for a box that is silent for less than the lockstep's
    # give-up bound (1 s of wall time): its world stands still meanwhile, so a 0.3 s loss or
    # stall of the stream is simply waited out. A box that stays away stops the arm as stale
    # (reboot, below).
    ("rdt_drop_all", "rdt", RdtDrop(duration=0.3), "none"),
    ("rdt_drop_some", "rdt", RdtDrop(rate=0.2, duration=0.3, seed=1), "none"),
    ("rdt_duplicate", "rdt", RdtDuplicate(rate=0.2, duration=0.3), "none"),
    ("rdt_reorder", "rdt", RdtReorder(rate=0.2, duration=0.3), "none"),
    ("rdt_delay", "rdt", RdtDelay(delay=0.02, duration=0.3), "none"),
    ("rdt_stall_skip", "rdt", RdtStall(duration=0.3, then="skip"), "none"),
    ("tcp_late", "tcp", TcpLate(delay=0.02, duration=0.3), "none"),
    ("tcp_cut", "tcp", TcpCut(count=1), "hold"),
    ("tcp_reset", "tcp", TcpReset(), "hold"),
    ("reboot", "tcp", Reboot(down=0.3), "stop: stale"),
    ("saturate", "rdt", Saturate(axis="Fz", duration=0.2), "stop: transducer saturation"),
    ("status_bits", "tcp", StatusBits(bits="ANALOG_BOARD_ERROR", duration=0.2), "stop: unhealthy"),
    ("threshold_trip", "tcp", ThresholdTrip(), "none"),
    # 4 N/s sideways for 0.5 s (of the box's wall clock), below the stop limit: read as the
    # hand's pull and followed (a stronger drift drives the tool into the workpiece, and how
    # far depends on how many simulated ticks a wall-clock second holds).
    ("drift", "rdt", Drift(per_s=(4.0, 0, 0, 0, 0, 0), duration=0.5), "none"),
    (
        "noise_burst",
        "tcp",
        NoiseBurst(sigma=(40.0, 40.0, 40.0, 0, 0, 0), duration=0.2),
        "stop: force",
    ),
    ("gauge_ack_drop", "tcp", GaugeAckDrop(count=40), "stop: stale"),
    ("gauge_ack_delay", "rdt", GaugeAckDelay(delay=0.005, count=100), "none"),
]


async def _cell(box: NetBoxEmulator, tmp_path: Path, sensor: str) -> CellRuntime:
    return await build_cell(
        RunSettings(
            record_dir=tmp_path,
            sensor=sensor,
            netbox=NetBoxAddress("127.0.0.1", box.rdt_port, box.tcp_port, box.http_port),
            gauge_port=box.gauge_port,
            simulated_time=True,
            keys="0.1:F1",
            timeout_s=0.5,
            stats_window=20_000,
        )
    )


async def _run_until(runtime: CellRuntime, done: Any, wall_s: float) -> None:
    deadline = time.monotonic() + wall_s
    while not done() and time.monotonic() < deadline:
        await runtime.task.run(max_ticks=5)


def _stops(runtime: CellRuntime) -> list[str]:
    return [t.cause for t in runtime.cell.modes.log if t.after is Mode.FAULT]


@pytest.mark.parametrize(
    ("sensor", "fault", "outcome"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
async def test_the_arm_holds_or_stops_through_the_fault(
    netbox: NetBoxEmulator, tmp_path: Path, sensor: str, fault: Fault, outcome: str
) -> None:
    runtime = await _cell(netbox, tmp_path, sensor)
    cell = runtime.cell
    try:
        await runtime.task.run(max_ticks=INJECT_AT_TICK)
        rows0 = cell.trace.array()
        moving = np.linalg.norm(rows0[-25:, V_COLS], axis=1)
        assert cell.modes.mode is Mode.WAIT and cell.biased and moving.max() > 1e-3
        if isinstance(fault, GaugeAckDrop):
            assert isinstance(runtime.sensor, LockstepSensor)
            runtime.sensor.give_up_s = 0.02  # 20 ms of wall time per unacknowledged sample
        fid = await netbox.inject(fault)
        t_inject = time.monotonic()
        if outcome.startswith("stop"):
            await _run_until(runtime, lambda: bool(_stops(runtime)), 10.0)
            assert _stops(runtime), f"no protective stop; events {list(cell.events)[-5:]}"
        else:
            window = max(fault.duration or 0.0, 0.3)
            await _run_until(runtime, lambda: time.monotonic() > t_inject + window + 0.1, 10.0)
        await _run_until(runtime, lambda: cell.modes.mode is Mode.WAIT, 20.0)
        await runtime.task.run(max_ticks=25)
        rows = cell.trace.array()[INJECT_AT_TICK:]
        f = await netbox.fault(fid)
    finally:
        await runtime.close()

    assert f["effects"] >= 1, f  # the fault really acted
    held = rows[:, column("held")] == 1.0
    in_fault = rows[:, column("mode")] == FAULT
    twist = np.abs(rows[:, V_COLS + W_COLS]).max(axis=1)
    assert np.all(twist[held | in_fault] == 0.0)  # holding or stopped: no motion commanded
    tvel = np.linalg.norm(rows[:, V_COLS], axis=1)
    assert tvel.max() <= 0.25 + 1e-9  # never beyond the hand-guiding speed (saturation)
    assert cell.modes.mode is Mode.WAIT  # the cause has cleared: back to WAIT
    stops = _stops(runtime)
    if outcome == "none":
        assert stops == [] and not held.any(), (stops, int(held.sum()))
        assert cell.biased
        return
    if outcome == "hold":
        assert held.any()
        assert all("stale" in s for s in stops), stops  # a slow reconnect ages the reading
        if not stops:
            return
    else:
        words = outcome.removeprefix("stop: ")
        assert stops and words in stops[0], stops
    # From the stop on the arm brakes, then stays put: the commanded tool tip settles.
    first = int(np.argmax(in_fault))
    end = first + (int(np.argmin(in_fault[first:])) or len(rows) - first)
    tip = rows[first:end][:, [column(f"tip_cmd_B_{a}_m") for a in "xyz"]]
    assert np.ptp(tip, axis=0).max() < 2e-3, np.ptp(tip, axis=0)  # braking distance
    settled = tip[len(tip) // 2 :]
    assert np.ptp(settled, axis=0).max() < 1e-6, np.ptp(settled, axis=0)
    if isinstance(fault, Reboot):
        assert not cell.biased  # the link went down: zero the sensor again before moving


@pytest.mark.netbox(source="gauge", faults=[HttpDown(duration=30.0)])
async def test_with_http_down_the_cell_discovers_over_tcp_and_runs(
    netbox: NetBoxEmulator, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, "cs8c_client.hardware.netbox")
    runtime = await _cell(netbox, tmp_path, "tcp")
    try:
        await runtime.task.run(max_ticks=INJECT_AT_TICK)
        assert runtime.cell.modes.mode is Mode.WAIT and runtime.cell.biased
    finally:
        await runtime.close()
    assert any("from tcp" in r.getMessage() for r in caplog.records), caplog.text
    c = await netbox.counters()
    assert c["stats"]["http_requests"] == 0 and c["faults"]["effects"] == {"http_down": 1}
