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

Split for speed: what depends only on the interval's wheel demand (the drive cycle: driveline, gear,
engine speed while moving, the engine's and the generator's figures at those speeds) is a
:class:`Driveline` (:meth:`Powertrain.driveline`; the in-process engine computes it for the whole day at
once, raps_service.cycle_arrays); :meth:`Powertrain.account_interval` adds what depends on the command.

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


class GeneratorTerms:
    """The generator at one shaft speed: ω_G (eq. 3-17, 3-19, 3-23, 3-25), its envelope and speed losses."""

    def __init__(self, speed_radps: float, max_power_w: float, speed_loss_w: float) -> None:
        self.speed_radps = speed_radps
        self.max_power_w = max_power_w
        self.speed_loss_w = speed_loss_w


class EngineTerms:
    """What depends on the engine speed ω_E alone: T_acc, p_L and T_L (eq. 3-34, 3-35), the full load,
    and the generator driven from the crank at that speed."""

    def __init__(self, speed_radps: float, accessory_torque_nm: float, loss_pressure_pa: float,
                 loss_torque_nm: float, full_load_torque_nm: float, generator: GeneratorTerms) -> None:
        self.speed_radps = speed_radps
        self.accessory_torque_nm = accessory_torque_nm
        self.loss_pressure_pa = loss_pressure_pa
        self.loss_torque_nm = loss_torque_nm
        self.full_load_torque_nm = full_load_torque_nm
        self.generator = generator


class Driveline:
    """One interval's cycle-only part: the wheel demand through final drive and transmission (eq. 3-9 ..
    3-14, gear and kickdown), and, while moving, the engine's terms at its speed and the generator's at
    the transmission's (regeneration). Standing, ``running`` and ``regen`` are None."""

    def __init__(self, moving: bool, braking: bool, gear: int, transmission_torque_nm: float,
                 transmission_speed_radps: float, wheel_power_w: float, final_drive_loss_w: float,
                 transmission_loss_w: float, braking_to_crank: bool, pto_on_shaft: bool,
                 running: EngineTerms | None, regen: GeneratorTerms | None) -> None:
        self.moving = moving
        self.braking = braking
        self.gear = gear
        self.transmission_torque_nm = transmission_torque_nm
        self.transmission_speed_radps = transmission_speed_radps
        self.wheel_power_w = wheel_power_w
        self.final_drive_loss_w = final_drive_loss_w
        self.transmission_loss_w = transmission_loss_w
        self.braking_to_crank = braking_to_crank
        self.pto_on_shaft = pto_on_shaft
        self.running = running
        self.regen = regen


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
        self.idle_terms = self.engine_terms(self._idle)
        self.stationary_terms = self.engine_terms(self._stationary)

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
        return self.step_interval(state, self.driveline(wheel_demand), raps_command, dt_s)

    def step_interval(self, state: bool, d: Driveline, command: RapsCommand,
                      dt_s: float) -> tuple[bool, tuple[PowertrainState, DriveState]]:
        """:meth:`step` from the interval's :class:`Driveline`."""
        out = self.account_interval(state, d, command, dt_s)
        # Positional: a call into raps_core's compiled group matches keywords at run time.
        return out.engine_on, (out, DriveState(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -out.dc_power_w))

    def account(self, engine_was_on: bool, *, wheel: WheelDemand, command: RapsCommand,
                dt_s: float) -> PowertrainState:
        """The powers of one interval (the module docstring's identity holds for them)."""
        return self.account_interval(engine_was_on, self.driveline(wheel), command, dt_s)

    def generator_terms(self, shaft_speed_radps: float) -> GeneratorTerms:
        """The generator driven by a shaft at ``shaft_speed_radps``."""
        w_g = self.connection.generator_speed_radps(shaft_speed_radps)                     # (3-17 .. 3-25)
        return GeneratorTerms(w_g, self.generator.max_power_w(w_g), self.generator.speed_loss_w(w_g))

    def engine_terms(self, speed_radps: float) -> EngineTerms:
        """The engine's terms at ω_E = ``speed_radps`` > 0."""
        e = self.engine
        return EngineTerms(speed_radps, e.accessory_torque_nm(speed_radps), e.loss_pressure_pa(speed_radps),
                           e.loss_torque_nm(speed_radps), e.full_load_torque_nm(speed_radps),
                           self.generator_terms(speed_radps))

    def driveline(self, wheel: WheelDemand) -> Driveline:
        """The cycle-only part of the interval of ``wheel`` (raps_service.cycle_arrays: the same for a day)."""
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
        braking = moving and t_t < 0.0
        coupled = moving and w_t >= self._idle
        # The braking torque reaches the crank only through a coupled torque converter.
        braking_to_crank = braking and coupled and not self.manual
        pto_on_shaft = braking and self.manual and self.connection.is_pto
        running: EngineTerms | None = None
        regen: GeneratorTerms | None = None
        if moving:
            running = self.idle_terms if braking and not braking_to_crank else self.engine_terms(max(w_t, self._idle))
            regen = self.generator_terms(w_t)
        return Driveline(moving, braking, gear, t_t, w_t, p_wheel, l_f, l_t, braking_to_crank, pto_on_shaft,
                         running, regen)

    def account_interval(self, engine_was_on: bool, d: Driveline, command: RapsCommand,
                         dt_s: float) -> PowertrainState:
        """The powers of one interval from its :class:`Driveline` and the command."""
        conn, gen, eng = self.connection, self.generator, self.engine
        moving, braking, braking_to_crank = d.moving, d.braking, d.braking_to_crank
        t_t, w_t = d.transmission_torque_nm, d.transmission_speed_radps
        engine_on = command.engine_on or moving
        terms: EngineTerms | None = None
        if not engine_on:
            terms = None
        elif moving:
            terms = d.running
        elif command.stationary and (command.charge_enabled or command.aux_follow_w > 0.0):
            terms = self.stationary_terms
        else:
            terms = self.idle_terms
        w_e = terms.speed_radps if terms is not None else 0.0

        t_t_crank = t_t if (moving and not braking) or braking_to_crank else 0.0
        t_r = terms.accessory_torque_nm if terms is not None else 0.0
        cap_el = command.max_dc_power_w / self.pe_efficiency
        mode, t_g, w_shaft, from_crank, speed_loss = GEN_OFF, 0.0, 0.0, True, 0.0
        w_g = 0.0
        regen = d.regen
        if (braking and command.regen_enabled and (command.pto_active or not conn.is_pto)
                and (braking_to_crank or d.pto_on_shaft) and regen is not None):
            mode, w_shaft, from_crank = GEN_REGEN, w_t, braking_to_crank
            w_g, speed_loss = regen.speed_radps, regen.speed_loss_w                                 # (3-17, 3-23)
            t_g = min(conn.regen_torque_nm(t_t, True),
                      gen.max_torque_at(w_g, regen.max_power_w, speed_loss, cap_el))               # (3-16, 3-22)
            if from_crank and terms is not None:
                cap = max(-t_t - (terms.loss_torque_nm + terms.accessory_torque_nm), 0.0)          # −T_T − T_R
                t_g = min(t_g, conn.charge_torque_nm(cap, True))
        elif (terms is not None and not braking and command.charge_enabled
              and (command.pto_active or not conn.is_pto)):
            mode, w_shaft = GEN_CHARGE, w_e
            g = terms.generator
            w_g, speed_loss = g.speed_radps, g.speed_loss_w                                         # (3-19, 3-25)
            # T_E_Charge: all the generator can make, within the engine's full load (3-18, 3-24).
            room = max(terms.full_load_torque_nm - t_r - t_t_crank, 0.0)
            t_g = min(gen.max_torque_at(w_g, g.max_power_w, speed_loss, cap_el), conn.charge_torque_nm(room, True))
        elif terms is not None and command.aux_follow_w > 0.0:
            mode, w_shaft = GEN_AUX, w_e
            g = terms.generator
            w_g, speed_loss = g.speed_radps, g.speed_loss_w
            t_g = min(gen.torque_for_power_at(command.aux_follow_w / self.pe_efficiency, w_g, speed_loss),
                      gen.max_torque_at(w_g, g.max_power_w, speed_loss))
        p_gm = t_g * w_g
        p_g = gen.electrical_power_at(t_g, w_g, speed_loss)                                         # (3-15)
        if p_g <= 0.0:
            # Below the no-load loss the regulator does not load the machine.
            mode, t_g, w_g, w_shaft, p_gm, p_g = GEN_OFF, 0.0, 0.0, 0.0, 0.0, 0.0
        t_in = conn.input_torque_nm(t_g)
        p_in = t_in * w_shaft
        dc = self.pe_efficiency * p_g
        t_charge = t_in if mode == GEN_CHARGE else 0.0

        t_e = t_r + t_t_crank + (t_in if from_crank else 0.0)                                       # (3-20)
        fuel, eta, bmep, p_e, started, p_overrun = 0.0, NAN, 0.0, 0.0, False, 0.0
        charge_eff, exceeded = NAN, False
        if terms is not None:
            p_l = terms.loss_pressure_pa
            started = not engine_was_on
            p_e = t_e * w_e
            bmep = eng.bmep_pa(t_e) if t_e > 0.0 else 0.0                                          # (3-29)
            fuel = eng.fuel_rate_at(t_e, w_e, p_l)                                                 # (3-36)
            eta = eng.efficiency_at(t_e, p_l)                                                      # (3-32)
            # Fuel cut: the wheels drive the engine's losses; what they bring beyond them is braked.
            p_overrun = max(-(t_e + terms.loss_torque_nm) * w_e, 0.0)
            if started:
                fuel += self._start_fuel_kg / dt_s
            if mode == GEN_CHARGE:
                charge_eff = eta
            elif not braking:
                g = terms.generator
                t_full = min(t_r + t_t_crank + conn.input_torque_nm(
                    gen.max_torque_at(g.speed_radps, g.max_power_w, g.speed_loss_w, cap_el)),
                    terms.full_load_torque_nm)
                charge_eff = eng.efficiency_at(t_full, p_l)
            exceeded = t_e > terms.full_load_torque_nm * (1.0 + 1e-9)
        p_fuel = fuel * self._h_l
        p_brake = p_overrun
        if braking and not braking_to_crank:
            p_brake += -(t_t * w_t) - (p_in if mode == GEN_REGEN else 0.0)
        l_bell = t_t * (w_e - w_t) if (moving and not braking and engine_on) else 0.0
        return PowertrainState(
            gear=d.gear, braking=braking, engine_on=engine_on, engine_started=started, engine_speed_radps=w_e,
            engine_torque_nm=t_e, resist_torque_nm=t_r, transmission_torque_nm=t_t, transmission_speed_radps=w_t,
            charge_torque_nm=t_charge, engine_efficiency=eta, charge_efficiency=charge_eff, bmep_pa=bmep,
            fuel_rate_kgps=fuel, generator_mode=mode, generator_torque_nm=t_g, generator_speed_radps=w_g,
            generator_efficiency=p_g / p_gm if p_gm > 0.0 else NAN, generator_power_w=p_g, dc_power_w=dc,
            fuel_power_w=p_fuel, wheel_power_w=d.wheel_power_w, final_drive_loss_w=d.final_drive_loss_w,
            transmission_loss_w=d.transmission_loss_w, bell_housing_loss_w=l_bell,
            engine_loss_w=p_fuel - p_e - p_overrun, resist_power_w=t_r * w_e, brake_power_w=p_brake,
            connection_loss_w=p_in - p_gm, generator_loss_w=p_gm - p_g, power_electronics_loss_w=p_g - dc,
            full_load_exceeded=exceeded)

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
