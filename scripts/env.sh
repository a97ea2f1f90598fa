# Source me (bash): the built RAPS environment = ROS (system or wheels) + .venv + the ros2_ws overlay.
#
#   source scripts/env.sh        # after scripts/setup
#
# What it sets, and why:
#   /opt/ros/jazzy/setup.bash    sourced first when the venv was made for the system ROS
#   VIRTUAL_ENV, PATH            .venv activated (python, colcon, pytest)
#   AMENT_PREFIX_PATH            + ros2_ws/install/<pkg> (+ .venv with the wheels): the ament index, through
#                                which rosidl finds the raps_msgs type-support libraries and packages find
#                                share/<pkg>/config
#   PYTHONPATH                   + ros2_ws/install/<pkg>/lib/python3.11/site-packages (raps_msgs, nodes)
#   LD_LIBRARY_PATH              + ros2_ws/install/raps_msgs/lib (the raps_msgs C type-support libs)
#   CMAKE_PREFIX_PATH            + ros2_ws/install/raps_msgs
#   RAPS_ROOT                    the repository root
# The wheels' ROS libraries are not on LD_LIBRARY_PATH: ros-wheels-bootstrapper re-executes python
# once at start-up to add them.
# Nothing here exits the calling shell; a missing build is reported and `return 1`s.

RAPS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export RAPS_ROOT

if [ ! -f "$RAPS_ROOT/.venv/.raps-setup-stamp" ] || [ ! -f "$RAPS_ROOT/ros2_ws/install/local_setup.sh" ]; then
    echo "env.sh: no built environment in $RAPS_ROOT; run scripts/setup first" >&2
    return 1
fi

case "$(cat "$RAPS_ROOT/.venv/.raps-setup-stamp")" in
    system\ *)
        # ROS's setup scripts read unset variables; keep a caller's `set -u` out of them.
        case $- in *u*) _raps_had_u=1; set +u ;; *) _raps_had_u=0 ;; esac
        # shellcheck disable=SC1091
        source /opt/ros/jazzy/setup.bash
        if [ "$_raps_had_u" = 1 ]; then set -u; fi
        unset _raps_had_u
        ;;
esac

# activate without the prompt change
VIRTUAL_ENV="$RAPS_ROOT/.venv"
export VIRTUAL_ENV
PATH="$VIRTUAL_ENV/bin:$PATH"
export PATH

case $- in *u*) _raps_had_u=1; set +u ;; *) _raps_had_u=0 ;; esac
# local_setup.sh cannot find its own path when sourced; colcon reads it from COLCON_CURRENT_PREFIX.
# shellcheck disable=SC2034
COLCON_CURRENT_PREFIX="$RAPS_ROOT/ros2_ws/install"
# shellcheck disable=SC1091
. "$RAPS_ROOT/ros2_ws/install/local_setup.sh"
unset COLCON_CURRENT_PREFIX
case "$(cat "$RAPS_ROOT/.venv/.raps-setup-stamp")" in
    wheels\ *)
        # after the overlay, so the workspace wins; lets ament_index find the wheels' packages too
        AMENT_PREFIX_PATH="$AMENT_PREFIX_PATH:$VIRTUAL_ENV"
        ;;
esac
# colcon leaves a trailing ':' on a previously empty variable, which would mean "the current directory"
LD_LIBRARY_PATH="${LD_LIBRARY_PATH%:}"
export AMENT_PREFIX_PATH LD_LIBRARY_PATH
if [ "$_raps_had_u" = 1 ]; then set -u; fi
unset _raps_had_u
