"""Every command-line and Python block of README.md runs as written, in an empty folder.

The blocks are found in the README itself (fenced ``bash``, ``sh``, ``shell``, ``console``
and ``python`` blocks), so a block added, edited or broken there is tested here without
touching this file. A block preceded by ``<!-- skip-test: REASON -->`` is not run (the two
set-up commands, which build a fresh virtual environment: this test runs in the installed
one). Each block runs on its own in a new temporary folder, as a reader pasting it would,
with the folder of ``sys.executable`` (where ``pip install`` put ``python`` and
``dmp-lwppr``) first on ``PATH``: shell blocks with ``bash -e -o pipefail`` (any failing
command fails the block), Python blocks with that interpreter. The one change made to a
block: the main job, ``dmp-lwppr demo``, runs with ``--balls 1``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BIN = Path(sys.executable).parent

#: Fence info strings that are run, and how.
LANGUAGES = {"bash": "shell", "sh": "shell", "shell": "shell", "console": "console",
             "python": "python", "py": "python"}  # fmt: skip

#: Balls the main job hits in this test (the README's block says how many it hits for real).
TEST_BALLS = 1

_FENCE = re.compile(r"^(?P<indent>[ \t]*)```[ \t]*(?P<info>[^\n`]*)\n(?P<body>.*?)^(?P=indent)```[ \t]*$",
                    re.M | re.S)  # fmt: skip
_SKIP = re.compile(r"<!--\s*skip-test\b:?(?P<reason>(?:(?!-->).)*)-->\s*\Z", re.S)
_DEMO = re.compile(r"\bdmp-lwppr\s+demo\b")


@dataclass(frozen=True)
class Block:
    """One fenced code block: its language, code, first line number and skip reason."""

    lang: str
    code: str
    line: int
    skip: str | None


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a markdown text, in order (every language)."""
    out, last = [], 0
    for m in _FENCE.finditer(text):
        before = text[last : m.start()]
        skip = _SKIP.search(before)
        lang = m["info"].strip().split(" ")[0].lower() if m["info"].strip() else ""
        out.append(Block(lang=lang, code=textwrap.dedent(m["body"]),
                         line=text.count("\n", 0, m.start()) + 1,
                         skip=None if skip is None else skip["reason"].strip()))  # fmt: skip
        last = m.end()
    return out


def shell_script(block: Block) -> str:
    """The commands of a shell block (a ``console`` block: its ``$ `` lines), with the
    main job shortened to :data:`TEST_BALLS` balls."""
    lines = block.code.splitlines()
    if LANGUAGES[block.lang] == "console":
        lines = [ln.strip()[2:] for ln in lines if ln.strip().startswith("$ ")]
    return "\n".join(shorten_main_job(ln) for ln in lines) + "\n"


def shorten_main_job(line: str) -> str:
    """``dmp-lwppr demo ... --balls N`` -> ``--balls 1`` (added if the line has none)."""
    m = _DEMO.search(line)
    if m is None:
        return line
    if re.search(r"--balls[ =]\d+", line):
        return re.sub(r"--balls[ =]\d+", f"--balls {TEST_BALLS}", line)
    return line[: m.end()] + f" --balls {TEST_BALLS}" + line[m.end() :]


README_BLOCKS = [b for b in blocks(README.read_text(encoding="utf-8")) if b.lang in LANGUAGES]
RUN = [b for b in README_BLOCKS if b.skip is None]


def run_block(block: Block, folder: Path) -> subprocess.CompletedProcess:
    """Run ``block`` with ``folder`` as working directory (the script is kept beside it,
    so the folder starts empty)."""
    env = dict(os.environ)
    env["PATH"] = str(BIN) + os.pathsep + env.get("PATH", "")
    env.setdefault("MUJOCO_GL", "egl")
    kind = LANGUAGES[block.lang]
    if kind == "python":
        script = folder.parent / "readme_block.py"
        script.write_text(block.code, encoding="utf-8")
        argv = [sys.executable, str(script)]
    else:
        script = folder.parent / "readme_block.sh"
        script.write_text(shell_script(block), encoding="utf-8")
        argv = ["bash", "-e", "-o", "pipefail", str(script)]
    return subprocess.run(argv, cwd=folder, env=env, capture_output=True, text=True,
                          timeout=600)  # fmt: skip


@pytest.mark.parametrize("block", RUN, ids=[f"{b.lang}-line{b.line}" for b in RUN])
def test_readme_block_runs_as_written(block, tmp_path):
    if LANGUAGES[block.lang] != "python" and not (BIN / "dmp-lwppr").exists():
        pytest.fail(f"no dmp-lwppr next to {sys.executable}: install the package (pip install .)")
    folder = tmp_path / "fresh"
    folder.mkdir()
    res = run_block(block, folder)
    report = (
        f"README.md line {block.line} ({block.lang}):\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    )
    assert res.returncode == 0, report
    assert "Traceback" not in res.stderr, report


def test_readme_has_the_blocks_this_test_runs():
    langs = {LANGUAGES[b.lang] for b in RUN}
    assert {"python", "shell"} <= langs
    # the command-line block starts from the shipped example and ends with the main job
    cli = [b for b in RUN if "dmp-lwppr record" in b.code]
    assert cli and "python -m dmp_lwppr.data swing.csv" in cli[0].code
    assert any(_DEMO.search(b.code) for b in RUN)
    # a skipped block says why; the set-up commands are the ones skipped
    skipped = [b for b in README_BLOCKS if b.skip is not None]
    assert all(b.skip for b in skipped), skipped
    assert any("pip install" in b.code for b in skipped)


def test_block_extraction_and_skip_marker():
    text = textwrap.dedent("""\
        Intro.

        <!-- skip-test: makes a venv -->
        ```bash
        python3 -m venv .venv
        ```

        ```python
        print(1)
        ```

        <!-- skip-test -->
        text in between, so the marker does not apply
        ```sh
        echo hi
        ```

        <!-- skip-test: a reason --> and text <!-- another comment -->
        ```bash
        echo run
        ```

        ```
        output, no language
        ```
        """)
    found = blocks(text)
    assert [(b.lang, b.skip) for b in found] == [("bash", "makes a venv"), ("python", None),
                                                 ("sh", None), ("bash", None), ("", None)]  # fmt: skip
    assert found[1].code == "print(1)\n" and found[1].line == 8
    console = Block("console", "$ dmp-lwppr info a.h5\nprinted output\n$ ls\n", 1, None)
    assert shell_script(console) == "dmp-lwppr info a.h5\nls\n"


def test_main_job_is_shortened_and_nothing_else():
    assert shorten_main_job("dmp-lwppr demo --out out --balls 8   # the main job") == (
        "dmp-lwppr demo --out out --balls 1   # the main job"
    )
    assert shorten_main_job("dmp-lwppr demo --balls=12") == "dmp-lwppr demo --balls 1"
    assert (
        shorten_main_job(".venv/bin/dmp-lwppr demo  # x")
        == ".venv/bin/dmp-lwppr demo --balls 1  # x"
    )
    same = "dmp-lwppr fit demo.h5 -o prim.h5 --balls 8"
    assert shorten_main_job(same) == same
