"""The user cache directory for files wristdyn generates (kernels, the default URDF in installed copies)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import WristdynError


def generated_directory(directory: str | Path | None = None) -> Path:
    """Where generated files go: the argument, $WRISTDYN_GENERATED_DIR, the user cache or the temp directory.

    Args:
        directory: An explicit directory (created if missing); None for the defaults
            (``$WRISTDYN_GENERATED_DIR``, else ``$XDG_CACHE_HOME/wristdyn/generated``
            (``~/.cache/...``), else ``<tmp>/wristdyn-generated``).

    Raises:
        WristdynError: If none of the candidates is writable.
    """
    if directory is not None:
        candidates = [Path(directory)]
    else:
        env = os.environ.get("WRISTDYN_GENERATED_DIR")
        cache_home = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        candidates = [Path(env)] if env else []
        candidates += [Path(cache_home) / "wristdyn" / "generated", Path(tempfile.gettempdir()) / "wristdyn-generated"]
    for path in candidates:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return path
    raise WristdynError(f"no writable directory for generated files among {[str(p) for p in candidates]}")


def write_if_changed(path: Path, text: str) -> Path:
    """Write text to path atomically unless the file already holds exactly it; returns path."""
    try:
        if path.read_text() == text:
            return path
    except OSError:
        pass
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)
    return path
