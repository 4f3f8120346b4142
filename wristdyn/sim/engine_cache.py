"""The keyed numba cache of the compiled engine's modules (:func:`cache_key`, :func:`cache_directory`).

numba keys a function's disk cache on its own file only, but the machine code of the engine's modules
(:mod:`wristdyn.sim.mechanics`, :mod:`wristdyn.sim.rhs`, :mod:`wristdyn.sim.integrators`, :mod:`wristdyn.sim.loop`,
:mod:`wristdyn.sim.entries`) holds what they call from each other and from other modules
(:mod:`wristdyn.linkage.compiled_linkage`'s linkage law, :mod:`wristdyn.model.compiled_dynamics`'s kinematics, the
circuit, the state layout of :mod:`wristdyn.state`, the packed layout of :mod:`wristdyn.sim.packing`). So all of them
cache in one directory named after a hash of all those sources and values: a change to any of them compiles
afresh instead of loading stale code. The decorators :data:`_jit` and :data:`_flat` cache there.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import state as _state_module
from .._cache import cached_njit, numba_cache_directory
from ..hydraulics import circuit as _circuit_module
from ..hydraulics import circuit_jacobian as _circuit_jacobian_module
from ..hydraulics import equilibrium as _equilibrium_module
from ..hydraulics import law_derivatives as _law_derivatives_module
from ..hydraulics import laws
from ..hydraulics import layout as _layout_module
from ..linkage import compiled_linkage as _kernels_module
from ..model import compiled_dynamics as fast
from . import plant

ENGINE_MODULES = (
    "packing",
    "mechanics",
    "base_motion",
    "run_data",
    "rhs",
    "integrators",
    "rosenbrock",
    "loop",
    "entries",
)
"""The modules of wristdyn.sim whose compiled code (or frozen constants) share this cache (read, not imported)."""
CACHE_DEPENDENCIES: tuple[Path, ...] = (
    Path(_kernels_module.__file__),
    Path(fast.__file__),
    Path(laws.__file__),
    Path(_layout_module.__file__),
    Path(_circuit_module.__file__),
    Path(_circuit_jacobian_module.__file__),
    Path(_law_derivatives_module.__file__),
    Path(_equilibrium_module.__file__),
    Path(_state_module.__file__),
    Path(__file__).with_name("linear_algebra.py"),
    *(Path(__file__).with_name(f"{name}.py") for name in ENGINE_MODULES),
)
"""Sources whose compiled functions or frozen constants the engine's compiled code uses: the other modules'
functions linked into its cache, the state schema's and the packed layout's constants compiled in, and the
engine's own modules (each links the others' functions; numba would key each on its own file only)."""
_PLANT_CONSTANTS = ("PENETRATION_MARGIN",)
"""Globals of :mod:`wristdyn.sim.plant` that compiled code here reads (numba freezes their values)."""
_STATE_CONSTANTS = tuple(sorted(name for name in vars(_state_module) if name.isupper()))
"""Every constant of :mod:`wristdyn.state` (the layout compiled code reads; numba freezes their values)."""


def cache_key(sources: Sequence[Path] = CACHE_DEPENDENCIES) -> str:
    """A hash of everything the engine's cached machine code depends on (all its modules' sources included).

    Args:
        sources: The dependency sources (default :data:`CACHE_DEPENDENCIES`); their bytes
            are hashed together with the values of the plant and state constants compiled code reads.

    Returns:
        16 hexadecimal digits of a SHA-256.
    """
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.name.encode())
        digest.update(Path(path).read_bytes())
    digest.update(repr([(name, getattr(plant, name)) for name in _PLANT_CONSTANTS]).encode())
    values = [getattr(_state_module, name) for name in _STATE_CONSTANTS]
    listed = [value.tolist() if isinstance(value, np.ndarray) else value for value in values]
    digest.update(repr(list(zip(_STATE_CONSTANTS, listed, strict=True))).encode())
    return digest.hexdigest()[:16]


def cache_directory() -> Path:
    """The directory of the engine's numba cache: ``wristdyn-compiled-<cache_key()>`` in wristdyn's numba cache.

    That is under $NUMBA_CACHE_DIR where it is set, else under wristdyn's generated-files directory
    (:func:`wristdyn._cache.numba_cache_directory`).
    """
    return numba_cache_directory(_CACHE_NAME)


_CACHE_NAME = f"wristdyn-compiled-{cache_key()}"


_jit = cached_njit(_CACHE_NAME)
"""Inner functions that allocate: compiled for the types of their first (compiled) caller, cached on disk."""
_NO_RUNTIME: dict[str, Any] = {"_nrt": False}
_flat = cached_njit(_CACHE_NAME, **_NO_RUNTIME)
"""Inner functions that allocate nothing: without numba's reference counting. A call that passes
arrays otherwise increfs and decrefs every array it uses, at both ends (tens of arrays here,
more than the arithmetic of a small function); the caller keeps them alive."""
