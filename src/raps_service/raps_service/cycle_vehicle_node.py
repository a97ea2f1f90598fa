"""Cycle vehicle node: no input → WheelDemand (t_k), the wheel demand of the interval (t_k, t_k+1].

The vehicle in backward mode (seed 000 Fig. 3-9): the day's drive cycle drives it (V_Des, A_Des through
the body, eq. 3-1 .. 3-7), so it steps on the clock alone. Wraps :class:`raps_service.cycle_vehicle.CycleVehicle`.
Parameters: ``vehicle.*``, ``ees.*`` and ``bms.*`` (M_EES of the pack), ``day.*`` and ``sim.step_s`` from
the node parameter file (raps_service.node_parameters).

To a fleet stack it is a vehicle as the APLA100-E is: ``odom`` (nav_msgs/Odometry, x the distance driven
along the cycle, the road taken as level and straight), ``/tf`` (odom -> base_link at that pose),
``robot_description`` and ``/tf_static`` of its URDF (parameter ``robot_model``, raps_lockstep.robot_model).

Status (:class:`raps_lockstep.diagnostics.OutputFields`): always OK (the cycle drives the body, nothing in
it can fail), with the cycle's speed, acceleration and wheel power as values.
"""
from __future__ import annotations

from typing import Any, Mapping

from nav_msgs.msg import Odometry
from raps_msgs.msg import WheelDemand as WheelDemandMsg
from tf2_msgs.msg import TFMessage

from raps_core import cdr, signals
from raps_lockstep import diagnostics, robot_model
from raps_lockstep.node import Output, signal_output
from raps_lockstep.node_main import main_of
from raps_service import components
from raps_service.service_node import ServiceNode
from raps_service.cycle_vehicle import CycleVehicle
from raps_service.service_signals import WheelDemand


class CycleVehicleNode(ServiceNode):
    """Thin wrapper around :class:`raps_service.cycle_vehicle.CycleVehicle`."""


    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "cycle_vehicle", sections=components.CYCLE_VEHICLE_SECTIONS, inputs=[],
            outputs=[signal_output("wheel/demand", WheelDemandMsg, WheelDemand),
                     Output("odom", Odometry, self._encode_odometry),
                     Output(robot_model.TF_TOPIC, TFMessage, self._encode_tf)], **node_kwargs)
        self._model = robot_model.RobotModel(self, self.robot_model_name())
        self._travelled_m = 0.0
        self._position_m = 0.0

    def _encode_odometry(self, demand: WheelDemand, stamp_ns: int) -> bytes:
        # Called once a step, in order (before /tf): the position at t_k is the distance of the intervals
        # before it; this step's demand drives (t_k, t_k+1] at speed_mps.
        self._position_m = self._travelled_m
        self._travelled_m += demand.speed_mps * self.dt_s
        return cdr.encode_odometry(signals.Odometry(position_m=self._position_m, speed_mps=demand.speed_mps,
                                                    gradient_permille=0.0), stamp_ns,
                                   self._model.odom_frame, self._model.base_frame)

    def _encode_tf(self, demand: WheelDemand, stamp_ns: int) -> bytes:
        return self._model.tf_cdr(self._position_m, 0.0, stamp_ns)

    def make_component(self, params: Mapping[str, Any]) -> CycleVehicle:
        return components.cycle_vehicle(params, self.dt_s)

    def make_monitor(self, params: Mapping[str, Any]) -> diagnostics.Monitor:
        """Where the drive cycle is (outputs: WheelDemand)."""
        return diagnostics.OutputFields("speed_mps", "accel_mps2", "wheel_power_w", "braking")


main = main_of(CycleVehicleNode)


if __name__ == "__main__":
    raise SystemExit(main())
