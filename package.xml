<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>seat_twin</name>
  <version>0.1.0</version>
  <description>
    Digital twin of a fore-and-aft seat-suspension vibration test rig: seated-human model coupled
    to a suspension (spring, damper, slide friction, end stops), ISO 2631-1 evaluation and SEAT
    factors, suspension design from constraints, apparent-mass identification and sim-to-real
    gap diagnosis, as rclpy nodes over a ROS-free physics core.
  </description>
  <maintainer email="seat-twin@example.org">seat_twin developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Not in rosdep's base keys; installed with pip (see requirements.lock). -->
  <!-- rosbags, mcap, mcap-ros2-support, numba -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
