"""Carrier arms from example-robot-data: where its files are, which arms wristdyn knows, loading one.

Carrier arms come from example-robot-data, by name (:data:`ARMS`, e.g. ``"ur5"``,
``"panda"``, ``"kinova"``, ``"so100"``), or from any URDF file (:func:`load_arm`).
example-robot-data 6.0.0 on PyPI ships only the data (URDFs, meshes, SRDFs) under
the cmeel prefix, ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``;
its Python loaders are a separate distribution (``example-robot-data-loaders``
5.0.0) that pins ``example-robot-data==5.0.0``. wristdyn uses the data only: it
locates the ``robots`` folder itself (:func:`example_robot_data_dir`) and keeps its
own name → URDF table for the arms it supports, so any data release whose files
keep these names works, without the loaders. An arm's own gripper is stripped from
its URDF (:data:`ArmSpec.strip_links`), the wrist replacing it.

Regenerate the example-robot-data checker verdicts (tests/data/erd_checker_verdicts.json)
with ``python -m wristdyn.carrier --verdicts > tests/data/erd_checker_verdicts.json``
(:func:`main`).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib.metadata
import json
import math
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..design.urdf_check import Finding, check_urdf, check_urdf_text
from ..errors import ArgumentTypeError, MissingDependencyError, ModelError, UnknownNameError, URDFError, WristdynError

__all__ = [
    "ARMS",
    "ArmSpec",
    "LoadedArm",
    "available_arms",
    "checker_verdicts",
    "example_robot_data_dir",
    "example_robot_data_urdfs",
    "example_robot_data_version",
    "load_arm",
    "main",
]

ERD_DISTRIBUTION = "example-robot-data"
"""The PyPI distribution that ships the example-robot-data files."""

ERD_INSTALL_HINT = (
    "install the data with `pip install example-robot-data` (6.0.0 ships them under "
    "<site-packages>/cmeel.prefix/share/example-robot-data), or point the "
    "WRISTDYN_EXAMPLE_ROBOT_DATA environment variable at a share/example-robot-data folder"
)

ERD_ENV = "WRISTDYN_EXAMPLE_ROBOT_DATA"
"""Environment variable that overrides where example-robot-data is looked for (its share/example-robot-data folder)."""


def _rx(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class ArmSpec:
    """How one example-robot-data arm carries the wrist.

    Attributes:
        name: Short name (the key of :data:`ARMS`).
        urdf: URDF path relative to example-robot-data's ``robots`` folder.
        flange: The arm's frame the wrist is mounted on by default.
        flange_rotation: Rotation of the mount face in the flange frame (3, 3): its z
            axis points out of the arm.
        flange_offset: Origin of the mount face in the flange frame (3,) [m].
        strip_links: Links removed with everything they carry (the arm's own
            gripper, replaced by the wrist).
        strip_meshes: Visual/collision meshes removed from the links that stay
            (file-name substrings: a gripper that is part of the last link's mesh).
        home: Arm joint angles (nv_arm,) [rad] of a pose with the flange pointing
            down, so that the wrist hangs as it is designed to.
        note: What was changed and why.
    """

    name: str
    urdf: str
    flange: str
    flange_rotation: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    flange_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    strip_links: tuple[str, ...] = ()
    strip_meshes: tuple[str, ...] = ()
    home: tuple[float, ...] = ()
    note: str = ""

    @property
    def flange_pose(self) -> pin.SE3:
        """Pose of the mount face in the flange frame."""
        return pin.SE3(np.array(self.flange_rotation, dtype=float), np.array(self.flange_offset, dtype=float))


def _rows(r: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple((float(a), float(b), float(c)) for a, b, c in np.round(r, 15))


_UR_HOME = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)

ARMS: dict[str, ArmSpec] = {
    spec.name: spec
    for spec in (
        ArmSpec("ur3", "ur_description/urdf/ur3_robot.urdf", "tool0", home=_UR_HOME, note="UR3 (3 kg payload)"),
        ArmSpec("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", home=_UR_HOME, note="UR5 (5 kg payload)"),
        ArmSpec("ur10", "ur_description/urdf/ur10_robot.urdf", "tool0", home=_UR_HOME, note="UR10 (10 kg payload)"),
        ArmSpec(
            "panda",
            "panda_description/urdf/panda.urdf",
            "panda_link8",
            strip_links=("panda_hand",),
            home=(0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398),
            note="Franka Panda; the hand and its two finger joints removed (the wrist replaces them)",
        ),
        ArmSpec(
            "kinova",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_6",
            flange_rotation=_rows(_rx(math.pi)),
            flange_offset=(0.0, 0.0, -0.01),
            strip_links=("j2s6s200_link_finger_1", "j2s6s200_link_finger_2"),
            strip_meshes=("hand_2finger",),
            home=(0.0, 3.1271, 2.5809, -3.1416, 0.5461, 0.0),
            note="Kinova Jaco2 j2s6s200; the fingers and the hand's mesh removed (its mass stays in link 6); "
            "the mount face is the last actuator ring, outwards along -z6",
        ),
        ArmSpec(
            "so100",
            "so_arm_description/urdf/so100.urdf",
            "gripper",
            flange_rotation=_rows(_rx(math.pi / 2)),
            flange_offset=(0.0, -0.037, 0.0),
            strip_links=("jaw",),
            strip_meshes=("Fixed_Jaw.stl",),
            home=(0.0, 1.2851, -1.1199, 1.0641, 0.0),
            note="SO-ARM100; the moving jaw and the fixed jaw's mesh removed; mount face at the roll servo, "
            "outwards along -y (a 0.6 kg hobby arm: the mounted wrist is far beyond its payload)",
        ),
        ArmSpec(
            "so101",
            "so_arm_description/urdf/so101.urdf",
            "gripper_link",
            flange_rotation=_rows(_rx(math.pi)),
            flange_offset=(0.0, 0.0, -0.036),
            strip_links=("moving_jaw_so101_v1_link",),
            strip_meshes=("wrist_roll_follower",),
            home=(0.0, -0.3211, 0.3669, 1.5249, 0.0),
            note="SO-ARM101; the moving jaw and the fixed jaw's mesh removed; mount face at the roll servo, "
            "outwards along -z",
        ),
        ArmSpec(
            "xarm7",
            "xarm_description/urdf/xarm7.urdf",
            "link_eef",
            home=(0.0, 0.0, 0.0, math.pi / 2, 0.0, math.pi / 2, 0.0),
            note="UFactory xArm7",
        ),
        ArmSpec(
            "z1",
            "z1_description/urdf/z1.urdf",
            "link06",
            flange_rotation=_rows(_ry(math.pi / 2)),
            flange_offset=(0.051, 0.0, 0.0),
            strip_links=("gripperStator",),
            home=(0.0, 1.5659, -1.4651, 1.4699, 0.0, 0.0),
            note="Unitree Z1; the gripper removed; mount face at the end of link 6, outwards along +x6",
        ),
    )
}
"""The example-robot-data arms :func:`mount` knows by name."""


# --- example-robot-data -----------------------------------------------------------------
def _robots_in(share_erd: Path) -> Path | None:
    robots = share_erd / "robots"
    return robots if robots.is_dir() else None


@functools.lru_cache(maxsize=1)
def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data.

    Looked for, in order: ``$WRISTDYN_EXAMPLE_ROBOT_DATA`` (a ``share/example-robot-data``
    folder); the files of the ``example-robot-data`` distribution
    (:mod:`importlib.metadata`); ``cmeel.prefix/share/example-robot-data`` under every
    :data:`sys.path` entry.

    Returns:
        ``.../share/example-robot-data/robots``.

    Raises:
        MissingDependencyError: If none is found (the message says how to install it).
    """
    configured = os.environ.get(ERD_ENV)
    if configured:
        found = _robots_in(Path(configured))
        if found is None:
            raise MissingDependencyError(
                ERD_DISTRIBUTION, f"{ERD_ENV}={configured!r} has no robots/ folder", ERD_INSTALL_HINT, configured
            )
        return found
    try:
        dist = importlib.metadata.distribution(ERD_DISTRIBUTION)
        files = dist.files or []
    except importlib.metadata.PackageNotFoundError:
        files = []
    for entry in files:
        parts = entry.parts
        for i in range(len(parts) - 2):
            if parts[i] == "share" and parts[i + 1] == "example-robot-data" and parts[i + 2] == "robots":
                root = Path(str(dist.locate_file(Path(*parts[: i + 2]))))
                found = _robots_in(root)
                if found is not None:
                    return found
    for entry_path in sys.path:
        found = _robots_in(Path(entry_path or ".") / "cmeel.prefix" / "share" / "example-robot-data")
        if found is not None:
            return found
    raise MissingDependencyError(ERD_DISTRIBUTION, "example-robot-data is not installed", ERD_INSTALL_HINT)


def example_robot_data_version() -> str:
    """Version of the installed example-robot-data distribution ("unknown" if it has no metadata)."""
    try:
        return importlib.metadata.version(ERD_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _package_dir() -> Path:
    """The folder ``package://example-robot-data/...`` URIs resolve against (``.../share``)."""
    return example_robot_data_dir().parent.parent


def example_robot_data_urdfs() -> list[Path]:
    """Every URDF example-robot-data ships, sorted by path."""
    return sorted(example_robot_data_dir().rglob("*.urdf"))


def available_arms() -> list[str]:
    """Names :func:`mount` accepts for an arm whose URDF is installed."""
    try:
        robots = example_robot_data_dir()
    except WristdynError:
        return []
    return sorted(name for name, spec in ARMS.items() if (robots / spec.urdf).is_file())


# --- loading an arm ----------------------------------------------------------------------
@dataclass
class LoadedArm:
    """A carrier arm's models.

    Attributes:
        model: Kinematic tree and inertias.
        visual_model: Visual geometry (None if there is none).
        collision_model: Collision geometry (None if there is none).
        name: Short name (the :data:`ARMS` key, the URDF's file stem, or the model's name).
        flange: Default mount frame.
        flange_pose: Pose of the mount face in the flange frame.
        home: Joint angles (nv,) [rad] of a viewing pose (zeros if unknown).
        source: The URDF file, if any.
        findings: :func:`~wristdyn.design.urdf_check.check_urdf` findings of the URDF as loaded
            (after stripping); kept for information, never refused (Pinocchio accepts them).
    """

    model: pin.Model
    visual_model: pin.GeometryModel | None
    collision_model: pin.GeometryModel | None
    name: str
    flange: str
    flange_pose: pin.SE3
    home: np.ndarray
    source: Path | None = None
    findings: list[Finding] = field(default_factory=list)


def _strip_urdf(text: str, links: Sequence[str], meshes: Sequence[str], source: str) -> str:
    """Remove links (with their subtrees and joints) and meshes from a URDF document."""
    if not links and not meshes:
        return text
    root = ET.fromstring(text)
    children: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(str(parent.get("link")), []).append(str(child.get("link")))
    known = {link.get("name") for link in root.findall("link")}
    removed: set[str] = set()
    stack = []
    for name in links:
        if name not in known:
            raise URDFError(source, [f"no link {name!r} to strip"])
        stack.append(name)
    while stack:
        node = stack.pop()
        if node not in removed:
            removed.add(node)
            stack.extend(children.get(node, []))
    for link in list(root.findall("link")):
        if link.get("name") in removed:
            root.remove(link)
        else:
            for tag in ("visual", "collision"):
                for el in list(link.findall(tag)):
                    mesh = el.find("geometry/mesh")
                    filename = mesh.get("filename", "") if mesh is not None else ""
                    if any(m in filename for m in meshes):
                        link.remove(el)
    for joint in list(root.findall("joint")):
        child = joint.find("child")
        if child is not None and child.get("link") in removed:
            root.remove(joint)
    for transmission in list(root.findall("transmission")):
        names = {j.get("name") for j in transmission.findall("joint")}
        if names and not names & {j.get("name") for j in root.findall("joint")}:
            root.remove(transmission)
    return ET.tostring(root, encoding="unicode")


def _models_from_urdf_text(
    text: str, package_dirs: Sequence[str], source: str, geometry: bool
) -> tuple[pin.Model, pin.GeometryModel | None, pin.GeometryModel | None]:
    try:
        model = pin.buildModelFromXML(text)
        if not geometry:
            return model, None, None
        visual = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL, package_dirs=list(package_dirs))
        collision = pin.buildGeomFromUrdfString(
            model, text, pin.GeometryType.COLLISION, package_dirs=list(package_dirs)
        )
    except (RuntimeError, ValueError) as exc:
        raise URDFError(source, [f"Pinocchio refused it: {exc}"]) from exc
    return model, visual, collision


def load_arm(
    arm: str | os.PathLike[str],
    *,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    geometry: bool = True,
) -> LoadedArm:
    """Load a carrier arm by example-robot-data name (:data:`ARMS`) or from a URDF file.

    Args:
        arm: A name such as ``"ur5"``, or a URDF path.
        package_dirs: Folders ``package://`` mesh URIs resolve against; default: the
            example-robot-data share folder (if installed), the URDF's folder and its
            parent.
        geometry: Load the visual and collision meshes (False: the kinematic tree
            only, several times faster; enough for the dynamics).

    Returns:
        The arm's models, default flange and viewing pose.

    Raises:
        UnknownNameError: If the name is unknown (the message lists the available names).
        MissingDependencyError: If example-robot-data or the arm's file in it is missing.
        ModelError: If the arm's home pose does not fit its model.
        URDFError: If the file cannot be read or Pinocchio refuses it.
    """
    if not isinstance(arm, str | os.PathLike):
        raise ArgumentTypeError("arm", arm, "an arm name (str) or a URDF path")
    text_arg = os.fspath(arm)
    if not isinstance(text_arg, str):
        raise ArgumentTypeError("arm", arm, "an arm name (str) or a URDF path (str, not bytes)")
    spec = ARMS.get(text_arg)
    path = Path(text_arg)
    if spec is None and not (path.suffix.lower() == ".urdf" or path.is_file()):
        names = available_arms()
        shown = ", ".join(names) if names else f"none (example-robot-data not found: {ERD_INSTALL_HINT})"
        raise UnknownNameError("arm", text_arg, f"give a URDF path or one of: {shown}")
    dirs: list[str] = []
    if spec is not None:
        robots = example_robot_data_dir()
        path = robots / spec.urdf
        if not path.is_file():
            raise MissingDependencyError(
                ERD_DISTRIBUTION,
                f"arm {spec.name!r}: {path} is missing from example-robot-data {example_robot_data_version()}",
                f"available: {', '.join(available_arms())}",
                str(path),
            )
    if package_dirs is not None:
        if not (isinstance(package_dirs, list | tuple) and all(isinstance(d, str | os.PathLike) for d in package_dirs)):
            raise ArgumentTypeError("package_dirs", package_dirs, "a sequence of folders (str or os.PathLike) or None")
        dirs = [os.fspath(d) for d in package_dirs]
    else:
        with contextlib.suppress(WristdynError):
            dirs.append(str(_package_dir()))
        dirs += [str(path.resolve().parent), str(path.resolve().parent.parent)]
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise URDFError(str(path), [f"cannot read the file: {exc}"]) from exc
    if spec is not None:
        text = _strip_urdf(text, spec.strip_links, spec.strip_meshes, str(path))
    model, visual, collision = _models_from_urdf_text(text, dirs, str(path), geometry)
    findings = check_urdf_text(text, source=str(path))
    if spec is not None:
        home = np.array(spec.home, dtype=float)
        if home.shape != (model.nv,):
            raise ModelError(f"arm {spec.name!r} home pose", spec.home, f"{model.nv} values (the model's nv)")
        return LoadedArm(model, visual, collision, spec.name, spec.flange, spec.flange_pose, home, path, findings)
    return LoadedArm(
        model,
        visual,
        collision,
        path.stem,
        _default_flange(model),
        pin.SE3.Identity(),
        np.zeros(model.nv),
        path,
        findings,
    )


def _default_flange(model: pin.Model) -> str:
    """A model's tool flange: ``tool0`` or ``flange`` if it has one, else the last body frame on its last joint."""
    names = [f.name for f in model.frames]
    for candidate in ("tool0", "flange"):
        if candidate in names:
            return candidate
    last = model.njoints - 1
    bodies = [f.name for f in model.frames if f.parentJoint == last and f.type == pin.FrameType.BODY]
    if bodies:
        return bodies[-1]
    return str(model.frames[len(model.frames) - 1].name)


# --- the URDF checker over example-robot-data ------------------------------------------------
def checker_verdicts() -> dict[str, Any]:
    """The URDF checker's verdict on every URDF example-robot-data ships.

    Returns:
        ``{"example_robot_data_version": ..., "regenerate": <command>, "files":
        {relative path: {"errors": n, "warnings": n, "fields": [sorted flagged fields]}}}``.
    """
    robots = example_robot_data_dir()
    files: dict[str, dict[str, Any]] = {}
    for path in example_robot_data_urdfs():
        findings = check_urdf(path)
        files[path.relative_to(robots).as_posix()] = {
            "errors": sum(f.severity == "error" for f in findings),
            "warnings": sum(f.severity == "warning" for f in findings),
            "fields": sorted({f.field for f in findings}),
        }
    return {
        "example_robot_data_version": example_robot_data_version(),
        "regenerate": "python -m wristdyn.carrier --verdicts > tests/data/erd_checker_verdicts.json",
        "files": files,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m wristdyn.carrier --verdicts`` prints the checker verdicts as JSON."""
    parser = argparse.ArgumentParser(prog="python -m wristdyn.carrier", description=__doc__.splitlines()[0])
    parser.add_argument("--verdicts", action="store_true", help="print the checker's verdicts on example-robot-data")
    parser.add_argument("--arms", action="store_true", help="list the arms mount() knows by name")
    args = parser.parse_args(argv)
    if args.verdicts:
        sys.stdout.write(json.dumps(checker_verdicts(), indent=1, sort_keys=True) + "\n")
        return 0
    if args.arms:
        for name in available_arms():
            sys.stdout.write(f"{name}: {ARMS[name].urdf} at {ARMS[name].flange} ({ARMS[name].note})\n")
        return 0
    parser.print_help()
    return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
