# EtherCAT bus of the rover's wheel modules: four steering drives (CSP) and
# four wheel drives (CST or CSV), all CiA 402. Format: docs/hardware_ethercat.md.
#
# Units: positions rad, velocities rad/s, torques Nm, all at the joint (after
# the gear); periods s. Drive side: encoder counts on the motor shaft, counts/s,
# per mille of rated_torque_nm.
#
# The real drives' vendor id and product code are not public: the values below
# are the ones of the emulated drives (test/hardware/ethercat_emulator.py). Read
# your drives' identity with
#   sudo python -m rover_wbc.hardware.bench_ethercat --scan --interface <nic>
# and put it here; bring-up refuses slaves whose identity differs.

interface: eth1                 # master NIC (<= 15 characters)
cycle_period_s: 0.001           # 1 kHz
distributed_clocks: true        # SYNC0 at the cycle period where slaves offer DC
wkc_error_cycles: 3             # consecutive wrong working counters -> bus fault
receive_timeout_us: 2000        # receive_processdata timeout
state_timeout_s: 3.0            # per EtherCAT state change at bring-up
enable_timeout_s: 1.0           # CiA 402 drives to OPERATION ENABLED
standstill_velocity_rad_s: 0.05 # |wheel rate| below which CST <-> CSV may switch
mode_switch_timeout_s: 0.1      # drive must display the new mode within this time

pdo_templates:
  drive_pdo: &drive_pdo
    rx:   # RxPDO 0x1600, master -> drive (SM2)
      - {name: controlword,        index: 0x6040, subindex: 0, type: uint16, offset: 0}
      - {name: modes_of_operation, index: 0x6060, subindex: 0, type: int8,   offset: 2}
      - {name: target_position,    index: 0x607A, subindex: 0, type: int32,  offset: 3}
      - {name: target_velocity,    index: 0x60FF, subindex: 0, type: int32,  offset: 7}
      - {name: target_torque,      index: 0x6071, subindex: 0, type: int16,  offset: 11}
    tx:   # TxPDO 0x1A00, drive -> master (SM3)
      - {name: statusword,                 index: 0x6041, subindex: 0, type: uint16, offset: 0}
      - {name: modes_of_operation_display, index: 0x6061, subindex: 0, type: int8,   offset: 2}
      - {name: position_actual,            index: 0x6064, subindex: 0, type: int32,  offset: 3}
      - {name: velocity_actual,            index: 0x606C, subindex: 0, type: int32,  offset: 7}
      - {name: torque_actual,              index: 0x6077, subindex: 0, type: int16,  offset: 11}
      - {name: error_code,                 index: 0x603F, subindex: 0, type: uint16, offset: 13}
  # 19-bit motor encoder, Harmonic Drive 100:1, 5 Nm nominal output torque.
  scaling: &scaling {counts_per_rev: 524288, gear_ratio: 100.0, rated_torque_nm: 5.0}
  steer_limits: &steer_limits
    position_min_rad: -1.75     # = steering_range of config/robot_description.yaml
    position_max_rad: 1.75
    velocity_max_rad_s: 1.5     # also bounds the CSP target step per cycle
    torque_max_nm: 5.0
  wheel_limits: &wheel_limits
    velocity_max_rad_s: 6.0     # drive limit; wbc_node (config/hardware.yaml) stays below it
    torque_max_nm: 5.0
  sdos: &sdos
    - {index: 0x6072, subindex: 0, type: uint16, value: 1000}  # max torque, per mille
    - {index: 0x60C2, subindex: 1, type: uint8,  value: 1}     # interpolation period 1 ...
    - {index: 0x60C2, subindex: 2, type: int8,   value: -3}    # ... x 10^-3 s

slaves:
  - {name: steer_fl, position: 1, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: csp,
     pdo: *drive_pdo, scaling: *scaling, limits: *steer_limits, startup_sdos: *sdos}
  - {name: drive_fl, position: 2, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: cst,
     pdo: *drive_pdo, scaling: *scaling, limits: *wheel_limits, startup_sdos: *sdos}
  - {name: steer_fr, position: 3, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: csp,
     pdo: *drive_pdo, scaling: *scaling, limits: *steer_limits, startup_sdos: *sdos}
  - {name: drive_fr, position: 4, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: cst,
     pdo: *drive_pdo, scaling: *scaling, limits: *wheel_limits, startup_sdos: *sdos}
  - {name: steer_rl, position: 5, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: csp,
     pdo: *drive_pdo, scaling: *scaling, limits: *steer_limits, startup_sdos: *sdos}
  - {name: drive_rl, position: 6, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: cst,
     pdo: *drive_pdo, scaling: *scaling, limits: *wheel_limits, startup_sdos: *sdos}
  - {name: steer_rr, position: 7, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: csp,
     pdo: *drive_pdo, scaling: *scaling, limits: *steer_limits, startup_sdos: *sdos}
  - {name: drive_rr, position: 8, vendor_id: 0x00000D1B, product_code: 0x4C525532, mode: cst,
     pdo: *drive_pdo, scaling: *scaling, limits: *wheel_limits, startup_sdos: *sdos}
