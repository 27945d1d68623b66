<!-- For users with ROS 2: ros2 launch launch_scripts/evolve.launch.xml experiment:=exp1a setting:=N
     Starts the simulator, the LUT controllers (one process) and the GA, with the
     binaries of `cargo build --release` (set bin:= to another folder). The launch
     ends when the GA does (on_exit="shutdown"), stopping the other two. -->
<launch>
  <arg name="experiment" default="exp1a"/>
  <arg name="setting" default="N"/>
  <arg name="out" default="results/ros2"/>
  <arg name="bin" default="target/release"/>
  <arg name="extra" default=""/>
  <executable cmd="$(var bin)/kilobot_sim_node $(var experiment) --setting $(var setting) $(var extra)" name="kilobot_sim" output="screen"/>
  <executable cmd="$(var bin)/kilobot_controller_node $(var experiment) --setting $(var setting)" name="kilobot_controllers" output="screen"/>
  <executable cmd="$(var bin)/ga_node $(var experiment) --setting $(var setting) --out $(var out) $(var extra)" name="kilobot_ga" output="screen" on_exit="shutdown"/>
</launch>
