//! `kilobots replay BAG --foxglove`: a bag played to Foxglove as a player
//! plays it. Every message goes out on its topic, in the bag's order, with
//! its recorded log time, which is also the server's time; the client's
//! playback bar plays, pauses, changes the speed and seeks.

use crate::server::{LiveError, LiveServer, Options, PlaybackControl};
use foxglove::websocket::{PlaybackCommand, PlaybackControlRequest, PlaybackState, PlaybackStatus, StatusLevel};
use kilobot_bag::{BagError, BagReader};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Why a bag could not be played.
#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error(transparent)]
    Live(#[from] LiveError),
}

/// How a bag is played.
#[derive(Clone, Debug)]
pub struct PlayOptions {
    /// Recorded seconds per wall-clock second (0: as fast as it goes),
    /// times the client's speed control.
    pub rate: f64,
    /// Start paused, until a client presses play.
    pub paused: bool,
    /// Once the bag has played: keep serving (a client may seek back)
    /// until `stop` says so, rather than return at once.
    pub linger: bool,
}

/// Where playback stands, shared by the player and the playback bar.
struct Control {
    playing: bool,
    /// The client's speed control (1 at the start): it multiplies `--rate`.
    speed: f64,
    /// A seek asked for and not yet done.
    seek: Option<u64>,
    /// The log time of the last message sent.
    now: u64,
    ended: bool,
    request: Option<String>,
}

type Shared = Arc<(Mutex<Control>, Condvar)>;

fn state(c: &Control, did_seek: bool) -> PlaybackState {
    PlaybackState {
        status: match (c.ended, c.playing) {
            (true, _) => PlaybackStatus::Ended,
            (false, true) => PlaybackStatus::Playing,
            (false, false) => PlaybackStatus::Paused,
        },
        current_time: c.now,
        playback_speed: c.speed as f32,
        did_seek,
        request_id: c.request.clone(),
    }
}

fn control_of(shared: Shared) -> PlaybackControl {
    Arc::new(move |r: &PlaybackControlRequest| {
        let (lock, changed) = &*shared;
        let mut c = lock.lock().unwrap();
        c.playing = r.playback_command == PlaybackCommand::Play;
        if r.playback_speed.is_finite() && r.playback_speed > 0.0 {
            c.speed = r.playback_speed as f64;
        }
        if let Some(t) = r.seek_time {
            c.seek = Some(t);
            c.now = t;
            c.ended = false;
        }
        c.request = Some(r.request_id.clone());
        changed.notify_all();
        state(&c, r.seek_time.is_some())
    })
}

/// Serves `bag` on `addr` and plays it as `opts` asks; `stop` (checked
/// often) ends it. Returns the server's address through `started` once it
/// listens, and how many messages went out.
pub fn play_bag(
    bag: &Path,
    addr: SocketAddr,
    opts: &PlayOptions,
    started: impl FnOnce(&LiveServer),
    stop: impl Fn() -> bool,
) -> Result<u64, PlayError> {
    let reader = BagReader::open(bag)?;
    let info = kilobot_bag::inspect(bag)?;
    let shared: Shared = Arc::new((
        Mutex::new(Control {
            playing: !opts.paused,
            speed: 1.0,
            seek: None,
            now: info.start_ns,
            ended: false,
            request: None,
        }),
        Condvar::new(),
    ));
    let options = Options {
        params: Vec::new(),
        playback: Some((info.start_ns, info.end_ns.max(info.start_ns), control_of(shared.clone()))),
        backlog: (8 * info.topics.len()).max(crate::server::BACKLOG),
    };
    let server = LiveServer::start(addr, "kilobots replay", options)?;
    let types: BTreeMap<&str, &str> = info.topics.iter().map(|(t, ty, _)| (t.as_str(), ty.as_str())).collect();
    for (topic, ty) in &types {
        server.advertise(topic, ty)?;
    }
    started(&server);
    let as_fast = opts.rate == 0.0;
    let (lock, changed) = &*shared;
    // A seek the client asked for, taken once.
    let take_seek = || lock.lock().unwrap().seek.take();
    let mut sent = 0u64;
    let mut from = info.start_ns;
    'play: loop {
        server.set_time(from, true);
        // (wall clock, log time) of the last time the pace was set.
        let mut anchor: Option<(Instant, u64)> = None;
        for m in reader.messages()? {
            let m = m?;
            if m.log_time < from {
                continue;
            }
            loop {
                if stop() {
                    break 'play;
                }
                if let Some(t) = take_seek() {
                    from = t;
                    continue 'play;
                }
                let c = lock.lock().unwrap();
                if !c.playing {
                    anchor = None;
                    let _ = changed.wait_timeout(c, Duration::from_millis(100)).unwrap();
                    continue;
                }
                if as_fast {
                    break;
                }
                let speed = c.speed * opts.rate;
                drop(c);
                let (wall, log) = *anchor.get_or_insert((Instant::now(), m.log_time));
                let due = Duration::from_secs_f64(m.log_time.saturating_sub(log) as f64 / 1e9 / speed);
                let Some(wait) = due.checked_sub(wall.elapsed()) else { break };
                // Short sleeps, so that a pause, a seek or a new speed is heard at once.
                let mut c = lock.lock().unwrap();
                let before = (c.playing, c.speed);
                c = changed.wait_timeout(c, wait.min(Duration::from_millis(50))).unwrap().0;
                if (c.playing, c.speed) != before {
                    anchor = None;
                }
            }
            server.set_time(m.log_time, false);
            server.publish_cdr(&m.topic, types.get(m.topic.as_str()).copied().unwrap_or(""), m.log_time, &m.data)?;
            lock.lock().unwrap().now = m.log_time;
            sent += 1;
        }
        server.set_time(lock.lock().unwrap().now, true);
        let mut c = lock.lock().unwrap();
        c.ended = true;
        c.playing = false;
        server.playback_state(state(&c, false));
        drop(c);
        server.status(StatusLevel::Info, format!("played {sent} messages of {}", bag.display()));
        if !opts.linger {
            break;
        }
        // Ended: wait for a seek (back into the bag) or the stop.
        loop {
            if stop() {
                break 'play;
            }
            if let Some(t) = take_seek() {
                from = t;
                continue 'play;
            }
            let _ = changed.wait_timeout(lock.lock().unwrap(), Duration::from_millis(100)).unwrap();
        }
    }
    // Give clients a moment to read the last messages before the server goes.
    std::thread::sleep(Duration::from_millis(300));
    Ok(sent)
}
