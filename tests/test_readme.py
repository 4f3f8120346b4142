"""Every ```python block of README.md runs, and prints what the README says it prints.

Blocks are grouped by the README section (## or ### heading) they sit in; the blocks of
one section run in order in one namespace, in a scratch working directory. A block opts
out only with a visible ``<!-- not-tested: reason -->`` comment on the line before its
fence; opted-out blocks are listed (and skipped with their reason) and their number is
capped by :data:`MAX_OPT_OUTS`.

Expected output: a statement followed by comment lines ``# -> text`` must print exactly
those lines, except that every number may differ from the README's by at most one unit
of the last digit the README shows (0 for integers), so a README rounded to four digits
stays true while the code keeps its behaviour and fails when a documented value changes.
"""

from __future__ import annotations

import ast
import contextlib
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parent.parent / "README.md"

MAX_OPT_OUTS = 0
"""Largest number of README python blocks allowed to opt out of execution."""

EXPECT = "# -> "
"""Prefix of a README comment line holding one line of the preceding statement's output."""

_FENCE = re.compile(r"^```\s*([\w+-]*)\s*$")
_HEADING = re.compile(r"^(#{2,3})\s+(.*\S)\s*$")
_OPT_OUT = re.compile(r"^<!--\s*not-tested:\s*(.*?)\s*-->\s*$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


@dataclass(frozen=True)
class Block:
    """One fenced python block of the README.

    Attributes:
        section: The heading of the section it sits in.
        line: README line number of its first code line (1-based).
        code: Its source.
        opt_out: The reason given in a ``<!-- not-tested: ... -->`` marker, or None.
    """

    section: str
    line: int
    code: str
    opt_out: str | None


def readme_blocks(text: str) -> list[Block]:
    """The fenced python blocks of a Markdown text, with their section and opt-out marker."""
    blocks: list[Block] = []
    section = "(top)"
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        heading = _HEADING.match(lines[i])
        fence = _FENCE.match(lines[i])
        if heading:
            section = heading.group(2)
        elif fence:
            start = i + 1
            end = start
            while end < len(lines) and not lines[end].startswith("```"):
                end += 1
            if fence.group(1).lower() in ("python", "py"):
                previous = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
                marker = _OPT_OUT.match(previous.strip())
                blocks.append(Block(section, start + 1, "\n".join(lines[start:end]), marker and marker.group(1)))
            i = end
        i += 1
    return blocks


def _expectations(code: str, statement: ast.stmt) -> list[str]:
    """The ``# -> `` lines right after a statement (its expected output lines)."""
    lines = code.splitlines()
    out: list[str] = []
    k = statement.end_lineno or statement.lineno  # 1-based: lines[k] is the line after the statement
    while k < len(lines) and lines[k].lstrip().startswith(EXPECT):
        out.append(lines[k].lstrip()[len(EXPECT) :])
        k += 1
    return out


def _tolerance(text: str) -> float:
    """One unit of the last digit a printed number shows (0 for an integer)."""
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa:
        return 0.0 if not exponent else 10.0 ** int(exponent)
    decimals = len(mantissa.split(".")[1])
    return 10.0 ** (int(exponent or 0) - decimals)


def output_matches(expected: str, actual: str) -> str | None:
    """None if ``actual`` is ``expected`` up to the last shown digit of each number, else why not."""
    exp_words = re.sub(r"\s+", "", _NUMBER.sub("#", expected))
    act_words = re.sub(r"\s+", "", _NUMBER.sub("#", actual))
    if exp_words != act_words:
        return f"text differs: expected {expected!r}, printed {actual!r}"
    for e, a in zip(_NUMBER.findall(expected), _NUMBER.findall(actual), strict=True):
        tol = _tolerance(e)
        if not math.isclose(float(a), float(e), rel_tol=0.0, abs_tol=1.0001 * tol):
            return f"{a} differs from the README's {e} by more than {tol:g}: printed {actual!r}"
    return None


BLOCKS = readme_blocks(README.read_text(encoding="utf-8"))
SECTIONS = list(dict.fromkeys(b.section for b in BLOCKS))
OPTED_OUT = [b for b in BLOCKS if b.opt_out is not None]


def test_the_readme_has_python_blocks_to_run() -> None:
    """The extractor finds the README's python blocks (the quick tour and the carrier arm at least)."""
    assert len(BLOCKS) >= 2, BLOCKS
    assert any("wristdyn.simulate(" in b.code for b in BLOCKS)
    assert any("wristdyn.mount(" in b.code for b in BLOCKS)


def test_extractor_reads_sections_markers_and_fences() -> None:
    """readme_blocks keeps python blocks only, with their section, first line and opt-out reason."""
    text = "\n".join(
        [
            "# Title",
            "## One",
            "```python",
            "x = 1",
            "```",
            "```bash",
            "make test",
            "```",
            "### Two",
            "<!-- not-tested: needs a display -->",
            "",
            "```python",
            "y = 2",
            "z = 3",
            "```",
        ]
    )
    blocks = readme_blocks(text)
    assert blocks == [Block("One", 4, "x = 1", None), Block("Two", 13, "y = 2\nz = 3", "needs a display")]


def test_output_comparison_allows_the_last_digit_only() -> None:
    """output_matches accepts a difference of one unit in the last shown digit and rejects anything more."""
    assert output_matches("[ 0.0776 -2.89 ]", "[0.0777 -2.89]") is None
    assert output_matches("[ 0.08  0.06]", "[0.08 0.06]") is None
    assert output_matches("[ 0.0776 -2.89 ]", "[0.0778 -2.89]") is not None
    assert output_matches("(6, 3)", "(6, 3)") is None
    assert output_matches("(6, 3)", "(6, 4)") is not None
    assert output_matches("29.62 kg", "29.62 N") is not None
    assert output_matches("2.0e-3", "2.1e-3") is None
    assert output_matches("2.0e-3", "2.2e-3") is not None


def test_opt_outs_are_listed_and_few() -> None:
    """Blocks that opt out say why, and there are at most MAX_OPT_OUTS of them (listed in the failure)."""
    listed = [f"README.md:{b.line} ({b.section}): {b.opt_out}" for b in OPTED_OUT]
    assert all(b.opt_out for b in OPTED_OUT), listed
    assert len(OPTED_OUT) <= MAX_OPT_OUTS, f"{len(OPTED_OUT)} README blocks opt out: {listed}"


@pytest.mark.parametrize("section", SECTIONS)
def test_readme_section_runs_and_prints_what_it_says(
    section: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each README section's python blocks run in order in one namespace and print their ``# -> `` lines."""
    monkeypatch.chdir(tmp_path)  # a snippet that writes a file writes it here
    with np.printoptions():  # snippets may set numpy's print options: restore them for the rest of the suite
        checked = _run_section(section)
    if section in {b.section for b in BLOCKS if b.opt_out is None}:
        assert checked > 0, f"section {section!r} prints nothing the README states (add '# -> ' lines)"


def _run_section(section: str) -> int:
    """Run a section's blocks statement by statement in one namespace; the number of outputs checked."""
    namespace: dict[str, object] = {"__name__": "__readme__"}
    checked = 0
    for block in (b for b in BLOCKS if b.section == section):
        if block.opt_out is not None:
            print(f"README.md:{block.line}: not tested ({block.opt_out})")
            continue
        tree = ast.parse(block.code, filename=f"README.md:{block.line}")
        stated = sum(line.lstrip().startswith(EXPECT) for line in block.code.splitlines())
        attached = sum(len(_expectations(block.code, statement)) for statement in tree.body)
        assert attached == stated, f"README.md:{block.line}: a '# -> ' line does not follow a statement directly"
        for statement in tree.body:
            expected = _expectations(block.code, statement)
            code = compile(ast.Module([statement], type_ignores=[]), f"README.md:{block.line}", "exec")
            where = f"README.md:{block.line + statement.lineno - 1}"
            if not expected:
                exec(code, namespace)
                continue
            buffer = io.StringIO()
            with contextlib.redirect_stdout(buffer):
                exec(code, namespace)
            problem = output_matches("\n".join(expected), buffer.getvalue().strip())
            assert problem is None, f"{where}: {problem}"
            checked += 1
    return checked
