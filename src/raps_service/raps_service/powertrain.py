"""Backward-looking powertrain of seed 000 (Fig. 3-9): wheel demand → final drive → transmission → engine,
with the RAPS generator at the belt or the Transmission Aperture PTO. One interval per step.

Engine torque (seed 000 eq. 3-20, 3-21): T_E = T_R + T_T + T_E_Charge at ω_E = ω_T, where the generator's
torque enters at the connection point (Connection.input_torque_nm): as T_E_Charge when the engine charges,
as the share α_Reg of the braking torque T_T (< 0) when regenerating. T_R(ω_E) is split as
willans_engine's docstring says: its friction and pumping part is in the Willans fuel equation, its
accessory part T_acc(ω_E) = P_acc/ω_E is ``resist_torque_nm``, so ``engine_torque_nm`` is the brake torque.

Regeneration takes only braking: with the converter coupled the generator's input torque is at most what
the braking transmission leaves after the engine's own resistance, −T_T − T_R(ω_E), so the engine stays
in fuel cut-off and more α_Reg never asks for fuel (``regen_torque_cap``). The engine is on whenever the
vehicle moves; standing, it runs only when the supervisor says so (anti-idling), at idle speed, or at
its stationary speed when it drives the generator at a work site.

Bell housing (seed 000, "Braking"):
- automatic: the torque converter couples the engine to the transmission from idle speed up; below it
  (launch) the engine idles and the converter slips (the slip power T_T·(ω_E − ω_T) is its loss), and
  while braking it passes no braking torque ("at very low vehicle speeds ... the torque converter does
  not pass the remaining braking energy").
- manual: while braking the clutch disconnects the engine. A belt generator then sees no braking torque
  (the seed's remaining source, the crankshaft's inertia, has no place in the seed's inertia-free body
  model), a Transmission Aperture PTO (point 3, on the transmission side) still takes its share from
  the braking transmission; the engine idles.
Braking power that reaches neither the generator nor the engine's drag goes to the friction brakes.

Every interval's powers satisfy, to rounding (PowertrainState fields):
    fuel = wheel + final_drive_loss + transmission_loss + bell_housing_loss + engine_loss + resist
           + brake + connection_loss + generator_loss + power_electronics_loss + dc
"""
from __future__ import annotations

import math

from raps_core.signals import DriveState
from raps_service.connection import Connection
from raps_service.driveline import FinalDrive, Transmission
from raps_service.generator import Generator
from raps_service.service_signals import (GEN_AUX, GEN_CHARGE, GEN_OFF, GEN_REGEN, PowertrainState, RapsCommand,
                                          WheelDemand)
from raps_service.willans_engine import WillansEngine

NAN = math.nan


class Powertrain:
    """Engine, bell housing, transmission, final drive, connection point, generator and power electronics."""

    def __init__(self, *, final_drive: FinalDrive, transmission: Transmission, engine: WillansEngine,
                 connection: Connection, generator: Generator, power_electronics_efficiency: float) -> None:
        if not 0.0 < power_electronics_efficiency <= 1.0:
            raise ValueError(f"power_electronics.efficiency = {power_electronics_efficiency!r} must be in (0, 1]")
        self.final_drive = final_drive
        self.transmission = transmission
        self.engine = engine
        self.connection = connection
        self.generator = generator
        self.pe_efficiency = power_electronics_efficiency
        self.manual = transmission.params.bell_housing == "manual"
        self.kickdown = transmission.params.kickdown
        e = engine.params
        self._idle = e.idle_speed_radps
        self._stationary = e.stationary_speed_radps
        self._w_max = e.max_speed_radps
        self._h_l = e.lower_heating_value_jpkg
        self._start_fuel_kg = engine.start_fuel_kg

    def initial_state(self) -> bool:
        """The caller-owned state: was the engine running in the last interval (a start costs fuel)."""
        return False

    def initial_output(self, state: bool) -> tuple[PowertrainState, DriveState]:
        return PowertrainState(), DriveState()

    def step(self, state: bool, *, wheel_demand: WheelDemand, raps_command: RapsCommand,
             dt_s: float) -> tuple[bool, tuple[PowertrainState, DriveState]]:
        """Account the interval of ``wheel_demand`` under ``raps_command``: (engine on, (state, DriveState)).

        The DriveState carries the generator's power into the DC bus as ``dc_power_w`` < 0 (returned to the
        bus, as a regenerating traction drive's), the one field raps_bms's battery reads.
        """
        out = self.account(state, wheel=wheel_demand, command=raps_command, dt_s=dt_s)
        return out.engine_on, (out, DriveState(dc_power_w=-out.dc_power_w))

    def account(self, engine_was_on: bool, *, wheel: WheelDemand, command: RapsCommand,
                dt_s: float) -> PowertrainState:
        """The powers of one interval (the module docstring's identity holds for them)."""
        conn, gen = self.connection, self.generator
        moving = not wheel.standing
        p_wheel = wheel.wheel_power_w
        gear, t_t, w_t, l_f, l_t = 0, 0.0, 0.0, 0.0, 0.0
        if moving:
            t_dl, w_dl = self.final_drive.backward(wheel.wheel_torque_nm, wheel.wheel_speed_radps)   # (3-9, 3-10)
            gear = self.transmission.gear(wheel.speed_mps)
            t_t, w_t = self.transmission.backward(t_dl, w_dl, gear)                                 # (3-13, 3-14)
            while self.kickdown and gear > 1 and self._over_full_load(t_t, w_t):
                t_low, w_low = self.transmission.backward(t_dl, w_dl, gear - 1)
                if w_low > self._w_max:
                    break
                gear, t_t, w_t = gear - 1, t_low, w_low
            l_f = t_dl * w_dl - p_wheel
            l_t = t_t * w_t - t_dl * w_dl
        p_t = t_t * w_t
        braking = moving and t_t < 0.0
        engine_on = command.engine_on or moving
        coupled = moving and w_t >= self._idle
        # The braking torque reaches the crank only through a coupled torque converter.
        braking_to_crank = braking and coupled and not self.manual
        pto_on_shaft = braking and self.manual and conn.is_pto

        if not engine_on:
            w_e = 0.0
        elif braking and not braking_to_crank:
            w_e = self._idle
        elif moving:
            w_e = max(w_t, self._idle)
        elif command.stationary and (command.charge_enabled or command.aux_follow_w > 0.0):
            w_e = self._stationary
        else:
            w_e = self._idle

        t_t_crank = t_t if (moving and not braking) or braking_to_crank else 0.0
        t_r = self.engine.accessory_torque_nm(w_e) if engine_on else 0.0
        cap_el = command.max_dc_power_w / self.pe_efficiency
        mode, t_g, w_shaft, from_crank = GEN_OFF, 0.0, 0.0, True
        if braking and command.regen_enabled and (command.pto_active or not conn.is_pto) and (
                braking_to_crank or pto_on_shaft):
            mode, w_shaft, from_crank = GEN_REGEN, w_t, braking_to_crank
            w_g = conn.generator_speed_radps(w_shaft)                                               # (3-17, 3-23)
            t_g = min(conn.regen_torque_nm(t_t, True), gen.max_torque_nm(w_g, cap_el))               # (3-16, 3-22)
            if from_crank:
                t_g = min(t_g, conn.charge_torque_nm(self.regen_torque_cap(t_t, w_e), True))
        elif engine_on and not braking and command.charge_enabled and (command.pto_active or not conn.is_pto):
            mode, w_shaft = GEN_CHARGE, w_e
            w_g = conn.generator_speed_radps(w_e)                                                   # (3-19, 3-25)
            # T_E_Charge: all the generator can make, within the engine's full load (3-18, 3-24).
            room = max(self.engine.full_load_torque_nm(w_e) - t_r - t_t_crank, 0.0)
            t_g = min(gen.max_torque_nm(w_g, cap_el), conn.charge_torque_nm(room, True))
        elif engine_on and command.aux_follow_w > 0.0:
            mode, w_shaft = GEN_AUX, w_e
            w_g = conn.generator_speed_radps(w_e)
            t_g = min(gen.torque_for_power(command.aux_follow_w / self.pe_efficiency, w_g),
                      gen.max_torque_nm(w_g))
        else:
            w_g = 0.0
        p_gm = t_g * w_g
        p_g = gen.electrical_power_w(t_g, w_g)                                                      # (3-15)
        if p_g <= 0.0:
            # Below the no-load loss the regulator does not load the machine.
            mode, t_g, w_g, w_shaft, p_gm, p_g = GEN_OFF, 0.0, 0.0, 0.0, 0.0, 0.0
        t_in = conn.input_torque_nm(t_g)
        p_in = t_in * w_shaft
        dc = self.pe_efficiency * p_g
        t_charge = t_in if mode == GEN_CHARGE else 0.0

        t_e = t_r + t_t_crank + (t_in if from_crank else 0.0)                                       # (3-20)
        fuel, eta, bmep, p_e, started, p_overrun = 0.0, NAN, 0.0, 0.0, False, 0.0
        if engine_on:
            started = not engine_was_on
            p_e = t_e * w_e
            bmep = self.engine.point(t_e, w_e).bmep_pa if t_e > 0.0 else 0.0
            fuel = self.engine.fuel_rate_kgps(t_e, w_e)                                            # (3-36)
            eta = self.engine.efficiency(t_e, w_e)                                                 # (3-32)
            # Fuel cut: the wheels drive the engine's losses; what they bring beyond them is braked.
            p_overrun = max(-(t_e + self.engine.loss_torque_nm(w_e)) * w_e, 0.0)
            if started:
                fuel += self._start_fuel_kg / dt_s
        p_fuel = fuel * self._h_l
        p_brake = p_overrun
        if braking and not braking_to_crank:
            p_brake += -p_t - (p_in if mode == GEN_REGEN else 0.0)
        l_bell = t_t * (w_e - w_t) if (moving and not braking and engine_on) else 0.0

        charge_eff = eta if mode == GEN_CHARGE else NAN
        if engine_on and not braking and mode != GEN_CHARGE:
            w_gc = conn.generator_speed_radps(w_e)
            t_full = min(t_r + t_t_crank + conn.input_torque_nm(gen.max_torque_nm(w_gc, cap_el)),
                         self.engine.full_load_torque_nm(w_e))
            charge_eff = self.engine.efficiency(t_full, w_e)
        return PowertrainState(
            gear=gear, braking=braking, engine_on=engine_on, engine_started=started, engine_speed_radps=w_e,
            engine_torque_nm=t_e, resist_torque_nm=t_r, transmission_torque_nm=t_t, transmission_speed_radps=w_t,
            charge_torque_nm=t_charge, engine_efficiency=eta, charge_efficiency=charge_eff, bmep_pa=bmep,
            fuel_rate_kgps=fuel, generator_mode=mode, generator_torque_nm=t_g, generator_speed_radps=w_g,
            generator_efficiency=p_g / p_gm if p_gm > 0.0 else NAN, generator_power_w=p_g, dc_power_w=dc,
            fuel_power_w=p_fuel, wheel_power_w=p_wheel, final_drive_loss_w=l_f, transmission_loss_w=l_t,
            bell_housing_loss_w=l_bell, engine_loss_w=p_fuel - p_e - p_overrun, resist_power_w=t_r * w_e,
            brake_power_w=p_brake, connection_loss_w=p_in - p_gm, generator_loss_w=p_gm - p_g,
            power_electronics_loss_w=p_g - dc,
            full_load_exceeded=engine_on and t_e > self.engine.full_load_torque_nm(w_e) * (1.0 + 1e-9))

    def _over_full_load(self, t_t: float, w_t: float) -> bool:
        """The kickdown's test: the gear's demand plus the accessories exceed the full load at its speed."""
        w_e = max(w_t, self._idle)
        return self.engine.accessory_torque_nm(w_e) + t_t > self.engine.full_load_torque_nm(w_e)

    def regen_torque_cap(self, transmission_torque_nm: float, engine_speed_radps: float) -> float:
        """The most the generator may take at the crank while braking: −T_T − T_R(ω_E) (0 if negative)."""
        return max(-transmission_torque_nm - self.engine.resistance_torque_nm(engine_speed_radps), 0.0)


LOSS_FIELDS = ("final_drive_loss_w", "transmission_loss_w", "bell_housing_loss_w", "engine_loss_w",
               "resist_power_w", "brake_power_w", "connection_loss_w", "generator_loss_w",
               "power_electronics_loss_w")


def balance_residual_w(state: PowertrainState) -> float:
    """fuel − (wheel + losses + dc) of one interval: 0 to rounding (the module docstring's identity)."""
    sinks = state.wheel_power_w + state.dc_power_w + sum(getattr(state, f) for f in LOSS_FIELDS)
    return state.fuel_power_w - sinks
