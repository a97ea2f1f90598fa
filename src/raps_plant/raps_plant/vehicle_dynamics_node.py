"""Vehicle dynamics node: DriveState (t_{k-1}) → nav_msgs/Odometry (t_k), seed 002 eq. 1-3.

Parameters: ``vehicle.*``, ``track.*`` (the mission's gradient arrives as ``track.gradient_permille``),
``odometry.*`` (:class:`OdometryCovarianceParams`) and ``sim.step_s`` from the vehicle YAML. Runs
alone against a hand-published DriveState and /clock.

Frames (REP-105, several robots): the vehicle's namespace prefixes its frame ids, ``v1/odom`` →
``v1/base_link`` in namespace ``/v1``, plain ``odom`` → ``base_link`` in the root namespace. The odom
frame runs along the track: x is the chainage, the pitch the track's gradient. The same pose goes to
``/tf`` every step, and the vehicle's URDF to ``robot_description`` and its fixed joints to
``/tf_static`` (:mod:`raps_lockstep.robot_model`).

Covariance. The published odometry is the model's own state, so its covariance states what a real
vehicle's odometry on the same run would carry: wheel-tachometer odometry, whose dominant error on
rail is the scale error of the wheel diameter (wear, slip), fully correlated along the run:
``twist σ_vx = ε·|v|`` and, integrated, ``pose σ_x = ε·s`` with s the distance travelled since t_0
and ε = ``odometry.speed_scale_std``. The other degrees of freedom are those of the track frame
(y, z, roll and yaw fixed by the rails, pitch the gradient of the track data): variance 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from nav_msgs.msg import Odometry
from raps_msgs.msg import DriveState
from tf2_msgs.msg import TFMessage

from raps_core import cdr, signals
from raps_core.parameters import param, validate
from raps_lockstep import diagnostics, robot_model
from raps_lockstep.node import LockstepNode, Output, signal_input
from raps_lockstep.node_main import main_of
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams

# nav_msgs/Odometry flattened, as raps_core.cdr encodes it: header, child_frame_id, pose (position
# xyz, orientation xyzw, covariance[36]), twist (linear xyz, angular xyz, covariance[36]).
_ODOMETRY = cdr.CdrCodec(["i", "I", "s", "s"] + ["d"] * 7 + ["36d"] + ["d"] * 6 + ["36d"])
_ZEROS_35 = (0.0,) * 35


@dataclass(frozen=True)
class OdometryCovarianceParams:
    """What the odometry covariance is based on (see the module docstring)."""

    # assumption: 2 % (1 σ) of the distance, the order of a wheel-tachometer odometer between two
    # calibrations (a rail wheel wears from ~920 to ~840 mm, 9 %, over its life; slip and slide add
    # to it); nothing in the seeds.
    speed_scale_std: float = param(0.02, lo=0.0, hi=1.0,
                                   doc="relative 1-sigma scale error of the odometry speed and distance [-]")

    def __post_init__(self) -> None:
        validate(self, "odometry.")


def odometry_cdr(odometry: signals.Odometry, stamp_ns: int, frame_id: str, child_frame_id: str,
                 pose_x_variance: float, twist_x_variance: float) -> bytes:
    """nav_msgs/Odometry CDR as :func:`raps_core.cdr.encode_odometry` writes it, with the frames and
    the x variances of pose and twist (every other covariance entry 0)."""
    sec, nanosec = divmod(int(stamp_ns), cdr.NS_PER_S)
    half = 0.5 * cdr.pitch_rad(odometry.gradient_permille)
    return _ODOMETRY.encode(
        [sec, nanosec, frame_id, child_frame_id, float(odometry.position_m), 0.0, 0.0,
         0.0, math.sin(half), 0.0, math.cos(half), pose_x_variance, *_ZEROS_35,
         float(odometry.speed_mps), 0.0, 0.0, 0.0, 0.0, 0.0, twist_x_variance, *_ZEROS_35])


class OdometryCovariance:
    """The x variances of a run's odometry, fed every step's odometry in order (module docstring)."""

    def __init__(self, speed_scale_std: float) -> None:
        self.scale = speed_scale_std
        self.travelled_m = 0.0
        self._last_m = math.nan

    def variances(self, odometry: signals.Odometry) -> tuple[float, float]:
        """(pose x, twist x) variance of this step's odometry [m², (m/s)²]."""
        position = float(odometry.position_m)
        if not math.isnan(self._last_m):
            self.travelled_m += abs(position - self._last_m)
        self._last_m = position
        return (self.scale * self.travelled_m) ** 2, (self.scale * float(odometry.speed_mps)) ** 2


class VehicleDynamicsNode(LockstepNode):
    """Thin wrapper: converts DriveState to the model's input and its state to Odometry."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "vehicle_dynamics",
            sections={"vehicle": VehicleParams, "track": TrackParams, "odometry": OdometryCovarianceParams},
            inputs=[signal_input("drive_state", "drive/state", DriveState, signals.DriveState)],
            outputs=[Output("odom", Odometry, self._encode_odometry),
                     Output(robot_model.TF_TOPIC, TFMessage, self._encode_tf)],
            **node_kwargs)
        self.odom_frame = self.frame_prefix + "odom"
        self.base_frame = self.frame_prefix + "base_link"
        self._covariance = OdometryCovariance(self.params["odometry"].speed_scale_std)
        # robot_description, /tf_static; /tf (odom -> base_link) with every odometry.
        self._model = robot_model.RobotModel(self, self.robot_model_name())

    def make_component(self, params: Mapping[str, Any]) -> VehicleDynamics:
        return VehicleDynamics(params["vehicle"], params["track"])

    def make_monitor(self, params: Mapping[str, Any]) -> diagnostics.Monitor:
        """Where the vehicle is: always OK (nothing in the body can fail in this model)."""
        return diagnostics.OutputFields("position_m", "speed_mps", "gradient_permille")

    def _encode_odometry(self, odometry: signals.Odometry, stamp_ns: int) -> bytes:
        # The encoder sees every step's odometry once, in order: the distance travelled accumulates here.
        return odometry_cdr(odometry, stamp_ns, self.odom_frame, self.base_frame,
                            *self._covariance.variances(odometry))


    def _encode_tf(self, odometry: signals.Odometry, stamp_ns: int) -> bytes:
        return self._model.tf_cdr(odometry.position_m, cdr.pitch_rad(odometry.gradient_permille), stamp_ns)


main = main_of(VehicleDynamicsNode)


if __name__ == "__main__":
    raise SystemExit(main())
