//! The GA node as a user starts it: bad input is one line naming what is
//! wrong and exit code 2, and nothing is written.

use std::process::Command;

fn refused(args: &[&str], needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_ga_node")).args(args).arg("--out").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(!out.exists(), "{args:?}: something was written");
}

#[test]
fn bad_input_is_named_with_exit_code_2() {
    refused(&["exp9"], "unknown preset 'exp9'");
    refused(&["exp1a", "--generations", "0"], "generations: must be between 1 and 100000");
    refused(&["exp1a", "--external-robots", "99"], "--external-robots: robot list '99'");
    refused(&["exp1a", "--record", "most"], "unknown record mode 'most'");
}
