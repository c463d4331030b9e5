# The main job's whole-body trajectory (README command A): the end effector
# drives 0.8 m forward along a gentle S-curve while rising 10 cm, and turns the
# tool by 20 deg about odom z, in 20 s (peak speed about 0.06 m/s). The arm
# alone cannot reach that far, so the platform must move: the controller
# computes its steering (beta, kappa) and speed itself. After the last waypoint
# the controller regulates the final pose (paper Sec. III.C).
# Positions are offsets from the start pose in odom axes (relative_to: start);
# waypoints carry no rates, so a clamped C² cubic spline (zero end velocities)
# runs through them.
type: task
frame_id: odom
relative_to: start
hold_final: true
waypoints:
  - time: 0.0
    position: [0.0, 0.0, 0.0]
  - time: 5.0
    position: [0.15, 0.05, 0.03]
    quaternion_xyzw: [0.0, 0.0, 0.0436194, 0.9990482]   # 5 deg about z
  - time: 10.0
    position: [0.4, 0.15, 0.06]
    quaternion_xyzw: [0.0, 0.0, 0.1305262, 0.9914449]   # 15 deg about z
  - time: 15.0
    position: [0.65, 0.15, 0.08]
    quaternion_xyzw: [0.0, 0.0, 0.1736482, 0.9848078]   # 20 deg about z
  - time: 20.0
    position: [0.8, 0.1, 0.1]
    quaternion_xyzw: [0.0, 0.0, 0.1736482, 0.9848078]
