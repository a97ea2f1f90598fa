# Operating point of the traction drive (IPM motor + inverter + gearbox), seed 002 eq. 4-5.
# Power sign convention: positive = drawn from the DC bus (motoring), negative = returned to it.
# Torques, speeds and forces are signed + forward in either gear (reverse: direction -1).
# Timing (docs/DESIGN.md): the message stamped t_k carries the command for (t_k, t_{k+1}] (torque_nm,
# torque_limit_nm, motor_speed_radps, tractive_force_n, friction_brake_force_n, direction) and the energy account of
# (t_{k-2}, t_{k-1}] (mode, shaft_power_w, dc_power_w, *_loss_w, efficiency): the work of the force
# published at t_{k-2} over the distance the vehicle covered, priced at the mean speed of that interval.

uint8 MODE_IDLE = 0
uint8 MODE_MOTORING = 1
uint8 MODE_GENERATING = 2

std_msgs/Header header

uint8 mode                         # one of MODE_*; over the accounted interval
float64 torque_nm                  # commanded shaft torque for the coming step, after envelope, power and adhesion limits [N·m]
float64 torque_limit_nm            # limit at the last measured speed, adhesion included, same quadrant as the request [N·m], >= 0
float64 motor_speed_radps          # motor speed at the last measured vehicle speed, where the limits were taken [rad/s]
float64 tractive_force_n           # force at the wheel rim the vehicle applies over the coming step [N], |F| <= adhesion
float64 friction_brake_force_n     # braking force the friction brakes add where electric braking falls short [N], >= 0
float64 shaft_power_w              # mechanical power at the motor shaft [W]; over the accounted interval
float64 dc_power_w                 # electrical power at the inverter DC terminals [W]; over the accounted interval
float64 motor_loss_w               # motor losses [W], >= 0; over the accounted interval
float64 inverter_loss_w            # inverter losses [W], >= 0; over the accounted interval
float64 gearbox_loss_w             # gearbox losses [W], >= 0; over the accounted interval
float64 efficiency                 # drive efficiency in the present power direction [0-1]; NaN when idle; over the accounted interval
int8 direction 1                   # gear of the coming step's force (DriveCommand.direction): +1 forward, -1 reverse
