"""Inverse dynamics of a Pinocchio model in CasADi, compiled and evaluated on many samples at once.

The plan checks need the joint torques and the grasped ball's placement at every 1 ms sample
of a throw (a few hundred samples). Calling ``pinocchio.rnea`` from Python costs a few
microseconds of call overhead per sample, several times the work itself; here the same
recursive Newton–Euler algorithm, with Pinocchio's conventions (spatial quantities in each
joint's local frame, gravity as a base acceleration), is written once as a CasADi expression
of the model's own joint placements and inertias, compiled with CasADi's code generation
(:mod:`tossopt.codegen`), and evaluated over blocks of samples in one call. Tests hold it equal
to ``pinocchio.rnea`` and to Pinocchio's frame placements to 1e-10;
:func:`tossopt.checks.verify_plan` also re-evaluates the samples that bind with
``pinocchio.rnea`` itself. Every object here may be used from many threads at once.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ..codegen import CompiledFunction
from ..kinematics import axis_rotation, frame_placement, joint_axis_and_kind

BLOCK = 256
"""Samples evaluated per call of the compiled function."""
TAIL = 32
"""Samples per call for what is left of a batch after its full blocks."""


@dataclass(frozen=True)
class LineSamples:
    """What the plan checks keep of a stroke's samples (every ``dt`` on the trajectory's clock,
    the release and the end included; see :meth:`ThrowTrajectory.times`).

    Attributes:
        count: the samples.
        path_range: (2,) the smallest and largest path position ``s``.
        path_peaks: (3,) the largest ``|ṡ|``, ``|s̈|``, ``|s⃛|``.
        lowest: the lowest ball-centre height [m].
        peaks: (nq, 6 + nq) per joint: its largest ``|τ|`` over its effort limit, the sample
            where it is (the first), the path ``(s, ṡ, s̈, s⃛)`` there and the torques there [N·m].
    """

    count: int
    path_range: np.ndarray
    path_peaks: np.ndarray
    lowest: float
    peaks: np.ndarray

    @classmethod
    def from_samples(cls, path: tuple[np.ndarray, ...], torques: np.ndarray, heights: np.ndarray,
                     effort: np.ndarray) -> LineSamples:
        """The same from every sample's path (s, ṡ, s̈, s⃛), torques (N, nq) and ball height (N,)."""
        s, ds, dds, ddds = path
        ratios = np.abs(torques) / effort
        at = np.argmax(ratios, axis=0)
        columns = np.arange(torques.shape[1])
        peaks = np.column_stack([ratios[at, columns], at, *(x[at] for x in path), torques[at]])
        return cls(int(s.size), np.array([np.min(s), np.max(s)]),
                   np.array([np.max(np.abs(x)) for x in (ds, dds, ddds)]), float(np.min(heights)), peaks)


def rnea_expression(model: pin.Model, q: ca.SX, dq: ca.SX, ddq: ca.SX) -> ca.SX:
    """Joint torques ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`` [N·m] of a chain of 1-DOF joints."""
    n = model.njoints
    rot: list[ca.SX] = [ca.SX.eye(3)] * n   # rotation of joint i's frame in its parent's
    pos: list[ca.SX] = [ca.SX.zeros(3)] * n  # origin of joint i's frame in its parent's
    w: list[ca.SX] = [ca.SX.zeros(3)] * n    # spatial velocity (angular, linear at the origin)
    v: list[ca.SX] = [ca.SX.zeros(3)] * n
    dw: list[ca.SX] = [ca.SX.zeros(3)] * n   # spatial acceleration; the base "accelerates" up
    dv: list[ca.SX] = [ca.SX.zeros(3)] * n
    dv[0] = ca.SX(-np.asarray(model.gravity.linear, float))
    force: list[ca.SX] = [ca.SX.zeros(3)] * n
    torque: list[ca.SX] = [ca.SX.zeros(3)] * n
    axes: list[tuple[np.ndarray, str]] = [(np.zeros(3), "")] * n
    for i in range(1, n):
        joint = model.joints[i]
        axis, kind = joint_axis_and_kind(joint)
        axes[i] = (axis, kind)
        placement = model.jointPlacements[i]
        k = joint.idx_v
        s_w, s_v = (ca.DM(axis), ca.DM.zeros(3)) if kind == "revolute" else (ca.DM.zeros(3), ca.DM(axis))
        if kind == "revolute":
            rot[i] = ca.DM(placement.rotation) @ axis_rotation(axis, q[joint.idx_q])
            pos[i] = ca.SX(ca.DM(placement.translation))
        else:
            rot[i] = ca.SX(ca.DM(placement.rotation))
            pos[i] = ca.DM(placement.translation) + ca.DM(placement.rotation) @ ca.DM(axis) * q[joint.idx_q]
        p, r_t = pos[i], rot[i].T
        parent = model.parents[i]
        # Motion from the parent's frame to this joint's: ω' = Rᵀω, v' = Rᵀ(v + ω × p).
        w_i = r_t @ w[parent] + s_w * dq[k]
        v_i = r_t @ (v[parent] + ca.cross(w[parent], p)) + s_v * dq[k]
        dw_i = r_t @ dw[parent] + s_w * ddq[k] + ca.cross(w_i, s_w * dq[k])
        dv_i = (r_t @ (dv[parent] + ca.cross(dw[parent], p)) + s_v * ddq[k]
                + ca.cross(v_i, s_w * dq[k]) + ca.cross(w_i, s_v * dq[k]))
        w[i], v[i], dw[i], dv[i] = w_i, v_i, dw_i, dv_i
        inertia = model.inertias[i]
        mass, com, rot_inertia = float(inertia.mass), ca.DM(inertia.lever), ca.DM(inertia.inertia)
        h_lin = mass * (v_i - ca.cross(com, w_i))
        h_ang = rot_inertia @ w_i + ca.cross(com, h_lin)
        f_lin = mass * (dv_i - ca.cross(com, dw_i))
        f_ang = rot_inertia @ dw_i + ca.cross(com, f_lin)
        # f = I a + v ×* (I v), with (ω, v) ×* (n, f) = (ω × n + v × f, ω × f).
        force[i] = f_lin + ca.cross(w_i, h_lin)
        torque[i] = f_ang + ca.cross(w_i, h_ang) + ca.cross(v_i, h_lin)
    tau = ca.SX.zeros(model.nv)
    for i in range(n - 1, 0, -1):
        joint = model.joints[i]
        axis, kind = axes[i]
        tau[joint.idx_v] = ca.dot(ca.DM(axis), torque[i] if kind == "revolute" else force[i])
        parent = model.parents[i]
        if parent > 0:
            f_p = rot[i] @ force[i]
            force[parent] = force[parent] + f_p
            torque[parent] = torque[parent] + rot[i] @ torque[i] + ca.cross(pos[i], f_p)
    return tau


class Blocked:
    """A per-sample CasADi function mapped over :data:`BLOCK` samples (and over :data:`TAIL`
    samples, for the rest of a batch), compiled, evaluated over any number of samples.

    The first inputs vary per sample (a row of ``numel`` values each), the last ``shared`` inputs
    are the same for every sample (vectors, passed once per call). Each thread fills buffers
    of its own.
    """

    def __init__(self, per_sample: ca.Function, name: str, *, shared: int = 0) -> None:
        n_in = per_sample.n_in()
        n_rows = n_in - shared
        self.widths = [int(per_sample.numel_in(i)) for i in range(n_rows)]
        self._shared_sizes = [int(per_sample.numel_in(n_rows + i)) for i in range(shared)]
        self.rows = int(per_sample.numel_out(0))
        self._maps: list[tuple[int, CompiledFunction]] = []
        for size, suffix in ((BLOCK, ""), (TAIL, "_tail")):
            flat = [ca.MX.sym(f"x{i}", w * size) for i, w in enumerate(self.widths)]
            common = [ca.MX.sym(f"p{i}", n) for i, n in enumerate(self._shared_sizes)]
            mapped = per_sample.map("mapped", "serial", size, list(range(n_rows, n_in)), [])
            blocked = mapped(*(ca.reshape(x, w, size) for x, w in zip(flat, self.widths)), *common)
            compiled = CompiledFunction(ca.Function(name + suffix, flat + common, [ca.vec(blocked)]), name + suffix,
                                        optimisation="-O3")
            self._maps.append((size, compiled))
        self._local = threading.local()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until both compiled versions are in use; True if they are."""
        return all([compiled.wait(timeout) for _, compiled in self._maps])

    def _buffers(self) -> list[tuple[int, CompiledFunction, list[np.ndarray], np.ndarray]]:
        """This thread's input and output buffers of each block size."""
        buffers = getattr(self._local, "buffers", None)
        if buffers is None:
            buffers = [(size, compiled, [np.zeros(w * size) for w in self.widths]
                        + [np.zeros(n) for n in self._shared_sizes], np.zeros(self.rows * size))
                       for size, compiled in self._maps]
            self._local.buffers = buffers
        return buffers

    def __call__(self, *samples: np.ndarray, shared: tuple[np.ndarray, ...] = ()) -> np.ndarray:
        """Rows (N, rows) of outputs at N samples, each per-sample input (N, width) (or (N,) for
        width 1), then the shared inputs."""
        maps = self._buffers()
        for _, _, buffers, _ in maps:
            for buffer, value in zip(buffers[len(self.widths):], shared):
                buffer[:] = np.ravel(value)
        n = samples[0].shape[0]
        out = np.empty((n, self.rows))
        start = 0
        while start < n:
            # Full blocks while they are filled at least half; the rest in tail blocks.
            size, compiled, buffers, result = maps[0 if n - start > BLOCK // 2 else 1]
            count = min(size, n - start)
            for buffer, values, width in zip(buffers, samples, self.widths):
                block = buffer.reshape(size, width)  # column-major (width, size) = row-major (size, width)
                block[:count] = values[start:start + count].reshape(count, width)
                block[count:] = 0.0
            compiled.evaluate(buffers, result)
            out[start:start + count] = result.reshape(size, self.rows)[:count]
            start += count
        return out


class SampledDynamics:
    """Torques and the object frame's placement of a model over many samples, in compiled code.

    Args:
        model: a Pinocchio model of 1-DOF joints (``nq == nv``).
        frame: the frame whose world placement is returned (the grasped ball's centre).
    """

    def __init__(self, model: pin.Model, frame: str) -> None:
        if model.nq != model.nv:
            raise NotImplementedError("SampledDynamics needs nq == nv (1-DOF joints)")
        q, dq, ddq = (ca.SX.sym(name, model.nq) for name in ("q", "dq", "ddq"))
        self._model, self._frame = model, frame
        self.nq = int(model.nq)
        self._stem = f"{model.name or 'robot'}_{self.nq}"
        position = frame_placement(model, frame, q)[1]
        # Along a straight joint line q = q_pre + s·u, from the path samples (s, ṡ, s̈): the
        # torques and the frame's height, without forming the joint samples in Python.
        path, q_pre, u = ca.SX.sym("path", 3), ca.SX.sym("q_pre", self.nq), ca.SX.sym("u", self.nq)
        q_s = q_pre + path[0] * u
        tau_s = ca.substitute(rnea_expression(model, q, dq, ddq), ca.vertcat(q, dq, ddq),
                              ca.vertcat(q_s, path[1] * u, path[2] * u))
        height = ca.substitute(position[2], q, q_s)
        line = ca.Function("line_dynamics", [path, q_pre, u], [ca.vertcat(tau_s, height)])
        self._line = Blocked(line, f"line_dynamics_{self._stem}", shared=2)
        self._lock = threading.Lock()
        self._dynamics: Blocked | None = None

    def _sample_dynamics(self) -> Blocked:
        """Torques and the frame's placement at any joint samples (built on first use, once
        however many threads ask: the plan checks use :meth:`along_line`)."""
        with self._lock:
            if self._dynamics is None:
                q, dq, ddq = (ca.SX.sym(name, self.nq) for name in ("q", "dq", "ddq"))
                rotation, position = frame_placement(self._model, self._frame, q)
                rows = ca.vertcat(rnea_expression(self._model, q, dq, ddq), position, ca.vec(rotation))
                self._dynamics = Blocked(ca.Function("sample_dynamics", [q, dq, ddq], [rows]),
                                         f"sampled_dynamics_{self._stem}")
            return self._dynamics

    def wait_compiled(self, timeout: float | None = None) -> bool:
        """Block until the functions built so far are compiled; True if they are."""
        built = [self._line] if self._dynamics is None else [self._line, self._dynamics]
        return all([f.wait(timeout) for f in built])

    def along_line(self, q_pre: np.ndarray, u: np.ndarray, s: np.ndarray, ds: np.ndarray, dds: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Torques (N, nq) [N·m] and frame heights (N,) [m] on the line ``q = q_pre + s·u`` at N
        path samples ``s, ṡ, s̈`` (joint velocity ``ṡ·u``, acceleration ``s̈·u``)."""
        out = self._line(np.stack([s, ds, dds], axis=1), shared=(q_pre, u))
        return out[:, :self.nq], out[:, self.nq]

    def evaluate(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Torques (N, nq) [N·m], frame positions (N, 3) [m] and rotations (N, 3, 3) at N samples."""
        out = self._sample_dynamics()(q, dq, ddq)
        rotations = out[:, self.nq + 3:].reshape(-1, 3, 3).transpose(0, 2, 1)  # column-major R
        return out[:, :self.nq], out[:, self.nq:self.nq + 3], rotations


_SHARED: dict[tuple[int, str], tuple[pin.Model, SampledDynamics]] = {}
_SHARED_LOCK = threading.Lock()


def sampled_dynamics(model: pin.Model, frame: str) -> SampledDynamics:
    """The (shared) :class:`SampledDynamics` of a model and frame, built on first use (once, if
    many threads ask at once)."""
    key = (id(model), frame)
    with _SHARED_LOCK:
        if key not in _SHARED:  # the model is kept with it, so its id cannot be reused
            _SHARED[key] = (model, SampledDynamics(model, frame))
        return _SHARED[key][1]
