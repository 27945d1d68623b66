<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>kilobot_sim_node</name>
  <version>0.1.0</version>
  <description>The kilobots simulator as a ROS 2 node: per-robot light and neighbour topics, motor-command subscriptions, /clock, poses, markers, and the reset and evaluate services</description>
  <maintainer email="dev@kilobots.invalid">kilobots developers</maintainer>
  <license>Apache-2.0</license>

  <depend>kilobot_msgs</depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
