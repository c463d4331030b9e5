#!/usr/bin/env bash
# Set everything up (scripts/setup_env.sh) and run the main job: the simulated
# rover (sim_bridge) and the controller (wbc_node) as installed executables,
# a whole-body end-effector trajectory sent by goal_sender, tracking errors and
# loop timing printed, metrics.json and main_job.png written to out/main_job/.
#
#   bash scripts/run_main.sh [--trajectory FILE] [--terrain rigid|soil]
#                            [--platform-mode velocity|torque] [--out DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup_env.sh"
# shellcheck disable=SC1091
set +u; source "$ROOT/scripts/env.sh"; set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND=Agg
cd "$ROOT"
exec python -m rover_wbc.tools.main_job --out "$ROOT/out/main_job" "$@"
