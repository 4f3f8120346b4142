"""Run every benchmark script and print their tables.

Usage: python benchmarks/run_all.py [--quick]
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ("bench_dynamics", "bench_peers", "bench_batch", "bench_simulation", "bench_sweep")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sys.path.insert(0, str(HERE))
    for name in SCRIPTS:
        module = importlib.import_module(name)
        module.main(list(argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
