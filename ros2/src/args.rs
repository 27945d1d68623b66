//! Command-line conventions shared by the node binaries.

/// Drops everything from `--ros-args` up to a closing `--` (or the end), as
/// ROS 2 node binaries do; the rest is ours.
pub fn strip_ros_args(args: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_ros = false;
    for a in args {
        if a == "--ros-args" {
            in_ros = true;
        } else if in_ros && a == "--" {
            in_ros = false;
        } else if !in_ros {
            out.push(a);
        }
    }
    out
}

/// Parses a robot list such as `0-9`, `3`, `0-4,7,9-10` into sorted,
/// distinct indices, each below `count`.
pub fn parse_robots(spec: &str, count: usize) -> Result<Vec<usize>, String> {
    let bad = |why: String| format!("robot list '{spec}': {why} (write e.g. 0-49 or 0-4,7)");
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let a: usize = a.parse().map_err(|_| bad(format!("'{part}' is not a number or range")))?;
        let b: usize = b.parse().map_err(|_| bad(format!("'{part}' is not a number or range")))?;
        if a > b {
            return Err(bad(format!("'{part}' runs backwards")));
        }
        if b >= count {
            return Err(bad(format!("robot {b} does not exist: there are {count} robots, 0 to {}", count - 1)));
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_args_are_stripped() {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(strip_ros_args(v(&["a", "--ros-args", "-r", "x:=y", "--", "b"])), v(&["a", "b"]));
        assert_eq!(strip_ros_args(v(&["a", "--ros-args", "-p", "q:=1"])), v(&["a"]));
    }

    #[test]
    fn robot_lists() {
        assert_eq!(parse_robots("0-3,7,2", 10).unwrap(), vec![0, 1, 2, 3, 7]);
        assert!(parse_robots("0-10", 10).unwrap_err().contains("robot 10 does not exist"));
        assert!(parse_robots("5-2", 10).unwrap_err().contains("backwards"));
        assert!(parse_robots("x", 10).is_err());
    }
}
