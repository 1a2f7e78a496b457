"""What every ``cpptp`` subcommand shares at the bottom: exit codes, the input error, and printing.

A subcommand returns an exit code, raises :class:`CliInputError` (or any
:class:`cpptp.CpptpValueError`) for input it cannot use, and prints its
result through :func:`emit`: a JSON summary with ``--json``, lines of text
otherwise, nothing with ``--quiet``.
"""

from __future__ import annotations

import json
import math
import sys
from argparse import Namespace
from typing import TYPE_CHECKING, Any

from ..errors import CpptpError, CpptpValueError

if TYPE_CHECKING:
    from ..robots import Robot

__all__ = ["EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "EXIT_INTERRUPTED", "CliInputError", "CliOutputError", "json_ready", "emit",
           "joint_label"]

#: Exit codes of every subcommand: success; a limit exceeded, a problem infeasible or not
#: solved; bad input (the message names the flag or key and the value).
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: The shell's code for a writer stopped by SIGPIPE (128 + 13).
EXIT_BROKEN_PIPE = 141
#: The shell's code for a command stopped by Ctrl-C, SIGINT (128 + 2).
EXIT_INTERRUPTED = 130


class CliInputError(CpptpValueError):
    """A command-line flag has a value that cannot be used."""


def json_ready(value: Any) -> Any:
    """``value`` with every non-finite float, at any depth of dicts and lists, as None (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    return value


class CliOutputError(CpptpError):
    """The command's output cannot be printed: stdout is closed."""


def emit(args: Namespace, summary: dict[str, Any], lines: list[str]) -> None:
    """Print ``summary`` as JSON with ``--json``, else ``lines`` unless ``--quiet``."""
    if sys.stdout is None and (args.json or not args.quiet):
        # Python's print() would drop the output without a word where stdout was closed (`cpptp robots >&-`)
        raise CliOutputError("stdout is closed, so the output could not be printed (give --quiet to print "
                             "nothing)")
    if args.json:
        print(json.dumps(json_ready(summary), indent=2, allow_nan=False))
    elif not args.quiet:
        print("\n".join(lines))


def joint_label(robot: Robot, k: int) -> str:
    """Joint ``k`` of ``robot`` as the messages name it: 0-based index and name, ``"0 (joint1)"``."""
    return f"{k} ({robot.joint_names[k]})"
