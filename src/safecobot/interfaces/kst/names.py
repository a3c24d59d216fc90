"""The KST (MATLAB) and iiwaPy3 names of :class:`~.client.KstClient`'s methods, declared statically.

:class:`KstNames` adds every name that MATLAB's ``KST`` class and iiwaPy3 use, with **the same SI
arguments** as the Pythonic methods (m, rad, s, N, N m; 4x4 poses), not KST's mm and A-B-C angles:

* a plain alias is a class attribute bound to the Pythonic method (``movePTPJointSpace =
  KstRobot.move_joints``): the same function, so ``inspect``, IDEs and mypy see its signature;
* a name that fixes an argument is a small explicit method: the ``nonBlocking_*`` motions
  (``wait=False``), the per-plane arcs and ellipses, the relative lines, the conditional home and
  transport motions, the ``feedback=`` variants of the streamed sends, the output setters
  (``setBlueOn``) and the input getters (``getPin3State``);
* the general-purpose ``gen_*`` are :mod:`.general`'s functions bound to the client's model.

The misspellings that the original clients use (``movePTPCirc1OrintationInter``,
``getEEFCartizianPosition``, ``gen_partialJacobeian``, ...) are kept as aliases too.
"""

from __future__ import annotations

import numpy as np

from ...kinematics import IKResult
from . import general
from .motions import HOME_POSITION, TRANSPORT_POSITION
from .robot import KstRobot

_R = KstRobot


class KstNames(KstRobot):
    """Every KST and iiwaPy3 method name (see the module docstring); builds on :class:`~.robot.KstRobot`."""

    # ================================================================== networking
    net_establishConnection = _R.connect
    netEstablishConnection = _R.connect
    net_turnOffServer = _R.close
    netTurnOffServer = _R.close
    net_pingIIWA = _R.ping
    net_updateDelay = _R.update_delay

    # ================================================================== soft real-time
    realTime_startDirectServoJoints = _R.start_joint_servo
    realTime_stopDirectServoJoints = _R.stop_servo
    realTime_startDirectServoCartesian = _R.start_cartesian_servo
    realTime_stopDirectServoCartesian = _R.stop_servo
    realTime_startVelControlJoints = _R.start_velocity_control
    realTime_stopVelControlJoints = _R.stop_servo
    realTime_startImpedanceJoints = _R.start_impedance
    realTime_stopImpedanceJoints = _R.stop_servo
    realTime_moveOnPathInJointSpace = _R.stream_joint_path
    sendJointsPositions = _R.send_joint_positions
    sendEEfPosition = _R.send_pose
    sendJointsVelocities = _R.send_joint_velocities

    # ------------------------------------------------------------------ joint targets with feedback
    def sendJointsPositionsGetMTorque(self, q) -> np.ndarray | None:
        """:meth:`send_joint_positions` with ``feedback="measured_torques"`` (7,) [N m]."""
        return self.send_joint_positions(q, feedback="measured_torques")

    sendJointsPositionsMTorque = sendJointsPositionsGetMTorque

    def sendJointsPositionsGetExTorque(self, q) -> np.ndarray | None:
        """:meth:`send_joint_positions` with ``feedback="external_torques"`` (7,) [N m]."""
        return self.send_joint_positions(q, feedback="external_torques")

    sendJointsPositionsExTorque = sendJointsPositionsGetExTorque

    def sendJointsPositionsGetActualJpos(self, q) -> np.ndarray | None:
        """:meth:`send_joint_positions` with ``feedback="joints"`` (7,) [rad]."""
        return self.send_joint_positions(q, feedback="joints")

    def sendJointsPositionsGetActualEEFpos(self, q) -> np.ndarray | None:
        """:meth:`send_joint_positions` with ``feedback="pose"`` (4, 4) [m]."""
        return self.send_joint_positions(q, feedback="pose")

    def sendJointsPositionsGetEEF_Force_rel_EEF(self, q) -> np.ndarray | None:
        """:meth:`send_joint_positions` with ``feedback="force"`` (3,) [N], TCP frame."""
        return self.send_joint_positions(q, feedback="force")

    # ------------------------------------------------------------------ Cartesian targets with feedback
    def sendEEfPositionGetMTorque(self, T) -> np.ndarray | None:
        """:meth:`send_pose` with ``feedback="measured_torques"`` (7,) [N m]."""
        return self.send_pose(T, feedback="measured_torques")

    sendEEfPositionMTorque = sendEEfPositionGetMTorque

    def sendEEfPositionGetExTorque(self, T) -> np.ndarray | None:
        """:meth:`send_pose` with ``feedback="external_torques"`` (7,) [N m]."""
        return self.send_pose(T, feedback="external_torques")

    sendEEfPositionExTorque = sendEEfPositionGetExTorque

    def sendEEfPositionGetActualJpos(self, T) -> np.ndarray | None:
        """:meth:`send_pose` with ``feedback="joints"`` (7,) [rad]."""
        return self.send_pose(T, feedback="joints")

    def sendEEfPositionGetActualEEFpos(self, T) -> np.ndarray | None:
        """:meth:`send_pose` with ``feedback="pose"`` (4, 4) [m]."""
        return self.send_pose(T, feedback="pose")

    def sendEEfPositionGetEEF_Force_rel_EEF(self, T) -> np.ndarray | None:
        """:meth:`send_pose` with ``feedback="force"`` (3,) [N], TCP frame."""
        return self.send_pose(T, feedback="force")

    # ------------------------------------------------------------------ joint velocities with feedback
    def sendJointsVelocitiesExTorques(self, qd) -> np.ndarray | None:
        """:meth:`send_joint_velocities` with ``feedback="external_torques"`` (7,) [N m]."""
        return self.send_joint_velocities(qd, feedback="external_torques")

    def sendJointsVelocitiesMTorques(self, qd) -> np.ndarray | None:
        """:meth:`send_joint_velocities` with ``feedback="measured_torques"`` (7,) [N m]."""
        return self.send_joint_velocities(qd, feedback="measured_torques")

    def sendJointsVelocitiesGetActualJpos(self, qd) -> np.ndarray | None:
        """:meth:`send_joint_velocities` with ``feedback="joints"`` (7,) [rad]."""
        return self.send_joint_velocities(qd, feedback="joints")

    def sendJointsVelocitiesGetActualEEfPos(self, qd) -> np.ndarray | None:
        """:meth:`send_joint_velocities` with ``feedback="pose"`` (4, 4) [m]."""
        return self.send_joint_velocities(qd, feedback="pose")

    # ================================================================== PTP
    movePTPJointSpace = _R.move_joints
    movePTPHomeJointSpace = _R.move_home
    movePTPTransportPositionJointSpace = _R.move_transport
    movePTPLineEEF = _R.move_line
    movePTPCirc1OrintationInter = _R.move_circle
    movePTPCirc1OrientationInterpolation = _R.move_circle
    movePTPArc_AC = _R.move_arc
    nonBlocking_isGoalReached = _R.is_goal_reached

    def movePTPLineEefRelBase(self, offset, speed: float = 0.05, wait: bool = True) -> bool | None:
        """:meth:`move_line_relative` by ``offset`` (3,) [m] in the base frame."""
        return self.move_line_relative(offset, "base", speed, wait)

    def movePTPLineEefRelEef(self, offset, speed: float = 0.05, wait: bool = True) -> bool | None:
        """:meth:`move_line_relative` by ``offset`` (3,) [m] in the TCP frame."""
        return self.move_line_relative(offset, "tool", speed, wait)

    def movePTPArcXY_AC(self, theta: float, centre, speed: float = 0.05, wait: bool = True) -> bool | None:
        """:meth:`move_arc_in_plane` in the xy plane."""
        return self.move_arc_in_plane("xy", theta, centre, speed, wait)

    def movePTPArcXZ_AC(self, theta: float, centre, speed: float = 0.05, wait: bool = True) -> bool | None:
        """:meth:`move_arc_in_plane` in the xz plane."""
        return self.move_arc_in_plane("xz", theta, centre, speed, wait)

    def movePTPArcYZ_AC(self, theta: float, centre, speed: float = 0.05, wait: bool = True) -> bool | None:
        """:meth:`move_arc_in_plane` in the yz plane."""
        return self.move_arc_in_plane("yz", theta, centre, speed, wait)

    def movePTPEllipseXY(self, semi_axes, speed: float = 0.05) -> None:
        """:meth:`move_ellipse` in the xy plane."""
        self.move_ellipse(semi_axes, "xy", speed)

    def movePTPEllipseXZ(self, semi_axes, speed: float = 0.05) -> None:
        """:meth:`move_ellipse` in the xz plane."""
        self.move_ellipse(semi_axes, "xz", speed)

    def movePTPEllipseYZ(self, semi_axes, speed: float = 0.05) -> None:
        """:meth:`move_ellipse` in the yz plane."""
        self.move_ellipse(semi_axes, "yz", speed)

    # ------------------------------------------------------------------ non-blocking PTP
    def nonBlocking_movePTPJointSpace(self, q, rel_vel: float = 0.1) -> None:
        """Non-blocking :meth:`move_joints` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_joints(q, rel_vel, wait=False)

    def nonBlocking_movePTPHomeJointSpace(self, rel_vel: float = 0.1) -> None:
        """Non-blocking :meth:`move_home` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_home(rel_vel, wait=False)

    def nonBlocking_movePTPTransportPositionJointSpace(self, rel_vel: float = 0.1) -> None:
        """Non-blocking :meth:`move_transport` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_transport(rel_vel, wait=False)

    def nonBlocking_movePTPLineEEF(self, T, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_line` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_line(T, speed, wait=False)

    def nonBlocking_movePTPArc_AC(self, theta: float, centre, axis, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_arc` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_arc(theta, centre, axis, speed, wait=False)

    def nonBlocking_movePTPCirc1OrientationInterpolation(self, T_via, T_end, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_circle` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."""
        self.move_circle(T_via, T_end, speed, wait=False)

    def nonBlocking_movePTPArcXY_AC(self, theta: float, centre, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_arc_in_plane` in the xy plane."""
        self.move_arc_in_plane("xy", theta, centre, speed, wait=False)

    def nonBlocking_movePTPArcXZ_AC(self, theta: float, centre, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_arc_in_plane` in the xz plane."""
        self.move_arc_in_plane("xz", theta, centre, speed, wait=False)

    def nonBlocking_movePTPArcYZ_AC(self, theta: float, centre, speed: float = 0.05) -> None:
        """Non-blocking :meth:`move_arc_in_plane` in the yz plane."""
        self.move_arc_in_plane("yz", theta, centre, speed, wait=False)

    # ------------------------------------------------------------------ torque-conditional PTP
    movePTP_ConditionalTorque_JointSpace = _R.move_joints_conditional
    movePTP_ConditionalTorque_LineEEF = _R.move_line_conditional
    movePTP_ConditionalTorque_LineEefRelBase = _R.move_line_relative_conditional
    movePTP_ConditionalTorque_Circ1OrientationInterpolation = _R.move_circle_conditional
    movePTP_ConditionalTorque_Arc_AC = _R.move_arc_conditional

    def movePTP_ConditionalTorque_HomeJointSpace(self, rel_vel: float, conditions) -> bool | None:
        """:meth:`move_joints_conditional` to :data:`~.motions.HOME_POSITION`."""
        return self.move_joints_conditional(HOME_POSITION, rel_vel, conditions)

    def movePTP_ConditionalTorque_TransportPositionJointSpace(self, rel_vel: float, conditions) -> bool | None:
        """:meth:`move_joints_conditional` to :data:`~.motions.TRANSPORT_POSITION`."""
        return self.move_joints_conditional(TRANSPORT_POSITION, rel_vel, conditions)

    def movePTP_ConditionalTorque_ArcXY_AC(
        self, theta: float, centre, speed: float, conditions, wait: bool = True
    ) -> bool | None:
        """:meth:`move_arc_in_plane_conditional` in the xy plane."""
        return self.move_arc_in_plane_conditional("xy", theta, centre, speed, conditions, wait)

    def movePTP_ConditionalTorque_ArcXZ_AC(
        self, theta: float, centre, speed: float, conditions, wait: bool = True
    ) -> bool | None:
        """:meth:`move_arc_in_plane_conditional` in the xz plane."""
        return self.move_arc_in_plane_conditional("xz", theta, centre, speed, conditions, wait)

    def movePTP_ConditionalTorque_ArcYZ_AC(
        self, theta: float, centre, speed: float, conditions, wait: bool = True
    ) -> bool | None:
        """:meth:`move_arc_in_plane_conditional` in the yz plane."""
        return self.move_arc_in_plane_conditional("yz", theta, centre, speed, conditions, wait)

    # ================================================================== setters
    def setBlueOn(self) -> None:
        """:meth:`set_output` ``("blue", True)`` (``blueOn``)."""
        self.set_output("blue", True)

    def setBlueOff(self) -> None:
        """:meth:`set_output` ``("blue", False)`` (``blueOff``)."""
        self.set_output("blue", False)

    def setPin1On(self) -> None:
        """:meth:`set_output` ``(1, True)`` (``pin1on``)."""
        self.set_output(1, True)

    def setPin1Off(self) -> None:
        """:meth:`set_output` ``(1, False)`` (``pin1off``)."""
        self.set_output(1, False)

    def setPin2On(self) -> None:
        """:meth:`set_output` ``(2, True)`` (``pin2on``)."""
        self.set_output(2, True)

    def setPin2Off(self) -> None:
        """:meth:`set_output` ``(2, False)`` (``pin2off``)."""
        self.set_output(2, False)

    def setPin11On(self) -> None:
        """:meth:`set_output` ``(11, True)`` (``pin11on``)."""
        self.set_output(11, True)

    def setPin11Off(self) -> None:
        """:meth:`set_output` ``(11, False)`` (``pin11off``)."""
        self.set_output(11, False)

    def setPin12On(self) -> None:
        """:meth:`set_output` ``(12, True)`` (``pin12on``)."""
        self.set_output(12, True)

    def setPin12Off(self) -> None:
        """:meth:`set_output` ``(12, False)`` (``pin12off``)."""
        self.set_output(12, False)

    # ================================================================== getters
    getJointsPos = _R.joint_positions
    getEEFPos = _R.tcp_pose
    getEEF_Force = _R.tcp_force
    getEEF_Moment = _R.tcp_moment
    getEEFCartesianPosition = _R.tcp_position
    getEEFCartizianPosition = _R.tcp_position
    getEEFCartesianOrientation = _R.tcp_rotation
    getEEFCartizianOrientation = _R.tcp_rotation
    getEEFOrientationR = _R.tcp_rotation
    getEEFOrientationQuat = _R.tcp_quaternion_wxyz
    getJointsExternalTorques = _R.external_torques
    getJointsMeasuredTorques = _R.measured_torques
    getMeasuredTorqueAtJoint = _R.measured_torque_at_joint
    getExternalTorqueAtJoint = _R.external_torque_at_joint

    def getPin3State(self) -> bool:
        """:meth:`input_pin` ``(3)``."""
        return self.input_pin(3)

    def getPin4State(self) -> bool:
        """:meth:`input_pin` ``(4)``."""
        return self.input_pin(4)

    def getPin10State(self) -> bool:
        """:meth:`input_pin` ``(10)``."""
        return self.input_pin(10)

    def getPin13State(self) -> bool:
        """:meth:`input_pin` ``(13)``."""
        return self.input_pin(13)

    def getPin16State(self) -> bool:
        """:meth:`input_pin` ``(16)``."""
        return self.input_pin(16)

    # ================================================================== general purpose (on self.model)
    def gen_DirectKinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """:func:`.general.gen_DirectKinematics` on this client's model: TCP pose (4, 4) [m], Jacobian (6, 7)."""
        return general.gen_DirectKinematics(self.model, q)

    directKinematics = gen_DirectKinematics

    def gen_partialJacobian(self, q, link: int, point) -> np.ndarray:
        """:func:`.general.gen_partialJacobian` on this client's model: Jacobian (6, 7) of ``point`` in ``link``."""
        return general.gen_partialJacobian(self.model, q, link, point)

    gen_partialJacobeian = gen_partialJacobian
    gen_partialJacobean = gen_partialJacobian

    def gen_InverseKinematics(self, q0, T, **kwargs) -> IKResult:
        """:func:`.general.gen_InverseKinematics` on this client's model."""
        return general.gen_InverseKinematics(self.model, q0, T, **kwargs)

    def gen_MassMatrix(self, q) -> np.ndarray:
        """:func:`.general.gen_MassMatrix` on this client's model (7, 7)."""
        return general.gen_MassMatrix(self.model, q)

    def gen_CoriolisMatrix(self, q, qd) -> np.ndarray:
        """:func:`.general.gen_CoriolisMatrix` on this client's model (7, 7)."""
        return general.gen_CoriolisMatrix(self.model, q, qd)

    def gen_CentrifugalMatrix(self, q) -> np.ndarray:
        """:func:`.general.gen_CentrifugalMatrix` on this client's model (7, 7)."""
        return general.gen_CentrifugalMatrix(self.model, q)

    def gen_GravityVector(self, q) -> np.ndarray:
        """:func:`.general.gen_GravityVector` on this client's model (7,) [N m]."""
        return general.gen_GravityVector(self.model, q)

    def gen_InverseDynamics(self, q, qd, qdd) -> np.ndarray:
        """:func:`.general.gen_InverseDynamics` on this client's model (7,) [N m]."""
        return general.gen_InverseDynamics(self.model, q, qd, qdd)

    def gen_DirectDynamics(self, q, qd, tau) -> np.ndarray:
        """:func:`.general.gen_DirectDynamics` on this client's model (7,) [rad/s^2]."""
        return general.gen_DirectDynamics(self.model, q, qd, tau)

    def gen_NullSpaceMatrix(self, q) -> np.ndarray:
        """:func:`.general.gen_NullSpaceMatrix` on this client's model (7, 7)."""
        return general.gen_NullSpaceMatrix(self.model, q)

    # ================================================================== physical interaction
    startHandGuiding = _R.start_hand_guiding
    startPreciseHandGuiding = _R.start_precise_hand_guiding
    preciseHandGuiding = _R.start_precise_hand_guiding
    performEventFunctionAtDoubleHit = _R.wait_double_hit
    eventFunctionAtDoubleHit = _R.event_at_double_hit
    moveWaitForDTWhenInterrupted = _R.move_line_wait_double_hit


__all__ = ["KstNames"]
