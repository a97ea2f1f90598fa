# Torque request from the energy supervisor to the traction drive.
# Sign convention: positive = motoring (traction), negative = generating (electric braking).

std_msgs/Header header             # stamp: sim time of the step this command was computed for

float64 torque_request_nm          # requested torque at the motor shaft [N·m]
float64 regen_power_limit_w        # most electrical power the drive may return to the DC bus [W], >= 0
