//! What ROS 2 tools see of a node beyond its topics: its settings as
//! read-only parameters (the six `rcl_interfaces` services that `ros2 param
//! list/get/describe/dump` call) and its warnings on `/rosout` (rqt_console,
//! `ros2 topic echo /rosout`).
//!
//! ros2-client's own Spinner serves parameters too, but it also subscribes to
//! `/clock` and `ros_discovery_info` inside the node's participant: the
//! simulator would then see a reader of `/clock` and publish the clock every
//! tick for its own spinner. Here one thread per node serves the services,
//! asleep in `mio` until a request comes, so the lockstep never pays for it.

use crate::rmw::{Node, Rosout, Server, Waiter};
use crate::{Result, ctx};
/// A parameter's value, as `ros2 param get` shows it.
pub use ros2_client::ParameterValue;
use ros2_client::log::LogLevel;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use ros2_client::{Message, Name, QosProfile, ServiceTypeName};
use rustdds::mio1::Token;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// One setting of a node, as `ros2 param get` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub value: ParameterValue,
    /// What it is, for `ros2 param describe`.
    pub description: String,
}

impl Param {
    pub fn new(name: &str, value: ParameterValue, description: &str) -> Param {
        Param { name: name.to_string(), value, description: description.to_string() }
    }

    pub fn integer(name: &str, value: i64, description: &str) -> Param {
        Param::new(name, ParameterValue::Integer(value), description)
    }

    pub fn double(name: &str, value: f64, description: &str) -> Param {
        Param::new(name, ParameterValue::Double(value), description)
    }

    pub fn string(name: &str, value: impl Into<String>, description: &str) -> Param {
        Param::new(name, ParameterValue::String(value.into()), description)
    }

    pub fn boolean(name: &str, value: bool, description: &str) -> Param {
        Param::new(name, ParameterValue::Boolean(value), description)
    }
}

/// Parameters named `prefix.key.subkey` for every leaf of `value`'s YAML
/// form (a config section as the config file spells it: `sim.arena.size_m`),
/// each described as `description`. Lists of numbers or strings become
/// arrays; anything else (a list of maps) its YAML text.
pub fn flatten<T: serde::Serialize>(prefix: &str, value: &T, description: &str) -> Vec<Param> {
    let mut out = Vec::new();
    if let Ok(v) = serde_yaml::to_value(value) {
        leaves(prefix, &v, description, &mut out);
    }
    out
}

fn leaves(name: &str, v: &serde_yaml::Value, description: &str, out: &mut Vec<Param>) {
    use serde_yaml::Value as Y;
    let value = match v {
        Y::Null => return,
        Y::Bool(b) => ParameterValue::Boolean(*b),
        Y::Number(n) => match n.as_i64() {
            Some(i) => ParameterValue::Integer(i),
            None => ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        },
        Y::String(s) => ParameterValue::String(s.clone()),
        Y::Mapping(m) => {
            for (k, sub) in m {
                let key = match k {
                    Y::String(s) => s.clone(),
                    other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
                };
                let full = if name.is_empty() { key } else { format!("{name}.{key}") };
                leaves(&full, sub, description, out);
            }
            return;
        }
        Y::Tagged(t) => {
            return leaves(
                &format!("{name}.{}", t.tag.to_string().trim_start_matches('!')),
                &t.value,
                description,
                out,
            );
        }
        Y::Sequence(items) => {
            if let Some(xs) = items.iter().map(|x| x.as_i64()).collect::<Option<Vec<i64>>>() {
                ParameterValue::IntegerArray(xs)
            } else if let Some(xs) = items.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>() {
                ParameterValue::DoubleArray(xs)
            } else if let Some(xs) = items.iter().map(|x| x.as_str().map(str::to_string)).collect::<Option<Vec<_>>>() {
                ParameterValue::StringArray(xs)
            } else {
                ParameterValue::String(serde_yaml::to_string(v).unwrap_or_default())
            }
        }
    };
    out.push(Param { name: name.to_string(), value, description: description.to_string() });
}

/// A node's parameters and its voice on `/rosout`. Build it from a node
/// made with rosout ([`crate::rmw::Context::node`]); dropping it stops the
/// parameter thread.
pub struct NodeTools {
    who: String,
    /// None for [`NodeTools::stderr_only`].
    log: Option<Rosout>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// The six parameter services of one node.
struct Servers {
    list: Server<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    get: Server<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    types: Server<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    describe: Server<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
    set: Server<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    set_atomically: Server<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
}

/// How long the parameter thread sleeps between looks at its stop flag.
const STOP_CHECK: Duration = Duration::from_millis(200);

impl NodeTools {
    /// Serves `params` (read-only) on `node`'s parameter services and logs
    /// as `who` (e.g. `kilobot_sim`) on `/rosout`.
    pub fn new(node: &mut Node, who: &str, params: Vec<Param>) -> Result<NodeTools> {
        let fqn = node.fully_qualified_name();
        // rclcpp's parameter services: reliable, volatile, a deep history.
        let qos = crate::qos::parameter_services();
        let servers = Servers {
            list: server(node, &fqn, "list_parameters", "ListParameters", &qos)?,
            get: server(node, &fqn, "get_parameters", "GetParameters", &qos)?,
            types: server(node, &fqn, "get_parameter_types", "GetParameterTypes", &qos)?,
            describe: server(node, &fqn, "describe_parameters", "DescribeParameters", &qos)?,
            set: server(node, &fqn, "set_parameters", "SetParameters", &qos)?,
            set_atomically: server(node, &fqn, "set_parameters_atomically", "SetParametersAtomically", &qos)?,
        };
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name(format!("{who} parameters"))
            .spawn(move || serve(servers, Store(params), &flag))
            .map_err(ctx("starting the parameter thread"))?;
        Ok(NodeTools { who: who.to_string(), log: Some(node.rosout()?), stop, thread: Some(thread) })
    }

    /// Warnings on stderr and `node`'s `/rosout`, no parameter services:
    /// for nodes of which a graph may hold many processes (a controller
    /// host: 50 controller processes would each add 12 service endpoints
    /// that every other participant has to discover).
    pub fn rosout_only(node: &Node, who: &str) -> Result<NodeTools> {
        Ok(NodeTools {
            who: who.to_string(),
            log: Some(node.rosout()?),
            stop: Arc::new(AtomicBool::new(true)),
            thread: None,
        })
    }

    /// No node: warnings go to stderr only.
    pub fn stderr_only(who: &str) -> NodeTools {
        NodeTools { who: who.to_string(), log: None, stop: Arc::new(AtomicBool::new(true)), thread: None }
    }

    /// Says `msg` on stderr (`warning: <who>: msg`) and on `/rosout` at level WARN.
    pub fn warn(&self, msg: &str) {
        eprintln!("warning: {}: {msg}", self.who);
        self.rosout(LogLevel::Warn, msg);
    }

    /// Says `msg` on `/rosout` at level INFO only (stderr stays quiet).
    pub fn info(&self, msg: &str) {
        self.rosout(LogLevel::Info, msg);
    }

    fn rosout(&self, level: LogLevel, msg: &str) {
        if let Some(log) = &self.log {
            log.log(level, msg, file!(), line!());
        }
    }
}

impl Drop for NodeTools {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn server<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    fqn: &str,
    name: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<Server<Req, Resp>> {
    let full = Name::new(fqn, name).map_err(ctx("parameter service name"))?;
    node.server_named(&full, &ServiceTypeName::new("rcl_interfaces", ty), qos, &format!("{fqn}/{name}"))
}

/// The parameters of one node, fixed for its life.
struct Store(Vec<Param>);

impl Store {
    fn find(&self, name: &str) -> Option<&Param> {
        self.0.iter().find(|p| p.name == name)
    }

    fn value(&self, name: &str) -> ParameterValue {
        self.find(name).map_or(ParameterValue::NotSet, |p| p.value.clone())
    }

    /// As rclcpp lists: every name, or those equal to a prefix or under `prefix.`.
    fn list(&self, prefixes: &[String]) -> rcl::ListParametersResult {
        let wanted = |n: &str| {
            prefixes.is_empty()
                || prefixes.iter().any(|p| n == p || n.strip_prefix(p.as_str()).is_some_and(|r| r.starts_with('.')))
        };
        let names: Vec<String> = self.0.iter().map(|p| p.name.clone()).filter(|n| wanted(n)).collect();
        let mut spaces: Vec<String> = Vec::new();
        for space in names.iter().filter_map(|n| n.rsplit_once('.').map(|(s, _)| s.to_string())) {
            if !spaces.contains(&space) {
                spaces.push(space);
            }
        }
        rcl::ListParametersResult { names, prefixes: spaces }
    }

    fn describe(&self, name: &str) -> raw::ParameterDescriptor {
        let (ty, description) = match self.find(name) {
            Some(p) => (ParameterValue::to_parameter_type_raw(&p.value), p.description.clone()),
            None => (raw::ParameterType::NOT_SET, "no such parameter".to_string()),
        };
        raw::ParameterDescriptor {
            name: name.to_string(),
            r#type: ty,
            description,
            additional_constraints: "fixed for the node's life: restart it with other flags".to_string(),
            read_only: true,
            dynamic_typing: false,
            floating_point_range: vec![],
            integer_range: vec![],
        }
    }

    /// Why `name` cannot be set: every parameter here is read-only.
    fn refuse(&self, name: &str) -> raw::SetParametersResult {
        let reason = match self.find(name) {
            Some(_) => format!("parameter '{name}' is read-only (a change would break a running evaluation)"),
            None => format!("parameter '{name}' does not exist"),
        };
        raw::SetParametersResult { successful: false, reason }
    }
}

/// Answers parameter requests until `stop` is set.
fn serve(s: Servers, store: Store, stop: &AtomicBool) {
    let Ok(mut waiter) = Waiter::new(16) else { return };
    let mut s = s;
    let ok = waiter.register(&mut s.list, Token(0)).is_ok()
        && waiter.register(&mut s.get, Token(1)).is_ok()
        && waiter.register(&mut s.types, Token(2)).is_ok()
        && waiter.register(&mut s.describe, Token(3)).is_ok()
        && waiter.register(&mut s.set, Token(4)).is_ok()
        && waiter.register(&mut s.set_atomically, Token(5)).is_ok();
    if !ok {
        return;
    }
    while !stop.load(Ordering::Relaxed) {
        if waiter.wait(STOP_CHECK).is_err() {
            std::thread::sleep(STOP_CHECK);
        }
        // A malformed request is dropped (rustdds moves past it); each
        // answer that cannot be sent is the caller's loss, never ours.
        while let Ok(Some((id, r))) = s.list.receive_request() {
            let _ = s.list.send_response(id, rcl::ListParametersResponse { result: store.list(&r.prefixes) });
        }
        while let Ok(Some((id, r))) = s.get.receive_request() {
            let values = r.names.iter().map(|n| raw::ParameterValue::from(store.value(n))).collect();
            let _ = s.get.send_response(id, rcl::GetParametersResponse { values });
        }
        while let Ok(Some((id, r))) = s.types.receive_request() {
            let values = r.names.iter().map(|n| ParameterValue::to_parameter_type_raw(&store.value(n))).collect();
            let _ = s.types.send_response(id, rcl::GetParameterTypesResponse { values });
        }
        while let Ok(Some((id, r))) = s.describe.receive_request() {
            let values = r.names.iter().map(|n| store.describe(n)).collect();
            let _ = s.describe.send_response(id, rcl::DescribeParametersResponse { values });
        }
        while let Ok(Some((id, r))) = s.set.receive_request() {
            let results = r.parameter.iter().map(|p| store.refuse(&p.name)).collect();
            let _ = s.set.send_response(id, rcl::SetParametersResponse { results });
        }
        while let Ok(Some((id, r))) = s.set_atomically.receive_request() {
            let first = r.parameter.first().map_or(String::new(), |p| p.name.clone());
            let result = store.refuse(&first);
            let _ = s.set_atomically.send_response(id, rcl::SetParametersAtomicallyResponse { result });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn store() -> Store {
        Store(vec![Param::integer("robots", 50, "robots"), Param::string("physics.backend", "kinematic", "backend")])
    }

    #[test]
    fn lists_by_prefix_as_rclcpp_does() {
        let s = store();
        assert_eq!(s.list(&[]).names, ["robots", "physics.backend"]);
        assert_eq!(s.list(&["physics".into()]).names, ["physics.backend"]);
        assert_eq!(s.list(&["physics".into()]).prefixes, ["physics"]);
        assert!(s.list(&["phys".into()]).names.is_empty());
    }

    #[test]
    fn a_config_section_flattens_to_dotted_names() {
        #[derive(serde::Serialize)]
        struct Arena {
            size_m: f64,
            walls: bool,
        }
        #[derive(serde::Serialize)]
        struct Sim {
            arena: Arena,
            ticks: u64,
            lights: Vec<f64>,
        }
        let p = flatten(
            "sim",
            &Sim { arena: Arena { size_m: 1.0, walls: true }, ticks: 5000, lights: vec![0.5, 0.25] },
            "d",
        );
        let names: Vec<&str> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["sim.arena.size_m", "sim.arena.walls", "sim.ticks", "sim.lights"]);
        assert_eq!(p[0].value, ParameterValue::Double(1.0));
        assert_eq!(p[2].value, ParameterValue::Integer(5000));
        assert_eq!(p[3].value, ParameterValue::DoubleArray(vec![0.5, 0.25]));
    }

    #[test]
    fn every_set_is_refused_by_name() {
        let s = store();
        let r = s.refuse("robots");
        assert!(!r.successful && r.reason.contains("'robots' is read-only"), "{}", r.reason);
        assert!(s.refuse("nope").reason.contains("does not exist"));
        assert!(s.describe("robots").read_only);
        assert_eq!(s.value("nope"), ParameterValue::NotSet);
    }
}
