<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ga_node</name>
  <version>0.1.0</version>
  <description>The kilobots genetic algorithm as a ROS 2 node: loads LUTs over set_lut, calls the simulator's evaluate, breeds, and writes the same results as kilobots evolve</description>
  <maintainer email="dev@kilobots.invalid">kilobots developers</maintainer>
  <license>Apache-2.0</license>

  <depend>kilobot_msgs</depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
