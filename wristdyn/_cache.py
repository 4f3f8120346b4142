"""The user cache directory for files wristdyn generates (kernels, the default URDF in installed copies).

numba's on-disk caches of wristdyn's own ``@njit(cache=True)`` functions go there too
(:func:`cached_njit`): numba's default is a ``__pycache__`` beside the source, which in an
installed copy is site-packages. ``$NUMBA_CACHE_DIR`` still wins where it is set.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from .errors import CacheError


def generated_directory(directory: str | Path | None = None) -> Path:
    """Where generated files go: the argument, $WRISTDYN_GENERATED_DIR, the user cache or the temp directory.

    Args:
        directory: An explicit directory (created if missing); None for the defaults
            (``$WRISTDYN_GENERATED_DIR``, else ``$XDG_CACHE_HOME/wristdyn/generated``
            (``~/.cache/...``), else ``<tmp>/wristdyn-generated``).

    Raises:
        CacheError: If none of the candidates is writable.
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
    raise CacheError("no writable directory for generated files among", [str(p) for p in candidates])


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


def numba_cache_directory(name: str = "") -> Path:
    """The folder of wristdyn's numba caches: ``$NUMBA_CACHE_DIR`` if set, else ``<generated>/numba``.

    Args:
        name: A subfolder (e.g. one keyed on the sources a module's machine code depends on); "" for none.
    """
    import numba

    config: Any = numba.config  # its attributes are set at run time from the environment
    configured = config.CACHE_DIR
    base = Path(configured) if configured else generated_directory() / "numba"
    return base / name if name else base


@contextlib.contextmanager
def numba_cache_in(directory: Path) -> Iterator[None]:
    """Functions decorated inside cache in ``directory`` (numba reads the setting when a function enables caching).

    The process-wide setting is restored on exit.
    """
    import numba

    config: Any = numba.config
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(directory)
    try:
        yield
    finally:
        config.CACHE_DIR = saved


def cached_njit(name: str = "", **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, **options)`` caching in :func:`numba_cache_directory` (``name``).

    Args:
        name: Subfolder of the cache directory ("" for the shared one).
        options: numba's njit options (``inline``, ``_nrt``, …).
    """
    from numba import njit

    def decorate(function: Callable[..., Any]) -> Any:
        with numba_cache_in(numba_cache_directory(name)):
            return njit(cache=True, **options)(function)

    return decorate


def python_function(function: Any) -> Any:
    """The pure-Python function behind a numba dispatcher (``py_func``); the function itself if it is one.

    Under ``NUMBA_DISABLE_JIT=1`` numba's decorators return the plain function, which has no ``py_func``.
    """
    return getattr(function, "py_func", function)


def sources_key(sources: Sequence[Path]) -> str:
    """16 hexadecimal digits of a SHA-256 of source files (names and bytes): a cache folder name's key.

    numba keys a function's disk cache on its own file only; a folder named after the sources its machine
    code also holds (the laws it links in, the layouts it freezes) is compiled afresh when any of them changes.

    Args:
        sources: The files.
    """
    import hashlib

    digest = hashlib.sha256()
    for path in sources:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]
