"""Where the upstream robot files come from.

The resolver looks, in order, in:

1. the folder named by the environment variable ``AMBIT_ROBOTS_DIR``;
2. ``../shared/robots`` beside the checkout;
3. the per-user cache (``$XDG_CACHE_HOME/ambit-lab/robots``, default ``~/.cache/ambit-lab/robots``),
   which :func:`fetch_assets` fills by downloading the pinned upstream files.

A folder counts for a robot when it holds ``<asset_dir>/<mjcf>`` and ``<asset_dir>/<urdf>``.
Downloads are verified file by file against the config's sha256 and installed atomically: a
mismatch is an error and leaves nothing behind, never a silent fallback.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import urllib.request
from collections.abc import Callable
from pathlib import Path

from ambit_lab.model.config import AssetFileCfg, RobotCfg
from ambit_lab.model.exceptions import AssetIntegrityError, AssetsNotFoundError

ENV_VAR = "AMBIT_ROBOTS_DIR"


def cache_root() -> Path:
    """The per-user asset cache."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ambit-lab" / "robots"


def shared_root() -> Path:
    """``../shared/robots`` beside the checkout."""
    return Path(__file__).resolve().parents[3] / "shared" / "robots"


def candidate_roots() -> list[tuple[str, Path]]:
    """The places the resolver looks, in order, each with a label saying where it came from."""
    roots: list[tuple[str, Path]] = []
    if os.environ.get(ENV_VAR):
        roots.append((f"${ENV_VAR}", Path(os.environ[ENV_VAR]).expanduser()))
    roots.append(("beside the checkout", shared_root()))
    roots.append(("user cache", cache_root()))
    return roots


def _holds(root: Path, cfg: RobotCfg) -> bool:
    folder = root / cfg.asset_dir
    return (folder / cfg.mjcf).is_file() and (folder / cfg.urdf).is_file()


def resolve_asset_dir(cfg: RobotCfg) -> Path:
    """The folder holding this robot's upstream files (MJCF, URDF, meshes).

    Raises:
        AssetsNotFoundError: no candidate holds them; the message lists where it looked and
            how to fetch them.
    """
    roots = candidate_roots()
    for _, root in roots:
        if _holds(root, cfg):
            return root / cfg.asset_dir
    looked = "\n".join(f"  - {label}: {root / cfg.asset_dir}" for label, root in roots)
    raise AssetsNotFoundError(
        f"no upstream files for robot {cfg.name!r} ({cfg.mjcf}, {cfg.urdf}); looked in:\n{looked}\n"
        f"fetch them with `ambit robots fetch {cfg.name}` (fills the user cache), or set "
        f"{ENV_VAR} to a folder that holds {cfg.asset_dir}/"
    )


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def verify_assets(cfg: RobotCfg, folder: Path) -> list[str]:
    """Check every pinned file in ``folder``; return one line per missing or mismatched file."""
    problems = []
    for asset in cfg.assets:
        path = folder / asset.path
        if not path.is_file():
            problems.append(f"{asset.path}: missing")
        elif (actual := sha256_file(path)) != asset.sha256:
            problems.append(f"{asset.path}: sha256 {actual}, pinned {asset.sha256}")
    return problems


def upstream_url(cfg: RobotCfg, asset: AssetFileCfg, base_url: str | None) -> str:
    """Where one file is downloaded from: the pinned upstream, or ``base_url/<asset_dir>/<path>``.

    A mirror (``base_url``) is laid out like the asset root: ``<asset_dir>/<path>``.
    """
    if base_url is None:
        return cfg.sources[asset.source].raw_url(asset.upstream)
    return f"{base_url.rstrip('/')}/{cfg.asset_dir}/{asset.path}"


def _download(url: str, dest: Path, timeout_s: float) -> None:
    with urllib.request.urlopen(url, timeout=timeout_s) as response, dest.open("wb") as fh:
        shutil.copyfileobj(response, fh)


def fetch_assets(
    cfg: RobotCfg,
    *,
    base_url: str | None = None,
    root: Path | None = None,
    timeout_s: float = 60.0,
    progress: Callable[[int, int, str], None] | None = None,
) -> Path:
    """Download the robot's pinned upstream files into ``root`` (default: the user cache).

    Every file goes to a staging folder beside the destination and is checked against its
    sha256; only when all match is the staging folder renamed into place (replacing an older
    copy). On any failure the staging folder is removed and nothing is installed.

    Args:
        cfg: the robot config (its ``assets`` list is the download list).
        base_url: a mirror laid out like the asset root; ``None`` for the pinned upstream.
        root: the asset root to install into.
        timeout_s: per-file network timeout [s].
        progress: called as ``progress(done, total, path)`` after each file.

    Returns:
        The installed folder, ``root/<asset_dir>``.

    Raises:
        AssetIntegrityError: a file's sha256 differs from the pinned one (nothing installed).
        OSError: a download failed (nothing installed).
    """
    root = cache_root() if root is None else root
    root.mkdir(parents=True, exist_ok=True)
    final = root / cfg.asset_dir
    staging = Path(tempfile.mkdtemp(prefix=f".{cfg.asset_dir}.staging-", dir=root))
    try:
        for i, asset in enumerate(cfg.assets):
            dest = staging / asset.path
            dest.parent.mkdir(parents=True, exist_ok=True)
            url = upstream_url(cfg, asset, base_url)
            try:
                _download(url, dest, timeout_s)
            except OSError as err:
                raise OSError(f"download of {asset.path} from {url} failed: {err}") from err
            actual = sha256_file(dest)
            if actual != asset.sha256:
                raise AssetIntegrityError(
                    f"{asset.path} from {url}: sha256 {actual} does not match the pinned "
                    f"{asset.sha256} in {cfg.path.name}; nothing was installed"
                )
            if progress is not None:
                progress(i + 1, len(cfg.assets), asset.path)
        old = None
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{cfg.asset_dir}.old-", dir=root))
            os.replace(final, old / cfg.asset_dir)
        os.replace(staging, final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return final
