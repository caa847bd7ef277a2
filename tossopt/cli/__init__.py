"""The ``tossopt`` command: plan, reach, throw, play, eval and prepare.

Degrees at this edge only; everything inside is SI. Every argument is checked before any
planning, simulation or evaluation starts, output paths included; a bad one, or a throw the
planner refuses, prints one line on stderr and exits with status 2, without a traceback. The
library's messages speak Python (``budget=None``, ``limits='seed'``): here they are told in the
command's own options.

A run leaves the compiled-code cache full (:func:`tossopt.codegen.compile_all`): ``plan``,
``reach``, ``throw`` and ``eval`` wait at the end for the compiles the planner started in the
background, so the next run loads compiled code at once. Ctrl-C ends the wait (and the run) with
status 130; the compile it interrupts leaves nothing in the cache.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Callable, Sequence

from ..errors import TossoptError
from .arguments import build_parser
from .commands import cmd_eval, cmd_plan, cmd_play, cmd_throw
from .prepare import cmd_prepare
from .reach import cmd_reach, verified_reach
from .text import cli_message

__all__ = ["COMMANDS", "build_parser", "cli_message", "finish_compiling", "main", "verified_reach"]

COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "plan": cmd_plan, "reach": cmd_reach, "throw": cmd_throw, "play": cmd_play, "eval": cmd_eval,
    "prepare": cmd_prepare}
"""Each command's name and the function that runs it (it returns the exit status)."""
LEAVE_CACHE = ("plan", "reach", "throw", "eval", "prepare")
"""The commands that wait for the background compiles before they exit (``play`` ends on Ctrl-C)."""
COMPILING_NOTE = "compiling the planner's code for next time (once per machine)..."
NOTE_AFTER = 0.5
"""How long [s] the wait for the compiles may take before the command says what it is waiting for."""


def finish_compiling(*, note_after: float | None = None) -> None:
    """Wait for every compile started in this process (:func:`tossopt.codegen.compile_all`).

    If that takes longer than ``note_after`` seconds (default :data:`NOTE_AFTER`), something was
    still compiling: say so in one line on stderr when it is a terminal. A ``KeyboardInterrupt``
    ends the wait at once.
    """
    from .. import codegen

    note_after = NOTE_AFTER if note_after is None else note_after

    done = threading.Event()

    def wait() -> None:
        try:
            codegen.compile_all()
        finally:
            done.set()

    # In a thread, so that the main thread's wait on the event stays interruptible by Ctrl-C.
    threading.Thread(target=wait, daemon=True, name="tossopt compile_all").start()
    if done.wait(note_after):
        return
    if sys.stderr.isatty():
        print(COMPILING_NOTE, file=sys.stderr, flush=True)
    done.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for a refused or malformed request, 130 on Ctrl-C)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        try:
            code = int(COMMANDS[args.command](args))
        except TossoptError as exc:
            print(f"tossopt {args.command}: {cli_message(str(exc))}", file=sys.stderr)
            code = 2
        if args.command in LEAVE_CACHE:
            finish_compiling()
        return code
    except OSError as exc:  # a file that could be written when checked, and no longer could
        print(f"tossopt {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tossopt: interrupted", file=sys.stderr)
        return 130
