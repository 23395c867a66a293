"""``ambit app``: loopback detection, the warning for a wider bind, the default data."""

from __future__ import annotations

from ambit_lab.cli.app import DEFAULT_DATA, is_loopback


def test_loopback_hosts_and_wider_binds() -> None:
    """127.0.0.1, localhost and ::1 are local; 0.0.0.0 and a LAN address are not (they warn)."""
    assert all(is_loopback(h) for h in ("127.0.0.1", "localhost", "::1", "127.0.0.2"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "192.168.1.5", "::", "example.org"))


def test_default_data_ships_with_the_project() -> None:
    """The default --data folder is the committed R1 demo dataset, with its README."""
    assert (DEFAULT_DATA / "manifest.json").exists()
    assert len(list((DEFAULT_DATA / "episodes").glob("ep_*.npz"))) >= 8
    assert "ambit oracle run" in (DEFAULT_DATA / "README.md").read_text()
