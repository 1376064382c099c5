"""What compiled libraries print: captured at the file-descriptor level.

Pinocchio's URDF parser (urdfdom, through console_bridge) writes its errors and
warnings straight to the process's standard error, below Python's ``sys.stderr``,
so ``contextlib.redirect_stderr`` does not see them. :func:`call_quietly` points
file descriptors 1 and 2 at a temporary file for the duration of a call, restores
them in any case, and returns what was written, so that a caller can turn it into
one clear error (or drop it) instead of letting it reach the terminal.

The descriptors are the process's: output of other threads during the call is
captured too.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Callable
from typing import IO, Any, TypeVar

T = TypeVar("T")

#: console_bridge's error lines: "Error:   <message>" (the next line gives the C++ source line).
_ERROR = re.compile(r"^Error:\s*(.*?)\s*$")


def call_quietly(function: Callable[..., T], *args: Any, **kwargs: Any) -> tuple[T, str]:
    """Call ``function`` with the C-level standard output and error captured.

    Returns:
        The function's result and the text written to descriptors 1 and 2.
        If the function raises, the exception propagates with the output attached
        as its ``native_output`` attribute (when the exception allows it).
    """
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    saved = (os.dup(1), os.dup(2))
    with tempfile.TemporaryFile() as capture:
        try:
            os.dup2(capture.fileno(), 1)
            os.dup2(capture.fileno(), 2)
            try:
                result = function(*args, **kwargs)
            except BaseException as error:
                error_output = _read(capture)
                try:
                    error.native_output = error_output
                except AttributeError:  # pragma: no cover - built-in exceptions without a __dict__
                    pass
                raise
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        return result, _read(capture)


def _read(capture: IO[bytes]) -> str:
    capture.flush()
    capture.seek(0)
    return capture.read().decode(errors="replace")


def native_errors(output: str) -> list[str]:
    """The error messages of console_bridge output (its "Error:" lines, without the prefix)."""
    return [match.group(1) for match in map(_ERROR.match, output.splitlines()) if match]


def one_line(error: BaseException | str) -> str:
    """An exception's message (or a text) with its whitespace, newlines included, collapsed."""
    return " ".join(str(error).split())
