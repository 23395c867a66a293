"""The asset resolver and the sha256-checked, atomic download into the user cache.

Downloads run against a real local HTTP server that serves a folder laid out like
``../shared/robots`` (the shared folder itself, or a copy with one file corrupted).
"""

from __future__ import annotations

import functools
import http.server
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from ambit_lab.model import (
    AssetIntegrityError,
    AssetsNotFoundError,
    Robot,
    fetch_assets,
    load_robot_cfg,
    resolve_asset_dir,
    verify_assets,
)
from ambit_lab.model import assets as assets_mod

SHARED = assets_mod.shared_root()  # the real folder, before any test patches the resolver


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


@pytest.fixture
def serve() -> Iterator:
    """Start a loopback HTTP server over a folder; yields a function folder -> base URL."""
    servers: list[http.server.ThreadingHTTPServer] = []

    def start(folder: Path) -> str:
        handler = functools.partial(_QuietHandler, directory=str(folder))
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}"

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()


@pytest.fixture
def nowhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """No env var, an empty 'beside the checkout' folder and an empty user cache."""
    monkeypatch.delenv(assets_mod.ENV_VAR, raising=False)
    monkeypatch.setattr(assets_mod, "shared_root", lambda: tmp_path / "shared")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path


def test_pinned_hashes_match_shared_files(robot: Robot) -> None:
    """Every file the config pins is present beside the checkout with the pinned sha256."""
    assert verify_assets(robot.cfg, SHARED / robot.cfg.asset_dir) == []


def test_env_var_comes_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A folder named by AMBIT_ROBOTS_DIR wins over the shared folder."""
    cfg = load_robot_cfg("r1")
    (tmp_path / cfg.asset_dir).symlink_to(SHARED / cfg.asset_dir)
    monkeypatch.setenv(assets_mod.ENV_VAR, str(tmp_path))
    assert resolve_asset_dir(cfg) == tmp_path / cfg.asset_dir


def test_missing_assets_say_where_and_how(nowhere: Path) -> None:
    """With no assets anywhere, the error lists every place searched and the fetch command."""
    cfg = load_robot_cfg("g1")
    with pytest.raises(AssetsNotFoundError) as info:
        resolve_asset_dir(cfg)
    message = str(info.value)
    assert str(nowhere / "shared" / "unitree_g1") in message
    assert str(nowhere / "cache" / "ambit-lab" / "robots" / "unitree_g1") in message
    assert "ambit robots fetch g1" in message and assets_mod.ENV_VAR in message


def test_fetch_installs_verified_files(nowhere: Path, serve) -> None:
    """Fetching from a mirror installs every pinned file into the user cache, verified, and the
    robot then loads from the cache."""
    cfg = load_robot_cfg("r1")
    url = serve(SHARED)
    done: list[int] = []
    folder = fetch_assets(cfg, base_url=url, progress=lambda i, n, p: done.append(i))
    assert folder == assets_mod.cache_root() / cfg.asset_dir
    assert verify_assets(cfg, folder) == []
    assert done[-1] == len(cfg.assets)
    assert resolve_asset_dir(cfg) == folder
    robot = Robot(cfg, folder)
    assert robot.nv == 30
    # a second fetch replaces the installed copy atomically and leaves no staging folder
    fetch_assets(cfg, base_url=url)
    assert sorted(p.name for p in folder.parent.iterdir()) == [cfg.asset_dir]


def test_corrupted_file_is_refused(nowhere: Path, serve, tmp_path: Path) -> None:
    """A file whose sha256 differs from the pin is refused with its name, and nothing at all is
    installed (no half-filled folder, no staging leftovers)."""
    cfg = load_robot_cfg("r1")
    mirror = tmp_path / "mirror"
    shutil.copytree(SHARED / cfg.asset_dir, mirror / cfg.asset_dir)
    victim = mirror / cfg.asset_dir / "meshes" / "left_knee_link.STL"
    victim.write_bytes(victim.read_bytes()[:-10] + b"corrupted!")
    with pytest.raises(
        AssetIntegrityError, match=r"meshes/left_knee_link\.STL.*nothing was installed"
    ):
        fetch_assets(cfg, base_url=serve(mirror))
    root = assets_mod.cache_root()
    assert not (root / cfg.asset_dir).exists()
    assert list(root.iterdir()) == []


def test_missing_file_on_mirror_is_refused(nowhere: Path, serve, tmp_path: Path) -> None:
    """A mirror lacking a file fails the download with the file's name; nothing is installed."""
    cfg = load_robot_cfg("g1")
    mirror = tmp_path / "mirror"
    (mirror / cfg.asset_dir).mkdir(parents=True)
    with pytest.raises(OSError, match=cfg.mjcf):
        fetch_assets(cfg, base_url=serve(mirror))
    assert list(assets_mod.cache_root().iterdir()) == []
