"""A node runs alone against hand-published inputs; a bad parameter stops it before it spins
(the best-effort clock and default-QoS inputs are tests/test_node_clock.py)."""
from __future__ import annotations

import subprocess
import time

import pytest

import graph_testing as gt
import ros_helpers
from raps_core import signals
from raps_core.parameters import from_mapping, load_parameter_file
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_core.share import vehicle_config

CONFIG = vehicle_config("apla100e")
COMMAND = signals.DriveCommand(torque_request_nm=200.0, regen_power_limit_w=0.0)
ODOMETRY = signals.Odometry(position_m=0.0, speed_mps=1.0, gradient_permille=0.0)
PACK = signals.PackState(voltage_v=665.0, ocv_v=665.0, soc=0.9, soc_estimated=0.9,
                         charge_power_limit_w=50e3, discharge_power_limit_w=80e3)


def _node_command(module: str, *ros_args: str) -> list[str]:
    return ["python", "-m", module, "--ros-args", "--params-file", str(CONFIG),
            "-p", "use_sim_time:=true", *ros_args]


def test_traction_drive_alone_steps_on_hand_published_inputs():
    import rclpy
    from nav_msgs.msg import Odometry
    from raps_msgs.msg import DriveCommand, DriveState, PackState
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from diagnostic_msgs.msg import DiagnosticArray

    from raps_lockstep.qos import CLOCK_QOS, LINKS_QOS, LINKS_TOPIC, STEP_QOS
    from raps_core import msg_objects

    env = gt.environment(40)
    dt_ns = 100_000_000
    with ros_helpers.started(_node_command("raps_plant.traction_drive_node", "-p", "sim.step_s:=0.1"),
                             env=env) as process:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
        node = Node("hand", context=context)
        try:
            got = {}
            node.create_subscription(DriveState, "drive/state",
                                     lambda m: got.setdefault(msg_objects.stamp_ns(m.header), m),
                                     STEP_QOS)
            # The node's own start-gate report says when its subscriptions have matched these publishers
            # (matching is per side: ours seeing its subscriptions does not mean it sees ours).
            matched = {}
            node.create_subscription(DiagnosticArray, LINKS_TOPIC, lambda m: matched.update(
                {kv.key: int(kv.value) for st in m.status for kv in st.values}), LINKS_QOS)
            clock = node.create_publisher(Clock, "/clock", CLOCK_QOS)
            cmd = node.create_publisher(DriveCommand, "drive/command", STEP_QOS)
            odom = node.create_publisher(Odometry, "odom", STEP_QOS)
            pack = node.create_publisher(PackState, "battery/pack", STEP_QOS)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            # Generous: each loop ends as soon as its condition holds; the node's start-up (imports,
            # discovery) is what takes long on a loaded machine.
            deadline = time.monotonic() + 90.0
            # The node subscribes VOLATILE (so that a default-QoS publisher matches too): what is
            # published before the match is not delivered, as with any volatile subscription.
            def inputs_matched() -> bool:
                theirs = [v for k, v in matched.items() if k.startswith("subscription ")]
                return len(theirs) >= 3 and all(theirs)
            while not (all(p.get_subscription_count() for p in (clock, cmd, odom, pack)) and inputs_matched()) \
                    and time.monotonic() < deadline and process.poll() is None:
                executor.spin_once(timeout_sec=0.1)
            tick = Clock()
            tick.clock.sec, tick.clock.nanosec = 0, dt_ns
            clock.publish(tick)
            cmd.publish(msg_objects.to_msg(COMMAND, DriveCommand(), 0))
            odom.publish(msg_objects.odometry_to_msg(ODOMETRY, Odometry(), 0))
            pack.publish(msg_objects.to_msg(PACK, PackState(), 0))
            while len(got) < 2 and time.monotonic() < deadline and process.poll() is None:
                executor.spin_once(timeout_sec=0.1)
        finally:
            node.destroy_node()   # its /clock must not outlive the test on the session's domain
            rclpy.try_shutdown(context=context)
    assert sorted(got) == [0, dt_ns]
    # A thin wrapper: exactly what the component computes from the same parameters and inputs.
    drive = TractionDrive(from_mapping(DriveParams, load_parameter_file(CONFIG)["drive"], prefix="drive."))
    state = drive.initial_state()
    assert repr(msg_objects.from_msg(got[0], signals.DriveState)) == repr(drive.initial_output(state))
    _, expected = drive.step(state, drive_command=COMMAND, odometry=ODOMETRY, pack=PACK, dt_s=0.1)
    assert repr(msg_objects.from_msg(got[dt_ns], signals.DriveState)) == repr(expected)


@pytest.mark.parametrize("module, override, message", [
    ("raps_bms.battery_node", "bms.soc_min:=1.5",
     "bms.soc_min = 1.5 is outside the allowed range [0, 1]"),
    ("raps_plant.braking_chopper_node", "chopper.resistance_ohm:=-2.0",
     "chopper.resistance_ohm = -2.0 is outside the allowed range"),
    ("raps_plant.vehicle_dynamics_node", "vehicle.mass_kgg:=1.0",
     "unknown parameter(s) vehicle.mass_kgg"),
    ("raps_plant.vehicle_dynamics_node", "sim.step_s:=0.0",
     "sim.step_s = 0.0 is outside the allowed range [0.001, 0.25]"),
    ("raps_controller.energy_supervisor_node", "sim.step_s:=60.0",
     "sim.step_s = 60.0 is outside the allowed range [0.001, 0.25]"),
    ("raps_plant.braking_chopper_node", "sim.batched_inputs:=1",
     "sim.batched_inputs = 1 is not allowed: one of true, false"),
])
def test_bad_parameter_stops_the_node_before_it_spins(module, override, message):
    completed = subprocess.run(_node_command(module, "-p", override), env=gt.environment(41),
                               capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2
    assert "FATAL" in completed.stderr and message in completed.stderr


# --- what the nodes say in their status and odometry (in-process: the monitors and encoders) ---------

def _report(monitor, results, inputs=None, state=None, steps=()):
    from raps_lockstep import diagnostics
    for step_results, step_inputs in steps:
        monitor.observe(step_results, step_inputs)
    status = diagnostics.Status()
    monitor.report(status, results, inputs, state)
    return status.level, status.message(monitor.ok_message), dict(status.values)


def test_the_battery_status_follows_the_supervisor_thresholds_and_the_limits_hit():
    from raps_bms.battery_node import BatteryMonitor
    monitor = BatteryMonitor(0.30, 0.22, ("supervisor.soc_low", "supervisor.soc_min"), 0.1)
    pack = lambda soc, **kw: (signals.PackState(soc_estimated=soc, **kw),)  # noqa: E731
    assert _report(monitor, pack(0.5))[:2] == (0, "OK")
    level, message, values = _report(monitor, pack(0.29))
    assert level == 1 and message == "low SOC 0.290 below 0.3 (supervisor.soc_low)"
    assert values["soc_estimated"] == "0.29" and values["soc_warn_below"] == "0.3"
    assert _report(monitor, pack(0.22))[:2] == (2, "SOC 0.220 at or below 0.22 (supervisor.soc_min)")
    # Limits hit between two reports are counted, then counting starts anew.
    steps = [(pack(0.5, unserved_power_w=1e3), None)] * 3 + [(pack(0.5, rejected_power_w=5e3), None)]
    level, message, values = _report(monitor, pack(0.5), steps=steps)
    assert level == 2 and message.startswith("discharge limit hit: demand unserved for 3 steps (0.3 s)")
    assert "charge limit hit" in message and values["discharge_limit_hit_steps"] == "3"
    assert _report(monitor, pack(0.5))[:2] == (0, "OK")


def test_the_supervisor_status_says_the_mission_outcome_the_genset_and_unserved_power():
    from raps_controller.energy_supervisor_node import SupervisorMonitor
    from raps_controller.supervisor import ABORTED, SupervisorState
    monitor = SupervisorMonitor(0.1)
    phase = signals.MissionPhase(mission="m", index=1, count=3, kind=1, name="run")
    flow_on = signals.PowerFlow(genset_on=True, genset_power_w=11661.0)
    short = {"pack": signals.PackState(unserved_power_w=2000.0), "odometry": signals.Odometry()}
    level, message, values = _report(monitor, (None, flow_on, phase), short, SupervisorState(withheld=True),
                                     steps=[((None, flow_on, phase), short)])
    assert level == 2
    assert message == ("unserved power for 1 step (0.1 s), peak 2000 W; traction withheld at the SOC floor "
                       "(supervisor.soc_min); genset on, 11661 W")
    assert values["genset_starts"] == "1" and values["mission_outcome"] == "under way"
    assert values["unserved_energy_kwh"] == f"{2000.0 * 0.1 / 3.6e6:.6g}"
    done = signals.MissionPhase(mission="m", kind=4, name="done", finished=True)
    assert _report(monitor, (None, signals.PowerFlow(), done), None, SupervisorState())[:2] == \
        (0, "mission completed")
    aborted = signals.MissionPhase(mission="m", kind=4, name=ABORTED, finished=True)
    assert _report(monitor, (None, signals.PowerFlow(), aborted), None, SupervisorState())[:2] == \
        (2, f"mission aborted: {ABORTED}")


def test_the_chopper_and_drive_statuses_warn_at_their_limits():
    from raps_plant.braking_chopper_node import ChopperMonitor, ChopperStatusParams
    from raps_plant.traction_drive_node import DriveMonitor
    chopper = ChopperMonitor(ChopperStatusParams().resistor_temperature_limit_k, 0.1)
    hot = (signals.ChopperState(resistor_temperature_k=700.0),)
    assert _report(chopper, hot)[:2] == (1, "resistor at 700.0 K, at or above its limit 673.15 K")
    overflow = (signals.ChopperState(resistor_temperature_k=300.0, overflow_power_w=1e3),)
    assert _report(chopper, overflow[0:1], steps=[(overflow, None)])[0] == 2
    drive = DriveMonitor(0.1)
    cut = ((signals.DriveState(mode=1, torque_nm=250.0, torque_limit_nm=250.0),),
           {"drive_command": signals.DriveCommand(torque_request_nm=300.0)})
    level, message, _ = _report(drive, cut[0], cut[1], steps=[cut])
    assert (level, message) == (1, "torque limited: motoring request cut to the drive's limit for 1 step (0.1 s)")
    assert _report(drive, cut[0], cut[1])[:2] == (0, "OK")


def test_odometry_has_the_core_layout_the_vehicle_frames_and_the_covariance_of_the_distance():
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message

    from raps_core import cdr
    from raps_plant.vehicle_dynamics_node import OdometryCovariance, odometry_cdr
    odometry = signals.Odometry(position_m=12.5, speed_mps=2.0, gradient_permille=35.0)
    stamp = 700_000_000
    assert odometry_cdr(odometry, stamp, "odom", "base_link", 0.0, 0.0) == cdr.encode_odometry(odometry, stamp)
    data = odometry_cdr(odometry, stamp, "v1/odom", "v1/base_link", 0.25, 0.0016)
    msg = deserialize_message(data, Odometry)
    assert (msg.header.frame_id, msg.child_frame_id) == ("v1/odom", "v1/base_link")
    assert (msg.pose.covariance[0], msg.twist.covariance[0]) == (0.25, 0.0016)
    assert repr(cdr.decode_odometry(data)) == repr(odometry)
    covariance = OdometryCovariance(0.02)
    assert covariance.variances(signals.Odometry(position_m=0.0)) == (0.0, 0.0)
    assert covariance.variances(signals.Odometry(position_m=3.0, speed_mps=1.5)) == ((0.02 * 3.0) ** 2,
                                                                                    (0.02 * 1.5) ** 2)
    covariance.variances(signals.Odometry(position_m=1.0))       # back 2 m: distance travelled 5 m
    assert covariance.travelled_m == 5.0
