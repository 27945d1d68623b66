<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>kilobot_controller_node</name>
  <version>0.1.0</version>
  <description>Look-up-table controllers as ROS 2 nodes, one per robot, each with a set_lut service; and kilobot_rule_controller, an example of a controller of your own</description>
  <maintainer email="dev@kilobots.invalid">kilobots developers</maintainer>
  <license>Apache-2.0</license>

  <depend>kilobot_msgs</depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
