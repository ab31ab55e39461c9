"""The console entry point as a real process: ready line, SIGTERM, bind errors."""

from __future__ import annotations

import signal
import socket
from pathlib import Path

from netbox_harness import FREE, spawn_box
from netbox_rawclient import Tcp


def test_ready_line_then_sigterm_exits_zero() -> None:
    p = spawn_box(*FREE, "--load", "1,2,3,0,0,0")
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        assert line.startswith("netbox-server ready rdt=127.0.0.1:")
        addrs = dict(part.split("=") for part in line.split()[2:])
        assert set(addrs) == {"rdt", "tcp", "http", "gauge"}
        host, port = addrs["tcp"].rsplit(":", 1)
        t = Tcp((host, int(port)))
        assert t.readft()[1][0] > 0
        t.close()
        p.send_signal(signal.SIGTERM)
        out, _ = p.communicate(timeout=10)
        assert p.returncode == 0
        assert out == ""  # exactly one line on stdout
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=5)


def test_port_in_use_names_the_flag_and_exits_2() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        args = [*FREE]
        args[args.index("--tcp-port") + 1] = str(busy)
        p = spawn_box(*args)
        out, err = p.communicate(timeout=20)
    assert p.returncode == 2
    assert "--tcp-port" in err and str(busy) in err
    assert "ready" not in out


def test_bad_flag_value_names_field_and_range() -> None:
    p = spawn_box(*FREE, "--rate", "0")
    _, err = p.communicate(timeout=20)
    assert p.returncode == 2
    assert "rate=0: allowed 1..7000" in err


def test_config_file_and_flags_precedence(tmp_path: Path) -> None:
    cfg = tmp_path / "box.toml"
    cfg.write_text('[netbox]\nload = [5, 0, 0, 0, 0, 0]\nrate = 100\nsource = "static"\n')
    p = spawn_box(*FREE, "--config", str(cfg), "--load", "7,0,0,0,0,0")
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        host, port = dict(x.split("=") for x in line.split()[2:])["tcp"].rsplit(":", 1)
        t = Tcp((host, int(port)))
        _, raw = t.readft()
        t.close()
        assert raw[0] * 4426 / 1e6 == __import__("pytest").approx(7.0, abs=0.01)
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=10)
        assert p.returncode == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=5)
