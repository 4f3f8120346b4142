"""Mutation testing of the physics with cosmic-ray, driven by the ``[tool.cosmic-ray]`` table of pyproject.toml.

Not a test module (pytest does not collect it). cosmic-ray mutates the source in place, so every
session runs in a copy of the committed tree (``git ls-files``) at a work directory outside the
worktree; its session databases stay there. Usage::

    python tests/cosmic_ray_sessions.py init WORKDIR      # copy the tree, create and filter the sessions
    python tests/cosmic_ray_sessions.py exec WORKDIR [SESSION ...]
    python tests/cosmic_ray_sessions.py report WORKDIR [SESSION ...]
    python tests/cosmic_ray_sessions.py rerun WORKDIR [SESSION ...]   # survivors again, with today's tests

A mutant is *killed* when the session's tests fail (or time out), *survived* when they pass.
"""

from __future__ import annotations

import ast
import os
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import tomllib

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
PYTEST = "python -m pytest -x -q -p no:cacheprovider"


def _settings() -> dict[str, Any]:
    with open(ROOT / "pyproject.toml", "rb") as f:
        settings: dict[str, Any] = tomllib.load(f)["tool"]["cosmic-ray"]
    return settings


def function_lines(module: Path, names: list[str]) -> list[str]:
    """Line ranges ``"first-last"`` of the bodies of the named functions of a module, docstrings left out.

    Args:
        module: The source file.
        names: Function (or method) names, each defined once in the file.

    Raises:
        SystemExit: If a name is not defined in the file, or more than once.
    """
    found: dict[str, list[str]] = {}
    for node in ast.walk(ast.parse(module.read_text(), str(module))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if len(body) > 1 and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                body = body[1:]  # the docstring
            found.setdefault(node.name, []).append(f"{body[0].lineno}-{node.end_lineno}")
    wrong = [name for name in names if len(found.get(name, [])) != 1]
    if wrong:
        raise SystemExit(f"{module}: {wrong} not defined exactly once")
    return [found[name][0] for name in names]


def _lines(session: dict[str, Any]) -> list[str]:
    """A session's line ranges: its ``lines``, and the bodies of its ``functions`` (:func:`function_lines`)."""
    named = function_lines(ROOT / session["module"], session["functions"]) if "functions" in session else []
    return [*session.get("lines", []), *named]


def _config(settings: dict[str, Any], session: dict[str, Any]) -> str:
    """The cosmic-ray configuration (TOML text) of one session.

    With ``nojit = true`` the session's tests run with ``NUMBA_DISABLE_JIT=1``: a mutant of a module that
    compiled code links in (the laws) would otherwise recompile the laws and the compiled engine for every
    mutant; as plain Python the same source runs at once (``make nojit`` checks it runs the same).
    """
    import toml  # type: ignore[import-untyped]  # installed with cosmic-ray

    tests = session.get("tests", settings["hydraulics-tests"])
    prefix = "env NUMBA_DISABLE_JIT=1 " if session.get("nojit", False) else ""
    config = {
        "module-path": session["module"],
        "timeout": 300.0,
        "excluded-modules": [],
        "test-command": f"{prefix}{PYTEST} {tests}",
        "distributor": {"name": "local"},
        "filters": {
            "operators-filter": {"exclude-operators": settings["exclude-operators"]},
            "line-filter": {"lines": {session["module"]: _lines(session)}},
        },
    }
    return str(toml.dumps({"cosmic-ray": config}))


def _run(args: list[str], cwd: Path) -> None:
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    subprocess.run(args, cwd=cwd, env=env, check=True)


def _sample(database: Path, stride: int) -> None:
    """Skip all but every stride-th pending mutant (in the database's order: file position, then operator)."""
    from cosmic_ray.work_db import WorkDB, use_db  # type: ignore[import-untyped]
    from cosmic_ray.work_item import WorkerOutcome, WorkResult  # type: ignore[import-untyped]

    if stride <= 1:
        return
    with use_db(str(database), WorkDB.Mode.open) as db:
        items = sorted(db.pending_work_items, key=lambda w: (w.mutations[0].start_pos, w.mutations[0].operator_name))
        dropped = [w.job_id for k, w in enumerate(items) if k % stride]
        if dropped:
            db.set_multiple_results(
                dropped, WorkResult(output=f"sampled out (stride {stride})", worker_outcome=WorkerOutcome.SKIPPED)
            )


def _copy_tree(workdir: Path) -> None:
    """Copy the worktree's tracked files (as they are on disk) to workdir."""
    workdir.mkdir(parents=True, exist_ok=True)
    copy = f"git ls-files -z | tar -cf - --null -T - | tar -xf - -C {shlex.quote(str(workdir))}"
    subprocess.run(copy, shell=True, cwd=ROOT, check=True)


def init(workdir: Path, names: list[str]) -> None:
    """Copy the committed tree to workdir and create each session's filtered, sampled database."""
    _copy_tree(workdir)
    settings = _settings()
    (workdir / "cr").mkdir(exist_ok=True)
    for name in names:
        session = settings["sessions"][name]
        cfg, db = workdir / "cr" / f"{name}.toml", workdir / "cr" / f"{name}.sqlite"
        cfg.write_text(_config(settings, session))
        db.unlink(missing_ok=True)
        _run([str(BIN / "cosmic-ray"), "init", str(cfg), str(db)], workdir)
        _run([str(BIN / "cr-filter-operators"), str(db), str(cfg)], workdir)
        _run([str(BIN / "cr-filter-lines"), "--config", str(cfg), str(db)], workdir)
        _sample(db, int(session.get("stride", 1)))


def execute(workdir: Path, names: list[str]) -> None:
    """Run each session's pending mutants (the source is restored after every mutant)."""
    for name in names:
        cfg, db = workdir / "cr" / f"{name}.toml", workdir / "cr" / f"{name}.sqlite"
        _run([str(BIN / "cosmic-ray"), "exec", str(cfg), str(db)], workdir)


def rerun(workdir: Path, names: list[str]) -> None:
    """Run each session's surviving mutants again against the worktree's current tests and settings.

    The tree is copied afresh (the mutated modules must be unchanged since ``init``: the databases
    hold source positions), the configurations are rewritten from pyproject.toml, the survivors'
    results are dropped (so they are pending) and the sessions are executed.
    """
    from cosmic_ray.work_db import WorkDB, WorkResultStorage, use_db
    from cosmic_ray.work_item import TestOutcome

    _copy_tree(workdir)
    settings = _settings()
    for name in names:
        (workdir / "cr" / f"{name}.toml").write_text(_config(settings, settings["sessions"][name]))
        with use_db(str(workdir / "cr" / f"{name}.sqlite"), WorkDB.Mode.open) as db:
            survived = [w.job_id for w, r in db.completed_work_items if r.test_outcome == TestOutcome.SURVIVED]
            with db._session_maker.begin() as session:
                session.query(WorkResultStorage).filter(WorkResultStorage.job_id.in_(survived)).delete()
    execute(workdir, names)


def report(workdir: Path, names: list[str]) -> None:
    """Print killed / total per session and the diff of every surviving mutant."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome

    for name in names:
        with use_db(str(workdir / "cr" / f"{name}.sqlite"), WorkDB.Mode.open) as db:
            done = [(w, r) for w, r in db.completed_work_items if r.worker_outcome != WorkerOutcome.SKIPPED]
            survived = [(w, r) for w, r in done if r.test_outcome == TestOutcome.SURVIVED]
            pending = sum(1 for _ in db.pending_work_items)
            print(f"{name}: killed {len(done) - len(survived)} / {len(done)} ({pending} pending)")
            for w, r in survived:
                m = w.mutations[0]
                print(f"  SURVIVED {w.job_id} {m.module_path}:{m.start_pos[0]} {m.operator_name} #{m.occurrence}")
                print("    " + (r.diff or "").strip().replace("\n", "\n    "))


def main(argv: list[str]) -> None:
    """Command line: init | exec | rerun | report WORKDIR [SESSION ...]."""
    if len(argv) < 2 or argv[0] not in ("init", "exec", "rerun", "report"):
        raise SystemExit(__doc__)
    workdir = Path(argv[1]).resolve()
    if workdir == ROOT or ROOT in workdir.parents:
        raise SystemExit("WORKDIR must be outside the worktree: cosmic-ray mutates files in place")
    names = argv[2:] or list(_settings()["sessions"])
    {"init": init, "exec": execute, "rerun": rerun, "report": report}[argv[0]](workdir, names)


if __name__ == "__main__":
    main(sys.argv[1:])
