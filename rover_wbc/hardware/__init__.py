"""Hardware interfaces of rover_wbc (ROS-free).

The EtherCAT wheel-module bus (:mod:`rover_wbc.hardware.ethercat`), the bus-independent
CiA 402 drive profile (:mod:`rover_wbc.hardware.cia402`) and the CAN arm bus
(:mod:`rover_wbc.hardware.can_arm`).
"""
