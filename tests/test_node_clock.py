"""A node run alone steps on the clock a ROS user already has.

The installed ``vehicle_dynamics_node`` runs alone; this test is its whole world: a BEST_EFFORT
``/clock`` as rclpy, rclcpp (ClockQoS), Gazebo and ``ros2 bag play`` publish it, a DriveState
publisher and an Odometry subscriber with the default QoS (reliable, volatile, depth 10). The node
says at start-up what it steps on and, while it waits, what for; it steps and publishes the model's
odometry with its frames and covariance.
"""
from __future__ import annotations

import threading

import ros_helpers
from raps_core import signals
from raps_core.parameters import from_mapping, load_parameter_file
from raps_core.share import vehicle_config
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams

CONFIG = vehicle_config("apla100e")
DT_NS = 100_000_000
PUSH = signals.DriveState(mode=signals.DriveState.MODE_MOTORING, torque_nm=200.0, tractive_force_n=20000.0)
# Start-up (imports, discovery) is what takes long on a loaded machine; each wait ends at its event.
DEADLINE_S = 60.0


def _collect(stream, lines: list[str]) -> None:
    for line in stream:
        lines.append(line)


def test_a_node_alone_steps_on_a_best_effort_clock_and_default_qos_inputs():
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from raps_msgs.msg import DriveState
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from raps_core import msg_objects
    from raps_lockstep.qos import LINKS_QOS, LINKS_TOPIC

    env = ros_helpers.built_environment()
    command = [str(ros_helpers.installed_executable("raps_plant", "vehicle_dynamics_node")), "--ros-args",
               "--params-file", str(CONFIG), "-p", "use_sim_time:=true", "-p", "sim.step_s:=0.1"]
    with ros_helpers.started(command, env=env) as process:
        log: list[str] = []
        threading.Thread(target=_collect, args=(process.stderr, log), daemon=True).start()
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
        node = Node("ros_user", context=context)
        try:
            odom: dict[int, Odometry] = {}
            status: list[DiagnosticArray] = []
            node.create_subscription(Odometry, "odom", lambda m: odom.setdefault(
                msg_objects.stamp_ns(m.header), m), 10)
            node.create_subscription(DiagnosticArray, "/diagnostics", status.append, 10)
            # The node's start-gate report says when its subscription has matched our publisher (matching
            # is per side: ours seeing its subscription does not mean it sees ours, and the one DriveState
            # published below is volatile).
            links: dict[str, int] = {}
            node.create_subscription(DiagnosticArray, LINKS_TOPIC, lambda m: links.update(
                {kv.key: int(kv.value) for st in m.status for kv in st.values}), LINKS_QOS)
            clock = node.create_publisher(Clock, "/clock", QoSProfile(
                depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            drive = node.create_publisher(DriveState, "drive/state", 10)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)

            def spin_until(done, what: str) -> None:
                ros_helpers.wait_until(done, DEADLINE_S, lambda: f"{what} (log: {''.join(log)})", process=process,
                                       read_stderr=False, poll=lambda: executor.spin_once(timeout_sec=0.05))

            def tick(t_ns: int) -> None:
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
                clock.publish(msg)

            # Says what it steps on, then, with no clock, that it waits for one (every few seconds).
            spin_until(lambda: any("waiting for /clock: no clock received yet" in line for line in log),
                       "waiting line")
            spin_until(lambda: clock.get_subscription_count() and drive.get_subscription_count()
                       and node.count_publishers("odom") and links.get("subscription /drive/state"), "match")
            spin_until(lambda: (tick(0), 0 in odom)[1], "odometry at t_0")     # best effort: repeat
            # Clock at t_1, no DriveState yet: it waits for that input and says so.
            spin_until(lambda: (tick(DT_NS), any("step 1 (t = 0.1 s) waits for its input(s) on "
                                                  "/drive/state" in line for line in log))[1], "input wait")
            drive.publish(msg_objects.to_msg(PUSH, DriveState(), 0))
            spin_until(lambda: DT_NS in odom, "odometry at t_1")
            spin_until(lambda: status, "diagnostics")
        finally:
            node.destroy_node()   # its /clock must not outlive the test on the session's domain
            rclpy.try_shutdown(context=context)
    startup = next(line for line in log if "stepping on /clock" in line)
    assert "(any publisher: subscribed best-effort volatile depth 10)" in startup   # one subscription
    assert "/drive/state (raps_msgs/msg/DriveState, reliable volatile depth 100)" in startup

    cfg = load_parameter_file(CONFIG)
    model = VehicleDynamics(from_mapping(VehicleParams, cfg["vehicle"], prefix="vehicle."),
                            from_mapping(TrackParams, cfg["track"], prefix="track."))
    state = model.initial_state()
    _, expected = model.step(state, drive_state=PUSH, dt_s=0.1)
    got = odom[DT_NS]
    assert repr(msg_objects.odometry_from_msg(got)) == repr(expected)
    assert (got.header.frame_id, got.child_frame_id) == ("odom", "base_link")   # the root namespace
    # Covariance from a 2 % scale error (odometry.speed_scale_std): pose from the distance, twist the speed.
    assert got.pose.covariance[0] == (0.02 * expected.position_m) ** 2 > 0.0
    assert got.twist.covariance[0] == (0.02 * expected.speed_mps) ** 2 > 0.0
    assert not any(got.pose.covariance[1:]) and not any(got.twist.covariance[1:])
    first = status[0].status[0]
    assert (first.name, first.hardware_id, first.level) == ("/vehicle_dynamics", "/vehicle_dynamics", b"\x00")
