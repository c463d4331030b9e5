# Source this file to use rover_wbc from a shell:  source scripts/env.sh
# It activates the venv made by scripts/setup_env.sh, the ROS 2 Jazzy
# underlay (/opt/ros/jazzy when present, else the venv's wheels) and the
# workspace overlay install/setup.bash (after a build).
_rw_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_rw_venv="${ROVER_WBC_VENV:-$_rw_root/.venv}"
if [ -f /opt/ros/jazzy/setup.bash ]; then
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
fi
# shellcheck disable=SC1091
source "$_rw_venv/bin/activate"
_rw_prefix="$(python -c 'import sys; print(sys.prefix)')"
if [ ! -f /opt/ros/jazzy/setup.bash ]; then
  # ROS from the package index: the venv prefix is the underlay.
  export AMENT_PREFIX_PATH="$_rw_prefix${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_rw_prefix${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
mkdir -p "$_rw_root/log"
if [ -f "$_rw_root/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_rw_root/install/setup.bash"
fi
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_rw_root/log/ros}"
unset _rw_root _rw_venv _rw_prefix
export COLCON_DEFAULTS_FILE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/colcon_defaults.yaml"
# The controller's matrices are 7x7 to 9x9: OpenBLAS threads only add latency
# (and contend with the 1 kHz loop) at that size.
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
