"""Compile CasADi functions to C once per machine and reuse them.

The throw problem's derivatives are a few tens of thousands of instructions; CasADi's virtual
machine evaluates them about four times slower than gcc-compiled code. The first use compiles
in a background thread (about a minute) while the virtual machine serves; later processes load
the cached shared library at once. The cache lives in ``$TOSSOPT_CACHE`` or
``~/.cache/tossopt``, keyed by a hash of the generated C code, so a changed problem never loads
a stale library. A library may also hold C code of this package's own that calls the functions
(:class:`CompiledLibrary`: the Newton loop, the pass over a throw's samples, the collision
certificate), reached with ``ctypes``. Without a C compiler everything keeps running on the
virtual machine, and those loops in Python.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np


def cache_dir() -> Path:
    return Path(os.environ.get("TOSSOPT_CACHE", Path.home() / ".cache" / "tossopt"))


class CompiledLibrary:
    """CasADi functions, and optionally C code of this package's own that calls them, compiled
    into one shared library once per machine.

    Args:
        functions: the functions (SX or MX).
        name: a readable stem for the cache file.
        extra_source: C code appended to the generated code (it may call the functions by name);
            its symbols are reached through :attr:`cdll`.
        background: compile in a thread (default) or block until compiled.
        optimisation: gcc's optimisation flag: ``-O1`` compiles the large derivative functions in
            about a minute; small, hot functions gain from ``-O3``.
    """

    def __init__(self, functions: list[ca.Function], name: str, *, extra_source: str = "",
                 background: bool = True, optimisation: str = "-O1") -> None:
        self._names = [f.name() for f in functions]
        self._compiled: dict[str, ca.Function] = {}
        self._loaded = False
        self.cdll: ctypes.CDLL | None = None
        """The library itself (``ctypes``), once compiled: for ``extra_source``'s functions."""
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._optimisation = optimisation
        self._extra = bool(extra_source)
        source = self._source(functions) + extra_source
        digest = hashlib.sha256((optimisation + source).encode()).hexdigest()[:16]
        self.library = cache_dir() / f"{name}-{digest}.so"
        if self.library.is_file():
            self._load()
        elif os.environ.get("TOSSOPT_NO_COMPILE") != "1" and shutil.which("gcc"):
            if background:
                self._thread = threading.Thread(target=self._compile, args=(source,), daemon=True)
                self._thread.start()
            else:
                self._compile(source)

    @staticmethod
    def _source(functions: list[ca.Function]) -> str:
        if not functions:
            return ""
        with tempfile.TemporaryDirectory() as tmp:
            cg = ca.CodeGenerator("f.c", {"with_header": False})
            for function in functions:
                cg.add(function)
            path = Path(tmp) / "f.c"
            cwd = os.getcwd()
            try:
                os.chdir(tmp)
                cg.generate()
            finally:
                os.chdir(cwd)
            return path.read_text()

    def _compile(self, source: str) -> None:
        try:
            self.library.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory() as tmp:
                c_file = Path(tmp) / "f.c"
                c_file.write_text(source)
                out = Path(tmp) / "f.so"
                subprocess.run(["gcc", "-fPIC", "-shared", self._optimisation, str(c_file), "-o", str(out), "-lm"],
                               check=True, capture_output=True, timeout=900)
                # Atomic rename: a concurrent process never loads a half-written file.
                part = self.library.with_suffix(f".{os.getpid()}.part")
                shutil.copyfile(out, part)
                os.replace(part, self.library)
            self._load()
        except (OSError, subprocess.SubprocessError):
            return  # the virtual machine keeps serving

    def _load(self) -> None:
        compiled = {name: ca.external(name, str(self.library)) for name in self._names}
        cdll = ctypes.CDLL(str(self.library)) if self._extra else None
        with self._lock:
            self._compiled, self.cdll, self._loaded = compiled, cdll, True

    def function(self, name: str) -> ca.Function | None:
        """The compiled twin of the function ``name``, or None until it is compiled."""
        return self._compiled.get(name)

    @property
    def compiled(self) -> bool:
        return self._loaded

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the compiled version is in use (or the compile failed); True if compiled."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.compiled


class CompiledFunction:
    """A CasADi function that switches to its compiled twin as soon as that exists.

    Args:
        function: the function (SX or MX).
        name: a readable stem for the cache file.
        background: compile in a thread (default) or block until compiled.
        optimisation: gcc's optimisation flag (see :class:`CompiledLibrary`).
        library: a :class:`CompiledLibrary` that holds the function (with others); by default one
            of its own.
    """

    def __init__(self, function: ca.Function, name: str, *, background: bool = True,
                 optimisation: str = "-O1", library: CompiledLibrary | None = None) -> None:
        self._function = function
        self._library = library or CompiledLibrary([function], name, background=background,
                                                   optimisation=optimisation)
        self._bound: tuple[object, Callable[[], None]] = (None, lambda: None)
        self._bound_to: tuple[object, object, object, tuple[np.ndarray, ...]] = (None, None, None, ())

    @property
    def library(self) -> Path:
        return self._library.library

    @property
    def _compiled(self) -> ca.Function | None:
        return self._library.function(self._function.name())

    @property
    def compiled(self) -> bool:
        return self._compiled is not None

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the compiled version is in use (or the compile failed); True if compiled."""
        self._library.wait(timeout)
        return self.compiled

    def __call__(self, *args: object) -> object:
        function = self._compiled or self._function
        return function(*args)

    def evaluate(self, inputs: list[np.ndarray], output: np.ndarray) -> None:
        """Evaluate a single-output function into ``output`` through CasADi's buffer interface.

        The arrays are bound once per (function, arrays) pair; this avoids CasADi's Python
        conversions, which cost more than evaluating the compiled code itself.
        """
        function = self._compiled or self._function
        bound = self._bound_to
        # Callers keep one list of input arrays and fill them in place: the binding holds while the
        # function, the list and the arrays in it are the same.
        if bound[0] is not function or bound[1] is not inputs or bound[2] is not output or any(
                a is not b for a, b in zip(bound[3], inputs)):
            buffer, trigger = function.buffer()
            for i, array in enumerate(inputs):
                buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg, arg-type]
            buffer.set_res(0, memoryview(output))  # type: ignore[call-arg, arg-type]
            self._bound = (buffer, trigger)
            self._bound_to = (function, inputs, output, tuple(inputs))
        self._bound[1]()
