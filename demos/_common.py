"""Shared set-up of the demo scripts: the shipped forehand and its fitted primitive."""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from dmp_lwppr import Demonstration, Primitive  # noqa: E402
from dmp_lwppr.tennis.showcase import demo_path  # noqa: E402


def parser(description: str) -> argparse.ArgumentParser:
    """Argument parser with the options every demo takes (``--rerun OUT.rrd``)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--rerun", metavar="OUT.rrd", help="also write a rerun recording")
    return p


def forehand() -> tuple[Demonstration, Primitive]:
    """The shipped forehand demonstration and the primitive fitted to it in one shot."""
    demo = Demonstration.load(demo_path())
    return demo, Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)


def moving(demo: Demonstration) -> np.ndarray:
    """Mask (J,) of the joints that move in the demonstration."""
    return np.ptp(demo.positions, axis=0) > 1e-6
