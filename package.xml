<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>friwalk_socnav</name>
  <version>0.1.0</version>
  <description>
    Socially-aware opinion-based navigation with oval limit cycles for the FriWalk
    assistive walker: planner and simulator nodes, batch evaluation, benchmark and bag replay.
  </description>
  <maintainer email="friwalk-socnav@example.com">FriWalk socnav maintainers</maintainer>
  <license file="LICENSE">MIT</license>

  <url type="website">https://github.com/friwalk/friwalk_socnav</url>
  <url type="repository">https://github.com/friwalk/friwalk_socnav.git</url>
  <url type="bugtracker">https://github.com/friwalk/friwalk_socnav/issues</url>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- numba compiles the oval field and the speed plan's rollouts (core/jit.py) -->
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags (bag writing and reading): rosdep installs it from pip under this key. mcap has
       no rosdep key in ros/rosdistro's rosdep/python.yaml: it comes from pip, through
       setup.py's install_requires (pinned in requirements.txt for .venv). -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the launch files (launch/*.launch.py) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
