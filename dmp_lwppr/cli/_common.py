"""What the ``dmp-lwppr`` subcommands share: the one-line user error, argument types,
the outputs committed together, the parser class and the tables they print."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import math
import os
import sys
import textwrap
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn

from dmp_lwppr.recording import _files

PROG = "dmp-lwppr"


class UserError(Exception):
    """A problem with what the user asked for; printed as one line, exit status 2."""


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def progress(message: str) -> None:
    """Report progress on stderr, only when it is a terminal."""
    stream = sys.stderr
    if stream is not None and hasattr(stream, "isatty") and stream.isatty():
        print(f"{PROG}: {message}", file=stream, flush=True)


@contextlib.contextmanager
def about(path: str | os.PathLike[str] | None) -> Iterator[None]:
    """Prefix a ``ValueError`` raised inside with the file it concerns (unless it has it)."""
    try:
        yield
    except UserError:
        raise
    except ValueError as exc:
        msg = one_line(str(exc))
        label = os.fspath(path) if path is not None else None
        if label and not msg.startswith(label):
            msg = f"{label}: {msg}"
        raise UserError(msg) from exc


def optional_module(name: str, what: str) -> Any:
    """Import ``dmp_lwppr.<name>``; a clear user error if this installation lacks it."""
    full = f"dmp_lwppr.{name}"
    try:
        return importlib.import_module(full)
    except ModuleNotFoundError as exc:
        if exc.name in (full, "dmp_lwppr", name):
            raise UserError(f"{what}: {full} is not available in this installation") from None
        raise UserError(
            f"{what}: {full} needs the package {exc.name!r}, which is not installed"
        ) from None


def optional_function(module: str, func: str, what: str) -> Callable[..., Any]:
    mod = optional_module(module, what)
    fn = getattr(mod, func, None)
    if fn is None:
        raise UserError(f"{what}: dmp_lwppr.{module} has no {func}() in this installation")
    return fn


def parse_assignments(items: Sequence[str] | None, option: str, label: str) -> dict[str, str]:
    """``["a=1", "b=2"]`` (or ``"a=1,b=2"`` in one item) -> ``{"a": "1", "b": "2"}``."""
    out: dict[str, str] = {}
    for item in items or ():
        if not item.replace(",", "").strip():
            raise UserError(f"{label}: {option} {item!r} names nothing (expected NAME=VALUE)")
        for part in item.split(","):
            part = part.strip()
            if not part:
                continue
            name, sep, value = part.partition("=")
            name, value = name.strip(), value.strip()
            if not sep or not name or not value:
                raise UserError(f"{label}: {option} {part!r} is not NAME=VALUE")
            if name in out:
                raise UserError(f"{label}: {option} gives {name!r} twice")
            out[name] = value
    return out


def parse_float_assignments(
    items: Sequence[str] | None, option: str, label: str, joint_names: Sequence[str]
) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, value in parse_assignments(items, option, label).items():
        if name not in joint_names:
            raise UserError(
                f"{label}: {option} {name}={value}: unknown joint {name!r} "
                f"(joints: {', '.join(joint_names)})"
            )
        try:
            number = float(value)
        except ValueError:
            raise UserError(
                f"{label}: {option} {name}={value}: {value!r} is not a number"
            ) from None
        if not math.isfinite(number):
            raise UserError(f"{label}: {option} {name}={value}: {value!r} is not finite")
        out[name] = number
    return out


def positive_number(text: str) -> float:
    """argparse type: a positive finite number (:func:`dmp_lwppr._validation.positive`)."""
    from dmp_lwppr._validation import positive

    try:
        return positive("value", text)
    except ValueError:
        try:
            float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number") from None


def finite_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return value


def byte_size(text: str) -> int:
    try:
        return _files.parse_bytes(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def joint_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r} names no joint")
    return names


class Outputs:
    """A command's outputs, staged and committed together (:class:`_files.OutputSet`).

    Problems are :class:`UserError`; a message naming a staging file names its
    destination instead.
    """

    def __init__(self, inputs: Sequence[str | os.PathLike[str]]) -> None:
        self._set = _files.OutputSet(inputs)

    def claim(self, dest: str | os.PathLike[str], *, folder: bool = False) -> Path:
        """Check ``dest`` and return the staging path to write it to."""
        try:
            return self._set.claim(dest, folder=folder)
        except ValueError as exc:
            raise UserError(one_line(str(exc))) from None

    def commit(self) -> None:
        """Move every staged output into place."""
        self._set.commit()

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        try:
            if isinstance(exc, UserError | ValueError):
                text = self._set.relabel(str(exc))
                if text != str(exc):
                    raise UserError(one_line(text)) from exc
            if isinstance(exc, OSError) and exc.filename is not None:
                exc.filename = self._set.relabel(os.fspath(exc.filename))
        finally:
            self._set.discard()


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in header]] + [[fmt_cell(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                       for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
             for r in cells]  # fmt: skip
    return "\n".join("  " + line for line in lines)


def fmt_cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def rf_count(model: Any) -> str:
    """Receptive fields of a regressor: ``"12"``, ``"12+9"`` (several outputs), ``"0"``."""
    try:
        n = model.n_receptive_fields_
    except AttributeError:  # a model that has seen no data
        return "0"
    return "+".join(str(int(k)) for k in n) if isinstance(n, list | tuple) else str(int(n))


def supported_kwargs(fn: Callable[..., Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``kwargs`` that ``fn`` accepts (all of them if it takes ``**kw``)."""
    import inspect

    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return kwargs
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return kwargs
    return {k: v for k, v in kwargs.items() if k in params}


def headless_rendering() -> None:
    """Use MuJoCo's EGL backend when there is no display and the user chose none.

    Must run before ``mujoco`` is imported (it reads ``MUJOCO_GL`` then).
    """
    if not any(os.environ.get(v) for v in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl"


class Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line (``dmp-lwppr: error: ...``), status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {self.prog}: {one_line(message)} (see --help)\n")


def wrap(text: str) -> str:
    return textwrap.fill(text, width=79)


def epilog(text: str) -> str:
    return "Example:\n" + textwrap.indent(textwrap.dedent(text).strip("\n"), "  ")
