"""The paper's three experiments in simulation, ROS-free, in one process.

``python -m rover_wbc.experiments exp1|exp2|exp3|torque-gap|robustness|all``
runs the whole-body controller (:mod:`rover_wbc.whole_body_controller`) in
closed loop with the MuJoCo rover (:mod:`sim_bridge.rover_plant`) at 1 kHz,
faster than real time, scores the runs on the simulator's ground truth (and
on the odometry the controller sees), prints them beside the paper's
reported numbers and writes JSON and PNG figures. See docs/experiments.md.

Modules: :mod:`~.runner` (closed loop), :mod:`~.experiment` (base class and
run options), :mod:`~.exp1`, :mod:`~.exp2`, :mod:`~.exp3` (the paper's
experiments), :mod:`~.metrics` and :mod:`~.evaluation` (errors),
:mod:`~.paper_results` (the paper's numbers), :mod:`~.plots` (figures),
:mod:`~.robustness` (randomized repetitions), :mod:`~.torque_gap` (the τ_wgc
estimator study).
"""

import os as _os

# One BLAS thread per process: the controller's small (7x7 to 9x9) LAPACK calls run
# about 100 times slower when OpenBLAS spreads them over threads on a loaded 2-core
# machine (measured: 13 ms instead of ~0.1 ms per double-diagonalization damping step).
# Effective only if numpy is not imported yet (true for `python -m rover_wbc.experiments`
# and for the robustness worker processes, which inherit the environment).
for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    _os.environ.setdefault(_var, '1')
