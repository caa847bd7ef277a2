"""Compile CasADi functions to C once per machine and reuse them.

CasADi's virtual machine evaluates the throw problem's derivatives and the checks' per-sample
functions several times slower than gcc-compiled code. The first use compiles CasADi's own
generated code in a background thread while the virtual machine serves (the function is the
same either way); later processes load the cached shared library at once. The cache lives in
``$TOSSOPT_CACHE`` or ``~/.cache/tossopt``, keyed by a hash of the generated C code, so a
changed function never loads a stale library.

A cache entry is ``<name>-<hash>.so`` and ``<name>-<hash>.so.sha256``, the library's checksum,
written when it is compiled. Generating the code takes seconds for the largest functions (the
torque-bounded problem's derivatives), so a library made with a ``key`` (a cheap
serialisation of what its functions are derived from) also leaves ``<name>-index-<hash>``, the
name of its entry: a later process with the same key loads that entry without generating code.
Before a library is loaded its bytes are read and checked against the checksum; an entry that is
truncated, empty, foreign or has no checksum is deleted and compiled again. The checked bytes
are loaded from a private copy, so nothing done to the cache file later can reach a process that
already loaded it.

``TOSSOPT_COMPILE=sync`` compiles in the constructor instead of a thread (``TOSSOPT_NO_COMPILE=1``:
never), and :func:`compile_all` waits for every library made so far: a command-line run ends
with a full cache. A compile still running when the process exits is killed with its children
and leaves nothing in the cache.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import weakref
from collections.abc import Callable, Sequence
from pathlib import Path

import casadi as ca
import numpy as np

COMPILE_TIMEOUT = 900.0
"""Longest a compile may take [s] before it is given up (the virtual machine keeps serving)."""


def cache_dir() -> Path:
    return Path(os.environ.get("TOSSOPT_CACHE", Path.home() / ".cache" / "tossopt"))


def checksum_path(library: Path) -> Path:
    """Where the sha256 checksum of a cached ``library`` is kept."""
    return library.with_name(library.name + ".sha256")


class _Compilers:
    """The gcc runs in progress, each in its own process group, killed with their children at exit."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._running: dict[subprocess.Popen[bytes], str] = {}  # the run and its work folder
        self.exiting = False

    def run(self, command: list[str], folder: str) -> bool:
        """Run ``command`` (gcc) in ``folder`` to the end; True if it succeeded."""
        with self._lock:
            if self.exiting:
                return False
            process = subprocess.Popen(command, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                       start_new_session=True)
            self._running[process] = folder
        try:
            return process.wait(COMPILE_TIMEOUT) == 0
        except subprocess.TimeoutExpired:
            self._kill(process)
            return False
        finally:
            with self._lock:
                self._running.pop(process, None)

    @staticmethod
    def _kill(process: subprocess.Popen[bytes]) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)  # gcc and the cc1, as and ld it started
        process.wait()

    def stop(self) -> None:
        """Kill every run in progress and remove its work folder (at exit)."""
        with self._lock:
            self.exiting = True
            running = list(self._running.items())
        for process, folder in running:
            self._kill(process)
            shutil.rmtree(folder, ignore_errors=True)


_COMPILERS = _Compilers()
atexit.register(_COMPILERS.stop)
_LIBRARIES: weakref.WeakSet[CompiledLibrary] = weakref.WeakSet()
_LIBRARIES_LOCK = threading.Lock()


def compile_all(timeout: float | None = None) -> bool:
    """Block until every library made so far in this process is compiled and loaded; True if all
    are. For command-line runs, which should leave a full
    cache behind, and for benchmarks, which should time compiled code."""
    with _LIBRARIES_LOCK:
        libraries = list(_LIBRARIES)
    return all([library.wait(timeout) for library in libraries])


class CompiledLibrary:
    """CasADi functions compiled from CasADi's generated C code into one shared library, once per
    machine.

    Args:
        functions: the functions (SX or MX).
        name: a readable stem for the cache file.
        background: compile in a thread (default, unless ``TOSSOPT_COMPILE=sync``) or block
            until compiled.
        optimisation: gcc's optimisation flag: ``-O1`` compiles the large derivative functions in
            about a minute; small, hot functions gain from ``-O3``.
    """

    def __init__(self, functions: list[ca.Function] | Callable[[], list[ca.Function]], name: str, *,
                 background: bool = True, optimisation: str = "-O1", key: str | None = None,
                 names: Sequence[str] | None = None) -> None:
        self._compiled: dict[str, ca.Function] = {}
        self._loaded = False
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._optimisation = optimisation
        with _LIBRARIES_LOCK:
            _LIBRARIES.add(self)
        index = None
        if key is not None and names is not None:
            stamp = hashlib.sha256(f"{optimisation} {ca.CasadiMeta.version()} {key}".encode()).hexdigest()[:16]
            index = cache_dir() / f"{name}-index-{stamp}"
            if self._load_indexed(index, name, names):
                return
        functions = functions() if callable(functions) else functions
        self._names = [f.name() for f in functions]
        self._source = self._generate(functions)
        digest = hashlib.sha256((optimisation + self._source).encode()).hexdigest()[:16]
        self.library = cache_dir() / f"{name}-{digest}.so"
        if index is not None:
            _write_atomically(index, self.library.name.encode())
        if self._load_cached() or not self._can_compile():
            return
        if background and os.environ.get("TOSSOPT_COMPILE") != "sync":
            self._thread = threading.Thread(target=self._compile, daemon=True, name=f"compile {name}")
            self._thread.start()
        else:
            self._compile()

    @staticmethod
    def _can_compile() -> bool:
        return os.environ.get("TOSSOPT_NO_COMPILE") != "1" and shutil.which("gcc") is not None

    @staticmethod
    def _generate(functions: list[ca.Function]) -> str:
        with tempfile.TemporaryDirectory() as tmp:
            cg = ca.CodeGenerator("f.c", {"with_header": False})
            for function in functions:
                cg.add(function)
            cwd = os.getcwd()
            try:
                os.chdir(tmp)
                cg.generate()
            finally:
                os.chdir(cwd)
            return (Path(tmp) / "f.c").read_text()

    def _load_indexed(self, index: Path, name: str, names: Sequence[str]) -> bool:
        """Load the library the ``index`` entry names, without generating its code; False if there is
        none, or it names no sound library of this ``name`` (then the code is generated as without
        a key)."""
        try:
            entry = index.read_text().strip()
        except OSError:
            return False
        if not (entry.startswith(f"{name}-") and entry.endswith(".so") and Path(entry).name == entry):
            return False
        self.library, self._names = cache_dir() / entry, list(names)
        return self.library.exists() and self._load_cached()

    def _load_cached(self) -> bool:
        """Load the cached library if its bytes match its checksum; otherwise delete the entry."""
        try:
            data = self.library.read_bytes()
            expected = checksum_path(self.library).read_text().strip()
        except OSError:
            if self.library.exists():
                self._discard()  # a library without its checksum is not trusted
            return False
        try:
            if hashlib.sha256(data).hexdigest() == expected and self._load(data):
                return True
        except OSError:
            return False  # no private copy could be written: the entry may be sound, and stays
        self._discard()
        return False

    def _discard(self) -> None:
        for path in (self.library, checksum_path(self.library)):
            with contextlib.suppress(OSError):
                path.unlink()

    def _compile(self) -> None:
        folder = None
        try:
            folder = tempfile.mkdtemp(prefix="tossopt-compile-")
            (Path(folder) / "f.c").write_text(self._source)
            if not _COMPILERS.run(["gcc", "-fPIC", "-shared", self._optimisation, "f.c", "-o", "f.so", "-lm"], folder):
                return  # the virtual machine keeps serving
            data = (Path(folder) / "f.so").read_bytes()
            if not self._load(data):
                return
            # The checksum first, then the library, each by an atomic rename: a reader sees a
            # library only with a checksum (a mismatch from a concurrent writer costs a rebuild).
            for path, content in ((checksum_path(self.library), hashlib.sha256(data).hexdigest().encode()),
                                  (self.library, data)):
                _write_atomically(path, content)
        except OSError:
            return  # no work folder, or an unwritable cache (then the library is in use here all the same)
        finally:
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)

    def _load(self, data: bytes) -> bool:
        """Load the functions from a private copy of the library's bytes; False if CasADi cannot
        load them (``OSError`` if no private copy can be written)."""
        with tempfile.TemporaryDirectory(prefix="tossopt-load-") as tmp:
            path = Path(tmp) / self.library.name
            path.write_bytes(data)
            try:
                compiled = {name: ca.external(name, str(path)) for name in self._names}
            except RuntimeError:
                return False
        with self._lock:
            self._compiled, self._loaded = compiled, True
        return True

    def function(self, name: str) -> ca.Function | None:
        """The compiled version of the function ``name``, or None until it is compiled."""
        return self._compiled.get(name)

    @property
    def compiled(self) -> bool:
        return self._loaded

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the compiled version is in use (or the compile failed); True if compiled."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.compiled


def _write_atomically(path: Path, content: bytes) -> None:
    """Write ``content`` to ``path`` by a rename (a reader sees the old file or the new, whole);
    raises ``OSError`` if the cache cannot be written."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.part")
    temporary.write_bytes(content)
    os.replace(temporary, path)


class CompiledFunction:
    """A CasADi function evaluated by its compiled code as soon as that is loaded (by CasADi's
    virtual machine until then: the same function either way).

    Safe to call from many threads at once: :meth:`evaluate` binds its buffers per thread.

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
        self._local = threading.local()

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

        The arrays are bound once per (function, arrays) pair and thread; this avoids CasADi's
        Python conversions, which cost more than evaluating the compiled code itself. Callers
        keep one list of input arrays (per thread) and fill them in place.
        """
        function = self._compiled or self._function
        local = self._local
        key = getattr(local, "key", None)
        if key is None or key[0] is not function or key[1] is not inputs or key[2] is not output or any(
                a is not b for a, b in zip(key[3], inputs)):
            buffer, trigger = function.buffer()
            for i, array in enumerate(inputs):
                buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg, arg-type]
            buffer.set_res(0, memoryview(output))  # type: ignore[call-arg, arg-type]
            local.buffer, local.trigger = buffer, trigger
            local.key = (function, inputs, output, tuple(inputs))
        local.trigger()
