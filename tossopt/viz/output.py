"""Output files: a path is checked before the work whose result it will hold.

A figure, a playback or a report is often the last thing a long run writes: a path that cannot
be written should fail at once, not after the planning, simulation or evaluation. Light on
purpose (no meshcat, no matplotlib), so the command line checks its paths without loading them.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..errors import InvalidRequest


def writable_file(path: Any, what: str = "path", *, suffix: str | None = None) -> Path:
    """``path`` as a :class:`~pathlib.Path`, once a file can be written there.

    The file's directory must exist and take a new file (tried by creating the file and, if
    it was not there before, removing it again); an existing file must be writable. Nothing
    is written to an existing file.

    Args:
        path: a ``str`` or ``os.PathLike``.
        what: how the caller names the path in messages (``"--png"``, ``"path"``).
        suffix: the ending the file must have (``".png"``), case-insensitive; ``None`` for any.

    Returns:
        The path.

    Raises:
        InvalidRequest: not a path, empty, a directory, the wrong ending, its directory missing,
            not a directory, or not writable.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidRequest(f"{what} must be a file path, got {path!r} ({type(path).__name__})")
    raw = os.fspath(path)
    text = raw if isinstance(raw, str) else os.fsdecode(raw)
    example = f"throw{suffix or '.html'}"
    if not text.strip():
        raise InvalidRequest(f"{what} is empty: give the name of the file to write, e.g. {example}")
    file = Path(text).expanduser()
    if file.is_dir():
        raise InvalidRequest(f"{what} {text} is a directory: give a file name inside it, e.g. {file / example}")
    if suffix is not None and file.suffix.lower() != suffix.lower():
        raise InvalidRequest(f"{what} {text} must end in {suffix} (it is written as a {suffix[1:].upper()} file), "
                             f"e.g. {file.with_suffix(suffix).name}")
    folder = file.parent
    if not folder.exists():
        raise InvalidRequest(f"{what} {text}: the directory {folder} does not exist; create it first or write "
                             f"elsewhere")
    if not folder.is_dir():
        raise InvalidRequest(f"{what} {text}: {folder} is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidRequest(f"{what} {text}: the directory {folder} is not writable; write elsewhere")
    existed = file.exists()
    try:
        with open(file, "a"):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InvalidRequest(f"{what} {text}: no file can be written there ({reason}); choose a writable "
                             f"directory") from None
    if not existed:
        file.unlink(missing_ok=True)
    return file
