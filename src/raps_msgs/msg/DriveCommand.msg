# Torque request from the energy supervisor to the traction drive.
# Sign convention: the torque turning the wheels forward is positive. In forward gear (direction +1) a
# positive request motors (traction) and a negative one brakes (generating); in reverse (-1) a negative
# request drives backwards and a positive one brakes the backward motion.

std_msgs/Header header             # stamp: sim time of the step this command was computed for

float64 torque_request_nm          # requested torque at the motor shaft [N·m]
float64 regen_power_limit_w        # most electrical power the drive may return to the DC bus [W], >= 0
int8 direction 1                   # gear: +1 forward, -1 reverse
