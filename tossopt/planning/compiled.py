"""The throw problem's functions compiled with CasADi's own code generation, for IPOPT to load."""

from __future__ import annotations

import hashlib
import tempfile
import threading
from pathlib import Path
from typing import Any

import casadi as ca

from ..codegen import CompiledLibrary, checksum_path


class CompiledNLP:
    """The functions IPOPT evaluates (objective, constraints and their derivatives), compiled once
    per machine, and a private copy of the checked library for IPOPT to load."""

    NAMES = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")

    def __init__(self, nlp: dict[str, ca.SX], options: dict[str, Any], *, background: bool) -> None:
        def functions() -> list[ca.Function]:  # (IPOPT's derivatives: generated only to be compiled)
            solver = ca.nlpsol("throw", "ipopt", nlp, dict(options))
            return [solver.oracle()] + [solver.get_function(name) for name in self.NAMES]

        # What the derivatives are made from: the problem's expressions and the solver's options.
        oracle = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
        key = oracle.serialize() + repr(sorted(options.items()))
        self._library = CompiledLibrary(functions, f"throw_nlp_{nlp['x'].numel()}", background=background,
                                        key=key, names=("nlp", *self.NAMES))
        self._folder: tempfile.TemporaryDirectory[str] | None = None
        self._path: Path | None = None
        self._lock = threading.Lock()

    def wait(self, timeout: float | None = None) -> bool:
        return self._library.wait(timeout) and self.path() is not None

    @property
    def name(self) -> str:
        """The cache entry's name: a hash of the generated code (the problem's expressions)."""
        return self._library.library.name

    def path(self) -> Path | None:
        """The private copy of the compiled library (made once, when it is compiled), or None."""
        if self._path is None and self._library.compiled:
            with self._lock:
                if self._path is None:
                    self._path = self._copy()
        return self._path

    def _copy(self) -> Path | None:
        try:
            data = self._library.library.read_bytes()
            if hashlib.sha256(data).hexdigest() != checksum_path(self._library.library).read_text().strip():
                return None
        except OSError:
            return None
        self._folder = tempfile.TemporaryDirectory(prefix="tossopt-nlp-")
        path = Path(self._folder.name) / self._library.library.name
        path.write_bytes(data)
        return path
