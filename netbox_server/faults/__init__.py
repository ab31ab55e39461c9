"""Faults the emulated box commits on purpose, for testing Net F/T clients.

`spec` (the kinds and their fields), `scenario` (the ``--faults`` TOML file), `select` (the
seeded choice of items), `armed` (an injected fault and what it did), the pure paths the
transports consult (`rdt`, `tcp`, `http`, `gauge`, `device`), and `injector` (the I/O glue).
"""

from __future__ import annotations

from netbox_server.faults.scenario import FaultScenario, load_fault_scenario
from netbox_server.faults.spec import (
    FAULT_KINDS,
    Drift,
    Fault,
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
    fault_from_table,
    fault_to_table,
)

__all__ = [
    "FAULT_KINDS",
    "Drift",
    "Fault",
    "FaultScenario",
    "GaugeAckDelay",
    "GaugeAckDrop",
    "HttpDown",
    "HttpSlow",
    "NoiseBurst",
    "RdtDelay",
    "RdtDrop",
    "RdtDuplicate",
    "RdtReorder",
    "RdtStall",
    "Reboot",
    "Saturate",
    "StatusBits",
    "TcpCut",
    "TcpLate",
    "TcpReset",
    "ThresholdTrip",
    "fault_from_table",
    "fault_to_table",
    "load_fault_scenario",
]
