"""The in-process engine's lockstep loop and its recording, compiled with the supervisor (mypyc).

``raps_bringup.run.inprocess_engine.simulate`` builds the components and turns the recorded rows into series; the
loop is here so that mypyc compiles it: interpreted, each step's five calls, their keyword arguments
and the recording cost more than the supervisor and the plant models together (docs/PERFORMANCE.md,
2026-12-24). The step is the engine's (docs/DESIGN.md, "Components and their step"): every output at
t_k from the others' outputs at t_{k-1}; the chopper, a leaf, follows the battery within the step.

Recording: the seven recorded signals as rows of float64 (raps_core.signal_rows, one byte buffer per
signal), written as they come, so the step's signal objects are freed at once instead of held for a
conversion pass; MissionPhase's two strings go into lists. Every component's step is a native call:
this package's build links to the plant's and the BMS's mypyc groups (src/mypyc_modules.py), so
keyword arguments are matched when compiling, ``dt_s`` stays unboxed and the returned tuples are C
structs.
"""
from __future__ import annotations

from librt.strings import BytesWriter

from raps_core.signal_rows import (write_chopper, write_drive_command, write_drive_state, write_mission_phase,
                                   write_odometry, write_pack, write_power_flow)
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
        write_drive_command(self.cmd, cmd)
        write_power_flow(self.flow, flow)
        write_mission_phase(self.phase, phase)
        self.mission.append(phase.mission)
        self.name.append(phase.name)
        write_drive_state(self.drive, drive)
        write_odometry(self.odom, odom)
        write_pack(self.pack, pack)
        write_chopper(self.chop, chop)
        self.count += 1

    def numeric(self) -> list[bytes]:
        """Each signal's float64 buffer, in row order."""
        return [w.getvalue() for w in (self.cmd, self.flow, self.phase, self.drive, self.odom, self.pack,
                                       self.chop)]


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
