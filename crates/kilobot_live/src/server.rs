//! The Foxglove WebSocket server of one process, on the Foxglove SDK: a
//! channel per topic with the topic's ROS 2 type and `ros2msg` schema (the
//! text the bag's schema records hold), CDR messages stamped with the
//! bag's log times, `/clock` as the server's time, latched topics resent
//! to each client that subscribes, read-only parameters and status lines.
//!
//! Publishing never waits for a client: the SDK queues at most
//! [`BACKLOG`] messages per client and drops the oldest of a client that
//! does not keep up.

use foxglove::websocket::{
    AnyClient, Capability, ChannelView, Client, GetParametersResponder, Parameter, ParameterHandler, ParameterValue,
    PlaybackControlRequest, PlaybackState, ServerListener, SetParametersResponder, Status, StatusLevel,
};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use kilobot_msgs::WireType;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// Messages the SDK holds for one client before it drops the oldest, at the least.
pub const BACKLOG: usize = 4096;

/// The backlog for a run of `robots` robots: [`BACKLOG`], or eight ticks'
/// messages where that is more.
pub fn backlog_for(robots: usize) -> usize {
    (8 * (3 * robots + 4)).max(BACKLOG)
}

/// How often the server's time goes out.
pub const TIME_EVERY: Duration = Duration::from_millis(20);

/// Where the server listens unless told otherwise: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Why the server could not start or a message could not go out.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error("Foxglove server on {addr}: {source}")]
    Start { addr: SocketAddr, source: foxglove::FoxgloveError },
    #[error("Foxglove channel {topic}: {source}")]
    Channel { topic: String, source: foxglove::FoxgloveError },
    #[error("{topic}: no ros2msg schema for type {ros_type}")]
    Schema { topic: String, ros_type: String },
    #[error("encoding a message for {topic}: {source}")]
    Encode { topic: String, source: kilobot_msgs::cdr::CdrError },
}

/// One parameter as a client's parameter panel shows it.
pub type LiveParam = (String, ParameterValue);

/// What a client's playback bar (play, pause, speed, seek) asks of a
/// server that plays a recording, answered with the state it leads to.
pub type PlaybackControl = Arc<dyn Fn(&PlaybackControlRequest) -> PlaybackState + Send + Sync>;

/// What a server offers beyond its channels.
#[derive(Default)]
pub struct Options {
    /// Read-only, in the client's parameter panel.
    pub params: Vec<LiveParam>,
    /// A recording's time range (log times, ns) and the handler of the
    /// client's playback bar; None for a live run.
    pub playback: Option<(u64, u64, PlaybackControl)>,
    /// Messages held per client before the oldest are dropped (and
    /// control messages before it is disconnected); 0 for [`BACKLOG`].
    pub backlog: usize,
}

/// A running Foxglove WebSocket server. Dropping it stops the server.
pub struct LiveServer {
    /// The server's own runtime: two threads, whatever the machine.
    runtime: tokio::runtime::Runtime,
    context: Arc<Context>,
    /// Shared with the thread that sends the server's time.
    handle: Arc<Mutex<Option<WebSocketServerHandle>>>,
    /// The server's time (ns); `u64::MAX` before any.
    time: Arc<AtomicU64>,
    clock: Option<std::thread::JoinHandle<()>>,
    stopping: Arc<std::sync::atomic::AtomicBool>,
    addr: SocketAddr,
    channels: Mutex<HashMap<String, Arc<RawChannel>>>,
    watchers: Arc<Watchers>,
    /// Messages handed to the SDK, every channel together.
    published: AtomicU64,
}

/// What the server's callbacks share with it: which topics have a
/// subscriber, and the last message of each latched topic.
#[derive(Default)]
struct Watchers {
    subscribed: Mutex<HashMap<String, usize>>,
    changed: Condvar,
    /// The last message of each latched topic, by topic.
    latched: Mutex<HashMap<String, Latched>>,
    clients: AtomicU64,
}

/// A latched topic's last message: its log time, its CDR bytes, its channel.
type Latched = (u64, Vec<u8>, Arc<RawChannel>);

struct Listener(Arc<Watchers>, Option<PlaybackControl>);

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let topic = channel.topic().to_string();
        if let Some((t, data, ch)) = self.0.latched.lock().unwrap().get(&topic)
            && let Some(sink) = client.sink_id()
        {
            ch.log_with_meta_to_sink(data, PartialMetadata { log_time: Some(*t) }, Some(sink));
        }
        *self.0.subscribed.lock().unwrap().entry(topic).or_default() += 1;
        self.0.changed.notify_all();
    }

    fn on_unsubscribe(&self, _client: Client, channel: ChannelView) {
        if let Some(n) = self.0.subscribed.lock().unwrap().get_mut(channel.topic()) {
            *n = n.saturating_sub(1);
        }
    }

    fn on_client_connect(&self) {
        self.0.clients.fetch_add(1, Ordering::Relaxed);
    }

    fn on_client_disconnect(&self) {
        self.0.clients.fetch_sub(1, Ordering::Relaxed);
    }

    fn on_playback_control_request(&self, request: PlaybackControlRequest) -> Option<PlaybackState> {
        self.1.as_ref().map(|control| control(&request))
    }
}

/// Parameters a client may read and never change.
struct ReadOnly(Vec<Parameter>);

impl ParameterHandler for ReadOnly {
    fn get(&self, _client: AnyClient, names: Vec<String>, _id: Option<String>, responder: GetParametersResponder) {
        let wanted = |p: &&Parameter| names.is_empty() || names.contains(&p.name);
        responder.respond(self.0.iter().filter(wanted).cloned().collect());
    }

    /// Nothing is set: the answer is the parameters as they are.
    fn set(&self, _client: AnyClient, asked: Vec<Parameter>, _id: Option<String>, responder: SetParametersResponder) {
        let names: Vec<&str> = asked.iter().map(|p| p.name.as_str()).collect();
        responder.respond(self.0.iter().filter(|p| names.contains(&p.name.as_str())).cloned().collect());
    }
}

impl LiveServer {
    /// Starts a server named `name` on `addr` (port 0: any free port).
    pub fn start(addr: SocketAddr, name: &str, options: Options) -> Result<LiveServer, LiveError> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("foxglove server")
            .enable_all()
            .build()
            .map_err(|e| LiveError::Start { addr, source: foxglove::FoxgloveError::IoError(e) })?;
        let context = Context::new();
        let watchers = Arc::new(Watchers::default());
        let params =
            options.params.into_iter().map(|(name, value)| Parameter { name, value: Some(value), r#type: None });
        let mut server = WebSocketServer::new()
            .name(name)
            .bind(addr.ip().to_string(), addr.port())
            .context(&context)
            .capabilities([Capability::Time, Capability::Parameters])
            .parameter_handler(Arc::new(ReadOnly(params.collect())))
            .message_backlog_size(if options.backlog == 0 { BACKLOG } else { options.backlog })
            .tokio_runtime(runtime.handle());
        let control = match options.playback {
            Some((start, end, control)) => {
                server = server.playback_time_range(start, end);
                Some(control)
            }
            None => None,
        };
        let server = server.listener(Arc::new(Listener(watchers.clone(), control)));
        let handle = runtime.block_on(server.start()).map_err(|source| LiveError::Start { addr, source })?;
        let addr = SocketAddr::new(addr.ip(), handle.port());
        let handle = Arc::new(Mutex::new(Some(handle)));
        let time = Arc::new(AtomicU64::new(u64::MAX));
        let stopping = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let clock = {
            let (handle, time, stopping) = (handle.clone(), time.clone(), stopping.clone());
            std::thread::Builder::new()
                .name("foxglove time".into())
                .spawn(move || {
                    while !stopping.load(Ordering::Relaxed) {
                        std::thread::sleep(TIME_EVERY);
                        let t = time.load(Ordering::Relaxed);
                        if let (Some(h), true) = (handle.lock().unwrap().as_ref(), t != u64::MAX) {
                            h.broadcast_time(t);
                        }
                    }
                })
                .map_err(|e| LiveError::Start { addr, source: foxglove::FoxgloveError::IoError(e) })?
        };
        Ok(LiveServer {
            runtime,
            context,
            handle,
            time,
            clock: Some(clock),
            stopping,
            addr,
            channels: Mutex::new(HashMap::new()),
            watchers,
            published: AtomicU64::new(0),
        })
    }

    /// Where it listens (the port chosen, for port 0).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The URL a Foxglove client opens.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Says on stderr where to connect: once every channel a client should
    /// find at once is advertised (a client that connects on reading this
    /// line gets them all before the answer to its first request).
    pub fn announce(&self) {
        eprintln!(
            "Foxglove: open a Foxglove WebSocket connection to {} (layout: docs/foxglove/kilobots.json)",
            self.url()
        );
    }

    /// Advertises `topic` carrying `ros_type` (its schema from
    /// `kilobot_msgs`), if it is not advertised yet.
    pub fn advertise(&self, topic: &str, ros_type: &str) -> Result<Arc<RawChannel>, LiveError> {
        let mut channels = self.channels.lock().unwrap();
        if let Some(ch) = channels.get(topic) {
            return Ok(ch.clone());
        }
        let schema = kilobot_msgs::definitions::ros2msg_schema(ros_type)
            .ok_or_else(|| LiveError::Schema { topic: topic.into(), ros_type: ros_type.into() })?;
        let ch = ChannelBuilder::new(topic)
            .message_encoding("cdr")
            .schema(Schema::new(ros_type, "ros2msg", schema.into_bytes()))
            .context(&self.context)
            .build_raw()
            .map_err(|source| LiveError::Channel { topic: topic.into(), source })?;
        channels.insert(topic.to_string(), ch.clone());
        Ok(ch)
    }

    /// `msg` on `topic`, stamped `time_ns`; encoded only if some client
    /// subscribes to `topic` (Foxglove subscribes to what its panels show).
    pub fn publish<T: WireType>(&self, topic: &str, time_ns: u64, msg: &T) -> Result<(), LiveError> {
        let Some(ch) = self.watched_channel(topic, T::ROS_TYPE)? else { return Ok(()) };
        let data =
            kilobot_msgs::cdr::encode(msg).map_err(|source| LiveError::Encode { topic: topic.into(), source })?;
        self.send(&ch, time_ns, &data);
        Ok(())
    }

    /// `topic`'s channel (advertised if need be), if some client subscribes to it.
    fn watched_channel(&self, topic: &str, ros_type: &str) -> Result<Option<Arc<RawChannel>>, LiveError> {
        let ch = self.advertise(topic, ros_type)?;
        Ok(ch.has_sinks().then_some(ch))
    }

    fn send(&self, ch: &RawChannel, time_ns: u64, data: &[u8]) {
        ch.log_with_meta(data, PartialMetadata { log_time: Some(time_ns) });
        self.published.fetch_add(1, Ordering::Relaxed);
    }

    /// CDR bytes `data` of `ros_type` on `topic`, stamped `time_ns`, if some client subscribes to `topic`.
    pub fn publish_cdr(&self, topic: &str, ros_type: &str, time_ns: u64, data: &[u8]) -> Result<(), LiveError> {
        if let Some(ch) = self.watched_channel(topic, ros_type)? {
            self.send(&ch, time_ns, data);
        }
        Ok(())
    }

    /// As [`LiveServer::publish`], and kept: a client that subscribes
    /// later gets this message first (a latched topic, as the arena is
    /// over ROS 2).
    pub fn publish_latched<T: WireType>(&self, topic: &str, time_ns: u64, msg: &T) -> Result<(), LiveError> {
        let data =
            kilobot_msgs::cdr::encode(msg).map_err(|source| LiveError::Encode { topic: topic.into(), source })?;
        let ch = self.advertise(topic, T::ROS_TYPE)?;
        self.watchers.latched.lock().unwrap().insert(topic.to_string(), (time_ns, data.clone(), ch));
        self.publish_cdr(topic, T::ROS_TYPE, time_ns, &data)
    }

    /// The server's time (what a client's playback bar shows), in
    /// nanoseconds: sent every [`TIME_EVERY`] of wall-clock time, and at
    /// once if `force`. The steady beat also bounds how long a client that
    /// stopped reading stays: its control queue fills within
    /// `backlog x TIME_EVERY`, and the SDK disconnects it.
    pub fn set_time(&self, time_ns: u64, force: bool) {
        self.time.store(time_ns, Ordering::Relaxed);
        if force && let Some(h) = self.handle.lock().unwrap().as_ref() {
            h.broadcast_time(time_ns);
        }
    }

    /// Tells every client where playback stands (a recording's player).
    pub fn playback_state(&self, state: PlaybackState) {
        if let Some(h) = self.handle.lock().unwrap().as_ref() {
            h.broadcast_playback_state(state);
        }
    }

    /// A status line every client shows (what `/rosout` carries over ROS 2).
    pub fn status(&self, level: StatusLevel, text: impl Into<String>) {
        if let Some(h) = self.handle.lock().unwrap().as_ref() {
            h.publish_status(Status::new(level, text));
        }
    }

    /// How many clients are connected now.
    pub fn clients(&self) -> u64 {
        self.watchers.clients.load(Ordering::Relaxed)
    }

    /// Data messages dropped so far because a client's queue was full
    /// (every client together), and clients disconnected because they
    /// stopped reading.
    pub fn losses(&self) -> (u64, u64) {
        match self.handle.lock().unwrap().as_ref() {
            Some(h) => (h.dropped_messages(), h.stalled_clients()),
            None => (0, 0),
        }
    }

    /// Messages handed to the SDK so far (for topics some client subscribes to).
    pub fn published(&self) -> u64 {
        self.published.load(Ordering::Relaxed)
    }

    /// Whether some client is subscribed to `topic` now.
    pub fn is_watched(&self, topic: &str) -> bool {
        self.watchers.subscribed.lock().unwrap().get(topic).is_some_and(|&n| n > 0)
    }

    /// Waits until a client subscribes to `topic`, or `stop()` says to give
    /// up (checked every `poll`); returns whether one did.
    pub fn wait_for_subscriber(&self, topic: &str, poll: Duration, stop: impl Fn() -> bool) -> bool {
        let mut subscribed = self.watchers.subscribed.lock().unwrap();
        loop {
            if subscribed.get(topic).is_some_and(|&n| n > 0) {
                return true;
            }
            if stop() {
                return false;
            }
            subscribed = self.watchers.changed.wait_timeout(subscribed, poll).unwrap().0;
        }
    }
}

/// How long a stopping server waits for its clients to close: a
/// connection that never finished its handshake, or a client that does not
/// read, would otherwise hold it for good.
pub const CLOSE_WAIT: Duration = Duration::from_secs(2);

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stopping.store(true, Ordering::Relaxed);
        if let Some(clock) = self.clock.take() {
            let _ = clock.join();
        }
        if let Some(h) = self.handle.lock().unwrap().take() {
            let closing = h.stop();
            // Dropping the handle when the wait times out aborts what is left.
            let _ = self.runtime.block_on(async { tokio::time::timeout(CLOSE_WAIT, closing.wait()).await });
        }
    }
}

/// The server `args` ask for, named `name`, with `cfg` in its parameter
/// panel (as config.yaml spells it); None without --foxglove. Say its URL
/// ([`LiveServer::announce`]) once its channels are advertised.
pub fn serve(
    args: &crate::ServeArgs,
    name: &str,
    cfg: &kilobot_evolve::ExperimentConfig,
) -> Result<Option<Arc<LiveServer>>, LiveError> {
    let Some(addr) = args.foxglove else { return Ok(None) };
    let params = kilobot_ros::introspect::flatten("", cfg, "the run's config, as config.yaml spells it");
    let backlog = args.foxglove_backlog.map_or_else(|| backlog_for(cfg.sim.robots.count), |n| n as usize);
    let options = Options { params: params_of(&params), playback: None, backlog };
    Ok(Some(Arc::new(LiveServer::start(addr, name, options)?)))
}

/// Our parameters in the Foxglove client's form: `ros2 param get`'s
/// values (from [`kilobot_ros::introspect`]) as the panel shows them.
pub fn params_of(params: &[kilobot_ros::introspect::Param]) -> Vec<LiveParam> {
    params.iter().map(|p| (p.name.clone(), convert(&p.value))).collect()
}

fn convert(v: &kilobot_ros::introspect::ParameterValue) -> ParameterValue {
    use ParameterValue as F;
    use kilobot_ros::introspect::ParameterValue as R;
    match v {
        R::NotSet => F::String(String::new()),
        R::Boolean(b) => F::Bool(*b),
        R::Integer(i) => F::Integer(*i),
        R::Double(d) => F::Float64(*d),
        R::String(s) => F::String(s.clone()),
        R::ByteArray(b) => F::Array(b.iter().map(|&x| F::Integer(x as i64)).collect()),
        R::BooleanArray(b) => F::Array(b.iter().map(|&x| F::Bool(x)).collect()),
        R::IntegerArray(b) => F::Array(b.iter().map(|&x| F::Integer(x)).collect()),
        R::DoubleArray(b) => F::Array(b.iter().map(|&x| F::Float64(x)).collect()),
        R::StringArray(b) => F::Array(b.iter().map(|x| F::String(x.clone())).collect()),
    }
}
