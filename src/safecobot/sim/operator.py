"""A simulated operator who hand-guides the robot at its handle on the twin (seeded).

The operator makes straight strokes: rest, push along a direction with a force that rises and falls
smoothly (raised-cosine ramps), and lets go once the handle has travelled the stroke length. The
force is not a clean push along one axis, as a real hand's is not (values from the hand-tremor and
manual-guidance literature, order of magnitude only):

* **misalignment**: the push leans off the intended direction by a fixed random angle per stroke
  (``misalign_deg`` standard deviation, about 5 degrees), so a 20 N push has ~2 N off-axis;
* **wander**: a slow random force (Ornstein-Uhlenbeck, ``wander_n`` standard deviation, ``wander_tau``
  correlation time) on every axis;
* **tremor**: physiological tremor, three sinusoids at random frequencies in 8-12 Hz with random
  phases, ``tremor_n`` RMS per axis, plus a grip moment with its own wander and tremor;
* **visual correction**: the operator watches the handle and pushes it back towards the intended
  line, ``correction_gain`` [N/m] on the perpendicular error seen ``reaction_delay`` seconds ago (human
  visuo-motor delay ~0.15-0.2 s), ignoring errors below ``visual_deadband``, at most
  ``correction_max``.

Every part of the hand's force rises and falls with the grip (the raised-cosine level of the
stroke), so taking the hand off is smooth.

The same seed gives the same feed-forward profile (misalignment, wander, tremor) whatever the robot
does; the correction and the stroke end depend on where the handle actually is.

Applied with a :class:`~safecobot.sim.TwinRobot` hook (``hooks=(operator.apply,)``): the force acts
at the ``tcp`` site (the handle) of the ``tool`` body through ``xfrc_applied``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigurationError

REST, RAMP_UP, PUSH, RAMP_DOWN, DONE = "rest", "ramp_up", "push", "ramp_down", "done"


@dataclass(frozen=True)
class Stroke:
    """One straight stroke: ``direction`` (3,) in the world/base axes, ``length`` [m], ``force`` [N]."""

    direction: tuple
    length: float = 0.2
    force: float = 20.0
    rest_before: float = 0.5
    ramp: float = 0.3

    def __post_init__(self) -> None:
        try:
            d = np.asarray(self.direction, dtype=float)
            nums = [float(v) for v in (self.length, self.force, self.rest_before, self.ramp)]
        except (TypeError, ValueError):
            raise ConfigurationError(
                "a stroke's direction must be 3 numbers and its length, force, rest_before and ramp numbers, "
                f"got {self}"
            ) from None
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) < 1e-9:
            raise ConfigurationError(f"direction must be a non-zero finite 3-vector, got {self.direction}")
        length, force, rest, ramp = nums
        if not (all(math.isfinite(v) for v in nums) and length > 0 and force > 0 and rest >= 0 and ramp > 0):
            raise ConfigurationError(
                "a stroke's length [m], force [N] and ramp [s] must be finite and > 0 and rest_before [s] >= 0, "
                f"got {length}, {force}, {ramp}, {rest}"
            )


@dataclass
class SimulatedOperator:
    """Forces at the handle following :class:`Stroke` s (see the module docstring).

    Parameters
    ----------
    strokes : tuple of Stroke
    seed : int
    misalign_deg, wander_n, wander_tau, tremor_n : float
        Feed-forward imperfections (degrees, N, s, N RMS per axis).
    moment_n_m, moment_tremor_n_m : float
        Grip-moment wander and tremor [N m].
    correction_gain, correction_max : float
        Visual correction [N/m] on the perpendicular error, and its largest force [N].
    reaction_delay, visual_deadband : float
        [s], [m].
    hold_after : float
        Rest after the last stroke [s].
    """

    strokes: tuple
    seed: int = 0
    misalign_deg: float = 5.0
    wander_n: float = 0.8
    wander_tau: float = 0.5
    tremor_n: float = 0.5
    moment_n_m: float = 0.05
    moment_tremor_n_m: float = 0.02
    correction_gain: float = 400.0
    correction_max: float = 15.0
    reaction_delay: float = 0.15
    visual_deadband: float = 0.0005
    hold_after: float = 0.5
    log: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not self.strokes or not all(isinstance(s, Stroke) for s in self.strokes):
            raise ConfigurationError(f"strokes must be a non-empty tuple of Stroke, got {self.strokes!r}")
        for name in (
            "misalign_deg",
            "wander_n",
            "wander_tau",
            "tremor_n",
            "moment_n_m",
            "moment_tremor_n_m",
            "correction_gain",
            "correction_max",
            "reaction_delay",
            "visual_deadband",
            "hold_after",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0.0):
                raise ConfigurationError(f"{name} must be a finite number >= 0, got {v!r}")
        if not self.wander_tau > 0.0:
            raise ConfigurationError(f"wander_tau must be > 0 s, got {self.wander_tau}")
        rng = np.random.default_rng(self.seed)
        self._dirs = []
        for s in self.strokes:
            d = np.asarray(s.direction, float) / np.linalg.norm(s.direction)
            # a random tilt of the push, about an axis perpendicular to d
            perp = np.cross(d, rng.standard_normal(3))
            perp /= np.linalg.norm(perp)
            ang = math.radians(self.misalign_deg) * rng.standard_normal()
            push = d * math.cos(ang) + perp * math.sin(ang)
            self._dirs.append((d, push))
        self._freq = rng.uniform(8.0, 12.0, size=(2, 3, 3))  # force / moment, axis, component
        self._phase = rng.uniform(0.0, 2 * math.pi, size=(2, 3, 3))
        self._rng = rng
        self._wander = np.zeros(6)
        self._t_last: float | None = None
        self._history: deque[tuple[float, np.ndarray]] = deque()
        self._k = 0
        self._phase_name = REST
        self._t_phase = 0.0
        self._start: np.ndarray | None = None
        self._level = 0.0
        self._level0 = 0.0
        self._body: int | None = None
        self._site: int | None = None
        self.done = False
        self.force = np.zeros(3)
        self.moment = np.zeros(3)
        self.log = {"t": [], "force": [], "moment": [], "stroke": [], "phase": []}

    @property
    def stroke_index(self) -> int:
        """Index of the current stroke (len(strokes) when all are done)."""
        return self._k

    @property
    def phase(self) -> str:
        return self._phase_name

    def _ff(self, t: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Wander + tremor force and moment (feed-forward imperfections) at time t."""
        a = math.exp(-dt / self.wander_tau) if dt > 0 else 1.0
        sig = np.array([self.wander_n] * 3 + [self.moment_n_m] * 3)
        self._wander = a * self._wander + math.sqrt(max(1.0 - a * a, 0.0)) * sig * self._rng.standard_normal(6)
        amp = np.array([self.tremor_n, self.moment_tremor_n_m]) * math.sqrt(2.0 / 3.0)  # RMS per axis
        trem = np.sin(2 * math.pi * self._freq * t + self._phase).sum(axis=2) * amp[:, None]
        return self._wander[:3] + trem[0], self._wander[3:] + trem[1]

    def force_at(self, t: float, handle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force [N] and moment [N m] (world axes) the hand applies at time t with the handle at ``handle`` (3,)."""
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        self._history.append((t, handle.copy()))
        while len(self._history) > 1 and self._history[1][0] <= t - self.reaction_delay:
            self._history.popleft()
        seen = self._history[0][1]
        f_ff, m_ff = self._ff(t, dt)
        if self._k >= len(self.strokes):
            self.done = True
            self._phase_name = DONE
            return np.zeros(3), np.zeros(3)
        s = self.strokes[self._k]
        d, push = self._dirs[self._k]
        self._t_phase += dt
        ph = self._phase_name
        if ph == REST and self._t_phase >= s.rest_before:
            ph, self._t_phase, self._start = RAMP_UP, 0.0, handle.copy()
        if self._start is None:
            self._start = handle.copy()
        travelled = float((handle - self._start) @ d)
        if ph == RAMP_UP and self._t_phase >= s.ramp:
            ph, self._t_phase = PUSH, 0.0
        if ph in (RAMP_UP, PUSH) and travelled >= s.length:
            ph, self._t_phase, self._level0 = RAMP_DOWN, 0.0, self._level
        if ph == RAMP_DOWN and self._t_phase >= s.ramp:
            self._k += 1
            self._t_phase, self._start = 0.0, None
            ph = REST if self._k < len(self.strokes) else DONE
        self._phase_name = ph
        if ph == RAMP_UP:
            self._level = 0.5 * (1.0 - math.cos(math.pi * self._t_phase / s.ramp))
        elif ph == PUSH:
            self._level = 1.0
        elif ph == RAMP_DOWN:
            self._level = self._level0 * 0.5 * (1.0 + math.cos(math.pi * self._t_phase / s.ramp))
        else:
            self._level = 0.0
        if ph == DONE:
            self.done = True
            return np.zeros(3), np.zeros(3)
        grip = self._level > 0.0
        force = self._level * s.force * push
        moment = np.zeros(3)
        if grip:  # the hand is on the handle: imperfections and correction act
            line = self._start if self._start is not None else seen
            err = seen - line
            err -= (err @ d) * d
            e = float(np.linalg.norm(err))
            corr = np.zeros(3)
            if e > self.visual_deadband:
                corr = -self.correction_gain * err * (1.0 - self.visual_deadband / e)
                c = float(np.linalg.norm(corr))
                if c > self.correction_max:
                    corr *= self.correction_max / c
            force = force + self._level * (f_ff + corr)  # everything fades in and out with the grip
            moment = self._level * m_ff
        return force, moment

    def apply(self, data, t: float) -> None:
        """TwinRobot hook: set ``xfrc_applied`` of the tool body to the hand's force at the handle."""
        if self._body is None:
            m = data.model
            self._body = m.body("tool").id
            self._site = m.site("tcp").id
        handle = data.site_xpos[self._site]
        f, mo = self.force_at(t, np.array(handle))
        com = data.xipos[self._body]
        r = handle - com
        tau = mo + np.array([r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]])
        data.xfrc_applied[self._body, :3] = f
        data.xfrc_applied[self._body, 3:] = tau
        self.force, self.moment = f, mo
        lg = self.log
        lg["t"].append(t)
        lg["force"].append(f)
        lg["moment"].append(mo)
        lg["stroke"].append(self._k)
        lg["phase"].append(self._phase_name)


__all__ = ["Stroke", "SimulatedOperator"]
