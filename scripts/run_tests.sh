#!/usr/bin/env bash
# Set everything up (scripts/setup_env.sh) and run the whole test suite.
#
#   bash scripts/run_tests.sh [extra pytest arguments]
#
# Exits non-zero if any test fails or if no test ran.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup_env.sh"
# The EtherCAT tests put an emulated bus on a veth pair in a network namespace
# (iproute2, root). Install iproute2 where it is missing and we may.
if ! command -v ip >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  (apt-get update -qq && apt-get install -y -qq iproute2) >/dev/null 2>&1 ||
    echo "[tests] could not install iproute2: the EtherCAT tests will skip" >&2
fi
# shellcheck disable=SC1091
set +u; source "$ROOT/scripts/env.sh"; set -u
# Keep this run's DDS traffic to itself.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 100 + 100 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND=Agg
cd "$ROOT"
set +e
python -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "[tests] no test was collected: treating as a failure" >&2
  exit 1
fi
exit "$rc"
