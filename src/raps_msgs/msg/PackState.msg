# Traction pack and BMS state (the DC bus voltage is the pack terminal voltage: no DC/DC).
# Current and power sign convention: positive = discharging (power out of the pack).
# sensor_msgs/BatteryState is published beside this with the ROS convention (negative = discharging).

std_msgs/Header header

float64 voltage_v                  # terminal (= DC bus) voltage [V]
float64 ocv_v                      # open-circuit voltage [V]
float64 current_a                  # pack current [A], + discharge
float64 power_w                    # terminal power [W], + discharge
float64 bus_demand_w               # net power the bus asked of the pack this step [W], + discharge
float64 rejected_power_w           # regenerated power the pack could not accept, handed to the chopper [W], >= 0
float64 unserved_power_w           # demand the pack could not deliver within its limits [W], >= 0
float64 soc                        # true state of charge (plant) [0-1]
float64 soc_estimated              # BMS estimate from measured current and voltage [0-1]
float64 soc_error                  # soc_estimated - soc [-]
float64 soc_estimate_std           # one-sigma uncertainty of the estimate [-]
float64 current_measured_a         # current as the BMS sensor reads it (noise + bias) [A]
float64 voltage_measured_v         # voltage as the BMS sensor reads it (noise) [V]
float64 charge_power_limit_w       # most power the pack accepts now [W], >= 0
float64 discharge_power_limit_w    # most power the pack delivers now [W], >= 0
float64 loss_w                     # ohmic loss inside the pack [W], >= 0
float64 energy_out_j               # cumulative energy delivered at the terminals [J]
float64 energy_in_j                # cumulative energy accepted at the terminals [J]
