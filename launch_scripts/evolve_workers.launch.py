"""The evolution over N simulator workers, for users with ROS 2:

    ros2 launch launch_scripts/evolve_workers.launch.py experiment:=exp1a setting:=N simulators:=2

The same graph as `launch_scripts/evolve.sh --simulators N`: per worker k a
simulator and its LUT controllers in namespace /sim_<k>, then ga_node
--workers, which dispatches the evaluations over every worker of this run
it hears on /kilobots/workers (these, and any started on other hosts with
the same flags, --namespace and --lan). `extra` goes to the simulators and
the GA (e.g. extra:="--trials 2 --generations 5"). Binaries of
`cargo build --release` (set bin:= to another folder). The processes start
0.3 s apart, as evolve.sh starts them (ARCHITECTURE.md, "Decisions": starting participants).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction, RegisterEventHandler, Shutdown, TimerAction
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration


def _graph(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)
    bin_dir, experiment, setting = arg("bin"), arg("experiment"), arg("setting")
    extra = arg("extra").split()
    simulators = int(arg("simulators"))
    if not 1 <= simulators <= 99:
        raise RuntimeError(f"simulators:={simulators}: a number of workers from 1 to 99")
    actions, delay = [], 0.0
    for k in range(simulators):
        ns = ["--namespace", f"sim_{k}"]
        sim = ExecuteProcess(cmd=[f"{bin_dir}/kilobot_sim_node", experiment, "--setting", setting, *extra, *ns], output="screen")
        ctl = ExecuteProcess(cmd=[f"{bin_dir}/kilobot_controller_node", experiment, "--setting", setting, *ns], output="screen")
        actions += [TimerAction(period=delay, actions=[sim]), TimerAction(period=delay + 0.3, actions=[ctl])]
        delay += 0.6
    ga = ExecuteProcess(
        cmd=[f"{bin_dir}/ga_node", experiment, "--setting", setting, "--out", arg("out"), *extra,
             "--workers", "--min-workers", str(simulators)],
        output="screen",
    )
    # The GA ends the run: shut the launch down with it.
    actions += [TimerAction(period=delay, actions=[ga]), RegisterEventHandler(OnProcessExit(target_action=ga, on_exit=[Shutdown()]))]
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("experiment", default_value="exp1a"),
        DeclareLaunchArgument("setting", default_value="N"),
        DeclareLaunchArgument("simulators", default_value="2"),
        DeclareLaunchArgument("out", default_value="results/ros2_workers"),
        DeclareLaunchArgument("bin", default_value="target/release"),
        DeclareLaunchArgument("extra", default_value=""),
        OpaqueFunction(function=_graph),
    ])
