"""Physical interaction of :class:`~.client.KstClient`: hand guiding and the double hit on the tool.

:class:`KstGuiding` starts KUKA's hand guiding (``handGuiding``) and KST's precise hand guiding
(``preciseHandGuiding1/2``), which end when the operator presses the flange button, so their waits
are bounded by ``motion_timeout`` only. The double-hit functions poll the TCP force on the PC and
detect two taps with :class:`~.interaction.DoubleHitDetector` (KST's
``performEventFunctionAtDoubleHit`` and ``moveWaitForDTWhenInterrupted``).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import numpy as np

from ...errors import ConfigurationError, InputValueError
from . import codec
from .interaction import DoubleHitDetector
from .motions import KstMotions

log = logging.getLogger(__name__)

#: Largest distance of the tool's centre of mass from the flange for precise hand guiding [m].
MAX_TOOL_COM = 0.5


class KstGuiding(KstMotions):
    """Hand guiding and double-hit detection (see the module docstring); builds on :class:`~.motions.KstMotions`."""

    def start_hand_guiding(self) -> None:
        """KUKA hand-guiding until the flange button ends it (``startHandGuiding``; LTS server: returns at once)."""
        self._main_thread("handGuiding")
        self._send(codec.HAND_GUIDING)
        self._check_word(self._readline(self.motion_timeout, "handGuiding"), codec.ACK, "handGuiding")

    def start_precise_hand_guiding(self, tool_mass: float, tool_com) -> None:
        """KST's precise hand-guiding (``startPreciseHandGuiding``) with the tool's mass [kg] and COM (3,)
        [m, flange frame]; the variant follows the model (1 = 7 R800, 2 = 14 R820).

        Raises
        ------
        ConfigurationError
            A tool mass < 0 kg or not finite, or a COM that is not (3,) within 0.5 m of the flange.
        """
        self._main_thread("preciseHandGuiding")
        mass = float(tool_mass)
        com = np.asarray(tool_com, dtype=float)
        if not (math.isfinite(mass) and mass >= 0) or com.shape != (3,) or not np.linalg.norm(com) <= MAX_TOOL_COM:
            raise ConfigurationError(
                f"precise hand-guiding needs a tool mass >= 0 kg and a COM (3,) within {MAX_TOOL_COM} m of the "
                f"flange; got {tool_mass!r} kg, COM {tool_com!r}"
            )
        variant = 1 if self.model.name.startswith("iiwa7") else 2
        data = codec.encode_precise_hand_guiding(variant, mass * 9.81, com)
        self._send(data)
        self._check_word(self._readline(self.motion_timeout, "preciseHandGuiding"), codec.ACK, "preciseHandGuiding")

    def event_at_double_hit(self) -> None:
        """Default event of :meth:`wait_double_hit` (KST ``eventFunctionAtDoubleHit``): logs it."""
        log.info("double hit detected at the end-effector")

    def wait_double_hit(
        self,
        callback: Callable[[], object] | None = None,
        axis: int = 2,
        timeout: float | None = None,
        detector: DoubleHitDetector | None = None,
        poll: float = 0.005,
    ) -> bool:
        """Poll the TCP force until the operator taps the tool twice along ``axis`` (0, 1, 2 = TCP x, y, z),
        then call ``callback`` (default :meth:`event_at_double_hit`). Returns False on ``timeout`` [s]
        (``performEventFunctionAtDoubleHit``)."""
        if axis not in (0, 1, 2):
            raise InputValueError(f"axis must be 0, 1 or 2, got {axis!r}")
        det = detector or DoubleHitDetector()
        t0 = time.monotonic()
        while timeout is None or time.monotonic() - t0 < timeout:
            f = self.tcp_force()
            if det.feed(f[axis], time.monotonic() - t0):
                (callback or self.event_at_double_hit)()
                return True
            time.sleep(poll)
        return False

    def move_line_wait_double_hit(
        self,
        T,
        speed: float = 0.05,
        torque_limit: float = 10.0,
        conditions=None,
        axis: int = 2,
        max_interruptions: int = 10,
        timeout: float | None = None,
    ) -> bool:
        """Line that stops on contact (external torque beyond ``torque_limit`` N m on any joint, or
        ``conditions``), waits until the contact is released and the operator taps the tool twice along
        ``axis``, and goes on once the second tap is released too (a motion resumed under the hand
        would stop on it again); True once the target is reached, False if the contact is not
        released or no double hit came within ``timeout`` s (``moveWaitForDTWhenInterrupted``)."""
        if conditions is None:
            if not torque_limit > 0:
                raise InputValueError(f"torque_limit must be > 0 N m, got {torque_limit}")
            conditions = [(j, -torque_limit, torque_limit) for j in range(1, 8)]
        for _ in range(int(max_interruptions) + 1):
            baseline = float(self.tcp_force()[axis])
            if self.move_line_conditional(T, speed, conditions):
                return True
            det = DoubleHitDetector(baseline=baseline)
            deadline = None if timeout is None else time.monotonic() + timeout
            if not (
                self._released(axis, baseline, 0.5 * det.threshold, deadline)
                and self.wait_double_hit(
                    axis=axis, detector=det, timeout=None if deadline is None else max(0.0, deadline - time.monotonic())
                )
                and self._released(axis, baseline, 0.5 * det.threshold, deadline)
            ):
                return False
        return False

    def _released(self, axis: int, baseline: float, band: float, deadline: float | None) -> bool:
        """Poll the TCP force until it is within ``band`` N of ``baseline`` along ``axis`` (the hand is
        off the tool); False if ``deadline`` (time.monotonic) passes first."""
        while abs(self.tcp_force()[axis] - baseline) > band:
            if deadline is not None and time.monotonic() > deadline:
                return False
            time.sleep(0.005)
        return True


__all__ = ["KstGuiding", "MAX_TOOL_COM"]
