"""The bus balance every component computes alike (signals.bus_demand_w)."""
from raps_core import signals


def test_bus_demand_counts_the_genset_and_a_charger_as_sources():
    drive = signals.DriveState(dc_power_w=12e3)
    flow = signals.PowerFlow(aux_power_w=1e3, equipment_power_w=3e3, genset_power_w=2e3, charger_power_w=20e3)
    assert signals.bus_demand_w(drive, flow) == 12e3 + 1e3 + 3e3 - 2e3 - 20e3


def test_without_a_charger_the_demand_is_the_one_of_loads_and_genset():
    drive = signals.DriveState(dc_power_w=-7.25e3)
    flow = signals.PowerFlow(aux_power_w=1883.0, equipment_power_w=0.1, genset_power_w=11661.0)
    assert flow.charger_power_w == 0.0
    assert signals.bus_demand_w(drive, flow) == -7.25e3 + 1883.0 + 0.1 - 11661.0


def test_the_gear_defaults_to_forward():
    assert signals.DriveCommand().direction == 1 and signals.DriveCommand(1.0, 2.0).direction == 1
    assert signals.DriveState().direction == 1
