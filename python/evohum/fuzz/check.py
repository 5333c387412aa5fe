"""What a fuzz harness accepts: an input that works, or an error evohum raised on
purpose with a message. Anything else is a finding."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

from evohum import _core

__all__ = ["Finding", "deliberate", "ACCEPTED"]

PACKAGE = Path(__file__).resolve().parents[1]

#: The error types evohum reports bad input with (options.py's convention), when it
#: raises them itself; the core's ModelError (a ValueError) is raised by evohum's C++.
ACCEPTED = (ValueError, TypeError, FileNotFoundError, FileExistsError)


class Finding(AssertionError):
    """An input a harness does not accept: a bare exception from deep inside, a NaN
    leaking into a result, or a value outside the contract."""


@functools.lru_cache(maxsize=None)
def _raise_lines(path: str) -> frozenset[int]:
    """The lines of ``path`` that are part of a ``raise`` statement."""
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return frozenset()
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise):
            lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    return frozenset(lines)


def deliberate(error: BaseException) -> bool:
    """True when ``error`` is one evohum raised on purpose for bad input: a ModelError
    from the core, or an accepted type with a message whose innermost frame is a
    ``raise`` statement in evohum's own code (not a KeyError, not a TypeError from
    inside numpy or from ``float(None)``)."""
    if isinstance(error, _core.ModelError):
        return bool(str(error))
    if not isinstance(error, ACCEPTED) or not str(error):
        return False
    tb = error.__traceback__
    if tb is None:
        return False
    while tb.tb_next is not None:
        tb = tb.tb_next
    path = Path(tb.tb_frame.f_code.co_filename).resolve()
    if PACKAGE not in path.parents or path.parent == Path(__file__).resolve().parent:
        return False
    return tb.tb_lineno in _raise_lines(str(path))
