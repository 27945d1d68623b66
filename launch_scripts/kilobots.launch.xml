<!-- For a ROS 2 workspace that built this repository with colcon (README, "In a
     ROS 2 workspace"): ros2 launch ga_node kilobots.launch.xml experiment:=exp1a setting:=N
     Starts the installed simulator, the LUT controllers (one process) and the GA;
     the launch ends when the GA does (on_exit="shutdown"), stopping the other two.
     evolve.launch.xml is the same graph with the binaries of a cargo build. -->
<launch>
  <arg name="experiment" default="exp1a"/>
  <arg name="setting" default="N"/>
  <arg name="out" default="results/ros2"/>
  <arg name="extra" default=""/>
  <node pkg="kilobot_sim_node" exec="kilobot_sim_node" name="kilobot_sim" output="screen"
        args="$(var experiment) --setting $(var setting) $(var extra)"/>
  <node pkg="kilobot_controller_node" exec="kilobot_controller_node" name="kilobot_controllers" output="screen"
        args="$(var experiment) --setting $(var setting)"/>
  <node pkg="ga_node" exec="ga_node" name="kilobot_ga" output="screen" on_exit="shutdown"
        args="$(var experiment) --setting $(var setting) --out $(var out) $(var extra)"/>
</launch>
