"""The service day's step loop and its recording, compiled with the models (mypyc, raps_service's setup.py).

raps_service.day_sim builds the components and the cycle's part of every interval (raps_service.cycle_arrays,
for the whole day at once); what is left here depends on the pack and the rules: the supervisor's decision,
the powertrain's account of the interval under it (Powertrain.account_interval) and the BMS (raps_bms, its
group linked, so the call is native). The step is raps_service.service_engine's Jacobi lockstep: every
output at t_k from the others' outputs at t_k-1.

The cycle's part comes as one float64 row per interval (cycle_arrays.DRIVELINE_COLUMNS, little-endian) and is
read with ``librt.strings.read_f64_le``; the recorded signals go the same way into a byte buffer each
(raps_core.signal_rows: the fields in their dataclass order, booleans and ints as 0/1 and floats; the pack's
with its writer there, the one raps_controller.inprocess_loop records the APLA100-E's with).
"""
from __future__ import annotations

from typing import Final

from librt.strings import BytesWriter, read_f64_le, write_f64_le

from raps_bms.bms import Bms, BmsState
from raps_core.signal_rows import f64_of_bool, write_pack
from raps_core.signals import PackState, PowerFlow
from raps_service.powertrain import Driveline, EngineTerms, GeneratorTerms, Powertrain
from raps_service.service_signals import PowertrainState, RapsCommand
from raps_service.service_supervisor import Supervisor

NAN: Final = float("nan")
# The float64 values of one interval's row (cycle_arrays.DRIVELINE_COLUMNS).
ROW_VALUES: Final = 20


class DayRows:
    """The recorded samples: powertrain, command, pack and the loads (the auxiliary power), a row each."""

    def __init__(self) -> None:
        self.count = 0
        self.powertrain = BytesWriter()
        self.command = BytesWriter()
        self.pack = BytesWriter()
        self.flow = BytesWriter()

    def append(self, pt: PowertrainState, command: RapsCommand, pack: PackState, flow: PowerFlow) -> None:
        _powertrain(self.powertrain, pt)
        _command(self.command, command)
        write_pack(self.pack, pack)
        write_f64_le(self.flow, flow.aux_power_w)
        self.count += 1

    def numeric(self) -> list[bytes]:
        return [w.getvalue() for w in (self.powertrain, self.command, self.pack, self.flow)]


def _powertrain(w: BytesWriter, s: PowertrainState) -> None:
    write_f64_le(w, float(s.gear))
    write_f64_le(w, f64_of_bool(s.braking))
    write_f64_le(w, f64_of_bool(s.engine_on))
    write_f64_le(w, f64_of_bool(s.engine_started))
    write_f64_le(w, s.engine_speed_radps)
    write_f64_le(w, s.engine_torque_nm)
    write_f64_le(w, s.resist_torque_nm)
    write_f64_le(w, s.transmission_torque_nm)
    write_f64_le(w, s.transmission_speed_radps)
    write_f64_le(w, s.charge_torque_nm)
    write_f64_le(w, s.engine_efficiency)
    write_f64_le(w, s.charge_efficiency)
    write_f64_le(w, s.bmep_pa)
    write_f64_le(w, s.fuel_rate_kgps)
    write_f64_le(w, float(s.generator_mode))
    write_f64_le(w, s.generator_torque_nm)
    write_f64_le(w, s.generator_speed_radps)
    write_f64_le(w, s.generator_efficiency)
    write_f64_le(w, s.generator_power_w)
    write_f64_le(w, s.dc_power_w)
    write_f64_le(w, s.fuel_power_w)
    write_f64_le(w, s.wheel_power_w)
    write_f64_le(w, s.final_drive_loss_w)
    write_f64_le(w, s.transmission_loss_w)
    write_f64_le(w, s.bell_housing_loss_w)
    write_f64_le(w, s.engine_loss_w)
    write_f64_le(w, s.resist_power_w)
    write_f64_le(w, s.brake_power_w)
    write_f64_le(w, s.connection_loss_w)
    write_f64_le(w, s.generator_loss_w)
    write_f64_le(w, s.power_electronics_loss_w)
    write_f64_le(w, f64_of_bool(s.full_load_exceeded))


def _command(w: BytesWriter, s: RapsCommand) -> None:
    write_f64_le(w, f64_of_bool(s.engine_on))
    write_f64_le(w, f64_of_bool(s.regen_enabled))
    write_f64_le(w, f64_of_bool(s.charge_enabled))
    write_f64_le(w, f64_of_bool(s.pto_active))
    write_f64_le(w, f64_of_bool(s.stationary))
    write_f64_le(w, s.aux_follow_w)
    write_f64_le(w, s.max_dc_power_w)
    write_f64_le(w, s.soc_used)
    write_f64_le(w, f64_of_bool(s.charge_latched))


def driveline(pt: Powertrain, table: bytes, k: int, regen_enabled: bool) -> Driveline:
    """Interval k's Driveline from its row: what Powertrain.driveline builds from its demand, less the
    generator's terms at the transmission's speed where they cannot be used (no braking, or regeneration
    not enabled: Powertrain.account_interval)."""
    at = 8 * ROW_VALUES * k
    moving = read_f64_le(table, at) != 0.0
    braking = read_f64_le(table, at + 8) != 0.0
    running: EngineTerms | None = None
    regen: GeneratorTerms | None = None
    if moving:
        gen = pt.generator
        if read_f64_le(table, at + 80) != 0.0:
            running = pt.idle_terms
        else:
            w_g = read_f64_le(table, at + 128)
            running = EngineTerms(read_f64_le(table, at + 88), read_f64_le(table, at + 96),
                                  read_f64_le(table, at + 104), read_f64_le(table, at + 112),
                                  read_f64_le(table, at + 120),
                                  GeneratorTerms(w_g, read_f64_le(table, at + 136), gen.speed_loss_w(w_g)))
        if braking and regen_enabled:
            w_r = read_f64_le(table, at + 144)
            regen = GeneratorTerms(w_r, read_f64_le(table, at + 152), gen.speed_loss_w(w_r))
    return Driveline(moving, braking, int(read_f64_le(table, at + 16)), read_f64_le(table, at + 24),
                     read_f64_le(table, at + 32), read_f64_le(table, at + 40), read_f64_le(table, at + 48),
                     read_f64_le(table, at + 56), read_f64_le(table, at + 64) != 0.0,
                     read_f64_le(table, at + 72) != 0.0, running, regen)


def run_day(pt: Powertrain, sup: Supervisor, bms: Bms | None, bms_start: BmsState | None, table: bytes,
            steps: int, dt_s: float, record: bool, rows: DayRows) -> None:
    """Step the day's ``steps`` intervals (``table``: their rows) from the BMS's state ``bms_start`` (its
    initial_state(), None without a pack), appending sample 0 and every step's outputs to ``rows``
    (``record`` False: sample 0 and the last)."""
    s_pt = pt.initial_state()
    s_sup = sup.initial_state()
    pt_out, drive_state = pt.initial_output(s_pt)
    command, flow = sup.initial_output(s_sup)
    s_bms = bms_start
    if bms is not None and s_bms is not None:
        pack = bms.initial_output(s_bms)
    else:
        # What the baseline's supervisor is handed for a pack it does not have (positional: a call into
        # raps_core's group matches keywords at run time).
        pack = PackState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, NAN, NAN)
    rows.append(pt_out, command, pack, flow)
    for k in range(1, steps + 1):
        # Jacobi: every output at t_k from the others' outputs at t_k-1.
        s_pt, (pt_n, drive_n) = pt.step_interval(s_pt, driveline(pt, table, k - 1, command.regen_enabled),
                                              command, dt_s)
        pack_n = pack
        if bms is not None and s_bms is not None:
            s_bms, pack_n = bms.step(s_bms, drive_state=drive_state, power_flow=flow, dt_s=dt_s)
        s_sup, (command_n, flow_n) = sup.step(s_sup, pack=pack, powertrain_state=pt_out, dt_s=dt_s)
        pt_out, drive_state, pack, command, flow = pt_n, drive_n, pack_n, command_n, flow_n
        if record or k == steps:
            rows.append(pt_out, command, pack, flow)
