//! `kilobots security`: SROS2's keystore and enclaves for users without a
//! ROS install (`ros2 security create_keystore` / `create_enclave`), with
//! permissions that grant each node of the graph exactly its topics.

use kilobot_evolve::exit::{BadArgument, Failure};
use kilobot_ros::args::parse_robots;
use kilobot_ros::security::keystore::{create_enclave, create_keystore};
use kilobot_ros::security::permissions::{Robots, Role};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum SecurityCommand {
    /// Make a keystore: a CA (identity and permissions) and the signed
    /// governance (unauthenticated participants refused, discovery and
    /// data encrypted), as `ros2 security create_keystore` does.
    CreateKeystore {
        /// The keystore folder (created).
        dir: PathBuf,
    },
    /// Make enclaves in a keystore: each a certificate `CN=<NAME>` from the
    /// keystore's CA, its key, and permissions signed by the keystore. The
    /// role follows from the last part of NAME (`sim`, `controllers`, `ga`,
    /// `recorder`, `replay`: the default enclaves /kilobots/sim,
    /// /kilobots/controllers, /kilobots/ga, /kilobots/recorder and
    /// /kilobots/replay of `kilobots replay --publish`) unless --role says it.
    CreateEnclave {
        /// The keystore folder.
        dir: PathBuf,
        /// Enclave names, e.g. /kilobots/sim /kilobots/controllers /kilobots/ga.
        #[arg(required = true)]
        names: Vec<String>,
        /// What the enclave may do: sim, controllers, ga, recorder, replay, or all
        /// (every topic and service, SROS2's default policy).
        #[arg(long)]
        role: Option<String>,
        /// For a controllers enclave: the only robots it may drive (e.g. 0-9).
        #[arg(long, value_name = "LIST")]
        robots: Option<String>,
    },
}

/// The largest robot index a `--robots` list may name.
const MAX_ROBOTS: usize = 100_000;

pub fn security(cmd: SecurityCommand) -> Result<ExitCode, Failure> {
    let domain = kilobot_ros::net::domain_id().map_err(Failure::usage)?;
    match cmd {
        SecurityCommand::CreateKeystore { dir } => {
            create_keystore(&dir, domain).map_err(Failure::usage)?;
            println!("keystore {} (domain {domain})", dir.display());
        }
        SecurityCommand::CreateEnclave { dir, names, role, robots } => {
            let robots = match robots {
                None => Robots::All,
                Some(spec) => {
                    Robots::Only(parse_robots(&spec, MAX_ROBOTS).map_err(|e| Failure::usage(e.for_flag("--robots")))?)
                }
            };
            for name in &names {
                let role = role_of(name, role.as_deref(), &robots)?;
                let at = create_enclave(&dir, name, &role, domain).map_err(Failure::usage)?;
                println!("enclave {name}: {} ({})", at.display(), describe(&role));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn role_of(name: &str, role: Option<&str>, robots: &Robots) -> Result<Role, Failure> {
    let role = match role {
        None => Role::from_enclave(name).ok_or_else(|| {
            Failure::usage(BadArgument::new(
                "--role",
                format!("enclave {name}: say what it may do (sim, controllers, ga, recorder, replay or all); its name does not end in one"),
            ))
        })?,
        Some("sim") => Role::Sim,
        Some("controllers") => Role::Controllers(Robots::All),
        Some("ga") => Role::Ga,
        Some("recorder") => Role::Recorder,
        Some("replay") => Role::Replay,
        Some("all") => Role::All,
        Some(other) => {
            return Err(Failure::usage(BadArgument::new(
                "--role",
                format!("'{other}': must be sim, controllers, ga, recorder, replay or all"),
            )));
        }
    };
    match (role, robots) {
        (Role::Controllers(_), r) => Ok(Role::Controllers(r.clone())),
        (role, Robots::All) => Ok(role),
        (_, Robots::Only(_)) => {
            Err(Failure::usage(BadArgument::new("--robots", "only a controllers enclave drives a set of robots")))
        }
    }
}

fn describe(role: &Role) -> String {
    match role {
        Role::Sim => "the simulator".into(),
        Role::Ga => "the GA".into(),
        Role::Recorder => "the recorder: reads every topic".into(),
        Role::Replay => "replay: publishes every topic".into(),
        Role::All => "every topic and service".into(),
        Role::Controllers(Robots::All) => "controllers of every robot".into(),
        Role::Controllers(Robots::Only(r)) => {
            format!("controllers of robots {} only", kilobot_ros::args::robot_ranges(r))
        }
    }
}
