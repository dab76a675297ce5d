"""The shipped example recording and ``python -m dmp_lwppr.data``.

``data/swing.csv`` is what ``data/README.md`` says it is: the README's code block, run in
an empty folder, writes the same file (to its 6 decimals). ``python -m dmp_lwppr.data``
lists the shipped files and copies them into a folder, never over a different file.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dmp_lwppr.data.__main__ import copy, main, shipped

from dmp_lwppr.recording.demonstration import from_csv

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "data" / "swing.csv"


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if not ln.startswith("#")]
    return lines[0].split(","), np.loadtxt(lines[1:], delimiter=",")


def test_example_is_what_data_readme_says(tmp_path):
    text = (ROOT / "data" / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## `swing.csv`") :]
    (code,) = re.findall(r"^```python\n(.*?)^```", section, re.M | re.S)
    (tmp_path / "make_swing.py").write_text(code, encoding="utf-8")
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    res = subprocess.run([sys.executable, "make_swing.py"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr
    header, made = read_table(tmp_path / "swing.csv")
    shipped_header, rows = read_table(EXAMPLE)
    assert header == shipped_header == ["t", "torso_rot", "r_shoulder_flex", "r_shoulder_abd",
                                        "r_elbow"]  # fmt: skip
    assert made.shape == rows.shape == (113, 5)
    # the same simulation; 2e-6 rad allows a last-decimal flip on another MuJoCo build
    np.testing.assert_allclose(made, rows, rtol=0, atol=2e-6)


def test_example_is_a_usable_recording():
    demo = from_csv(EXAMPLE)
    assert demo.n_samples == 113 and demo.duration == pytest.approx(1.12)
    assert demo.rate_hz == pytest.approx(100.0)
    # it starts at rest, as a demonstration must, and it moves
    v0 = np.abs(np.diff(demo.positions[:3], axis=0)).max() / 0.01
    assert v0 < 0.1  # rad/s
    assert np.ptp(demo.positions, axis=0).min() > 0.1  # every joint moves (0.17 rad at least)


def test_copy_into_a_folder(tmp_path):
    assert {"swing.csv", "forehand_demo.h5", "humanoid.xml"} <= set(shipped())
    dest, written = copy("swing.csv", tmp_path)
    assert written and dest == tmp_path / "swing.csv"
    assert dest.read_bytes() == EXAMPLE.read_bytes()
    assert copy("swing.csv", tmp_path) == (dest, False)  # the same bytes: left alone
    dest.write_text("t,a\n0,1\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"swing\.csv: exists and differs"):
        copy("swing.csv", tmp_path)
    assert dest.read_text(encoding="utf-8") == "t,a\n0,1\n1,2\n"  # kept
    assert copy("swing.csv", tmp_path, force=True) == (dest, True)
    assert dest.read_bytes() == EXAMPLE.read_bytes()
    with pytest.raises(ValueError, match=r"nope\.csv: not a shipped file .*swing\.csv"):
        copy("nope.csv", tmp_path)
    with pytest.raises(ValueError, match="no such folder"):
        copy("swing.csv", tmp_path / "missing")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["swing.csv"]  # no leftovers


def test_module_command(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    listing = capsys.readouterr().out
    assert "swing.csv" in listing and "forehand_demo.h5" in listing
    assert main(["swing.csv"]) == 0
    assert capsys.readouterr().out.strip() == "wrote swing.csv"
    assert main(["nope.h5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("python -m dmp_lwppr.data: error: nope.h5")
    (tmp_path / "sub").mkdir()
    assert main(["swing.csv", "humanoid.xml", "--to", "sub"]) == 0
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["humanoid.xml", "swing.csv"]
