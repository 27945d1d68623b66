//! A ROS 2 workspace builds the repository with colcon, as a ROS user does:
//! the repository's files copied into a fresh workspace's `src/`, `colcon
//! list` and `colcon build` of the node packages (colcon-core, colcon-cargo
//! and colcon-ros-cargo from pip, cargo-ament-build from cargo, as `.ci/run`
//! installs them; `kilobot_msgs` left out by name, since building it needs
//! ROS 2's rosidl), then the installed simulator, controllers and GA run an
//! evolution that gives the embedded run's bytes.

mod graph;

use graph::{bin_dir, have_namespaces, in_namespace, one_graph_at_a_time, without_this_tests_cargo_variables};
use std::path::Path;
use std::process::{Command, Stdio};

/// The colcon that pip installed beside python3 (its scripts folder, which
/// need not be on the PATH).
fn colcon_command() -> Command {
    let o = Command::new("python3")
        .args(["-c", "import sysconfig; print(sysconfig.get_path('scripts'))"])
        .output()
        .expect("python3 runs");
    Command::new(Path::new(String::from_utf8_lossy(&o.stdout).trim()).join("colcon"))
}

/// Whether colcon (with colcon-cargo and colcon-ros-cargo) and
/// cargo-ament-build are installed; skips the test, saying how to install
/// them, where not.
fn have_colcon() -> bool {
    let works = |cmd: &mut Command| cmd.stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    let colcon = works(Command::new("python3").args(["-c", "import colcon_cargo, colcon_ros_cargo"]))
        && works(colcon_command().arg("--help"));
    let ament_build = works(Command::new("cargo").args(["ament-build", "--help"]));
    if !colcon || !ament_build {
        graph::skip(
            "needs colcon with colcon-cargo and colcon-ros-cargo (python3 -m pip install -r tests/requirements.txt) \
             and cargo-ament-build (cargo install --locked cargo-ament-build --version 0.1.11)",
        );
    }
    colcon && ament_build
}

/// The repository's files (tracked, and new ones git does not ignore) copied
/// into `dest`, as a clone would have them.
fn copy_repository(dest: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new("git")
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard"])
        .current_dir(root)
        .output()
        .expect("git runs");
    assert!(o.status.success(), "git ls-files failed");
    for name in o.stdout.split(|b| *b == 0).filter(|n| !n.is_empty()) {
        let name = std::str::from_utf8(name).unwrap();
        let (from, to) = (root.join(name), dest.join(name));
        if from.is_file() {
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            std::fs::copy(&from, &to).unwrap();
        }
    }
}

/// `colcon ARGS` in workspace `ws`, its output, asserting it succeeded.
fn colcon(ws: &Path, args: &[&str]) -> String {
    let mut cmd = colcon_command();
    cmd.args(args).current_dir(ws);
    without_this_tests_cargo_variables(&mut cmd);
    // A build made once, for this test's nodes: no debug information, no
    // incremental state (a shorter first build; the binaries are the same code).
    cmd.env("CARGO_PROFILE_DEV_DEBUG", "false").env("CARGO_INCREMENTAL", "0");
    let o = cmd.output().expect("colcon runs");
    let out = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "colcon {args:?} failed:\n{out}");
    out
}

/// The ament_cargo packages: the three nodes.
const NODE_PACKAGES: [&str; 3] = ["kilobot_sim_node", "kilobot_controller_node", "ga_node"];

/// The flags of the small evolution each run below uses.
const RUN: &str = "exp1a --setting N --robots 4 --ticks 100";

#[test]
fn colcon_builds_the_node_packages_and_the_installed_nodes_give_the_embedded_bytes() {
    if !have_colcon() || !have_namespaces() {
        return;
    }
    let ws = tempfile::tempdir().unwrap();
    let ws = ws.path();
    copy_repository(&ws.join("src/kilobots"));

    // The interface package's name, as its types spell it.
    let interfaces =
        kilobot_msgs::package_and_name(<kilobot_msgs::Evaluate as kilobot_msgs::Service>::ROS_TYPE).unwrap().0;

    // What colcon finds: the interface package, the three nodes, the
    // command line; no library crate (each carries a COLCON_IGNORE).
    let listed = colcon(ws, &["list"]);
    let mut packages: Vec<(&str, &str)> = listed
        .lines()
        .filter_map(|l| {
            let cols: Vec<&str> = l.split('\t').collect();
            (cols.len() == 3).then(|| (cols[0], cols[2]))
        })
        .collect();
    packages.sort();
    assert_eq!(
        packages,
        [
            ("ga_node", "(ament_cargo)"),
            ("kilobot_controller_node", "(ament_cargo)"),
            (interfaces, "(ros.ament_cmake)"),
            ("kilobot_sim_node", "(ament_cargo)"),
            ("kilobots", "(cargo)"),
        ],
        "{listed}"
    );

    // colcon gives each package a target folder of its own (build/<package>);
    // linked to one, as the README shows, the shared dependencies compile
    // once instead of once per package.
    let target = ws.join("build/target");
    std::fs::create_dir_all(&target).unwrap();
    for package in NODE_PACKAGES {
        std::os::unix::fs::symlink("target", ws.join("build").join(package)).unwrap();
    }
    colcon(
        ws,
        &[
            "build",
            "--executor",
            "sequential",
            "--packages-ignore",
            interfaces,
            "kilobots",
            "--event-handlers",
            "console_direct-",
        ],
    );

    // Where ros2 run, ros2 launch and the ament index look.
    let install = ws.join("install");
    for (package, binaries) in [
        ("kilobot_sim_node", &["kilobot_sim_node"][..]),
        ("kilobot_controller_node", &["kilobot_controller_node", "kilobot_rule_controller"][..]),
        ("ga_node", &["ga_node"][..]),
    ] {
        for b in binaries {
            let bin = install.join(package).join("lib").join(package).join(b);
            assert!(bin.is_file(), "{} is not installed", bin.display());
        }
        let share = install.join(package).join("share");
        assert!(share.join(package).join("package.xml").is_file(), "{package}: no package.xml");
        assert!(share.join("ament_index/resource_index/packages").join(package).is_file(), "{package}: not indexed");
    }
    let share = |package: &str, file: &str| install.join(package).join("share").join(package).join(file);
    for file in ["launch_scripts/kilobots.launch.xml", "launch_scripts/evolve.launch.xml"] {
        assert!(share("ga_node", file).is_file(), "ga_node: {file} not installed");
    }
    for file in ["rviz/kilobots.rviz", "foxglove/kilobots.json"] {
        assert!(share("kilobot_sim_node", file).is_file(), "kilobot_sim_node: {file} not installed");
    }

    // The installed nodes, as `ros2 run` starts them, run an evolution...
    let lib = |package: &str| install.join(package).join("lib").join(package).join(package);
    let out = ws.join("ros");
    let _one = one_graph_at_a_time();
    let script = format!(
        "{sim} {RUN} & S=$!; sleep 0.3; \
         {ctl} {RUN_CTL} & C=$!; sleep 0.3; \
         timeout 300 {ga} {RUN} --generations 2 --trials 1 --record none -q -o {out}; rc=$?; kill $S $C; exit $rc",
        sim = lib("kilobot_sim_node").display(),
        ctl = lib("kilobot_controller_node").display(),
        ga = lib("ga_node").display(),
        RUN_CTL = "exp1a --setting N --robot-count 4",
        out = out.display(),
    );
    let o = in_namespace(&script).output().unwrap();
    assert!(o.status.success(), "the installed graph failed:\n{}", String::from_utf8_lossy(&o.stderr));

    // ... whose results are the embedded run's.
    let embedded = ws.join("embedded");
    let mut evolve = Command::new(bin_dir().join("kilobots"));
    evolve.args(["evolve"]).args(RUN.split(' ')).args([
        "--generations",
        "2",
        "--trials",
        "1",
        "--record",
        "none",
        "-q",
    ]);
    let o = evolve.arg("-o").arg(&embedded).output().unwrap();
    assert!(o.status.success(), "kilobots evolve failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let read = |dir: &Path| std::fs::read(dir.join("generations.csv")).unwrap();
    assert_eq!(read(&out), read(&embedded), "the installed nodes' generations.csv is not the embedded run's");
}
