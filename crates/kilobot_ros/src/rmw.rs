//! The middleware under the graph, chosen per process ([`Rmw`]): DDS
//! (rustdds; what Fast DDS and rmw_cyclonedds peers see) or Zenoh
//! (ros2-client's backend, mapped as rmw_zenoh maps ROS 2: its key
//! expressions, liveliness tokens and attachments). The nodes make their
//! endpoints through [`Node`] and wait on [`Waiter`]; what they publish,
//! take, ask and answer is the same on both, byte for byte (CDR).

// Endpoints are made once and live as long as their node: a variant's size
// costs nothing, boxing it would cost an indirection on every sample.
#![allow(clippy::large_enum_variant)]

use crate::{Result, RosError, ctx};
use kilobot_msgs::{Service, WireType};
use ros2_client::dds;
use ros2_client::{Message, MessageInfo, MessageTypeName, Name, NodeName, NodeOptions, QosProfile, RmwRequestId};
use ros2_client::{ReadResult, ServiceTypeName, WriteResult};
use rustdds::mio1::{Events, Interest, Poll, Token, Waker};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[cfg(feature = "zenoh")]
use ros2_client::zenoh;

/// Which middleware a node speaks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Rmw {
    /// DDS (RTPS over UDP), as rmw_fastrtps_cpp and rmw_cyclonedds_cpp.
    #[default]
    Dds,
    /// Zenoh, as rmw_zenoh_cpp: through a router (`tcp/localhost:7447`
    /// unless told otherwise).
    Zenoh,
}

impl Rmw {
    /// What `RMW_IMPLEMENTATION` asks for: `rmw_zenoh_cpp` is Zenoh; unset,
    /// empty, `rmw_fastrtps_cpp`, `rmw_fastrtps_dynamic_cpp`,
    /// `rmw_cyclonedds_cpp` and `rmw_connextdds` are DDS; anything else
    /// is an error naming it.
    pub fn from_env() -> Result<Rmw> {
        Rmw::named(std::env::var("RMW_IMPLEMENTATION").ok().as_deref())
    }

    /// The middleware an `RMW_IMPLEMENTATION` value names (see [`Rmw::from_env`]).
    pub fn named(implementation: Option<&str>) -> Result<Rmw> {
        match implementation.map(str::trim) {
            None | Some("") => Ok(Rmw::Dds),
            Some("rmw_fastrtps_cpp" | "rmw_fastrtps_dynamic_cpp" | "rmw_cyclonedds_cpp" | "rmw_connextdds") => {
                Ok(Rmw::Dds)
            }
            Some("rmw_zenoh_cpp") => Ok(Rmw::Zenoh),
            Some(other) => Err(RosError::Environment(format!(
                "RMW_IMPLEMENTATION={other}: not a middleware this graph speaks (rmw_fastrtps_cpp, rmw_cyclonedds_cpp and rmw_connextdds are DDS; rmw_zenoh_cpp is Zenoh)"
            ))),
        }
    }
}

/// One process's way into the graph.
#[derive(Clone)]
pub enum Context {
    Dds(dds::Context),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Context),
}

impl From<dds::Context> for Context {
    fn from(c: dds::Context) -> Context {
        Context::Dds(c)
    }
}

impl From<&dds::Context> for Context {
    fn from(c: &dds::Context) -> Context {
        Context::Dds(c.clone())
    }
}

impl From<&Context> for Context {
    fn from(c: &Context) -> Context {
        c.clone()
    }
}

#[cfg(feature = "zenoh")]
impl From<zenoh::Context> for Context {
    fn from(c: zenoh::Context) -> Context {
        Context::Zenoh(c)
    }
}

impl Context {
    /// The middleware of this context.
    pub fn rmw(&self) -> Rmw {
        match self {
            Context::Dds(_) => Rmw::Dds,
            #[cfg(feature = "zenoh")]
            Context::Zenoh(_) => Rmw::Zenoh,
        }
    }

    /// The DDS context, if this is one (DDS-only tools: security, the
    /// participant's discovery).
    pub fn dds(&self) -> Option<&dds::Context> {
        match self {
            Context::Dds(c) => Some(c),
            #[cfg(feature = "zenoh")]
            Context::Zenoh(_) => None,
        }
    }

    /// A node `namespace/name`; `rosout`: it logs on `/rosout`. Parameter
    /// services are ours ([`crate::introspect`]), never the backend's.
    pub fn node(&self, namespace: &str, name: &str, rosout: bool) -> Result<Node> {
        let name = NodeName::new(namespace, name).map_err(ctx("node name"))?;
        let options = NodeOptions::new().enable_rosout(rosout).start_parameter_services(false);
        Ok(match self {
            Context::Dds(c) => Node::Dds(c.new_node(name, options).map_err(ctx("creating a node"))?),
            #[cfg(feature = "zenoh")]
            Context::Zenoh(c) => Node::Zenoh(c.new_node(name, options).map_err(ctx("creating a node"))?),
        })
    }

    /// Who reads what in the graph now, as discovery knows it.
    pub fn readers(&self) -> Readers {
        match self {
            Context::Dds(c) => Readers::Dds(
                c.domain_participant()
                    .discovered_readers()
                    .into_iter()
                    .map(|r| r.subscription_topic_data.topic_name)
                    .collect(),
            ),
            #[cfg(feature = "zenoh")]
            Context::Zenoh(c) => Readers::Zenoh(c.clone()),
        }
    }
}

/// The readers (and servers) of the graph at one moment ([`Context::readers`]).
pub enum Readers {
    /// The DDS topic names (`rt/...`) some reader reads.
    Dds(std::collections::HashSet<String>),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Context),
}

impl Readers {
    /// Whether some reader in the graph reads the topic `full` (a ROS name
    /// such as `/kilobot_3/light`).
    pub fn read(&self, full: &str) -> bool {
        match self {
            Readers::Dds(names) => names.contains(&format!("rt{full}")),
            #[cfg(feature = "zenoh")]
            Readers::Zenoh(c) => c.subscription_count(full) > 0,
        }
    }

    /// Whether some server in the graph serves the service `full` (such as
    /// `/kilobot_3/set_lut`).
    pub fn serves(&self, full: &str) -> bool {
        match self {
            Readers::Dds(names) => names.contains(&format!("rq{full}Request")),
            #[cfg(feature = "zenoh")]
            Readers::Zenoh(c) => c.server_count(full) > 0,
        }
    }
}

/// The name of a full topic or service name such as `/kilobot_3/light`.
pub fn ros_name(full: &str) -> Result<Name> {
    let (ns, base) = full.rsplit_once('/').ok_or_else(|| RosError::Protocol(format!("topic '{full}' has no '/'")))?;
    Name::new(if ns.is_empty() { "/" } else { ns }, base).map_err(ctx("topic name"))
}

/// The message type name of a ROS type `pkg/msg/Type`.
pub fn message_type_name(ros_type: &str) -> Result<MessageTypeName> {
    let (pkg, name) = kilobot_msgs::package_and_name(ros_type)
        .ok_or_else(|| RosError::Protocol(format!("type '{ros_type}' is not pkg/msg/Type")))?;
    Ok(MessageTypeName::new(pkg, name))
}

/// The name and type name of service `S` at `namespace/name`, and how to say it.
pub(crate) fn service_names<S: Service>(namespace: &str, name: &str) -> Result<(Name, ServiceTypeName, String)> {
    let (pkg, ty) = kilobot_msgs::package_and_name(S::ROS_TYPE)
        .ok_or_else(|| RosError::Protocol(format!("service type '{}' is not pkg/srv/Type", S::ROS_TYPE)))?;
    let full = Name::new(namespace, name).map_err(ctx("service name"))?;
    Ok((full, ServiceTypeName::new(pkg, ty), format!("{namespace}/{name}")))
}

/// A ROS 2 node on either middleware.
pub enum Node {
    Dds(dds::Node),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Node),
}

impl Node {
    /// The DDS node, if this is one.
    pub fn dds(&mut self) -> Option<&mut dds::Node> {
        match self {
            Node::Dds(n) => Some(n),
            #[cfg(feature = "zenoh")]
            Node::Zenoh(_) => None,
        }
    }

    /// The node's full name, `/namespace/name`.
    pub fn fully_qualified_name(&self) -> String {
        match self {
            Node::Dds(n) => n.fully_qualified_name(),
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => n.fully_qualified_name(),
        }
    }

    /// What logs on `/rosout` for this node (a node made with `rosout`),
    /// from any thread.
    pub fn rosout(&self) -> Result<Rosout> {
        Ok(match self {
            Node::Dds(n) => Rosout::Dds(n.logging_handle()),
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => Rosout::Zenoh(n.create_logger().map_err(ctx("a /rosout logger"))?),
        })
    }

    /// A publisher of topic `full` (a ROS name such as `/kilobot_3/light`) with `qos`.
    pub fn publisher<T: WireType + Message>(&mut self, full: &str, qos: &QosProfile) -> Result<Publisher<T>> {
        let (name, ty, what) = (ros_name(full)?, message_type_name(T::ROS_TYPE)?, format!("{full} publisher"));
        Ok(match self {
            Node::Dds(n) => {
                let topic = n.create_topic(&name, ty, qos).map_err(ctx(&format!("creating topic {full}")))?;
                Publisher::Dds(n.create_publisher(&topic, None).map_err(ctx(&what))?)
            }
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => {
                let topic = n.create_topic(&name, ty, qos);
                Publisher::Zenoh(n.create_publisher(&topic, None).map_err(ctx(&what))?)
            }
        })
    }

    /// A subscription to topic `full` with `qos`.
    pub fn subscription<T: WireType + Message + 'static>(
        &mut self,
        full: &str,
        qos: &QosProfile,
    ) -> Result<Subscription<T>> {
        let (name, ty, what) = (ros_name(full)?, message_type_name(T::ROS_TYPE)?, format!("{full} subscription"));
        Ok(match self {
            Node::Dds(n) => {
                let topic = n.create_topic(&name, ty, qos).map_err(ctx(&format!("creating topic {full}")))?;
                Subscription::Dds(n.create_subscription(&topic, None).map_err(ctx(&what))?)
            }
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => {
                let topic = n.create_topic(&name, ty, qos);
                Subscription::Zenoh(n.create_subscription(&topic, None).map_err(ctx(&what))?)
            }
        })
    }

    /// A server of service `S` at `namespace/name`. Over DDS it answers
    /// each request in the layout it came in ([`crate::endpoint::SERVICE_LAYOUT`]).
    pub fn server<S: Service>(
        &mut self,
        namespace: &str,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Server<S::Request, S::Response>>
    where
        S::Request: Message,
        S::Response: Message,
    {
        let (full, ty, what) = service_names::<S>(namespace, name)?;
        self.server_named(&full, &ty, qos, &what)
    }

    /// A server of the service `full` of type `ty` (one not of ours, such
    /// as `rcl_interfaces/srv/GetParameters`); `what` names it in errors.
    pub fn server_named<Req: Message + Clone + 'static, Resp: Message + 'static>(
        &mut self,
        full: &Name,
        ty: &ServiceTypeName,
        qos: &QosProfile,
        what: &str,
    ) -> Result<Server<Req, Resp>> {
        let what = format!("{what} service");
        Ok(match self {
            Node::Dds(n) => Server::Dds(
                n.create_server(crate::endpoint::SERVICE_LAYOUT, full, ty, qos.clone(), qos.clone())
                    .map_err(ctx(&what))?,
            ),
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => Server::Zenoh(n.create_server(full, ty).map_err(ctx(&what))?),
        })
    }

    /// A client of service `S` at `namespace/name`.
    pub fn client<S: Service>(
        &mut self,
        namespace: &str,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Client<S::Request, S::Response>>
    where
        S::Request: Message,
        S::Response: Message,
    {
        let (full, ty, what) = service_names::<S>(namespace, name)?;
        let what = format!("{what} client");
        Ok(match self {
            Node::Dds(n) => Client::Dds(
                n.create_client(crate::endpoint::SERVICE_LAYOUT, &full, &ty, qos.clone(), qos.clone())
                    .map_err(ctx(&what))?,
            ),
            #[cfg(feature = "zenoh")]
            Node::Zenoh(n) => Client::Zenoh(n.create_client(&full, &ty).map_err(ctx(&what))?),
        })
    }
}

/// A node's voice on `/rosout` ([`Node::rosout`]).
pub enum Rosout {
    Dds(dds::NodeLoggingHandle),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Logger),
}

impl Rosout {
    /// Says `msg` at `level`, stamped now, from `file:line`.
    pub fn log(&self, level: ros2_client::log::LogLevel, msg: &str, file: &str, line: u32) {
        match self {
            Rosout::Dds(log) => {
                use ros2_client::dds::RosoutRaw;
                let now = ros2_client::builtin_interfaces::Time::now();
                log.rosout_raw(now, level, log.base_name(), msg, file, "", line);
            }
            #[cfg(feature = "zenoh")]
            Rosout::Zenoh(log) => log.log_at(level, msg, file, "", line),
        }
    }
}

/// A publisher on either middleware.
pub enum Publisher<M: Message> {
    Dds(dds::Publisher<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Publisher<M>),
}

impl<M: Message> Publisher<M> {
    /// Sends `msg`; an error gives it back (a full reliable window, a Zenoh session closed).
    pub fn publish(&self, msg: M) -> WriteResult<(), M> {
        match self {
            Publisher::Dds(p) => p.publish(msg),
            #[cfg(feature = "zenoh")]
            Publisher::Zenoh(p) => p.publish(msg),
        }
    }
}

/// A subscription on either middleware.
pub enum Subscription<M: Message + 'static> {
    Dds(dds::Subscription<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Subscription<M>),
}

impl<M: Message + 'static> Subscription<M> {
    /// The next sample, if one has come; an error is a sample that did not
    /// decode (the next take reads the one after it).
    pub fn take(&self) -> ReadResult<Option<(M, MessageInfo)>> {
        match self {
            Subscription::Dds(s) => s.take(),
            #[cfg(feature = "zenoh")]
            Subscription::Zenoh(s) => s.try_take(),
        }
    }
}

/// Why a request or a reply could not be taken or sent.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ServiceFailure(String);

fn failure(e: impl std::fmt::Display) -> ServiceFailure {
    ServiceFailure(e.to_string())
}

/// A service server on either middleware.
pub enum Server<Req: Message, Resp: Message> {
    Dds(dds::Server<Req, Resp>),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Server<Req, Resp>),
}

impl<Req: Message + 'static, Resp: Message + 'static> Server<Req, Resp> {
    /// The next request, if one has come; an error is one that did not decode.
    pub fn receive_request(&self) -> std::result::Result<Option<(RmwRequestId, Req)>, ServiceFailure> {
        match self {
            Server::Dds(s) => s.receive_request().map_err(failure),
            #[cfg(feature = "zenoh")]
            Server::Zenoh(s) => s.try_receive_request().map_err(failure),
        }
    }

    /// Answers the request `id` with `resp`.
    pub fn send_response(&self, id: RmwRequestId, resp: Resp) -> std::result::Result<(), ServiceFailure> {
        match self {
            Server::Dds(s) => s.send_response(id, resp).map_err(failure),
            #[cfg(feature = "zenoh")]
            Server::Zenoh(s) => s.send_response(id, resp).map_err(failure),
        }
    }
}

/// A service client on either middleware.
pub enum Client<Req: Message, Resp: Message> {
    Dds(dds::Client<Req, Resp>),
    #[cfg(feature = "zenoh")]
    Zenoh(zenoh::Client<Req, Resp>),
}

impl<Req: Message + 'static, Resp: Message + 'static> Client<Req, Resp> {
    /// Sends `req` without waiting for the answer; it comes from
    /// [`Client::receive_response`] with the id returned here.
    pub fn send_request(&self, req: Req) -> std::result::Result<RmwRequestId, ServiceFailure> {
        match self {
            Client::Dds(c) => c.send_request(req).map_err(failure),
            #[cfg(feature = "zenoh")]
            Client::Zenoh(c) => c.send_request(req).map_err(failure),
        }
    }

    /// An answer to an earlier request, if one has come; an error is one that did not decode.
    pub fn receive_response(&self) -> std::result::Result<Option<(RmwRequestId, Resp)>, ServiceFailure> {
        match self {
            Client::Dds(c) => c.receive_response().map_err(failure),
            #[cfg(feature = "zenoh")]
            Client::Zenoh(c) => c.receive_response().map_err(failure),
        }
    }
}

/// Something a [`Waiter`] can wake for: a subscription (a sample came), a
/// server (a request) or a client (an answer).
pub trait Waitable {
    /// Makes `waiter` name `token` when this has something to take.
    fn register_with(&mut self, waiter: &Waiter, token: Token) -> Result<()>;
}

/// Waits for any of the endpoints registered with it, on either
/// middleware: DDS endpoints wake its `mio` poll directly, Zenoh ones
/// through a `mio` waker from Zenoh's receiving thread.
pub struct Waiter {
    poll: Poll,
    events: Events,
    /// Wakes the poll for Zenoh arrivals.
    #[cfg_attr(not(feature = "zenoh"), allow(dead_code))]
    waker: Arc<Waker>,
    /// The tokens of the Zenoh endpoints that had an arrival since the last wait.
    arrived: Arc<Mutex<Vec<Token>>>,
    woken: Vec<Token>,
}

/// The token the Zenoh waker wakes the poll with (never an endpoint's).
const WAKER: Token = Token(usize::MAX);

impl Waiter {
    /// A waiter for about `capacity` endpoints.
    pub fn new(capacity: usize) -> Result<Waiter> {
        let poll = Poll::new().map_err(ctx("mio poll"))?;
        let waker = Arc::new(Waker::new(poll.registry(), WAKER).map_err(ctx("a mio waker"))?);
        Ok(Waiter {
            poll,
            events: Events::with_capacity(capacity.max(8)),
            waker,
            arrived: Arc::default(),
            woken: Vec::with_capacity(capacity),
        })
    }

    /// Wakes for `endpoint` with `token` from now on.
    pub fn register<E: Waitable + ?Sized>(&mut self, endpoint: &mut E, token: Token) -> Result<()> {
        if token == WAKER {
            return Err(RosError::Protocol("a waiter's token usize::MAX is its own".into()));
        }
        endpoint.register_with(self, token)
    }

    fn register_dds<S: rustdds::mio1::event::Source + ?Sized>(&self, source: &mut S, token: Token) -> Result<()> {
        self.poll.registry().register(source, token, Interest::READABLE).map_err(ctx("registering with a mio poll"))
    }

    /// What a Zenoh endpoint calls on each arrival to wake this waiter for `token`.
    #[cfg(feature = "zenoh")]
    fn notifier(&self, token: Token) -> Arc<dyn Fn() + Send + Sync> {
        let (waker, arrived) = (self.waker.clone(), self.arrived.clone());
        Arc::new(move || {
            arrived.lock().unwrap_or_else(|e| e.into_inner()).push(token);
            let _ = waker.wake();
        })
    }

    /// Waits up to `timeout` and returns the tokens of the endpoints that
    /// have something (each at most once; empty: nothing came in time). A
    /// signal that interrupts the wait (EINTR: Ctrl-C, a child process
    /// ending) is a short wait, not an error: the caller's loop looks at its
    /// stop flag and waits again.
    pub fn wait(&mut self, timeout: Duration) -> Result<&[Token]> {
        self.woken.clear();
        let pending = !self.arrived.lock().unwrap_or_else(|e| e.into_inner()).is_empty();
        let timeout = if pending { Duration::ZERO } else { timeout };
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => self.events.clear(),
            Err(e) => return Err(ctx("waiting on a mio poll")(e)),
            Ok(()) => {}
        }
        self.woken.extend(self.events.iter().map(|e| e.token()).filter(|&t| t != WAKER));
        self.woken.append(&mut self.arrived.lock().unwrap_or_else(|e| e.into_inner()));
        self.woken.sort_unstable();
        self.woken.dedup();
        Ok(&self.woken)
    }
}

/// `Waitable` for an endpoint enum whose DDS variant is a mio source and
/// whose Zenoh variant has `notify_on_arrival`.
macro_rules! waitable {
    ($endpoint:ident <$($p:ident),+>) => {
        impl<$($p: Message + 'static),+> Waitable for $endpoint<$($p),+> {
            fn register_with(&mut self, waiter: &Waiter, token: Token) -> Result<()> {
                match self {
                    $endpoint::Dds(e) => waiter.register_dds(e, token),
                    #[cfg(feature = "zenoh")]
                    $endpoint::Zenoh(e) => {
                        e.notify_on_arrival(waiter.notifier(token));
                        Ok(())
                    }
                }
            }
        }
    };
}

waitable!(Subscription<M>);
waitable!(Server<Req, Resp>);
waitable!(Client<Req, Resp>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmw_implementation_names_a_middleware_or_is_refused() {
        assert_eq!(Rmw::named(None).unwrap(), Rmw::Dds);
        assert_eq!(Rmw::named(Some("")).unwrap(), Rmw::Dds);
        assert_eq!(Rmw::named(Some("rmw_cyclonedds_cpp")).unwrap(), Rmw::Dds);
        assert_eq!(Rmw::named(Some("rmw_fastrtps_cpp")).unwrap(), Rmw::Dds);
        assert_eq!(Rmw::named(Some("rmw_zenoh_cpp")).unwrap(), Rmw::Zenoh);
        let e = Rmw::named(Some("rmw_bogus")).unwrap_err().to_string();
        assert!(e.contains("RMW_IMPLEMENTATION=rmw_bogus"), "{e}");
    }
}
