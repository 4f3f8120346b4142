"""What the examples share: their output folder and the quick setting the tests use.

``WRISTDYN_EXAMPLES_OUT``: folder the examples write their files into (created); default a
fresh temporary folder, never the repository. ``WRISTDYN_EXAMPLES_QUICK=1``: shorter runs
(the test suite sets it).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

QUICK = os.environ.get("WRISTDYN_EXAMPLES_QUICK", "") not in ("", "0")
"""True when the runs are to be short (WRISTDYN_EXAMPLES_QUICK set and not 0)."""


def output_dir(name: str) -> Path:
    """The folder an example writes into: ``$WRISTDYN_EXAMPLES_OUT/<name>`` or a new temporary folder.

    Args:
        name: The example's name (a subfolder, so examples do not overwrite each other).

    Returns:
        The existing folder.
    """
    root = os.environ.get("WRISTDYN_EXAMPLES_OUT")
    out = Path(root) / name if root else Path(tempfile.mkdtemp(prefix=f"wristdyn-{name}-"))
    out.mkdir(parents=True, exist_ok=True)
    return out
