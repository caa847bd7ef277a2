"""Meshcat playback of a throw: live on a local server, or as one self-contained HTML file.

Both run meshcat's server as a subprocess (``static_html`` asks the server for the scene) and
always stop it: ``vis.window.server_proc.kill()`` then ``wait()``, on success, on exceptions,
on Ctrl-C and (while ``Playback.wait`` runs) on SIGTERM.
"""

from __future__ import annotations

import contextlib
import io
import signal
import threading
import time
import warnings
import webbrowser
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

with warnings.catch_warnings():
    # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop; harmless, but fatal under -W error.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.animation

from ..errors import InvalidRequest
from .motion import ThrowMotion, is_sim_result
from .output import writable_file
from .scene import DEFAULT_FPS, Camera, build_scene

LOOP_REPETITIONS = 1000
"""Repetitions of a looping HTML playback (three.js needs a finite count)."""


def _start_server() -> meshcat.Visualizer:
    # meshcat prints its URL on start; callers print their own message instead.
    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer()


def _stop_server(vis: meshcat.Visualizer) -> None:
    window = vis.window
    proc = getattr(window, "server_proc", None)
    if proc is not None:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
    with contextlib.suppress(AttributeError):
        window.zmq_socket.close(linger=0)


@contextlib.contextmanager
def meshcat_server() -> Iterator[meshcat.Visualizer]:
    """A meshcat server on 127.0.0.1 for the ``with`` block, killed (and waited for) on exit.

    Yields:
        A ``meshcat.Visualizer`` connected to the new server.
    """
    vis = _start_server()
    try:
        yield vis
    finally:
        _stop_server(vis)


def save_html(plan_or_result: Any, path: str | Path, *, plan: Any = None, fps: float = DEFAULT_FPS,
              loop: bool = True, camera: Camera | None = None) -> Path:
    """Write a self-contained HTML playback of a throw (opens offline in any browser).

    Args:
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        path: the ``.html`` file to write.
        plan: the Plan a SimResult came from, if the result does not carry it.
        fps: animation frame rate [Hz].
        loop: replay the throw over and over (else play it once; meshcat's "Animations" menu
            replays it).
        camera: viewpoint; ``default_camera`` when omitted.

    Returns:
        The path written.

    Raises:
        InvalidRequest: ``path`` cannot be written (checked before the server starts), a ``fps``
            that is not positive, or something that is not a throw.
    """
    path = writable_file(path, "path")
    _check_fps(fps)
    _check_throw(plan_or_result, "save_html")
    with meshcat_server() as vis:
        animation, _ = build_scene(vis, plan_or_result, plan=plan, fps=fps, camera=camera, compact=True)
        vis.set_animation(animation, play=True, repetitions=LOOP_REPETITIONS if loop else 1)
        html = vis.static_html()
    path.write_text(html, encoding="utf-8")
    return path


class Playback:
    """A live meshcat playback; a context manager that stops its server on exit.

    Attributes:
        url: the viewer's address on 127.0.0.1.
        motion: the throw as played (resampled at the animation rate).
    """

    def __init__(self, vis: meshcat.Visualizer, animation: meshcat.animation.Animation,
                 motion: ThrowMotion, repetitions: int) -> None:
        self._vis: meshcat.Visualizer | None = vis
        self._animation = animation
        self._repetitions = repetitions
        self.motion = motion
        self.url: str = vis.url()
        self._proc = vis.window.server_proc

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"Playback({self.url}, {state}, {self.motion.duration:.2f} s of motion)"

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The meshcat visualizer, for drawing more into the scene.

        Raises:
            RuntimeError: once the playback is closed.
        """
        if self._vis is None:
            raise RuntimeError("the playback is closed: its meshcat server has been stopped")
        return self._vis

    @property
    def server_process(self) -> Any:
        """The meshcat server's ``subprocess.Popen`` (kept after ``close`` to check it is gone)."""
        return self._proc

    @property
    def running(self) -> bool:
        """Whether the meshcat server process is alive."""
        return self._vis is not None and self._proc.poll() is None

    def replay(self) -> None:
        """Play the throw again from the start in every connected browser."""
        self.visualizer.set_animation(self._animation, play=True, repetitions=self._repetitions)

    def wait(self, timeout: float | None = None) -> None:
        """Block until Ctrl-C (or SIGTERM), or for ``timeout`` [s]; then the caller's ``with`` ends.

        Ctrl-C ends the wait quietly: leaving the ``with`` block then stops the server.
        """
        if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                    or not timeout >= 0):
            raise InvalidRequest(f"timeout must be a number of seconds >= 0, or None to wait until Ctrl-C; "
                                 f"got {timeout!r}")
        deadline = None if timeout is None else time.monotonic() + timeout
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
        try:
            while self.running and (deadline is None or time.monotonic() < deadline):
                time.sleep(0.1 if deadline is None else min(0.1, max(0.0, deadline - time.monotonic())))
        except KeyboardInterrupt:
            pass
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

    def close(self) -> None:
        """Stop the meshcat server (kill, then wait for it); safe to call twice."""
        if self._vis is not None:
            vis, self._vis = self._vis, None
            _stop_server(vis)

    def __enter__(self) -> Playback:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


def _check_fps(fps: Any) -> None:
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps <= 1000:
        raise InvalidRequest(f"fps must be a frame rate in (0, 1000] Hz, got {fps!r}")


def _check_throw(obj: Any, caller: str) -> None:
    if not (isinstance(obj, ThrowMotion) or is_sim_result(obj) or hasattr(obj, "trajectory")):
        raise InvalidRequest(f"{caller}() takes a Plan, a SimResult or a ThrowMotion, got {type(obj).__name__}")


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def play(plan_or_result: Any, *, plan: Any = None, open_browser: bool = False, fps: float = DEFAULT_FPS,
         repetitions: int = 1, camera: Camera | None = None) -> Playback:
    """Start a meshcat server on 127.0.0.1, print its URL and play the throw there.

    Use it as a context manager so the server always stops::

        with tossopt.viz.play(plan) as playback:
            playback.wait()          # until Ctrl-C

    A browser that connects later gets the whole scene and the animation from the start.

    Args:
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        plan: the Plan a SimResult came from, if the result does not carry it.
        open_browser: also open the URL in the default web browser.
        fps: animation frame rate [Hz].
        repetitions: how many times the animation plays.
        camera: viewpoint; ``default_camera`` when omitted.

    Returns:
        The running ``Playback``.

    Raises:
        InvalidRequest: a ``fps`` that is not positive, ``repetitions`` not a whole number >= 1,
            or something that is not a throw (checked before the server starts).
    """
    _check_fps(fps)
    if isinstance(repetitions, bool) or not isinstance(repetitions, int) or repetitions < 1:
        raise InvalidRequest(f"repetitions must be a whole number >= 1, got {repetitions!r}")
    _check_throw(plan_or_result, "play")
    vis = _start_server()
    try:
        animation, motion = build_scene(vis, plan_or_result, plan=plan, fps=fps, camera=camera)
        playback = Playback(vis, animation, motion, repetitions)
        playback.replay()
    except BaseException:
        _stop_server(vis)
        raise
    print(f"tossopt playback at {playback.url} (Ctrl-C to stop)", flush=True)
    if open_browser:
        webbrowser.open(playback.url, new=2)
    return playback
