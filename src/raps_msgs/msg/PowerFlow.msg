# Decisions of the energy supervisor's rule-based power management (seed 000) for this step.
# Powers are at the DC bus; positive = drawn from the bus, except genset_power_w and charger_power_w
# (delivered to it).

std_msgs/Header header

float64 aux_power_w                # 24 V circuit, AC sockets and other hotel loads [W], >= 0
float64 equipment_power_w          # hydraulics for crane and work platform [W], >= 0
float64 genset_power_w             # emergency diesel generator output to the bus [W], >= 0
float64 genset_fuel_rate_kgps      # generator fuel mass flow [kg/s], >= 0
float64 genset_efficiency          # engine (Willans-line) efficiency at its operating point [0-1]; NaN when off
bool genset_on                     # generator running
bool regen_enabled                 # regenerative braking allowed (braking, above speed threshold, SOC < 100 %)
bool chopper_enabled               # chopper allowed to dissipate surplus regenerated power
float64 speed_reference_mps        # mission speed reference [m/s]
float64 speed_error_mps            # reference - measured speed [m/s]
float64 soc_used                   # SOC the rules acted on (the BMS estimate) [0-1]
float64 charger_power_w            # DC power a charger the vehicle stands at feeds the bus [W], >= 0; 0 unless charging
