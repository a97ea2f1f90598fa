"""The backward-looking powertrain: engine torque balance (seed 000 eq. 3-20, 3-21), the generator at the
belt and the PTO while braking and charging, the bell-housing cases, and the power identity of every interval."""
from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings, strategies as st

from raps_service.connection import Connection, ConnectionParams
from raps_service.driveline import FinalDrive, FinalDriveParams, Transmission, TransmissionParams
from raps_service.generator import Generator, GeneratorParams
from raps_service.powertrain import Powertrain, balance_residual_w
from raps_service.service_signals import GEN_AUX, GEN_CHARGE, GEN_OFF, GEN_REGEN, RapsCommand
from raps_service.vehicle_body import VehicleBody, VehicleParams
from raps_service.willans_engine import RPM, EngineParams, WillansEngine

BODY = VehicleBody(VehicleParams())
ENGINE = EngineParams()


def powertrain(kind: str = "belt", bell_housing: str = "automatic", kickdown: bool = True,
               pe: float = 0.95) -> Powertrain:
    return Powertrain(final_drive=FinalDrive(FinalDriveParams()),
                      transmission=Transmission(TransmissionParams(bell_housing=bell_housing, kickdown=kickdown)),
                      engine=WillansEngine(ENGINE),
                      connection=Connection(ConnectionParams(kind=kind, pto_ratio=1.2, pto_efficiency=0.95)),
                      generator=Generator(GeneratorParams()), power_electronics_efficiency=pe)


def step(pt: Powertrain, v: float, a: float, was_on: bool = True, **command):
    cmd = RapsCommand(**{"engine_on": True, "max_dc_power_w": 1e9, **command})
    return pt.account(was_on, wheel=BODY.demand(v, a), command=cmd, dt_s=1.0)


def test_engine_torque_balance_3_20_while_charging_and_speed_3_21():
    pt = powertrain()
    s = step(pt, 12.0, 0.3, charge_enabled=True)
    assert s.generator_mode == GEN_CHARGE
    assert s.engine_speed_radps == pytest.approx(s.transmission_speed_radps)                     # (3-21)
    assert s.engine_torque_nm == pytest.approx(s.resist_torque_nm + s.transmission_torque_nm
                                               + s.charge_torque_nm)                            # (3-20)
    assert s.generator_torque_nm == pytest.approx(s.charge_torque_nm / 2.8)                      # (3-18)
    assert s.generator_speed_radps == pytest.approx(2.8 * s.engine_speed_radps)                  # (3-19)
    # T_R's accessory part at this speed (its friction part is inside the Willans fuel equation).
    assert s.resist_torque_nm == pytest.approx(WillansEngine(ENGINE).accessory_torque_nm(s.engine_speed_radps))
    assert s.dc_power_w == pytest.approx(0.95 * s.generator_power_w)


def test_belt_regeneration_3_16_3_17_takes_its_share_of_the_braking_torque():
    pt = powertrain()
    s = step(pt, 12.0, -1.2, regen_enabled=True)
    assert s.braking and s.generator_mode == GEN_REGEN
    w_g = 2.8 * s.transmission_speed_radps                                                      # (3-17)
    assert s.generator_speed_radps == pytest.approx(w_g)
    wanted = 0.5 * abs(s.transmission_torque_nm) / 2.8                                          # (3-16)
    cap = pt.generator.max_torque_nm(w_g)
    left = pt.regen_torque_cap(s.transmission_torque_nm, s.engine_speed_radps) / 2.8
    assert s.generator_torque_nm == pytest.approx(min(wanted, cap, left))
    assert s.fuel_rate_kgps == 0.0 and math.isnan(s.engine_efficiency)       # fuel cut-off while braking


def test_pto_regeneration_3_22_3_23_and_charging_3_24_3_25():
    pt = powertrain("pto")
    s = step(pt, 12.0, -1.2, regen_enabled=True, pto_active=True)
    assert s.generator_mode == GEN_REGEN
    assert s.generator_speed_radps == pytest.approx(1.2 * s.transmission_speed_radps)            # (3-23)
    wanted = 0.5 * abs(s.transmission_torque_nm) / 1.2 * 0.95                                    # (3-22)
    assert s.generator_torque_nm == pytest.approx(min(wanted, pt.generator.max_torque_nm(s.generator_speed_radps)))
    c = step(pt, 12.0, 0.2, charge_enabled=True, pto_active=True)
    assert c.generator_torque_nm == pytest.approx(c.charge_torque_nm / 1.2 * 0.95)               # (3-24)
    assert c.generator_speed_radps == pytest.approx(1.2 * c.engine_speed_radps)                  # (3-25)
    assert c.connection_loss_w == pytest.approx(c.charge_torque_nm * c.engine_speed_radps * 0.05)
    # C_Act-PTO = 0: the PTO turns nothing.
    off = step(pt, 12.0, 0.2, charge_enabled=True, pto_active=False)
    assert off.generator_mode == GEN_OFF and off.generator_torque_nm == 0.0


def test_no_regeneration_through_an_uncoupled_converter_or_an_open_clutch():
    slow = step(powertrain(), 1.0, -0.5, regen_enabled=True)          # ω_T below idle: converter slips
    assert slow.braking and slow.generator_mode == GEN_OFF
    assert slow.engine_speed_radps == pytest.approx(ENGINE.idle_speed_radps)
    manual_belt = step(powertrain(bell_housing="manual"), 12.0, -0.4, regen_enabled=True)
    assert manual_belt.generator_mode == GEN_OFF and manual_belt.engine_speed_radps == pytest.approx(
        ENGINE.idle_speed_radps)
    # A Transmission Aperture PTO (point 3) sits on the transmission side of the clutch.
    manual_pto = step(powertrain("pto", "manual"), 12.0, -0.4, regen_enabled=True, pto_active=True)
    assert manual_pto.generator_mode == GEN_REGEN
    assert manual_pto.engine_torque_nm == pytest.approx(manual_pto.resist_torque_nm)     # the engine idles


def test_launch_slip_is_the_bell_housing_loss():
    s = step(powertrain(), 1.0, 1.0)
    assert s.engine_speed_radps == pytest.approx(ENGINE.idle_speed_radps)
    assert s.engine_speed_radps > s.transmission_speed_radps
    assert s.bell_housing_loss_w == pytest.approx(
        s.transmission_torque_nm * (s.engine_speed_radps - s.transmission_speed_radps))


def test_engine_off_at_a_stop_burns_nothing_and_a_start_costs_fuel():
    pt = powertrain()
    off = step(pt, 0.0, 0.0, engine_on=False)
    assert not off.engine_on and off.fuel_rate_kgps == 0.0 and off.engine_speed_radps == 0.0
    start = step(pt, 0.0, 0.0, was_on=False)
    idle = step(pt, 0.0, 0.0, was_on=True)
    assert start.engine_started
    assert start.fuel_rate_kgps - idle.fuel_rate_kgps == pytest.approx(WillansEngine(ENGINE).start_fuel_kg)
    assert idle.fuel_rate_kgps == pytest.approx(ENGINE.idle_fuel_rate_kgps)


def test_stationary_charging_runs_at_the_stationary_speed():
    pt = Powertrain(final_drive=FinalDrive(FinalDriveParams()), transmission=Transmission(TransmissionParams()),
                    engine=WillansEngine(dataclasses.replace(ENGINE, stationary_speed_rpm=1200.0)),
                    connection=Connection(ConnectionParams()), generator=Generator(GeneratorParams()),
                    power_electronics_efficiency=0.95)
    s = pt.account(True, wheel=BODY.demand(0.0, 0.0), command=RapsCommand(
        engine_on=True, charge_enabled=True, stationary=True, max_dc_power_w=1e9), dt_s=1.0)
    assert s.engine_speed_radps == pytest.approx(1200.0 * RPM) and s.generator_mode == GEN_CHARGE


def test_the_charge_is_capped_by_what_the_bus_takes():
    s = step(powertrain(), 12.0, 0.0, charge_enabled=True, max_dc_power_w=500.0)
    assert s.dc_power_w == pytest.approx(500.0)


def test_kickdown_keeps_the_engine_within_its_full_load():
    hard = dict(v=8.0, a=1.55)
    table = step(powertrain(kickdown=False), hard["v"], hard["a"])
    kicked = step(powertrain(kickdown=True), hard["v"], hard["a"])
    assert table.full_load_exceeded and not kicked.full_load_exceeded
    assert kicked.gear == table.gear - 1


@settings(max_examples=300, deadline=None)
@given(v=st.floats(0.0, 30.0), a=st.floats(-2.5, 2.0), kind=st.sampled_from(["belt", "pto"]),
       bell=st.sampled_from(["automatic", "manual"]), mode=st.sampled_from(["none", "regen", "charge", "aux"]),
       engine_on=st.booleans(), was_on=st.booleans(), cap=st.floats(0.0, 5000.0))
def test_every_interval_satisfies_the_power_identity(v, a, kind, bell, mode, engine_on, was_on, cap):
    if v == 0.0:
        a = 0.0
    command = RapsCommand(engine_on=engine_on, regen_enabled=mode == "regen", charge_enabled=mode == "charge",
                          pto_active=mode in ("regen", "charge"), aux_follow_w=600.0 if mode == "aux" else 0.0,
                          max_dc_power_w=cap)
    s = powertrain(kind, bell).account(was_on, wheel=BODY.demand(v, a), command=command, dt_s=1.0)
    assert abs(balance_residual_w(s)) <= 1e-9 * max(1.0, s.fuel_power_w + abs(s.wheel_power_w))
    for name in ("final_drive_loss_w", "transmission_loss_w", "bell_housing_loss_w", "engine_loss_w",
                 "brake_power_w", "connection_loss_w", "generator_loss_w", "power_electronics_loss_w"):
        assert getattr(s, name) >= -1e-9, name
    assert s.dc_power_w <= cap / 1.0 + 1e-6 or mode == "aux"
    if s.braking:
        assert s.generator_mode != GEN_CHARGE                         # seed 000 rule 3


def test_baseline_generator_follows_the_load():
    s = step(powertrain(pe=1.0), 0.0, 0.0, aux_follow_w=600.0)
    assert s.generator_mode == GEN_AUX and s.dc_power_w == pytest.approx(600.0)


def test_the_component_step_hands_the_battery_the_generator_power_as_a_drive_state():
    pt = powertrain()
    on, (state, drive) = pt.step(True, wheel_demand=BODY.demand(12.0, -1.2),
                                 raps_command=RapsCommand(engine_on=True, regen_enabled=True, max_dc_power_w=1e9),
                                 dt_s=1.0)
    assert on and state.dc_power_w > 0.0 and drive.dc_power_w == pytest.approx(-state.dc_power_w)


@pytest.mark.parametrize("kind", ["belt", "pto"])
@pytest.mark.parametrize("a", [-0.2, -0.4, -0.8, -1.2, -2.0])
def test_regeneration_takes_only_braking_so_more_of_it_never_costs_fuel(kind, a):
    """The generator takes at most −T_T − T_R(ω): the fuel at any α_Reg is that without regeneration (0
    where the braking covers the engine's resistance; a light brake below it still fuels the engine)."""
    fuel_without = None
    for alpha in (0.0, 0.25, 0.5, 0.75, 1.0):
        pt = Powertrain(final_drive=FinalDrive(FinalDriveParams()), transmission=Transmission(TransmissionParams()),
                        engine=WillansEngine(ENGINE),
                        connection=Connection(ConnectionParams(kind=kind, pto_ratio=1.2, pto_efficiency=0.95,
                                                               regen_coefficient=alpha)),
                        generator=Generator(GeneratorParams()), power_electronics_efficiency=0.95)
        s = step(pt, 12.0, a, regen_enabled=True, pto_active=True)
        fuel_without = s.fuel_rate_kgps if fuel_without is None else fuel_without
        assert s.braking and s.fuel_rate_kgps == pytest.approx(fuel_without, abs=1e-15)
        if a <= -0.8:
            assert s.fuel_rate_kgps == 0.0
        assert s.brake_power_w >= -1e-9
        assert abs(balance_residual_w(s)) < 1e-6
