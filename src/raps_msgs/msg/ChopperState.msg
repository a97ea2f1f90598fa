# Braking chopper and resistor, seed 002 eq. 20-25.

std_msgs/Header header

bool enabled                       # enabled by the energy supervisor
bool active                        # dissipating this step
float64 bus_voltage_v              # DC bus voltage seen by the chopper [V]
float64 power_w                    # power dissipated in the resistor [W], >= 0
float64 current_a                  # resistor current [A], >= 0
float64 duty                       # switching duty cycle [0-1]
float64 requested_power_w          # power the bus asked it to dissipate [W], >= 0
float64 overflow_power_w           # requested power beyond its rating, taken by the friction brakes [W], >= 0
float64 resistor_temperature_k     # resistor temperature, first-order thermal model [K]
float64 energy_j                   # cumulative energy dissipated [J]
