# Operating point of the traction drive (IPM motor + inverter + gearbox), seed 002 eq. 4-5.
# Power sign convention: positive = drawn from the DC bus (motoring), negative = returned to it.

uint8 MODE_IDLE = 0
uint8 MODE_MOTORING = 1
uint8 MODE_GENERATING = 2

std_msgs/Header header

uint8 mode                         # one of MODE_*
float64 torque_nm                  # delivered motor shaft torque after the torque envelope [N·m]
float64 torque_limit_nm            # envelope limit at the present speed, same quadrant as the request [N·m], >= 0
float64 motor_speed_radps          # motor shaft speed [rad/s]
float64 tractive_force_n           # force at the wheel rim after the gearbox [N]
float64 friction_brake_force_n     # braking force the friction brakes add where electric braking falls short [N], >= 0
float64 shaft_power_w              # mechanical power at the motor shaft [W]
float64 dc_power_w                 # electrical power at the inverter DC terminals [W]
float64 motor_loss_w               # motor losses [W], >= 0
float64 inverter_loss_w            # inverter losses [W], >= 0
float64 gearbox_loss_w             # gearbox losses [W], >= 0
float64 efficiency                 # drive efficiency in the present power direction [0-1]; NaN when idle
