//! The controller node and the example rule controller as a user starts
//! them: a bad preset or robot list is one line naming what is wrong and
//! exit code 2, before any DDS participant exists.

use std::process::Command;

fn refused(bin: &str, args: &[&str], needle: &str) {
    let o = Command::new(bin).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
}

#[test]
fn bad_input_is_named_with_exit_code_2() {
    let node = env!("CARGO_BIN_EXE_kilobot_controller_node");
    refused(node, &["exp9"], "unknown preset 'exp9'");
    refused(node, &["exp1a", "--robots", "0-60"], "--robots: robot list '0-60': robot 60 does not exist");
    refused(node, &["exp1a", "--robots", "3", "--except", "3"], "--robots: the list is empty");
    let rule = env!("CARGO_BIN_EXE_kilobot_rule_controller");
    refused(rule, &["--robots", "7-2"], "runs backwards");
}
