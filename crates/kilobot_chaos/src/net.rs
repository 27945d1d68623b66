//! The network of a chaos run: one network namespace per host (three
//! workers, the GA, the hostile peer), each joined by a veth pair to a
//! bridge in a hub namespace, with link-local addresses (169.254.88.x/16)
//! and a multicast route for DDS discovery. Nothing reaches any other
//! address. Every namespace, and with them the veths and the bridge, is
//! deleted on drop.
//!
//! The link faults act on a host's end of its veth: down (a partition),
//! random loss each way (an nftables `numgen random` rule: this kernel
//! family has no `netem`), or a slow queueing rate (`tc ... tbf`).

use std::net::Ipv4Addr;
use std::path::PathBuf;
use std::process::Command;

/// One host: its namespace, its end of the veth, its address.
pub struct Member {
    pub ns: String,
    pub dev: String,
    pub addr: Ipv4Addr,
}

pub struct Net {
    hub: String,
    pub members: Vec<Member>,
}

/// Runs `ip`/`tc`/`nft` with `args`, its error as text naming the command.
fn run(program: &str, args: &[&str], stdin: Option<&str>) -> Result<(), String> {
    use std::io::Write;
    let mut cmd = Command::new(program);
    cmd.args(args).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped());
    if stdin.is_some() {
        cmd.stdin(std::process::Stdio::piped());
    }
    let mut child = cmd.spawn().map_err(|e| format!("{program}: {e} (is it installed?)"))?;
    if let (Some(text), Some(mut pipe)) = (stdin, child.stdin.take()) {
        pipe.write_all(text.as_bytes()).map_err(|e| format!("{program}: {e}"))?;
    }
    let o = child.wait_with_output().map_err(|e| format!("{program}: {e}"))?;
    match o.status.success() {
        true => Ok(()),
        false => Err(format!("{program} {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim())),
    }
}

fn ip(args: &[&str]) -> Result<(), String> {
    run("ip", args, None)
}

impl Net {
    /// Namespaces `<prefix>_<name>` for each of `names`, joined to a bridge.
    pub fn new(prefix: &str, names: &[&str]) -> Result<Net, String> {
        let hub = format!("{prefix}_hub");
        // From here on, drop deletes whatever was made.
        let mut net = Net { hub: hub.clone(), members: Vec::new() };
        ip(&["netns", "add", &hub])?;
        ip(&["-n", &hub, "link", "add", "br0", "type", "bridge"])?;
        ip(&["-n", &hub, "link", "set", "br0", "up"])?;
        let short = prefix.chars().rev().take(5).collect::<String>().chars().rev().collect::<String>();
        for (i, name) in names.iter().enumerate() {
            let ns = format!("{prefix}_{name}");
            let (dev, peer) = (format!("kc{short}m{i}"), format!("kc{short}h{i}"));
            let addr = Ipv4Addr::new(169, 254, 88, 10 + i as u8);
            ip(&["netns", "add", &ns])?;
            net.members.push(Member { ns: ns.clone(), dev: dev.clone(), addr });
            ip(&["-n", &ns, "link", "add", &dev, "type", "veth", "peer", "name", &peer, "netns", &hub])?;
            ip(&["-n", &hub, "link", "set", &peer, "master", "br0", "up"])?;
            ip(&["-n", &ns, "addr", "add", &format!("{addr}/16"), "dev", &dev])?;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
            net.link(i, true)?;
        }
        Ok(net)
    }

    /// The file whose descriptor `setns(2)` takes to enter member `i`'s namespace.
    pub fn path(&self, i: usize) -> PathBuf {
        PathBuf::from("/run/netns").join(&self.members[i].ns)
    }

    /// Member `i`'s link up (with its multicast route, which a link going down loses) or down.
    pub fn link(&self, i: usize, up: bool) -> Result<(), String> {
        let m = &self.members[i];
        ip(&["-n", &m.ns, "link", "set", &m.dev, if up { "up" } else { "down" }])?;
        if up {
            ip(&["-n", &m.ns, "route", "replace", "224.0.0.0/4", "dev", &m.dev])?;
        }
        Ok(())
    }

    /// Drops `percent` of member `i`'s packets each way on its link; `None` ends it.
    pub fn loss(&self, i: usize, percent: Option<u32>) -> Result<(), String> {
        let m = &self.members[i];
        let rules = match percent {
            Some(p) => format!(
                "table inet kilobot_chaos {{\n chain in {{ type filter hook input priority 0; iifname \"{d}\" numgen random mod 100 < {p} drop; }}\n chain out {{ type filter hook output priority 0; oifname \"{d}\" numgen random mod 100 < {p} drop; }}\n}}\n",
                d = m.dev
            ),
            None => "delete table inet kilobot_chaos\n".to_string(),
        };
        run("ip", &["netns", "exec", &m.ns, "nft", "-f", "-"], Some(&rules))
    }

    /// Member `i`'s link held to [`crate::schedule::SLOW_RATE`] with a
    /// queue of up to half a second, or back to full speed.
    pub fn slow(&self, i: usize, on: bool) -> Result<(), String> {
        let m = &self.members[i];
        match on {
            true => run(
                "tc",
                &[
                    "-n",
                    &m.ns,
                    "qdisc",
                    "add",
                    "dev",
                    &m.dev,
                    "root",
                    "tbf",
                    "rate",
                    crate::schedule::SLOW_RATE,
                    "burst",
                    "4kb",
                    "latency",
                    "500ms",
                ],
                None,
            ),
            false => run("tc", &["-n", &m.ns, "qdisc", "del", "dev", &m.dev, "root"], None),
        }
    }

    /// The network namespace identity (`net:[inode]`) of member `i`, as
    /// `/proc/<pid>/ns/net` of a process inside it reads.
    pub fn identity(&self, i: usize) -> Option<String> {
        std::fs::metadata(self.path(i)).ok().map(|m| format!("net:[{}]", std::os::unix::fs::MetadataExt::ino(&m)))
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        for m in &self.members {
            let _ = ip(&["netns", "del", &m.ns]);
        }
        let _ = ip(&["netns", "del", &self.hub]);
    }
}
