"""The in-process engine's lockstep loop and its recording, compiled with the supervisor (mypyc).

``raps_bringup.run.inprocess_engine.simulate`` builds the components and turns the recorded rows into series; the
loop is here so that mypyc compiles it: interpreted, each step's five calls, their keyword arguments
and the recording cost more than the supervisor and the plant models together (docs/PERFORMANCE.md,
2026-12-24). The step is the engine's (docs/DESIGN.md, "Components and their step"): every output at
t_k from the others' outputs at t_{k-1}; the chopper, a leaf, follows the battery within the step.

Recording: every numeric field of the seven recorded signals (ints and booleans as 0/1) goes as a
little-endian float64 into one byte buffer per signal, a row per step in the field order of the
signal's dataclass (``librt.strings.write_f64_le``, which mypyc compiles to a store: no float object
per value, and the step's signal objects are freed at once instead of held for a conversion pass).
MissionPhase's two strings go into lists. Every component's step is a native call: this package's
build links to the plant's and the BMS's mypyc groups (src/mypyc_modules.py), so keyword arguments are
matched when compiling, ``dt_s`` stays unboxed and the returned tuples are C structs.
"""
from __future__ import annotations

from librt.strings import BytesWriter, write_f64_le

from raps_core.signals import (ChopperState, DriveCommand, DriveState, MissionPhase, Odometry, PackState,
                               PowerFlow)
from raps_bms.bms import Bms
from raps_controller.supervisor import EnergySupervisor
from raps_plant.braking_chopper import BrakingChopper
from raps_plant.traction_drive import TractionDrive
from raps_plant.vehicle_dynamics import VehicleDynamics


class Rows:
    """The recorded rows of (drive_command, power_flow, mission_phase, drive_state, odometry, pack,
    chopper): ``numeric[i]`` holds signal i's numeric fields, row after row; ``mission``/``name`` the
    phase's strings. ``count`` rows so far."""

    def __init__(self) -> None:
        self.count = 0
        self.cmd = BytesWriter()
        self.flow = BytesWriter()
        self.phase = BytesWriter()
        self.drive = BytesWriter()
        self.odom = BytesWriter()
        self.pack = BytesWriter()
        self.chop = BytesWriter()
        self.mission: list[str] = []
        self.name: list[str] = []

    def append(self, cmd: DriveCommand, flow: PowerFlow, phase: MissionPhase, drive: DriveState,
               odom: Odometry, pack: PackState, chop: ChopperState) -> None:
        _drive_command(self.cmd, cmd)
        _power_flow(self.flow, flow)
        _mission_phase(self.phase, phase)
        self.mission.append(phase.mission)
        self.name.append(phase.name)
        _drive_state(self.drive, drive)
        _odometry(self.odom, odom)
        _pack(self.pack, pack)
        _chopper(self.chop, chop)
        self.count += 1

    def numeric(self) -> list[bytes]:
        """Each signal's float64 buffer, in row order."""
        return [w.getvalue() for w in (self.cmd, self.flow, self.phase, self.drive, self.odom, self.pack,
                                       self.chop)]


def _b(value: bool) -> float:
    return 1.0 if value else 0.0


def _drive_command(w: BytesWriter, s: DriveCommand) -> None:
    write_f64_le(w, s.torque_request_nm)
    write_f64_le(w, s.regen_power_limit_w)
    write_f64_le(w, float(s.direction))


def _power_flow(w: BytesWriter, s: PowerFlow) -> None:
    write_f64_le(w, s.aux_power_w)
    write_f64_le(w, s.equipment_power_w)
    write_f64_le(w, s.genset_power_w)
    write_f64_le(w, s.genset_fuel_rate_kgps)
    write_f64_le(w, s.genset_efficiency)
    write_f64_le(w, _b(s.genset_on))
    write_f64_le(w, _b(s.regen_enabled))
    write_f64_le(w, _b(s.chopper_enabled))
    write_f64_le(w, s.speed_reference_mps)
    write_f64_le(w, s.speed_error_mps)
    write_f64_le(w, s.soc_used)
    write_f64_le(w, s.charger_power_w)


def _mission_phase(w: BytesWriter, s: MissionPhase) -> None:
    # mission and name (strings) go to Rows.mission / Rows.name.
    write_f64_le(w, float(s.index))
    write_f64_le(w, float(s.count))
    write_f64_le(w, float(s.kind))
    write_f64_le(w, s.elapsed_s)
    write_f64_le(w, s.duration_s)
    write_f64_le(w, s.target_distance_m)
    write_f64_le(w, s.target_speed_mps)
    write_f64_le(w, s.gradient_permille)
    write_f64_le(w, _b(s.finished))


def _drive_state(w: BytesWriter, s: DriveState) -> None:
    write_f64_le(w, float(s.mode))
    write_f64_le(w, s.torque_nm)
    write_f64_le(w, s.torque_limit_nm)
    write_f64_le(w, s.motor_speed_radps)
    write_f64_le(w, s.tractive_force_n)
    write_f64_le(w, s.friction_brake_force_n)
    write_f64_le(w, s.shaft_power_w)
    write_f64_le(w, s.dc_power_w)
    write_f64_le(w, s.motor_loss_w)
    write_f64_le(w, s.inverter_loss_w)
    write_f64_le(w, s.gearbox_loss_w)
    write_f64_le(w, s.efficiency)
    write_f64_le(w, float(s.direction))


def _odometry(w: BytesWriter, s: Odometry) -> None:
    write_f64_le(w, s.position_m)
    write_f64_le(w, s.speed_mps)
    write_f64_le(w, s.gradient_permille)


def _pack(w: BytesWriter, s: PackState) -> None:
    write_f64_le(w, s.voltage_v)
    write_f64_le(w, s.ocv_v)
    write_f64_le(w, s.current_a)
    write_f64_le(w, s.power_w)
    write_f64_le(w, s.bus_demand_w)
    write_f64_le(w, s.rejected_power_w)
    write_f64_le(w, s.unserved_power_w)
    write_f64_le(w, s.soc)
    write_f64_le(w, s.soc_estimated)
    write_f64_le(w, s.soc_error)
    write_f64_le(w, s.soc_estimate_std)
    write_f64_le(w, s.current_measured_a)
    write_f64_le(w, s.voltage_measured_v)
    write_f64_le(w, s.charge_power_limit_w)
    write_f64_le(w, s.discharge_power_limit_w)
    write_f64_le(w, s.loss_w)
    write_f64_le(w, s.energy_out_j)
    write_f64_le(w, s.energy_in_j)


def _chopper(w: BytesWriter, s: ChopperState) -> None:
    write_f64_le(w, _b(s.enabled))
    write_f64_le(w, _b(s.active))
    write_f64_le(w, s.bus_voltage_v)
    write_f64_le(w, s.power_w)
    write_f64_le(w, s.current_a)
    write_f64_le(w, s.duty)
    write_f64_le(w, s.requested_power_w)
    write_f64_le(w, s.overflow_power_w)
    write_f64_le(w, s.resistor_temperature_k)
    write_f64_le(w, s.energy_j)


class Lockstep:
    """The five components' states and latest outputs; :meth:`run` steps them.

    ``steps`` and ``phase`` tell where a run stopped, also after a model raised mid-step (then
    ``steps`` counts the completed steps and ``phase`` is the supervisor's latest output)."""

    def __init__(self, supervisor: EnergySupervisor, drive: TractionDrive, vehicle: VehicleDynamics, bms: Bms,
                 chopper: BrakingChopper) -> None:
        self.sup = supervisor
        self.drv = drive
        self.veh = vehicle
        self.bms = bms
        self.chp = chopper
        self.s_sup = supervisor.initial_state()
        self.s_drv = drive.initial_state()
        self.s_veh = vehicle.initial_state()
        self.s_bms = bms.initial_state()
        self.s_chp = chopper.initial_state()
        self.cmd, self.flow, self.phase = supervisor.initial_output(self.s_sup)
        self.drive_state = drive.initial_output(self.s_drv)
        self.odom = vehicle.initial_output(self.s_veh)
        self.pack = bms.initial_output(self.s_bms)
        self.chop = chopper.initial_output(self.s_chp)
        self.steps = 0

    def record(self, rows: Rows) -> None:
        """Append the latest outputs as one row."""
        rows.append(self.cmd, self.flow, self.phase, self.drive_state, self.odom, self.pack, self.chop)

    def run(self, dt_s: float, limit: int, rows: Rows | None) -> bool:
        """Step until the mission phase says finished (True) or ``steps`` reaches ``limit`` (False),
        appending each step's outputs to ``rows`` (None: record nothing)."""
        sup, drv, veh, bms, chp = self.sup, self.drv, self.veh, self.bms, self.chp
        s_sup, s_drv, s_veh, s_bms, s_chp = self.s_sup, self.s_drv, self.s_veh, self.s_bms, self.s_chp
        cmd, flow, phase = self.cmd, self.flow, self.phase
        drive_state, odom, pack, chop = self.drive_state, self.odom, self.pack, self.chop
        steps = self.steps
        finished = phase.finished
        try:
            while not finished and steps < limit:
                s_sup, (cmd_n, flow_n, phase) = sup.step(s_sup, odometry=odom, pack=pack, dt_s=dt_s)
                s_drv, drive_n = drv.step(s_drv, drive_command=cmd, odometry=odom, pack=pack, dt_s=dt_s)
                s_veh, odom_n = veh.step(s_veh, drive_state=drive_state, dt_s=dt_s)
                s_bms, pack_n = bms.step(s_bms, drive_state=drive_state, power_flow=flow, dt_s=dt_s)
                s_chp, chop = chp.step(s_chp, power_flow=flow, pack=pack_n, dt_s=dt_s)
                cmd, flow, drive_state, odom, pack = cmd_n, flow_n, drive_n, odom_n, pack_n
                steps += 1
                finished = phase.finished
                if rows is not None:
                    rows.append(cmd, flow, phase, drive_state, odom, pack, chop)
        finally:
            # Also when a model raised mid-step: the steps completed and the latest phase, which the
            # engine names in its message.
            self.steps, self.phase = steps, phase
            self.s_sup, self.s_drv, self.s_veh, self.s_bms, self.s_chp = s_sup, s_drv, s_veh, s_bms, s_chp
            self.cmd, self.flow, self.drive_state, self.odom, self.pack, self.chop = (cmd, flow, drive_state,
                                                                                    odom, pack, chop)
        return finished
