"""The compiled-code cache: the same function compiled, and a damaged cache never crashes a process."""

import hashlib
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from tossopt.codegen import CompiledFunction, checksum_path, compile_all

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler on this machine")

# A child process that builds (or loads) one small compiled function and prints whether it is
# compiled and its value.
CHILD = textwrap.dedent("""
    import casadi as ca, numpy as np
    from tossopt.codegen import CompiledFunction
    x = ca.SX.sym("x", 3)
    f = ca.Function("{name}", [x], [ca.sin(x) * ca.exp(x[0]) + ca.dot(x, x)])
    compiled = CompiledFunction(f, "test", background=False)
    print(compiled.compiled, compiled.library, float(np.array(compiled(np.array([0.3, -1.2, 2.0])))[0, 0]))
""")
EXPECTED = float(np.sin(0.3) * np.exp(0.3) + 0.3**2 + 1.2**2 + 2.0**2)


def _child(cache: Path, name: str = "tossopt_test_fn", **env: str) -> tuple[bool, Path, float]:
    out = subprocess.run([sys.executable, "-c", CHILD.format(name=name)], capture_output=True, text=True,
                         timeout=300, env={**os.environ, "TOSSOPT_CACHE": str(cache), **env})
    assert out.returncode == 0, f"the process died ({out.returncode}): {out.stderr[-2000:]}"
    compiled, library, value = out.stdout.split()
    return compiled == "True", Path(library), float(value)


def _intact(library: Path) -> bool:
    return hashlib.sha256(library.read_bytes()).hexdigest() == checksum_path(library).read_text().strip()


@needs_gcc
def test_the_compiled_function_equals_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("TOSSOPT_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("tossopt_test_fn", [x], [ca.sin(x) * ca.exp(x[0]) + ca.dot(x, x)])
    compiled = CompiledFunction(f, "test", background=False)
    assert compiled.compiled
    value = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.array(compiled(value)), np.array(f(value)), atol=1e-14, rtol=0)
    output = np.zeros(3)
    compiled.evaluate([value], output)
    assert np.allclose(output, np.array(f(value)).ravel(), atol=1e-14, rtol=0)
    assert compiled.library.is_file() and _intact(compiled.library)


@needs_gcc
@pytest.mark.parametrize("damage", ["truncated", "empty", "random bytes", "no checksum", "wrong checksum",
                                    "another function's library"])
def test_a_damaged_cache_entry_is_rebuilt_and_never_crashes_the_process(tmp_path, damage):
    cache = tmp_path / "cache"
    compiled, library, value = _child(cache)
    assert compiled and value == pytest.approx(EXPECTED, abs=1e-12) and _intact(library)
    good = library.read_bytes()
    if damage == "truncated":  # as a copy cut short: loading it used to end the process with SIGBUS
        library.write_bytes(good[: len(good) // 2])
    elif damage == "empty":
        library.write_bytes(b"")
    elif damage == "random bytes":
        library.write_bytes(np.random.default_rng(1).bytes(len(good)))
    elif damage == "no checksum":
        checksum_path(library).unlink()
    elif damage == "wrong checksum":
        checksum_path(library).write_text("0" * 64)
    else:  # a valid library of another function, with its own (matching) checksum
        _, other, _ = _child(tmp_path / "other", name="tossopt_other_fn")
        shutil.copyfile(other, library)
        shutil.copyfile(checksum_path(other), checksum_path(library))
    damaged = library.read_bytes() if library.exists() else None
    compiled, again, value = _child(cache)
    assert again == library
    assert compiled and value == pytest.approx(EXPECTED, abs=1e-12)
    assert _intact(library) and (damage in ("no checksum", "wrong checksum") or library.read_bytes() != damaged)
    assert _child(cache)[0]  # and the next process loads the rebuilt entry


@needs_gcc
def test_an_unreadable_cache_leaves_the_compiled_function_in_use(tmp_path):
    cache = tmp_path / "cache"
    cache.write_text("a file where the cache folder should be")
    compiled, _, value = _child(cache)
    assert compiled and value == pytest.approx(EXPECTED, abs=1e-12)


@needs_gcc
def test_sync_compiles_in_the_constructor_and_compile_all_waits_for_the_rest(tmp_path, monkeypatch):
    monkeypatch.setenv("TOSSOPT_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 2)
    monkeypatch.setenv("TOSSOPT_COMPILE", "sync")
    now = CompiledFunction(ca.Function("tossopt_sync_fn", [x], [ca.cos(x)]), "sync")
    assert now.compiled
    monkeypatch.delenv("TOSSOPT_COMPILE")
    later = CompiledFunction(ca.Function("tossopt_later_fn", [x], [ca.tan(x)]), "later")
    assert compile_all(300) and later.compiled


def test_a_compile_running_at_exit_is_killed_with_its_children_and_leaves_nothing(tmp_path):
    """A background compile (here a stand-in gcc that starts a child and waits) is killed when the
    process exits: no process of it is left, and nothing reaches the cache or the temporary folder."""
    bin_dir, cache, tmp, pids = tmp_path / "bin", tmp_path / "cache", tmp_path / "tmp", tmp_path / "pids"
    bin_dir.mkdir()
    tmp.mkdir()
    gcc = bin_dir / "gcc"
    gcc.write_text(f"#!/bin/sh\nsleep 300 &\necho $! $$ > {pids}.part\nmv {pids}.part {pids}\nwait\n")
    gcc.chmod(0o755)
    script = textwrap.dedent(f"""
        import os, time, casadi as ca
        from tossopt.codegen import CompiledFunction
        x = ca.SX.sym("x", 2)
        compiled = CompiledFunction(ca.Function("tossopt_exit_fn", [x], [ca.sin(x)]), "exit")
        for _ in range(500):
            if os.path.exists({str(pids)!r}):
                break
            time.sleep(0.01)
        print(compiled.compiled)
    """)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "TOSSOPT_CACHE": str(cache),
           "TMPDIR": str(tmp)}
    env.pop("TOSSOPT_COMPILE", None)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False"]
    children = [int(p) for p in pids.read_text().split()]
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in children)
    assert not cache.exists() or not list(cache.iterdir())
    assert not list(tmp.iterdir())


def _alive(pid: int) -> bool:
    """Whether a process runs (a zombie waiting to be reaped does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


@needs_gcc
def test_a_keyed_library_loads_later_without_its_code_generated_and_a_bad_index_costs_only_a_rebuild(
        tmp_path, monkeypatch):
    from tossopt.codegen import CompiledLibrary

    monkeypatch.setenv("TOSSOPT_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("tossopt_keyed_fn", [x], [ca.sin(x) * ca.exp(x[0]) + ca.dot(x, x)])
    made = []

    def functions():
        made.append(1)
        return [f]

    first = CompiledLibrary(functions, "keyed", background=False, key="f of x", names=["tossopt_keyed_fn"])
    assert first.compiled and made == [1]
    again = CompiledLibrary(functions, "keyed", background=False, key="f of x", names=["tossopt_keyed_fn"])
    assert again.compiled and made == [1] and again.library == first.library  # no code generated
    value = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.array(again.function("tossopt_keyed_fn")(value)), np.array(f(value)), atol=1e-14, rtol=0)
    other = CompiledLibrary(functions, "keyed", background=False, key="g of x", names=["tossopt_keyed_fn"])
    assert made == [1, 1] and other.library == first.library  # another key: generated (the same code here)
    for index in tmp_path.glob("keyed-index-*"):  # an index naming what is not a library of this name
        index.write_text("../elsewhere.so")
    damaged = CompiledLibrary(functions, "keyed", background=False, key="f of x", names=["tossopt_keyed_fn"])
    assert damaged.compiled and made == [1, 1, 1] and damaged.library == first.library
    first.library.write_bytes(b"")  # a damaged library the index names: rebuilt
    rebuilt = CompiledLibrary(functions, "keyed", background=False, key="f of x", names=["tossopt_keyed_fn"])
    assert rebuilt.compiled and made == [1, 1, 1, 1] and _intact(rebuilt.library)
