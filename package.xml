<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rover_wbc</name>
  <version>0.1.0</version>
  <description>
    Passivity-based whole-body tracking controller for a planetary rover with a
    robotic arm (Lakatos et al., DLR), with a MuJoCo simulation bridge and an
    EtherCAT/CAN hardware bridge.
  </description>
  <maintainer email="maintainers@example.com">rover_wbc maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS packages imported by the Python code (checked by test/test_package_manifest.py). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rover_wbc_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python libraries (rosdep keys; pinned versions in requirements/). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-canopen-pip</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-pysoem-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>iproute2</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
