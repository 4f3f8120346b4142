"""The figure façade wristdyn.plotting: every figure function of wristdyn.viz, loaded lazily.

``import wristdyn.plotting`` loads no matplotlib; each name it exports is the very function of
its wristdyn.viz module, loaded on first access; ``__all__`` lists every public ``plot_*``
function of the four figure modules (and ``save_report_plots``); an unknown name is an
AttributeError.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import wristdyn.plotting as plotting

pytest.importorskip("matplotlib")

FIGURE_MODULES = ("plots", "design_plots", "linear_plots", "capability_plots")


def test_import_loads_no_matplotlib_until_a_figure_is_asked_for() -> None:
    """In a fresh interpreter: no matplotlib after the import, nor after dir(); loaded once plot_bode is accessed."""
    code = (
        "import sys, wristdyn.plotting as p\n"
        "names = dir(p)\n"
        "before = 'matplotlib' in sys.modules\n"
        "f = p.plot_bode\n"
        "from wristdyn.viz import linear_plots\n"
        "print(before, 'matplotlib' in sys.modules, f is linear_plots.plot_bode, 'plot_pole_map' in names)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["False", "True", "True", "True"]


def test_all_lists_every_figure_function_and_each_is_its_modules() -> None:
    """__all__ = the public plot_* functions of the four modules and save_report_plots, the same objects."""
    import importlib

    expected = {"save_report_plots"}
    for name in FIGURE_MODULES:
        module = importlib.import_module(f"wristdyn.viz.{name}")
        own = {n for n in module.__all__ if n.startswith("plot_")}
        expected |= own
        for n in own | ({"save_report_plots"} & set(module.__all__)):
            assert getattr(plotting, n) is getattr(module, n), n
    assert set(plotting.__all__) == expected
    assert len(plotting.__all__) == len(set(plotting.__all__))


def test_unknown_names_are_attribute_errors() -> None:
    """A name the façade does not export raises AttributeError (also the viz helpers it leaves out)."""
    for name in ("plot_everything", "workspace_grid", "_finish"):
        with pytest.raises(AttributeError):
            getattr(plotting, name)
