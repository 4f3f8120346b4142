"""Visual inspection (wristdyn.viz): offline HTML replays, headless screenshots, the live viewer."""

from __future__ import annotations

import base64
import os
import re
import types
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.viz import (
    CHAMBER_KEYS,
    PRESSURE_COLOR_STOPS,
    BrowserNotFoundError,
    PageOptions,
    WristViewer,
    cylinder_placements,
    default_pressure_range,
    export_html,
    find_chromium,
    pressure_color,
    render_png,
    workspace_sweep,
)

pytest.importorskip("meshcat", reason="meshcat is not installed (pip install meshcat)")
pytest.importorskip("pinocchio.visualize", reason="pinocchio.visualize is not installed (pip install pin)")
Image = pytest.importorskip("PIL.Image", reason="Pillow is not installed (pip install pillow)")

SIZE = (800, 600)
STEEL = (0.62, 0.64, 0.68)
MOTOR = (0.85, 0.45, 0.10)
SENSOR = (0.15, 0.35, 0.75)


# --- helpers ---------------------------------------------------------------------
def _hsv_of(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """RGB in [0, 1] and its hue [deg], saturation and value, per pixel."""
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    delta = np.maximum(mx - mn, 1e-9)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    hue = np.where(mx == r, ((g - b) / delta) % 6.0, np.where(mx == g, (b - r) / delta + 2.0, (r - g) / delta + 4.0))
    return rgb, 60.0 * hue, (mx - mn) / np.maximum(mx, 1e-9), mx


def _hsv(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """RGB in [0, 1] and hue [deg], saturation, value of a PNG's pixels."""
    return _hsv_of(np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0)


def _hue(rgb: tuple[float, float, float]) -> float:
    """Hue [deg] of an RGB colour."""
    return float(_hsv_of(np.array([[rgb]], dtype=float))[1][0, 0])


def _central(a: np.ndarray) -> np.ndarray:
    """The central region where the wrist must be drawn (clear of the legend and meshcat's controls)."""
    h, w = a.shape[:2]
    return a[int(0.14 * h) : int(0.92 * h), int(0.28 * w) : int(0.75 * w)]


def _colour_classes(path: Path) -> dict[str, int]:
    """Pixel counts of the wrist's colours and of the background, in the central region."""
    _, h, s, v = (_central(x) for x in _hsv(path))
    return {
        "steel": int(((s < 0.15) & (v > 0.25) & (v < 0.85)).sum()),
        "motor": int(((abs(h - _hue(MOTOR)) < 8.0) & (s > 0.6) & (v > 0.3)).sum()),
        "sensor": int(((abs(h - _hue(SENSOR)) < 7.0) & (s > 0.5) & (v > 0.3)).sum()),
        "background": int(((v > 0.9) & (s < 0.08)).sum()),
    }


def _pressure_pixels(path: Path, pressure: float) -> int:
    """Pixels (central region) with the hue and saturation of a chamber colour at a pressure."""
    low, high = default_pressure_range()
    target = pressure_color(pressure, low, high)
    _, h, s, v = (_central(x) for x in _hsv(path))
    dh = np.minimum(abs(h - _hue(target)), 360.0 - abs(h - _hue(target)))
    return int(((dh < 6.0) & (s > 0.6) & (v > 0.3)).sum())


def _commands(html: str) -> list[dict]:
    """The meshcat commands embedded in an exported page, in page order."""
    import umsgpack

    block = html[html.index("var commands = [") : html.index("];", html.index("var commands = ["))]
    return [umsgpack.unpackb(base64.b64decode(b64)) for b64 in re.findall(r'"([A-Za-z0-9+/=]{8,})"', block)]


# --- fixtures --------------------------------------------------------------------
@pytest.fixture(scope="module")
def chromium() -> str:
    """The Chromium executable (skip with the install command if there is none; fail in CI, where it must run)."""
    try:
        return find_chromium()
    except BrowserNotFoundError as exc:
        if os.environ.get("WRISTDYN_REQUIRE_BROWSER"):
            pytest.fail(f"WRISTDYN_REQUIRE_BROWSER is set but Chromium is missing: {exc}")
        pytest.skip(f"headless Chromium is not installed (apt-get install chromium): {exc}")


@pytest.fixture(scope="module")
def sim_result(wrist: wristdyn.Wrist) -> wristdyn.SimResult:
    """A real 0.2 s open-loop run: pitch and swing valves opened, the wrist moves ~0.3 rad."""
    return wristdyn.simulate(
        wrist,
        lambda t: np.zeros(3),
        0.2,
        valve_commands=lambda t: np.array([0.4, -0.4, 0.5]),
        sample_rate=200.0,
    )


@pytest.fixture(scope="module")
def sim_html(sim_result: wristdyn.SimResult, wrist: wristdyn.Wrist, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The real run exported to HTML."""
    return export_html(sim_result, tmp_path_factory.mktemp("html") / "sim.html", wrist)


@pytest.fixture(scope="module")
def sim_shots(sim_html: Path, chromium: str) -> dict[float, Path]:
    """Screenshots of the real run's replay at its start and end."""
    return {t: render_png(sim_html, sim_html.with_name(f"sim_{t}.png"), time=t, size=SIZE) for t in (0.0, 0.2)}


@pytest.fixture(scope="module")
def pressurising_html(wrist: wristdyn.Wrist, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A synthetic record: the wrist holds still while every chamber goes from tank to supply pressure."""
    low, high = default_pressure_range()
    t = np.linspace(0.0, 1.0, 51)
    q = np.tile([0.2, -0.15, 0.3], (len(t), 1))
    pressures = {key: low + (high - low) * t for keys in CHAMBER_KEYS.values() for key in keys}
    record = types.SimpleNamespace(t=t, q=q, pressures=pressures)
    return export_html(record, tmp_path_factory.mktemp("html") / "pressurising.html", wrist, fps=25)


# --- the exported page -------------------------------------------------------------
def test_html_has_no_external_urls(sim_html: Path) -> None:
    """The exported page is self-contained: no http(s) URL at all, no remote src/href, network forbidden by CSP."""
    text = sim_html.read_text(encoding="utf-8")
    assert not re.findall(r"https?://", text, re.IGNORECASE), "the page names an http(s) URL"
    assert not re.findall(r"""(?:src|href)\s*=\s*["']?\s*(?://|[a-z][a-z0-9+.-]*:)(?!data:)""", text, re.IGNORECASE)
    for m in re.finditer(r"wss?://", text):  # meshcat's viewer.connect() default, never called here
        assert text[m.end() : m.end() + 16] == "${location.host}", text[m.start() - 40 : m.end() + 40]
    assert "connect-src 'none'" in text and "default-src 'none'" in text
    assert "MeshCat.Viewer" in text and "viewer.connect(" not in text.split("MeshCat.Viewer(", 1)[1]
    assert sim_html.stat().st_size > 500_000  # the viewer's JavaScript is inline


def test_page_options_refuse_unknown_names_and_bad_rates() -> None:
    """PageOptions.from_settings names an unknown keyword; fps and speed must be finite and > 0; defaults apply."""
    from wristdyn.errors import ParameterError, UnknownNameError

    with pytest.raises(UnknownNameError, match="page option 'frames'"):
        PageOptions.from_settings({"frames": 10})
    for bad in ({"fps": 0.0}, {"fps": float("nan")}, {"speed": -1.0}, {"speed": float("inf")}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            PageOptions.from_settings(bad)
    options = PageOptions.from_settings({"fps": 12.0}, title="other")
    assert (options.fps, options.speed, options.title, options.loop) == (12.0, 1.0, "other", True)


def test_html_objects_before_animation(sim_html: Path) -> None:
    """Every object is created before the one animation command, which is last and animates colour on real meshes."""
    commands = _commands(sim_html.read_text(encoding="utf-8"))
    kinds = [c["type"] for c in commands]
    assert kinds.count("set_animation") == 1 and kinds[-1] == "set_animation"
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert len(objects) >= 27 + 2 * 6  # the URDF's visuals and six parts per cylinder
    clips = commands[-1]["animations"]
    colour_paths = []
    for clip in clips:
        path = clip["path"]
        names = {track["name"] for track in clip["clip"]["tracks"]}
        if path.endswith("/<object>"):
            assert path.removesuffix("/<object>") in objects, path  # the mesh exists when the clip binds
            if ".material.color" in names:
                colour_paths.append(path)
        else:
            assert any(o == path or o.startswith(path + "/") for o in objects), path
    assert len(colour_paths) == 4  # chambers A and B of both cylinders
    assert all(len(clip["clip"]["tracks"][0]["keys"]) >= 7 for clip in clips)  # 0.2 s at 30 fps


# --- headless rendering ------------------------------------------------------------
def test_render_shows_wrist_colours(sim_shots: dict[float, Path]) -> None:
    """The replay screenshot shows steel, motor orange and sensor blue in its centre, well framed on a light ground."""
    png = sim_shots[0.0]
    assert Image.open(png).size == SIZE
    counts = _colour_classes(png)
    assert counts["steel"] > 15_000, counts
    assert counts["motor"] > 1_500, counts
    assert counts["sensor"] > 50, counts
    assert counts["background"] > 50_000, counts  # the wrist does not fill the frame: it is all in view
    _, _, s, v = _hsv(png)
    drawn = ~((v > 0.9) & (s < 0.08))
    drawn[:30, int(0.6 * SIZE[0]) :] = False  # meshcat's "Open Controls" bar
    drawn[:90, : int(0.27 * SIZE[0])] = False  # the legend
    ys, xs = np.nonzero(drawn)
    assert 0.35 * SIZE[0] < xs.mean() < 0.65 * SIZE[0] and 0.3 * SIZE[1] < ys.mean() < 0.7 * SIZE[1]
    assert ys.min() > 0.05 * SIZE[1] and ys.max() < 0.95 * SIZE[1]  # framed: not cut at the top or bottom


def test_pose_changes_between_animation_times(sim_shots: dict[float, Path]) -> None:
    """Two animation times of the real run give noticeably different pictures of the wrist."""
    a = _central(np.asarray(Image.open(sim_shots[0.0]).convert("RGB"), dtype=float))
    b = _central(np.asarray(Image.open(sim_shots[0.2]).convert("RGB"), dtype=float))
    changed = np.abs(a - b).max(axis=-1) > 40.0
    assert changed.mean() > 0.02, changed.mean()


def test_cylinder_colour_follows_pressure(pressurising_html: Path, chromium: str) -> None:
    """Chamber colours are animated: tank-pressure colour at the start, supply-pressure colour at the end."""
    low, high = default_pressure_range()
    start = render_png(pressurising_html, pressurising_html.with_name("p0.png"), time=0.0, size=SIZE)
    end = render_png(pressurising_html, pressurising_html.with_name("p1.png"), time=1.0, size=SIZE)
    start_low, start_high = _pressure_pixels(start, low), _pressure_pixels(start, high)
    end_low, end_high = _pressure_pixels(end, low), _pressure_pixels(end, high)
    # (a few "high" pixels at the start are the tool triad's red x axis)
    assert start_low > 1_500 and end_high > 1_500, (start_low, end_high)
    assert end_low < 0.05 * start_low and start_high < 0.2 * end_high, (start_high, end_low)
    # The pose is the same: only the chambers changed.
    a = np.asarray(Image.open(start).convert("RGB"), dtype=float)
    b = np.asarray(Image.open(end).convert("RGB"), dtype=float)
    steel_a, steel_b = _colour_classes(start)["steel"], _colour_classes(end)["steel"]
    assert abs(steel_a - steel_b) < 0.05 * steel_a
    assert (np.abs(a - b).max(axis=-1) > 40.0).mean() < 0.05


def test_missing_chromium_names_the_install(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Without Chromium, render_png raises BrowserNotFoundError telling how to install it."""
    monkeypatch.delenv("WRISTDYN_CHROMIUM", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    page = tmp_path / "page.html"
    page.write_text("<html><body></body></html>")
    with pytest.raises(BrowserNotFoundError, match="apt-get install chromium"):
        render_png(page, tmp_path / "out.png")


# --- the live viewer ---------------------------------------------------------------
def test_live_viewer_draws_and_close_stops_server(
    wrist: wristdyn.Wrist, chromium: str, sim_result: wristdyn.SimResult, tmp_path: Path
) -> None:
    """A live viewer serves the wrist (seen in a screenshot of its URL); close() ends the server process it started."""
    with WristViewer(wrist) as viewer:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", viewer.url), viewer.url
        proc = viewer.server_process
        assert proc is not None and proc.poll() is None
        viewer.play(sim_result, speed=4.0)  # 0.05 s of streaming
        q = viewer.sweep(0.3, realtime=False)
        assert np.all(q[:, :2] >= wrist.lower_limits[:2]) and np.all(q[:, :2] <= wrist.upper_limits[:2])
        low, high = viewer.pressure_range
        viewer.display([0.3, -0.2, 0.4], {"pitch_a": high, "pitch_b": low, "swing_a": low, "swing_b": high})
        png = render_png(viewer.url, tmp_path / "live.png", size=SIZE)
        counts = _colour_classes(png)
        assert counts["steel"] > 15_000 and counts["motor"] > 1_500 and counts["sensor"] > 50, counts
        assert _pressure_pixels(png, high) > 300 and _pressure_pixels(png, low) > 300
        with WristViewer(wrist, zmq_url=viewer.meshcat.window.zmq_url) as second:  # a client of the same server
            assert second.server_process is None and second.url == viewer.url
            second.display(np.zeros(3))
        assert proc.poll() is None  # closing a client leaves the server running
    assert viewer.closed
    assert proc.poll() is not None
    with pytest.raises(ProcessLookupError):
        os.kill(proc.pid, 0)


# --- geometry --------------------------------------------------------------------
def test_rod_end_at_rod_pivot(wrist: wristdyn.Wrist, actuator_samples) -> None:
    """For random strokes the drawn rod ends exactly at the rod pivot; the barrel lies on the augmented model's axis."""
    import pinocchio as pin

    bodies = wrist.cylinder_bodies
    assert bodies is not None
    data = bodies.model.createData()
    for s, _, _ in actuator_samples():
        q = wrist.joint_from_actuator(s)
        placements = cylinder_placements(wrist, q)
        y, _, _ = bodies.coordinates(s)
        pin.framesForwardKinematics(bodies.model, data, y)
        for k, (name, base, rod) in enumerate((("pitch", "O1", "O3"), ("swing", "O5", "O6"))):
            p = placements[name]
            assert p.stroke == pytest.approx(s[k], abs=1e-9)
            np.testing.assert_allclose(p.barrel[:3, 3], wrist.frame_position(base, q), atol=1e-12)
            np.testing.assert_allclose(p.rod_end, wrist.frame_position(rod, q), atol=1e-12)
            rod_far_end = p.part_in_base("rod") @ np.array([0.0, 0.5 * p.lengths["rod"], 0.0, 1.0])
            np.testing.assert_allclose(rod_far_end[:3], wrist.frame_position(rod, q), atol=1e-12)
            for part in ("chamber_a", "chamber_b"):  # unit-height geometry scaled to the chamber
                ends = p.part_in_base(part) @ np.array([[0.0, -0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]]).T
                assert np.linalg.norm(ends[:3, 1] - ends[:3, 0]) == pytest.approx(p.lengths[part], rel=1e-12)
            barrel = data.oMf[bodies.model.getFrameId(f"{name}_barrel_body", pin.FrameType.BODY)]
            np.testing.assert_allclose(p.barrel[:3, 0], barrel.rotation[:, 0], atol=1e-9)
            np.testing.assert_allclose(p.barrel[:3, :3].T @ p.barrel[:3, :3], np.eye(3), atol=1e-12)
            rod_end = data.oMf[bodies.model.getFrameId(f"{name}_rod_end", pin.FrameType.BODY)].translation
            np.testing.assert_allclose(p.rod_end, rod_end, atol=1e-9)


def test_pressure_colour_map() -> None:
    """The colour map runs from the first stop at low pressure to the last at high, clipped outside."""
    low, high = default_pressure_range()
    assert low < high
    assert pressure_color(low, low, high) == pytest.approx(PRESSURE_COLOR_STOPS[0][1])
    assert pressure_color(high, low, high) == pytest.approx(PRESSURE_COLOR_STOPS[-1][1])
    assert pressure_color(low - 1e6, low, high) == pytest.approx(PRESSURE_COLOR_STOPS[0][1])
    assert pressure_color(2 * high, low, high) == pytest.approx(PRESSURE_COLOR_STOPS[-1][1])
    reds = [pressure_color(p, low, high)[0] for p in np.linspace(low, high, 11)]
    assert np.all(np.diff(reds) > 0.0)
    with pytest.raises(wristdyn.ParameterError):
        pressure_color(1e6, high, low)


def test_workspace_sweep_stays_in_limits(wrist: wristdyn.Wrist) -> None:
    """The scripted sweep covers most of the pitch and swing ranges without leaving them."""
    t, q = workspace_sweep(wrist, 4.0, fps=30.0, margin=0.05)
    assert t[0] == 0.0 and t[-1] == pytest.approx(4.0) and q.shape == (len(t), 3)
    lo, hi = wrist.lower_limits[:2], wrist.upper_limits[:2]
    assert np.all(q[:, :2] >= lo + 0.05 - 1e-12) and np.all(q[:, :2] <= hi - 0.05 + 1e-12)
    assert np.all(np.ptp(q[:, :2], axis=0) > 0.8 * (hi - lo - 0.1))
    assert np.ptp(q[:, 2]) == pytest.approx(2.0 * np.pi)
