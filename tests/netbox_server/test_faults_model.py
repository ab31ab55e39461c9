"""The pure fault model: validation names the field and its range, tables round-trip, the
seeded choice repeats, and each path does exactly what its kind says (no sockets, no clock)."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import pytest

from netbox_server.config import ConfigError
from netbox_server.faults import (
    FAULT_KINDS,
    Drift,
    NoiseBurst,
    RdtDelay,
    RdtDrop,
    RdtDuplicate,
    RdtReorder,
    RdtStall,
    Saturate,
    StatusBits,
    TcpCut,
    TcpLate,
    ThresholdTrip,
    fault_from_table,
    fault_to_table,
    load_fault_scenario,
)
from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.device import DeviceFaultPath
from netbox_server.faults.rdt import HOLD_MAX_S, RdtFaultPath
from netbox_server.faults.tcp import TcpFaultPath
from protocol import status as st

DEST = ("127.0.0.1", 5000)
RATINGS = (145.0, 145.0, 290.0, 5.0, 5.0, 5.0)


def dg(seq: int) -> tuple[bytes, tuple[str, int]]:
    return struct.pack(">II", seq, 0) + bytes(28), DEST


def seqs(out: list[tuple[bytes, tuple[str, int]]]) -> list[int]:
    return [struct.unpack_from(">I", d)[0] for d, _ in out]


def armed(spec: object, now: float = 0.0, seed: int = 0, fid: int = 1) -> ArmedFault:
    return ArmedFault.arm(fid, spec, now, seed)  # type: ignore[arg-type]


# --- validation ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"kind": "rdt_drop", "rate": 1.5}, "rate=1.5: allowed a probability 0..1"),
        ({"kind": "rdt_drop", "rate": 0.1, "indices": [1]}, "rate=0.1: allowed absent when"),
        ({"kind": "rdt_drop", "indices": [-1]}, "indices=(-1,): allowed 1..100000 integers"),
        ({"kind": "rdt_delay", "delay": 0}, "delay=0: allowed a number > 0 and <= 10 (s)"),
        ({"kind": "rdt_stall"}, "duration=None: allowed a number > 0 (s), required by rdt_stall"),
        ({"kind": "rdt_stall", "duration": 1, "then": "flood"}, "then='flood': allowed skip|burst"),
        ({"kind": "reboot", "duration": 1}, "duration=1: allowed absent for reboot"),
        ({"kind": "reboot", "down": 61}, "down=61: allowed a number >= 0 and <= 60 (s)"),
        ({"kind": "saturate", "axis": "Fw"}, "axis='Fw': allowed Fx|Fy|Fz|Tx|Ty|Tz or 0..5"),
        (
            {"kind": "status_bits", "bits": "NOPE"},
            "bits='NOPE': allowed an integer 1..0xFFFFFFFF",
        ),
        ({"kind": "tcp_cut", "keep": 16}, "keep=16: allowed an integer 0..15"),
        ({"kind": "drift", "per_s": [1, 2]}, "per_s=(1.0, 2.0): allowed 6 finite numbers"),
        ({"kind": "noise_burst", "sigma": -1}, "sigma=-1: allowed 1, 2 or 6 numbers >= 0"),
        ({"kind": "rdt_drop", "at": -1}, "at=-1: allowed a number >= 0"),
        ({"kind": "rdt_drop", "speed": 2}, "speed=2: allowed one of the fields of rdt_drop"),
        ({"kind": "meteor"}, "kind='meteor': allowed rdt_drop|rdt_duplicate"),
        ({"kind": "rdt_delay", "delay": 10**400}, "delay=1000000"),  # too large for a float
        ({"kind": "drift", "per_s": [10**400] * 6}, "per_s=[1000000"),
        ({"kind": "noise_burst", "sigma": 10**400}, "sigma=1000000"),
    ],
)
def test_a_bad_fault_value_names_the_field_and_its_range(table: dict, message: str) -> None:
    with pytest.raises(ConfigError) as e:
        fault_from_table(table)
    assert message in str(e.value), str(e.value)


@pytest.mark.parametrize("kind", sorted(FAULT_KINDS))
def test_every_kind_round_trips_through_its_table(kind: str) -> None:
    cls = FAULT_KINDS[kind]
    table = {"kind": kind, "at": 0.5}
    if cls.DURATION_REQUIRED:
        table["duration"] = 0.25
    f = fault_from_table(table)
    assert isinstance(f, cls)
    assert fault_from_table(fault_to_table(f)) == f


def test_names_and_lists_are_accepted_from_python_and_tables_alike() -> None:
    assert Saturate(axis="Tz").axis_index == 5
    assert StatusBits(bits=["ANALOG_BOARD_ERROR", 0x4]).mask == st.ANALOG_BOARD_ERROR | 0x4
    assert Drift(per_s=[0, 0, 2, 0, 0, 0]).per_s == (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)
    assert NoiseBurst(sigma=(0.5, 0.01)).sigma == (0.5,) * 3 + (0.01,) * 3
    assert RdtDrop(indices=[3, 1]).indices == (3, 1)


def test_scenario_file_errors_name_the_fault_and_its_field(tmp_path: Path) -> None:
    p = tmp_path / "faults.toml"
    p.write_text('seed = 3\n[[fault]]\nkind = "rdt_drop"\nrate = 0.1\n'
                 '[[fault]]\nkind = "tcp_late"\ndelay = 20\n')  # fmt: skip
    with pytest.raises(ConfigError) as e:
        load_fault_scenario(p)
    assert f"{p}: fault[2].delay=20: allowed a number > 0 and <= 10 (s)" == str(e.value)
    p.write_text('seed = 3\n[[fault]]\nkind = "rdt_drop"\nrate = 0.1\nduration = 2\n')
    s = load_fault_scenario(p)
    assert s.seed == 3 and s.faults == (RdtDrop(rate=0.1, duration=2.0),)
    p.write_text("seeds = 3\n")
    with pytest.raises(ConfigError, match=r"seeds=3: allowed seed or \[\[fault\]\] tables"):
        load_fault_scenario(p)


# --- the seeded choice ---------------------------------------------------------------------
def test_the_same_seed_picks_the_same_indices_and_another_seed_others() -> None:
    def picked(seed: int) -> list[int]:
        a = armed(RdtDrop(rate=0.05), seed=seed)
        return [i for i in range(1, 20_001) if a.hits(i)]

    first, again, other = picked(7), picked(7), picked(8)
    assert first == again
    assert first != other
    assert 0.045 < len(first) / 20_000 < 0.055  # the rate is what it says
    # A different kind with the same seed is not the same choice (salted by kind).
    dup = armed(RdtDuplicate(rate=0.05), seed=7)
    assert [i for i in range(1, 20_001) if dup.hits(i)] != first


# --- RDT path -------------------------------------------------------------------------------
def test_rdt_drop_duplicate_and_count() -> None:
    path = RdtFaultPath()
    drop = armed(RdtDrop(indices=[2, 5]), fid=1)
    dup = armed(RdtDuplicate(indices=[3], copies=2), fid=2)
    path.add(drop)
    path.add(dup)
    out = path.outgoing([dg(i) for i in range(1, 7)], now=0.1)
    assert seqs(out) == [1, 3, 3, 3, 4, 6]
    assert (drop.effects, drop.noted, dup.effects, dup.noted) == (2, [2, 5], 2, [3])
    limited = armed(RdtDrop(count=2), fid=3)  # rate 1, but only two
    path2 = RdtFaultPath()
    path2.add(limited)
    assert seqs(path2.outgoing([dg(i) for i in range(1, 6)], now=0.0)) == [3, 4, 5]


def test_rdt_reorder_sends_the_held_datagram_after_the_next_depth() -> None:
    path = RdtFaultPath()
    f = armed(RdtReorder(rate=1.0, depth=2))
    path.add(f)
    # Every datagram is picked, but one is held at a time: the two it lets pass stay in place.
    out = path.outgoing([dg(i) for i in range(1, 8)], now=0.0)
    assert seqs(out) == [2, 3, 1, 5, 6, 4]
    assert path.holding == 1 and path.next_release() == pytest.approx(HOLD_MAX_S)
    assert seqs(path.outgoing([], now=HOLD_MAX_S)) == [7]  # the stream went quiet: sent anyway


def test_rdt_delay_releases_in_order_and_says_when() -> None:
    path = RdtFaultPath()
    f = armed(RdtDelay(indices=[2], delay=0.01))
    path.add(f)
    assert seqs(path.outgoing([dg(1), dg(2), dg(3)], now=1.0)) == [1, 3]
    assert path.next_release() == pytest.approx(1.01)
    assert seqs(path.outgoing([dg(4)], now=1.005)) == [4]
    assert seqs(path.outgoing([dg(5)], now=1.01)) == [2, 5]


def test_rdt_windows_and_stall() -> None:
    path = RdtFaultPath()
    drop = armed(RdtDrop(at=1.0, duration=0.5), now=10.0)  # window 11.0 .. 11.5
    stall = armed(RdtStall(at=2.0, duration=0.1, then="burst"), now=10.0, fid=2)
    path.add(drop)
    path.add(stall)
    assert seqs(path.outgoing([dg(1)], now=10.9)) == [1]
    assert seqs(path.outgoing([dg(2)], now=11.2)) == []
    assert seqs(path.outgoing([dg(3)], now=11.5)) == [3]
    assert path.stall(11.99) is None and path.stall(12.05) is stall and path.stall(12.1) is None


# --- TCP path -------------------------------------------------------------------------------
def test_tcp_plans_by_answer_index() -> None:
    path = TcpFaultPath()
    path.add(armed(TcpLate(indices=[2], delay=0.2), fid=1))
    path.add(armed(TcpCut(indices=[4], keep=5), fid=2))
    plans = [path.plan(i, now=0.0) for i in range(1, 6)]
    assert plans[0] is None and plans[2] is None and plans[4] is None
    assert plans[1] is not None and plans[1].delay == 0.2 and plans[1].keep is None
    assert plans[3] is not None and plans[3].keep == 5


# --- device path ---------------------------------------------------------------------------
def test_saturate_drift_noise_and_status_on_samples() -> None:
    path = DeviceFaultPath(RATINGS)
    w0 = (1.0, 2.0, 3.0, 0.0, 0.0, 0.0)
    sat = armed(Saturate(axis="Fx", at=1.0, duration=1.0), fid=1)
    drift = armed(Drift(per_s=(0, 0, 2.0, 0, 0, 0), at=3.0), fid=2)
    bits = armed(StatusBits(bits=st.ANALOG_BOARD_ERROR, at=5.0, duration=0.5), fid=3)
    for f in (sat, drift, bits):
        path.add(f)
    assert path.wrench_S(0.5, 1, w0) is w0  # before every window: untouched
    assert path.wrench_S(1.5, 2, w0)[0] == 145.0 * 1.25
    assert path.wrench_S(4.0, 3, w0)[2] == pytest.approx(3.0 + 2.0)
    assert path.status(4.0, 4) == 0
    assert path.status(5.2, 5) == st.ANALOG_BOARD_ERROR | st.ERROR  # with the roll-up bit
    assert path.status(5.6, 6) == 0
    assert (sat.effects, bits.effects) == (1, 1)


def test_noise_repeats_per_sample_index_and_threshold_trips_once() -> None:
    def noise_at(seed: int) -> list[float]:
        path = DeviceFaultPath(RATINGS)
        path.add(armed(NoiseBurst(sigma=1.0, seed=seed)))
        return [path.wrench_S(0.0, k, (0.0,) * 6)[0] for k in (0, 1, 2, 7000)]

    a, b = noise_at(4), noise_at(4)
    assert a == b and a != noise_at(5)
    assert a[0] == a[3]  # the block repeats after NOISE_BLOCK samples
    assert all(math.isfinite(x) for x in a)
    path = DeviceFaultPath(RATINGS)
    trip = armed(ThresholdTrip(at=1.0))
    path.add(trip)
    assert [path.trip(t, 0) for t in (0.5, 1.0, 1.5)] == [False, True, False]
    assert trip.effects == 1
