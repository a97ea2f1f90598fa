"""A stand-in vehicle on ROS 2: follows ``task/command``, publishes ``odom`` and ``battery/pack``.

For trying the task interface (and the example fleet manager) without the node graph; the graph's
energy supervisor takes the commands in live mode. The motion and the energy are those of
:class:`raps_fleet.standin.StandinVehicle` (not the plant models). Every ``step_s`` of simulated time,
``rate`` times faster than real time, it publishes Odometry (pose.x chainage, twist.x speed) and a
PackState with the SOC (true and estimated alike), the terminal voltage at rest and the energy
counters; the other PackState fields are 0.

Parameters: ``position_m`` and ``soc`` at start, ``step_s``, ``rate``, and the vehicle configuration's
sections (vehicle, track, drive, battery, bms, loads, supervisor) for the equations.
"""
from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from raps_msgs.msg import PackState, TaskCommand

from raps_lockstep.node_main import main_of, spin_until_shutdown
from raps_lockstep.ros_parameters import NodeParameters, ParameterError

from raps_fleet import forecast
from raps_fleet.standin import StandinVehicle
from raps_fleet.task_messages import command_from_msg, stamp
from raps_fleet.task_server_node import COMMAND_QOS
from raps_fleet.tasks import VehicleCommand

STATE_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                       durability=DurabilityPolicy.VOLATILE)


class StandinVehicleNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("standin_vehicle", automatically_declare_parameters_from_overrides=True, **node_kwargs)
        built = NodeParameters(self).sections(forecast.SECTIONS)
        f = forecast.EnergyForecaster(forecast.VehicleModel(**built))

        def declare(name: str, default: float, description: str) -> float:
            # Given ones were declared from the overrides already (undotted names stay so).
            if self.has_parameter(name):
                return float(self.get_parameter(name).value)
            return float(self.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                                   read_only=True)).value)

        self.step_s = declare("step_s", 0.5, "simulated time per published step [s]")
        rate = declare("rate", 1.0, "simulated seconds per wall-clock second [-]")
        if not (self.step_s > 0.0 and rate > 0.0):
            raise ParameterError(f"step_s = {self.step_s} and rate = {rate} must both be > 0")
        self.plant = StandinVehicle(f, position_m=declare("position_m", 0.0, "chainage at start [m]"),
                                    soc=declare("soc", 0.9, "SOC at start [-]"))
        self.command = VehicleCommand()
        prefix = self.get_namespace().strip("/")
        self.frame_prefix = prefix + "/" if prefix else ""
        self.create_subscription(TaskCommand, "task/command", self._on_command, COMMAND_QOS)
        self.odom_publisher = self.create_publisher(Odometry, "odom", STATE_QOS)
        self.pack_publisher = self.create_publisher(PackState, "battery/pack", STATE_QOS)
        self.create_timer(self.step_s / rate, self._tick)

    def _on_command(self, msg: TaskCommand) -> None:
        self.command = command_from_msg(msg)

    def _tick(self) -> None:
        self.plant.step(self.command, self.step_s)
        p = self.plant
        odom = Odometry()
        odom.header.stamp = stamp(p.time_s)
        odom.header.frame_id = self.frame_prefix + "odom"
        odom.child_frame_id = self.frame_prefix + "base_link"
        odom.pose.pose.position.x = p.position_m
        odom.pose.pose.orientation.w = 1.0
        odom.twist.twist.linear.x = p.speed_mps
        self.odom_publisher.publish(odom)
        pack = PackState(soc=p.soc, soc_estimated=p.soc, voltage_v=p.forecaster.pack.ocv_v(p.soc),
                         ocv_v=p.forecaster.pack.ocv_v(p.soc), energy_out_j=p.energy_out_j,
                         energy_in_j=p.energy_in_j)
        pack.header.stamp = odom.header.stamp
        self.pack_publisher.publish(pack)


main = main_of(StandinVehicleNode, spin_node=spin_until_shutdown, lockstep=False)
