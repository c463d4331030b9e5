# colcon does not crawl into a folder it has identified as a package, so the
# message package nested in this repository must be named as a base path.
# scripts/env.sh points COLCON_DEFAULTS_FILE here; run colcon from the repository root.
list:
  base-paths: [".", "rover_wbc_msgs"]
build:
  base-paths: [".", "rover_wbc_msgs"]
test:
  base-paths: [".", "rover_wbc_msgs"]
