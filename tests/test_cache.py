"""Where wristdyn's numba caches go: never beside the sources (site-packages in an installed copy)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import wristdyn

_PROBE = """
import json, sys
from numba.core.registry import CPUDispatcher
import wristdyn.sim.compiled, wristdyn.model.compiled_dynamics, wristdyn.linkage.compiled_linkage
from wristdyn.hydraulics import laws
paths = {}
for module in (wristdyn.sim.compiled, wristdyn.model.compiled_dynamics, wristdyn.linkage.compiled_linkage, laws):
    for name, value in vars(module).items():
        cache = getattr(value, "_cache", None)
        own = isinstance(value, CPUDispatcher) and value.__module__ == module.__name__
        if own and type(cache).__name__ == "FunctionCache":
            paths[module.__name__ + "." + name] = str(cache.cache_path)
json.dump(paths, sys.stdout)
"""


def test_numba_caches_go_to_the_generated_directory_not_the_package(tmp_path: Path) -> None:
    """Without $NUMBA_CACHE_DIR every cached njit function of wristdyn caches under <generated>/numba.

    numba's default is a __pycache__ beside the source file, which in an installed copy is
    site-packages; wristdyn writes nothing there. The probe runs in a fresh process with
    NUMBA_CACHE_DIR unset and WRISTDYN_GENERATED_DIR pointing at a temporary folder.
    """
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["WRISTDYN_GENERATED_DIR"] = str(tmp_path)
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True, timeout=300
    ).stdout
    paths = {name: Path(p).resolve() for name, p in json.loads(out).items()}
    package = Path(wristdyn.__file__).resolve().parent
    assert len(paths) >= 20, sorted(paths)  # the laws, the kernels and the compiled engine's helpers
    assert any(name.startswith("wristdyn.hydraulics.laws.") for name in paths)
    for name, path in paths.items():
        assert not path.is_relative_to(package), f"{name} caches in {path}"
        assert path.is_relative_to((tmp_path / "numba").resolve()), f"{name} caches in {path}"
