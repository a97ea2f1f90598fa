"""The published SOC (raps_bms.bms, "Published SOC"): the coulomb count at once, the estimator's
corrections at most at ``bms.soc_correction_rate_per_min``, its σ covering its error; a charge to half
a point above the published level at a 20 kW charger charges at least 0.2 points of it (issue 22's
charging jump: over 20 noise seeds, with the estimate published as it is, the true SOC rose 0.11 points
at least and 0.22 in the median; with 0.5 % a minute 0.25 and 0.39)."""
import pytest

from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams
from raps_core import signals

FLOW = signals.PowerFlow()
DT_S = 0.1


def charge_half_a_point(rate_per_min, seed):
    """Stand 30 s at 2 kW, then charge at 20 kW until the published SOC is 0.5 points above its value
    at the charge's start: (true SOC rise, published outputs of the charge, charged energy kWh)."""
    bms = Bms(BatteryParams(initial_soc=0.5), BmsParams(seed=seed, soc_correction_rate_per_min=rate_per_min))
    state = bms.initial_state()
    outs, start = [], None
    for k in range(int(300 / DT_S)):
        charging = start is not None
        state, out = bms.step(state, drive_state=signals.DriveState(dc_power_w=-20e3 if charging else 2e3),
                              power_flow=FLOW, dt_s=DT_S)
        if charging:
            outs.append((out, state.estimator.soc))
            if out.soc_estimated >= start[0] + 0.005:
                break
        elif (k + 1) * DT_S >= 30.0:
            start = (out.soc_estimated, out.soc, state.energy_in_j)
    return out.soc - start[1], outs, (state.energy_in_j - start[2]) / 3.6e6


@pytest.mark.parametrize("seed", [0, 3, 6])
def test_a_charge_to_half_a_point_more_charges_at_least_0_2_points(seed):
    """Seeds 0, 3, 6: the true SOC rose 0.17, 1.20, 0.16 points with the estimate published as it is
    (its corrections at the current step and its jitter: the charge ends at the first noise peak),
    0.32, 1.22, 0.26 points (0.23, 0.89, 0.19 kWh) with 0.5 % a minute; seed 3's wake-up estimate was
    high and is corrected down as the charge goes on."""
    rise, outs, energy_kwh = charge_half_a_point(0.005, seed)
    assert rise >= 0.002 and energy_kwh > 0.14
    rate_per_step = 0.005 / 60.0 * DT_S
    previous = None
    for out, estimate in outs:
        assert abs(out.soc_error) <= 3.0 * out.soc_estimate_std
        if previous is not None:
            # The published level moves by the coulomb count (~0.0008 % a step here) and the limited correction.
            assert out.soc_estimated - previous <= rate_per_step + 1e-5
        previous = out.soc_estimated


def test_rate_zero_publishes_the_estimate():
    _, outs, _ = charge_half_a_point(0.0, 0)
    assert all(out.soc_estimated == estimate for out, estimate in outs)
