"""``tossopt prepare``: complete a planner's reach map and atlas now, once per machine."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable


def cmd_prepare(args: argparse.Namespace) -> int:
    """Complete the reach map and then the atlas of each stroke's planner (kept in the cache;
    a planner prepares itself in a background thread otherwise), saying how long each took."""
    from ..planning.planner import get_planner

    strokes = ("free", "seed") if args.stroke == "both" else (args.stroke,)
    for stroke in strokes:
        planner = get_planner(args.robot, args.limits, stroke)
        name = f"{args.robot} ({args.limits} limits, {stroke} stroke)"
        for what, part in (("reach map", planner.reach_map), ("atlas", None)):
            began = time.perf_counter()
            was = (part or planner.atlas).is_complete
            if part is None:
                planner.atlas.complete(progress=_note(what, name))
            else:
                part.complete(progress=_note(what, name))
            state = "in the cache already" if was else f"completed in {time.perf_counter() - began:.0f} s"
            print(f"{name}: {what} {state}")
    return 0


def _note(what: str, name: str) -> Callable[[int], None]:
    """A progress callback that rewrites one status line on stderr (when it is a terminal)."""

    def note(done: int) -> None:
        if sys.stderr.isatty():
            print(f"\r{name}: {what}, {done} solved...", end="", file=sys.stderr, flush=True)
    return note
