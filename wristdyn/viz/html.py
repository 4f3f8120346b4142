"""Offline HTML replays: one self-contained page per run, no server, no network.

Why the page is not ``meshcat.Visualizer.static_html()``: meshcat 0.3.2's server
writes its scene tree root first, and the animation lives at the root, so its
``set_animation`` command comes *before* the objects it animates. The viewer's
``Animator`` binds each clip to the object found at the clip's path *when the
animation is loaded*: transform tracks bind to the (auto-created) group node and
survive, but tracks on a mesh (its ``<object>`` node, e.g. ``.material.color``) bind
to a placeholder that the later ``set_object`` replaces, so colour animations do
nothing. The static page also decodes each command with an asynchronous
``fetch("data:…")``, so even the order of the commands is not guaranteed. Here the
scene is instead recorded client-side (:class:`_RecordingWindow`, a recording
stand-in for meshcat's ZMQ window, no server at all), and the page is written by
:func:`_write_page` itself: every ``set_object`` / ``set_property`` /
``set_transform`` command first, ``set_animation`` last, all decoded synchronously in
order. Colour then animates with plain three.js keyframe tracks: meshcat's JS parses
clips with ``THREE.AnimationClip.parse`` and plays them with ``THREE.AnimationMixer``,
whose ``PropertyBinding`` resolves the track ``.material.color`` (type ``"color"``, a
``ColorKeyframeTrack``, linearly interpolated) on the chamber meshes. Chamber lengths
animate with ``.scale`` tracks. The inlined ``main.min.js`` contains no URL except the
XHTML namespace in four ``document.createElementNS("http://www.w3.org/1999/xhtml",
tag)`` calls; in an HTML document that is exactly ``document.createElement(tag)``, so
those calls are rewritten and the file holds no ``http(s)://`` string at all. A
Content-Security-Policy ``<meta>`` forbids the page any network access.

:func:`export_html` replays a run of the standalone wrist;
:func:`~wristdyn.viz.mounted.export_mounted_html` the wrist on its carrier arm. Both
sample their scene on one :class:`_Timeline` and hand the frames to :func:`_write_page`.
Render a page with :func:`~wristdyn.viz.render.render_png`.
"""

from __future__ import annotations

import base64
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Protocol, TypedDict

import numpy as np

from ..errors import UnknownNameError, ViewerError
from ..model.wrist import Wrist
from .drawing import PRESSURE_COLOR_STOPS
from .scene import (
    MotionRecord,
    _check_rates,
    _Frame,
    _Pose,
    _record_arrays,
    _require_meshcat,
    _sample,
    _Scene,
    _tool_path_stride,
)

__all__ = ["PageOptions", "PageSettings", "export_html"]


class _RecordingWindow:
    """Stand-in for ``meshcat.visualizer.ViewerWindow`` that keeps the lowered commands."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []
        self.web_url = ""
        self.server_proc = None

    def send(self, command: Any) -> None:
        """Keep one command (lowered now, so later changes to its inputs do not leak in)."""
        self.commands.append(command.lower())

    def get_image(self) -> None:  # pragma: no cover - pinocchio only checks it exists
        """Not available offline."""
        raise ViewerError("a recorded scene has no browser to capture an image from")


_XHTML_CALL = 'document.createElementNS("http://www.w3.org/1999/xhtml",'


def _viewer_javascript() -> str:
    """The bundled meshcat viewer (main.min.js), made free of URLs and safe to inline."""
    meshcat = _require_meshcat()
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise ViewerError(f"meshcat's viewer bundle is missing: {path}")
    js = path.read_text(encoding="utf-8")
    # The only URL in meshcat 0.3.2's bundle: three.js creates canvases and images in
    # the XHTML namespace. In an HTML document createElement(tag) is the same call.
    js = js.replace(_XHTML_CALL, "document.createElement(")
    return js.replace("</script", "<\\/script")


def _pack(command: Mapping[str, Any]) -> str:
    import umsgpack

    return base64.b64encode(umsgpack.packb(command)).decode("ascii")


def _legend_html(low: float, high: float) -> str:
    stops = ", ".join(
        f"rgb({round(255 * c[0])},{round(255 * c[1])},{round(255 * c[2])}) {round(100 * f)}%"
        for f, c in PRESSURE_COLOR_STOPS
    )
    return (
        '<div id="wristdyn-legend"><div>chamber pressure [MPa, abs]</div>'
        f'<div class="bar" style="background: linear-gradient(to right, {stops});"></div>'
        f'<div class="ends"><span>{low / 1e6:.2f}</span><span>{high / 1e6:.2f}</span></div>'
        '<div id="wristdyn-time">t = 0.000 s</div></div>'
    )


_CSP = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; worker-src blob:; connect-src 'none'"
)

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{csp}">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#wristdyn-legend {{ position: absolute; left: 10px; top: 10px; padding: 6px 8px; border-radius: 4px;
  font: 12px sans-serif; color: #222; background: rgba(255, 255, 255, 0.85); }}
#wristdyn-legend .bar {{ width: 180px; height: 10px; margin: 4px 0 2px 0; }}
#wristdyn-legend .ends {{ display: flex; justify-content: space-between; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // wristdyn: scene commands (set_object, set_property, set_transform) first, the
  // animation last, decoded synchronously in this order.
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) bytes[j] = text.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  var t0 = {t0!r}, speed = {speed!r};
  var label = document.getElementById("wristdyn-time");
  if (label) {{
    (function tick() {{
      label.textContent = "t = " + (t0 + speed * viewer.animator.time).toFixed(3) + " s";
      requestAnimationFrame(tick);
    }})();
  }}
}})();
</script>
</body>
</html>
"""


class _PageScene(Protocol):
    """What :func:`_write_page` needs of a scene (:class:`~wristdyn.viz.scene._Scene` and the mounted one have it)."""

    pressure_range: tuple[float, float]

    def load(self, vis: Any) -> None:
        """Send every object, the root, the camera and the background to a meshcat visualizer."""

    def set_tool_path(self, vis: Any, points: np.ndarray | None) -> None:
        """Draw the tool-point path (N, 3) [m] as a line, or remove it (None)."""


@dataclass(frozen=True)
class _Timeline:
    """When a replay's animation frames are sampled.

    Attributes:
        fps: Animation frames per second [Hz].
        speed: Playback rate [-]: animation time = (t − t0) / speed.
        t0: The record's first sample time [s].
        frames: Frame numbers (animation time × fps): every whole frame, plus the record's last instant.
        times: The record's time at each frame [s].
    """

    fps: float
    speed: float
    t0: float
    frames: list[float]
    times: list[float]


def _timeline(t: np.ndarray, fps: float, speed: float) -> _Timeline:
    """Animation frames uniform in animation time over a record's sample times t (N,) [s], plus its last instant."""
    span = float(t[-1] - t[0]) / speed  # [s] of animation
    frames = list(np.arange(0.0, span * fps + 1e-9, 1.0))
    if span * fps - frames[-1] > 1e-6:
        frames.append(span * fps)
    t0 = float(t[0])
    return _Timeline(fps, speed, t0, frames, [t0 + frame_number / fps * speed for frame_number in frames])


class PageSettings(TypedDict, total=False):
    """The keyword arguments that set a replay page's :class:`PageOptions`, for type checkers."""

    fps: float
    speed: float
    loop: bool
    pressure_range: tuple[float, float] | None
    show_tool_path: bool
    legend: bool
    title: str


@dataclass(frozen=True)
class PageOptions:
    """How an offline replay page plays and what it shows (:func:`export_html`, :func:`.export_mounted_html`).

    Attributes:
        fps: Animation frames per second [Hz], > 0.
        speed: Playback rate [-]: 1 real time, 0.1 ten times slower; > 0.
        loop: Repeat the animation forever (False: play once and go back to the start).
        pressure_range: Colour-map range [Pa] (None: :func:`~wristdyn.viz.drawing.default_pressure_range`).
        show_tool_path: Draw the tool point's path.
        legend: Show the colour legend and the simulation time.
        title: The page's title.
    """

    fps: float = 30.0
    speed: float = 1.0
    loop: bool = True
    pressure_range: tuple[float, float] | None = None
    show_tool_path: bool = True
    legend: bool = True
    title: str = "wristdyn replay"

    def __post_init__(self) -> None:
        """Refuse a frame rate or speed that is not finite and positive (ParameterError naming it)."""
        _check_rates(self.speed, self.fps)

    @classmethod
    def from_settings(cls, settings: PageSettings | dict[str, Any], **defaults: Any) -> PageOptions:
        """The options of keyword arguments, over these defaults.

        Args:
            settings: Field name → value (the keyword arguments of an export function).
            **defaults: Defaults that differ from the class's (e.g. another ``title``).

        Raises:
            UnknownNameError: For a name that is not a field.
            ParameterError: For a bad ``fps`` or ``speed``.
        """
        names = [f.name for f in fields(cls)]
        for name in settings:
            if name not in names:
                raise UnknownNameError("page option", name, f"the options are {', '.join(names)}")
        return replace(cls(**defaults), **settings)


def export_html(
    result: MotionRecord,
    path: str | os.PathLike[str],
    wrist: Wrist | None = None,
    fps: float = 30.0,
    *,
    speed: float = 1.0,
    loop: bool = True,
    pressure_range: tuple[float, float] | None = None,
    show_tool_path: bool = True,
    legend: bool = True,
    title: str = "wristdyn replay",
) -> Path:
    """Write one self-contained HTML file that replays a simulation, with no server and no network.

    The page holds meshcat's viewer inline and an animation of the wrist's links, the
    cylinders (extending, chambers coloured by pressure) and the tool frame, sampled
    at ``fps`` frames per second of animation; the animation time is
    (t − t[0]) / speed. meshcat's controls (top right, "Animations") pause, scrub and
    replay it.

    Args:
        result: A :class:`~wristdyn.sim.result.SimResult` (or any :class:`~wristdyn.viz.scene.MotionRecord`).
        path: Output file (``.html``); its folder must exist.
        wrist: The wrist simulated (default :func:`wristdyn.load`).
        fps: Animation frames per second [Hz], > 0.
        speed: Playback rate [-]: 1 real time, 0.1 ten times slower.
        loop: Repeat the animation forever (False: play once and go back to the start).
        pressure_range: Colour-map range [Pa] (default :func:`~wristdyn.viz.drawing.default_pressure_range`).
        show_tool_path: Draw the run's tool-point path.
        legend: Show the colour legend and the simulation time.
        title: The page's title.

    Returns:
        The path written.

    Raises:
        ParameterError: On a bad record, rate or speed.
        ImportError: If meshcat or pinocchio.visualize is missing.
    """
    page = PageOptions(fps, speed, loop, pressure_range, show_tool_path, legend, title)
    _require_meshcat()
    t, q, pressures = _record_arrays(result)
    if wrist is None:
        from ..model.wrist import load

        wrist = load()
    scene = _Scene(wrist, pressure_range=page.pressure_range)
    timeline = _timeline(t, page.fps, page.speed)
    states = [scene.frame(*_sample(t, q, pressures, tk)) for tk in timeline.times]
    tool_path = scene.tool_positions(q[:: _tool_path_stride(len(q))]) if page.show_tool_path else None
    return _write_page(path, scene, states, timeline, tool_path, page)


def _write_page(
    path: str | os.PathLike[str],
    scene: _PageScene,
    states: Sequence[_Frame],
    timeline: _Timeline,
    tool_path: np.ndarray | None,
    page: PageOptions,
) -> Path:
    """Record a scene and one animation track per moving or recoloured node; write the page.

    The commands are written objects first and the animation last (meshcat 0.3.2's
    ``static_html`` does the opposite, so its colour tracks bind to nothing).

    Args:
        path: Output ``.html`` file.
        scene: The scene, laid out for the whole replay.
        states: Its frame at each of the timeline's frames.
        timeline: When the frames are.
        tool_path: Tool-point path (N, 3) [m] in the scene root's axes (None: none).
        page: Looping, legend and title (the rates are in ``timeline``).

    Returns:
        The path written.
    """
    _require_meshcat()
    import meshcat.animation

    window = _RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    scene.load(vis)
    if tool_path is not None:
        scene.set_tool_path(vis, tool_path)
    for node, pose in states[0].poses.items():  # the scene as it is before the animation starts
        vis[node].set_transform(pose.matrix())
    for node, rgb in states[0].colors.items():
        vis[node].set_property("color", [*rgb, 1.0])
    # Tracks only for what moves (the base's visuals, for one, never do).
    moving = [n for n in states[0].poses if any(not _same_pose(st.poses[n], states[0].poses[n]) for st in states)]
    recoloured = [n for n in states[0].colors if any(st.colors[n] != states[0].colors[n] for st in states)]
    animation = meshcat.animation.Animation(default_framerate=timeline.fps)
    for frame_number, state in zip(timeline.frames, states, strict=True):
        with animation.at_frame(vis, float(frame_number)) as af:
            for node in moving:
                pose = state.poses[node]
                af[node].set_transform(pose.transform)
                if pose.scale is not None:
                    af[node].set_property("scale", "vector3", [float(v) for v in pose.scale])
            for node in recoloured:
                color = [float(c) for c in state.colors[node]]
                af[f"{node}/<object>"].set_property("material.color", "color", color)
    vis.set_animation(animation, play=True, repetitions=math.inf if page.loop else 1)

    commands = [c for c in window.commands if c["type"] != "set_animation"]
    commands += [c for c in window.commands if c["type"] == "set_animation"]
    low, high = scene.pressure_range
    text = _PAGE.format(
        csp=_CSP,
        title=_html_escape(page.title),
        legend=_legend_html(low, high) if page.legend else "",
        viewer_js=_viewer_javascript(),
        commands=",\n".join(f'    "{_pack(c)}"' for c in commands),
        t0=timeline.t0,
        speed=float(timeline.speed),
    )
    out = Path(path)
    out.write_text(text, encoding="utf-8")
    return out


def _same_pose(a: _Pose, b: _Pose) -> bool:
    if not np.allclose(a.transform, b.transform, rtol=0.0, atol=1e-12):
        return False
    if a.scale is None or b.scale is None:
        return a.scale is None and b.scale is None
    return bool(np.allclose(a.scale, b.scale, rtol=0.0, atol=1e-12))


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
