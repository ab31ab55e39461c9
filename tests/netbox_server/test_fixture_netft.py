"""A third-party client, unchanged, through the box's faults: the PyPI package `NetFT`
(CameronDevine/NetFT, BSD), driven by the plugin's ``netbox_blocking`` fixture (NetFT is
blocking; the box runs on its own thread). NetFT hard-codes port 49152; its connected UDP
socket is re-pointed at the fixture's OS-chosen port, nothing else is touched.

What the faults show about it: a lost datagram blocks it until its socket times out; it never
reads rdt_sequence, so a duplicated answer is returned as the answer to the next request (it
stays one behind); it drops the status word, so an error bit goes unnoticed; after a reboot
its stream is simply gone until it asks again.
"""

from __future__ import annotations

import pytest
from NetFT import Sensor  # type: ignore[import-untyped]

from netbox_server.emulator import BlockingNetBox
from netbox_server.faults import RdtDrop, RdtDuplicate, StatusBits

LOAD = (3.0, -2.0, 25.0, 0.5, -0.25, 0.125)  # on the Mini45 resolution grid
OTHER = (1.0, 1.0, 10.0, 0.25, 0.125, -0.125)
CPF = 1_000_000  # counts per N and per N·m of the default Mini45 calibration
pytestmark = [pytest.mark.timeout(30), pytest.mark.netbox(load=LOAD)]


def counts(w: tuple[float, ...]) -> list[float]:
    return [v * CPF for v in w]


def netft(box: BlockingNetBox) -> Sensor:
    s = Sensor("127.0.0.1")
    s.sock.connect(("127.0.0.1", box.rdt_port))  # instead of the hard-coded 49152
    s.sock.settimeout(0.5)  # NetFT blocks forever on recv; bound every wait in the test
    return s


def test_a_lost_answer_leaves_netft_waiting_until_its_timeout(
    netbox_blocking: BlockingNetBox,
) -> None:
    fid = netbox_blocking.inject(RdtDrop(indices=[1], count=1))  # the first answer only
    s = netft(netbox_blocking)
    with pytest.raises(TimeoutError):
        s.getMeasurement()
    assert s.getMeasurement() == pytest.approx(counts(LOAD), abs=1)  # the next one arrives
    assert netbox_blocking.fault(fid)["effects"] == 1
    starts = netbox_blocking.seen()["rdt_requests"]
    # NetFT's getMeasurement: 0x0002 with a sample count of 1, twice.
    assert [(r["command"], r["sample_count"]) for r in starts] == [("START_REALTIME", 1)] * 2


def test_a_duplicated_answer_is_taken_as_the_answer_to_the_next_request(
    netbox_blocking: BlockingNetBox,
) -> None:
    fid = netbox_blocking.inject(RdtDuplicate(indices=[1], count=1))
    s = netft(netbox_blocking)
    assert s.getMeasurement() == pytest.approx(counts(LOAD), abs=1)
    netbox_blocking.set_wrench(OTHER)
    stale = s.getMeasurement()  # the copy of the first answer, not the new load
    assert stale == pytest.approx(counts(LOAD), abs=1)
    assert s.getMeasurement() == pytest.approx(counts(OTHER), abs=1)  # one behind from now on
    assert netbox_blocking.fault(fid)["effects"] == 1


def test_netft_drops_the_status_word_so_an_error_bit_goes_unnoticed(
    netbox_blocking: BlockingNetBox,
) -> None:
    fid = netbox_blocking.inject(StatusBits(bits="ANALOG_BOARD_ERROR", duration=5.0))
    s = netft(netbox_blocking)
    assert s.getMeasurement() == pytest.approx(counts(LOAD), abs=1)  # looks healthy
    assert netbox_blocking.fault(fid)["effects"] >= 1  # the box flagged that very sample


def test_after_a_reboot_the_stream_is_gone_until_netft_asks_again(
    netbox_blocking: BlockingNetBox,
) -> None:
    s = netft(netbox_blocking)
    s.startStreaming(handler=False)  # 0x0002 with count 0: until stopped
    assert s.receive() == pytest.approx(counts(LOAD), abs=1)
    netbox_blocking.reboot(down_s=0.2)  # returns once the box is back on the same port
    s.sock.settimeout(0.3)
    with pytest.raises(TimeoutError):  # what was in flight, then nothing: no stream
        for _ in range(10_000):
            s.receive()
    s.startStreaming(handler=False)
    assert s.receive() == pytest.approx(counts(LOAD), abs=1)
    s.stopStreaming()
    c = netbox_blocking.counters()
    assert c["stats"]["reboots"] == 1
    assert c["device"]["ft_sequence"] < 7000 * 5  # counting from 0 again since the reboot
