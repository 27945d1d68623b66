//! The simulator node as a user starts it: bad input (an unknown preset or
//! setting, a value out of range) is one line naming what is wrong and exit
//! code 2, before any DDS participant exists.

use std::process::Command;

fn refused(args: &[&str], needle: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_kilobot_sim_node")).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
}

#[test]
fn bad_input_is_named_with_exit_code_2() {
    refused(&["exp9"], "unknown preset 'exp9'");
    refused(&["exp1a", "--setting", "Q"], "unknown setting 'Q'");
    refused(&["exp1a", "--robots", "100000"], "sim.robots.count");
    refused(&["exp1a", "--ros-args", "-r", "__node:=x", "--", "--ticks", "0"], "sim.ticks");
}
