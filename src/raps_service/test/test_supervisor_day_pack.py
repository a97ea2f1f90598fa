"""Seed 000's power-management rules, the service day, and the 12 V pack of Table 3-1 units."""
from __future__ import annotations

import math

import numpy as np
import pytest

from raps_analysis.packs import load_packs
from raps_bms.bms import Bms, BmsParams
from raps_core import signals as core_signals
from raps_service.cycle_vehicle import CycleVehicle
from raps_service.ees import EesParams, build_pack, load_units
from raps_service.service_day import KIND_DRIVE, KIND_WORK_SITE, DayParams, build_day
from raps_service.service_signals import PowertrainState
from raps_service.service_supervisor import Supervisor, SupervisorParams
from raps_service.vehicle_body import VehicleBody, VehicleParams

# A 60 s toy cycle: stand 5 s, accelerate to 10 m/s, cruise, brake to rest.
T = np.arange(61.0)
V = np.interp(T, [0, 5, 15, 40, 50, 60], [0, 0, 10, 10, 0, 0])
DAY = DayParams(work_sites=1, stop_duration_s=30.0, work_site_aux_power_w=600.0, driving_aux_power_w=150.0)


def schedule():
    return build_day(DAY, 1.0, cycle=(T, V))


def test_the_day_is_legs_around_stops_and_conserves_kinetic_energy():
    day = schedule()
    assert day.steps == 60 + 30 + 60
    assert list(day.kind[:60]) == [KIND_DRIVE] * 60 and list(day.kind[60:90]) == [KIND_WORK_SITE] * 30
    assert set(day.site[60:90]) == {1} and day.aux_power_w[70] == 600.0 and day.aux_power_w[10] == 150.0
    v_mean_a = [day.interval(k) for k in range(day.steps)]
    mass = 1000.0
    work = sum(mass * a * v for v, a in v_mean_a)          # Σ M A_Des V_Des dt, dt = 1 s
    assert work == pytest.approx(0.0, abs=1e-9)              # at rest at both ends: ΔKE = 0
    assert day.distance_m() == pytest.approx(2.0 * (0.5 * 10 * 10 + 25 * 10 + 0.5 * 10 * 10))
    assert day.interval(day.steps) == (0.0, 0.0)


def test_the_cycle_drives_the_vehicle_one_interval_ahead():
    day, body = schedule(), VehicleBody(VehicleParams())
    veh = CycleVehicle(body, day)
    state = veh.initial_state()
    assert veh.initial_output(state) == body.demand(*day.interval(0))
    for k in range(1, 12):
        state, demand = veh.step(state, dt_s=1.0)
    assert state == 11 and demand == body.demand(*day.interval(11)) and demand.accel_mps2 == pytest.approx(1.0)


def test_the_day_interpolates_other_steps_and_refuses_fractions():
    assert build_day(DAY, 0.5, cycle=(T, V)).steps == 300
    with pytest.raises(ValueError, match="whole number"):
        build_day(DAY, 0.7, cycle=(T, V))


def pack_state(soc: float, charge_limit: float = 2000.0) -> core_signals.PackState:
    return core_signals.PackState(soc=soc, soc_estimated=soc, charge_power_limit_w=charge_limit)


def supervisor(**params) -> Supervisor:
    day = schedule()
    return Supervisor(SupervisorParams(**params), day=day, body=VehicleBody(VehicleParams()), soc_floor=0.2)


EFFICIENT = PowertrainState(charge_efficiency=0.32)
INEFFICIENT = PowertrainState(charge_efficiency=0.20)
BRAKING_K, CRUISE_K, ACCEL_K, TRAFFIC_K, SITE_K = 44, 30, 8, 2, 70


def test_regeneration_rule_braking_above_16_kmh_and_not_full():
    sup = supervisor()
    assert sup.interval_facts(BRAKING_K)[1]
    _, cmd, _ = sup.decide(False, pack=pack_state(0.8), powertrain=INEFFICIENT, k=BRAKING_K)
    assert cmd.regen_enabled and cmd.pto_active and not cmd.charge_enabled
    _, full, _ = sup.decide(False, pack=pack_state(1.0), powertrain=INEFFICIENT, k=BRAKING_K)
    assert not full.regen_enabled
    slow = supervisor(regen_min_speed_mps=9.9)
    _, cmd, _ = slow.decide(False, pack=pack_state(0.8), powertrain=INEFFICIENT, k=48)   # ~2 m/s, braking
    assert not cmd.regen_enabled


def test_charging_rules_1_to_3():
    sup = supervisor()                       # floor 0.2: low 0.3, high 0.5
    _, cmd, _ = sup.decide(False, pack=pack_state(0.45), powertrain=EFFICIENT, k=CRUISE_K)
    assert cmd.charge_enabled                                         # rule 1: below high, >= 30 %
    _, cmd, _ = sup.decide(False, pack=pack_state(0.45), powertrain=INEFFICIENT, k=CRUISE_K)
    assert not cmd.charge_enabled
    _, cmd, _ = sup.decide(False, pack=pack_state(0.55), powertrain=EFFICIENT, k=CRUISE_K)
    assert not cmd.charge_enabled                                     # above high: no charging
    latched, cmd, _ = sup.decide(False, pack=pack_state(0.29), powertrain=INEFFICIENT, k=TRAFFIC_K)
    assert latched and cmd.charge_enabled and cmd.engine_on          # rule 2: any condition, idling too
    _, cmd, _ = sup.decide(True, pack=pack_state(0.29), powertrain=INEFFICIENT, k=BRAKING_K)
    assert not cmd.charge_enabled and cmd.regen_enabled              # rule 3: never while braking


def test_anti_idling_and_the_low_soc_latch():
    sup = supervisor()
    _, site, flow = sup.decide(False, pack=pack_state(0.6), powertrain=INEFFICIENT, k=SITE_K)
    assert not site.engine_on and site.stationary and flow.aux_power_w == 600.0
    _, traffic, _ = sup.decide(False, pack=pack_state(0.6), powertrain=INEFFICIENT, k=TRAFFIC_K)
    assert traffic.engine_on                                           # the cycle's own stops: idles
    _, traffic_off, _ = supervisor(engine_off_at_traffic_stops=True).decide(
        False, pack=pack_state(0.6), powertrain=INEFFICIENT, k=TRAFFIC_K)
    assert not traffic_off.engine_on
    latched, cmd, _ = sup.decide(False, pack=pack_state(0.29), powertrain=INEFFICIENT, k=SITE_K)
    assert latched and cmd.engine_on and cmd.charge_enabled          # the engine starts to charge
    latched, cmd, _ = sup.decide(latched, pack=pack_state(0.45), powertrain=INEFFICIENT, k=SITE_K)
    assert latched and cmd.charge_enabled                             # held until the high threshold
    latched, cmd, _ = sup.decide(latched, pack=pack_state(0.5), powertrain=INEFFICIENT, k=SITE_K)
    assert not latched and not cmd.engine_on


def test_the_bus_limit_and_the_baseline():
    sup = supervisor()
    _, cmd, _ = sup.decide(False, pack=pack_state(0.45, charge_limit=300.0), powertrain=EFFICIENT, k=CRUISE_K)
    assert cmd.max_dc_power_w == pytest.approx(300.0 + 150.0)
    base = Supervisor(SupervisorParams(), day=schedule(), body=VehicleBody(VehicleParams()), soc_floor=0.2,
                      baseline=True)
    _, cmd, flow = base.decide(False, pack=pack_state(math.nan), powertrain=INEFFICIENT, k=SITE_K)
    assert cmd.engine_on and cmd.aux_follow_w == 600.0 and flow.aux_power_w == 0.0


def test_thresholds_must_fit_between_floor_and_full():
    with pytest.raises(ValueError, match="soc_low_above_floor"):
        SupervisorParams(soc_low_above_floor=0.4, soc_high_above_floor=0.3)
    with pytest.raises(ValueError, match="thresholds"):
        Supervisor(SupervisorParams(soc_high_above_floor=0.9), day=schedule(), body=VehicleBody(VehicleParams()),
                   soc_floor=0.2)


TEMPLATE = BmsParams(soc_min=0.0, soc_max=1.0, charge_voltage_limit_v=1e9, voltage_noise_std_v=0.01,
                     current_noise_std_a=0.5, current_bias_a=0.2, ekf_voltage_model_std_v=0.05)


def test_pack_of_n_units_in_parallel():
    packs, units = load_packs(), load_units()
    gbs = build_pack(EesParams(pack="EV12_Li GBS_100Ah", parallel_rows=3, electrical_parts_mass_kg=25.0),
                     TEMPLATE, packs=packs, units=units)
    assert gbs.battery.model == "rint"
    assert gbs.battery.capacity_ah == pytest.approx(300.0)
    assert gbs.battery.internal_resistance_ohm == pytest.approx(0.005 / 3)
    assert gbs.battery.nominal_current_a == pytest.approx(300.0)
    assert gbs.mass_kg == pytest.approx(3 * 12.8 + 25.0) and gbs.price_usd == pytest.approx(3 * 555.0)
    assert gbs.energy_kwh == pytest.approx(3 * 1.28)
    assert gbs.bms.soc_min == pytest.approx(0.2) and gbs.bms.charge_voltage_limit_v == pytest.approx(14.4)
    dry = build_pack(EesParams(pack="EV12_140X DiscoverDryCell", parallel_rows=2), TEMPLATE, packs=packs, units=units)
    assert dry.soc_floor == pytest.approx(0.7)
    assert set(units) == {p.name for p in packs}          # every Table 3-1 unit has its figures
    with pytest.raises(ValueError, match="ees.pack"):
        build_pack(EesParams(pack="no such pack"), TEMPLATE, packs=packs, units=units)


@pytest.mark.parametrize("name", ["EV12_140X DiscoverDryCell", "EV12_Li_A123 ANR26650", "EV12_Li GBS_100Ah"])
def test_the_rint_pack_of_raps_bms_runs_the_12_v_units(name):
    built = build_pack(EesParams(pack=name, parallel_rows=2), TEMPLATE)
    bms = Bms(built.battery, built.bms)
    state = bms.initial_state()
    ocv = bms.pack.ocv_v(0.95)
    assert 12.0 < ocv < 14.0                                          # a 12 V pack
    # Seed 000 eq. 3-37/3-38: a 200 W load draws the smaller root of R I^2 + V_oc I + P = 0 (charge +).
    state, out = bms.step(state, drive_state=core_signals.DriveState(), power_flow=core_signals.PowerFlow(200.0),
                          dt_s=1.0)
    r = built.battery.internal_resistance_ohm
    i_seed = (-out.ocv_v + math.sqrt(out.ocv_v ** 2 - 4 * 200.0 * r)) / (2 * r)
    assert out.current_a == pytest.approx(-i_seed, rel=1e-9)
    assert out.power_w == pytest.approx(200.0, rel=1e-9)
    assert out.soc < 0.95


def test_the_component_steps_through_the_day_interval_by_interval():
    sup = supervisor()
    state = sup.initial_state()
    command, flow = sup.initial_output(state)
    assert command.engine_on and flow.aux_power_w == 150.0        # interval 0: a traffic stop, idling
    for k in range(1, SITE_K + 1):
        state, (command, flow) = sup.step(state, pack=pack_state(0.6), powertrain_state=INEFFICIENT, dt_s=1.0)
    assert state.interval == SITE_K and not command.engine_on and flow.aux_power_w == 600.0
    with pytest.raises(ValueError, match="dt_s"):
        sup.step(state, pack=pack_state(0.6), powertrain_state=INEFFICIENT, dt_s=0.5)


def test_the_dod_limit_source_table_or_text():
    """Seed 000: Table 3-1 says DOD < 80 % for lithium, its text 70 %; dry cells 30 % in both."""
    gbs = {src: build_pack(EesParams(pack="EV12_Li GBS_100Ah", parallel_rows=2, dod_limit_source=src), TEMPLATE)
           for src in ("table", "text")}
    assert gbs["table"].soc_floor == pytest.approx(0.20) and gbs["text"].soc_floor == pytest.approx(0.30)
    assert gbs["text"].bms.soc_min == pytest.approx(0.30)
    dry = build_pack(EesParams(pack="EV12_140X DiscoverDryCell", parallel_rows=2, dod_limit_source="text"), TEMPLATE)
    assert dry.soc_floor == pytest.approx(0.70)
    with pytest.raises(ValueError, match="ees.dod_limit_source"):
        EesParams(dod_limit_source="datasheet")
