"""Screenshots of a replay page or a live viewer's page by headless Chromium (software WebGL).

Headless Chromium (Debian: ``apt-get install chromium``) is needed only here;
:func:`find_chromium` says how to install it when it is missing.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import BrowserNotFoundError, ParameterError, RenderError, UsageError

__all__ = ["CHROMIUM_INSTALL_HINT", "find_chromium", "render_png"]

CHROMIUM_INSTALL_HINT = (
    "headless Chromium is needed to render screenshots: on Debian/Ubuntu run "
    "`apt-get install chromium` (as root), or point the WRISTDYN_CHROMIUM environment "
    "variable at a Chromium/Chrome executable"
)


def find_chromium() -> str:
    """Path of a Chromium executable: ``$WRISTDYN_CHROMIUM``, else chromium on the PATH.

    Raises:
        BrowserNotFoundError: If none is found (the message says how to install it).
    """
    configured = os.environ.get("WRISTDYN_CHROMIUM")
    if configured:
        if shutil.which(configured) is None:
            raise BrowserNotFoundError(
                f"WRISTDYN_CHROMIUM={configured!r} is not an executable; {CHROMIUM_INSTALL_HINT}"
            )
        return configured
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    raise BrowserNotFoundError(f"no Chromium executable found; {CHROMIUM_INSTALL_HINT}")


_SEEK_SCRIPT = """<script>
(function () {{
  // wristdyn.render_png: hold the animation at t = {time!r} s.
  var target = {time!r};
  function hold() {{
    if (typeof viewer === "undefined" || !viewer.animator || viewer.animator.actions.length === 0) return;
    var a = viewer.animator;
    var t = Math.max(0, Math.min(target, a.duration - 1e-6));
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }}
  hold();
  setInterval(hold, 50);
}})();
</script>
"""


def _is_url(target: str) -> bool:
    return bool(re.match(r"^(https?|file)://", target, re.IGNORECASE))


def render_png(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    time: float | None = None,
    size: tuple[int, int] = (800, 600),
    budget: float = 4.0,
    timeout: float = 120.0,
    chromium: str | None = None,
) -> Path:
    """Screenshot a page with headless Chromium (software WebGL).

    Args:
        html_path: An HTML file (e.g. from :func:`export_html`), or a URL such as a
            live :attr:`WristViewer.url`.
        png_path: Output PNG.
        time: Animation time to show [s] (for :func:`export_html` pages: (t − t[0]) /
            speed): a script injected into a temporary copy of the page pauses
            meshcat's animator there. None: the page as it is after ``budget``.
        size: Window (and image) size (width, height) [px].
        budget: Virtual time the page gets to load and run before the shot [s].
        timeout: Wall-clock limit for Chromium [s].
        chromium: Chromium executable (default :func:`find_chromium`).

    Returns:
        The PNG's path.

    Raises:
        BrowserNotFoundError: If Chromium is not installed (with the install command).
        RenderError: If Chromium fails or writes no image.
        ParameterError: On a bad size, time or budget.
        UsageError: On a time for a URL, or a target that is neither an HTML file nor a URL.
    """
    width, height = (int(v) for v in size)
    if width <= 0 or height <= 0:
        raise ParameterError("size", size, "(width, height) > 0 [px]")
    if time is not None and not (math.isfinite(time) and time >= 0.0):
        raise ParameterError("time", time, "finite and >= 0 [s]")
    if not (math.isfinite(budget) and budget > 0.0):
        raise ParameterError("budget", budget, "finite and > 0 [s]")
    exe = chromium if chromium is not None else find_chromium()
    out = Path(png_path).resolve()
    target = os.fspath(html_path)
    with tempfile.TemporaryDirectory(prefix="wristdyn-chromium-") as tmp:
        if _is_url(target):
            if time is not None:
                raise UsageError("time", time, "None for a URL (seeking needs an HTML file)")
            url = target
        else:
            source = Path(target)
            if not source.is_file():
                raise UsageError("html_path", target, "an existing HTML file or a URL")
            if time is None:
                url = source.resolve().as_uri()
            else:
                text = source.read_text(encoding="utf-8")
                script = _SEEK_SCRIPT.format(time=float(time))
                cut = text.rfind("</body>")
                text = text[:cut] + script + text[cut:] if cut >= 0 else text + script
                copy = Path(tmp) / "page.html"
                copy.write_text(text, encoding="utf-8")
                url = copy.as_uri()
        if out.exists():
            out.unlink()
        args = [
            exe,
            "--headless=new",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--no-first-run",
            "--no-default-browser-check",
            "--hide-scrollbars",
            "--mute-audio",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--screenshot={out}",
            f"--window-size={width},{height}",
            f"--virtual-time-budget={round(1000 * budget)}",
            url,
        ]
        try:
            proc = subprocess.run(args, capture_output=True, timeout=timeout, check=False, stdin=subprocess.DEVNULL)
        except FileNotFoundError as exc:
            raise BrowserNotFoundError(f"cannot run {exe!r}; {CHROMIUM_INSTALL_HINT}") from exc
        except subprocess.TimeoutExpired as exc:
            raise RenderError(f"Chromium did not finish within {timeout} s rendering {url}") from exc
    if proc.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
        tail = proc.stderr.decode("utf-8", "replace").strip().splitlines()[-12:]
        raise RenderError(f"Chromium (exit {proc.returncode}) wrote no screenshot of {url}:\n" + "\n".join(tail))
    return out
