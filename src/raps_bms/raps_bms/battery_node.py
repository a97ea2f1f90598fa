"""Battery/BMS node: DriveState, PowerFlow (t_{k-1}) → PackState and sensor_msgs/BatteryState (t_k).

Pack model (seed 002 eq. 6-13 or seed 000 eq. 3-37..3-41) with SOC estimation, wrapped by
:class:`raps_bms.bms.Bms`. BatteryState carries the *estimated* SOC and the ROS current sign
(negative when discharging, :func:`raps_bms.bms.battery_state_current_a`). Parameters:
``battery.*``, ``bms.*`` and ``sim.step_s`` from the vehicle YAML, and for its status the
supervisor's SOC thresholds ``supervisor.soc_low`` and ``supervisor.soc_min`` where the
configuration has them.

Status (:class:`BatteryMonitor`), on the estimated SOC a fleet manager sees: WARN below
``supervisor.soc_low`` (where the supervisor starts the genset), ERROR at or below
``supervisor.soc_min`` (where it withholds traction); without them (a configuration whose supervisor
has other thresholds) both are the BMS floor ``bms.soc_min``. ERROR too when a demand was unserved
(the discharge limit was hit) since the last report; the charge limit hit (regeneration rejected to
the chopper, its design job) is said at level OK.
"""
from __future__ import annotations

from typing import Any, Mapping

from rcl_interfaces.msg import ParameterDescriptor
from raps_msgs.msg import DriveState, PackState, PowerFlow
from sensor_msgs.msg import BatteryState

from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams, battery_state_current_a
from raps_core import cdr, signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import ERROR, OK, WARN, count_text
from raps_lockstep.node import LockstepNode, Output, ParameterError, signal_input, signal_output
from raps_lockstep.node_main import main_of
from raps_core.parameters import BACKWARD_STEP_S_RANGE
from raps_core.units import J_PER_KWH

# The supervisor's thresholds the status uses (APLA100-E supervisor, raps_controller.supervisor).
SOC_WARN_PARAMETER = "supervisor.soc_low"
SOC_ERROR_PARAMETER = "supervisor.soc_min"


class BatteryMonitor(diagnostics.Monitor):
    """The pack's status: the estimated SOC against its thresholds, the limits hit since the last report."""

    ok_message = "OK"

    def __init__(self, soc_warn: float, soc_error: float, sources: tuple[str, str], dt_s: float) -> None:
        self.soc_warn, self.soc_error = soc_warn, soc_error
        self.sources = sources
        self.dt_s = dt_s
        self.unserved_steps = 0
        self.rejected_steps = 0

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        pack = results[0]
        if pack.unserved_power_w > 0.0:
            self.unserved_steps += 1
        if pack.rejected_power_w > 0.0:
            self.rejected_steps += 1

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        pack = results[0]
        soc = pack.soc_estimated
        if soc <= self.soc_error:
            status.flag(ERROR, f"SOC {soc:.3f} at or below {self.soc_error:g} ({self.sources[1]})")
        elif soc < self.soc_warn:
            status.flag(WARN, f"low SOC {soc:.3f} below {self.soc_warn:g} ({self.sources[0]})")
        if self.unserved_steps:
            status.flag(ERROR, f"discharge limit hit: demand unserved for {count_text(self.unserved_steps, self.dt_s)}")
        if self.rejected_steps:
            status.flag(OK, f"charge limit hit: surplus rejected to the chopper for "
                            f"{count_text(self.rejected_steps, self.dt_s)}")
        status.value("soc_estimated", soc)
        status.fields(pack, "soc_estimate_std")
        status.value("soc_warn_below", self.soc_warn)
        status.value("soc_error_at_or_below", self.soc_error)
        status.fields(pack, "voltage_v", "current_a", "power_w", "discharge_power_limit_w", "charge_power_limit_w")
        status.value("discharge_limit_hit_steps", self.unserved_steps)
        status.value("charge_limit_hit_steps", self.rejected_steps)
        status.value("energy_out_kwh", pack.energy_out_j / J_PER_KWH)
        status.value("energy_in_kwh", pack.energy_in_j / J_PER_KWH)
        self.unserved_steps = self.rejected_steps = 0


class BatteryNode(LockstepNode):
    """Thin wrapper around :class:`raps_bms.bms.Bms`; one PackState feeds both outputs."""

    # Also a node of the service vehicles' graph, which steps at its drive cycle's 1 s.
    STEP_S_RANGE = BACKWARD_STEP_S_RANGE

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "battery", sections={"battery": BatteryParams, "bms": BmsParams},
            inputs=[signal_input("drive_state", "drive/state", DriveState, signals.DriveState),
                    signal_input("power_flow", "power_flow", PowerFlow, signals.PowerFlow)],
            outputs=[signal_output("battery/pack", PackState, signals.PackState),
                     Output("battery/state", BatteryState, self._battery_state)],
            **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> Bms:
        return Bms(params["battery"], params["bms"])

    def make_monitor(self, params: Mapping[str, Any]) -> BatteryMonitor:
        floor = params["bms"].soc_min
        warn, warn_source = self._threshold(SOC_WARN_PARAMETER, floor)
        error, error_source = self._threshold(SOC_ERROR_PARAMETER, floor)
        if error > warn:
            raise ParameterError(f"{SOC_ERROR_PARAMETER} = {error!r} must be <= {SOC_WARN_PARAMETER} = {warn!r}")
        return BatteryMonitor(warn, error, (warn_source, error_source), self.dt_s)

    def _threshold(self, name: str, floor: float) -> tuple[float, str]:
        """A supervisor SOC threshold if the configuration gives it, else the BMS floor; with its source."""
        value = self.declare_parameter(name, self.vehicle_default(name), ParameterDescriptor(
            description="SOC threshold of the battery's status [-] (the supervisor's)", read_only=True,
            dynamic_typing=True)).value
        if value is None:
            return floor, "bms.soc_min"
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
            raise ParameterError(f"{name} = {value!r} is outside the allowed range [0, 1]")
        return float(value), name

    def _battery_state(self, pack: signals.PackState, stamp_ns: int) -> bytes:
        capacity = self.params["battery"].capacity_ah
        return cdr.encode_battery_state(
            pack, stamp_ns, ros_current_a=battery_state_current_a(pack.current_a),
            capacity_ah=capacity, design_capacity_ah=capacity)


main = main_of(BatteryNode)


if __name__ == "__main__":
    raise SystemExit(main())
