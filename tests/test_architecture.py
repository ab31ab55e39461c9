"""Architecture rules that keep the layers honest (docs/architecture.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN_IN_PROTOCOL = {"asyncio", "socket", "selectors", "time", "asyncio_dgram", "aiohttp"}


def _imports(path: Path) -> set[str]:
    """Every absolute module path a file imports (``import a.b``, ``from a.b import c``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _offenders(folder: str, forbidden: tuple[str, ...], allowed: tuple[str, ...] = ()) -> dict:
    files = sorted((ROOT / folder).rglob("*.py"))
    assert files, f"{folder} has no modules"
    found = {}
    for f in files:
        bad = sorted(
            m
            for m in _imports(f)
            if any(m == p or m.startswith(p + ".") for p in forbidden)
            and not any(m == a or m.startswith(a + ".") for a in allowed)
        )
        if bad:
            found[str(f.relative_to(ROOT))] = bad
    return found


def _top(path: Path) -> set[str]:
    return {m.split(".")[0] for m in _imports(path)}


def test_protocol_is_sans_io() -> None:
    files = sorted((ROOT / "protocol").rglob("*.py"))
    offenders = {
        str(f.relative_to(ROOT)): sorted(_top(f) & FORBIDDEN_IN_PROTOCOL)
        for f in files
        if _top(f) & FORBIDDEN_IN_PROTOCOL
    }
    assert offenders == {}


@pytest.mark.parametrize(
    "folder",
    [
        "cs8c_client/control",
        "cs8c_client/motion",
        "cs8c_client/teach",
        "cs8c_client/app",
        "cs8c_client/library",
        "cs8c_client/val3",
    ],
)
def test_the_controller_layers_import_no_simulation(folder: str) -> None:
    """The cell and its libraries see the arm only through cs8c_client.hardware interfaces."""
    assert _offenders(folder, ("sim",)) == {}


def test_the_cell_app_sees_hardware_only_through_its_interfaces() -> None:
    backends = (
        "cs8c_client.hardware.netbox",
        "cs8c_client.hardware.mujoco_arm",
        "cs8c_client.hardware.plant_sensor",
        "cs8c_client.hardware.gauge_link",
        "cs8c_client.hardware.lockstep",
        "cs8c_client.hardware.registry",
    )
    assert _offenders("cs8c_client/app", backends) == {}


def test_val3_and_the_library_sit_below_the_cell() -> None:
    """val3/ runs applications on the motion layer and knows no library; library/ stores
    teaches and knows no cell, no CLI, no hardware (docs/architecture.md)."""
    above = ("cs8c_client.app", "cs8c_client.cli", "cs8c_client.hardware", "cs8c_client.pendant")
    assert _offenders("cs8c_client/val3", (*above, "cs8c_client.library")) == {}
    assert _offenders("cs8c_client/library", above) == {}


def test_the_simulation_knows_no_wire_format() -> None:
    assert _offenders("sim", ("protocol", "cs8c_client", "netbox_server")) == {}


def test_teach_imports_no_pendant_ui() -> None:
    allowed = ("cs8c_client.pendant.keys",)
    assert _offenders("cs8c_client/teach", ("cs8c_client.pendant",), allowed) == {}


def test_the_box_imports_nothing_of_the_controller() -> None:
    assert _offenders("netbox_server", ("cs8c_client", "sim")) == {}


def test_the_box_fault_model_is_pure() -> None:
    """netbox_server/faults/: the fault kinds, the seeded choice and the paths the transports
    consult take `now` and bytes, never a socket or a clock; only the injector does I/O."""
    files = sorted((ROOT / "netbox_server" / "faults").glob("*.py"))
    assert len(files) > 5
    impure = FORBIDDEN_IN_PROTOCOL
    offenders = {
        f.name: sorted(_top(f) & impure)
        for f in files
        if f.name != "injector.py" and _top(f) & impure
    }
    assert offenders == {}


def test_every_package_is_typed() -> None:
    for pkg in ("protocol", "netbox_server", "cs8c_client", "sim"):
        assert (ROOT / pkg / "py.typed").is_file(), pkg


def test_the_package_root_holds_only_the_entry_points() -> None:
    """cs8c_client/'s modules live in its rooms; only the package files stay at the top."""
    loose = sorted(p.name for p in (ROOT / "cs8c_client").glob("*.py"))
    assert loose == ["__init__.py", "__main__.py"]
