# Where the energy supervisor is in the mission (seed 002 Table 2 phases).

uint8 KIND_IDLE = 0
uint8 KIND_TRACTION = 1            # start, run at a speed for a distance, stop
uint8 KIND_EQUIPMENT = 2           # crane / platform movement, vehicle standing
uint8 KIND_WORK_STOP = 3           # standing for work execution
uint8 KIND_DONE = 4                # mission finished

std_msgs/Header header

string mission                     # mission name
uint32 index                       # phase number, from 0
uint32 count                       # number of phases in the mission
uint8 kind                         # one of KIND_*
string name                        # phase label
float64 elapsed_s                  # time spent in this phase [s]
float64 duration_s                 # planned duration of a timed phase [s]; NaN for traction
float64 target_distance_m          # distance to cover in a traction phase [m]; NaN otherwise
float64 target_speed_mps           # cruise speed of a traction phase [m/s]; NaN otherwise
float64 gradient_permille          # track gradient in force [‰], + uphill
bool finished                      # true once the last phase has ended
