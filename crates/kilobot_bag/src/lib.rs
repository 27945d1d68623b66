//! Writing rosbag2 bags: `DIR/bag/metadata.yaml` (version 9) and
//! `DIR/bag/bag_0.mcap` (profile `ros2`, `ros2msg` schemas with their
//! dependencies appended as rosbag2 does, `cdr` messages, zstd chunks), so
//! that `ros2 bag`, Foxglove, rosbags and the mcap readers open them.

mod mode;

pub use mode::{RecordMode, RecordModeError};

use kilobot_msgs::WireType;
use kilobot_msgs::cdr::CdrError;
use kilobot_msgs::definitions::ros2msg_schema;
use kilobot_msgs::topics::Topic;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

/// The ROS 2 distribution whose layouts our wire types follow.
pub const ROS_DISTRO: &str = "jazzy";

/// What went wrong writing or reading a bag.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("{}: not a readable MCAP file ({source}); it may have been cut short", path.display())]
    NotMcap { path: PathBuf, source: mcap::McapError },
    #[error("{}: no summary section; the recording was cut short", .0.display())]
    NoSummary(PathBuf),
    #[error("{}: no statistics record", .0.display())]
    NoStatistics(PathBuf),
    #[error("reading the bag: {0}")]
    Records(#[source] mcap::McapError),
    #[error("writing the bag: {0}")]
    Mcap(#[source] mcap::McapError),
    #[error("writing the bag: {0}")]
    Io(#[from] io::Error),
    #[error("no ros2msg definition of {0}")]
    NoDefinition(String),
    #[error(transparent)]
    Cdr(#[from] CdrError),
    #[error("{}: chunk {index} (messages from {start_ns} ns) is damaged: {why}", path.display())]
    BadChunk { path: PathBuf, index: usize, start_ns: u64, why: String },
    #[error("{}: no readable record at all: not a bag, or cut short before its first chunk", .0.display())]
    NothingReadable(PathBuf),
}

impl From<mcap::McapError> for BagError {
    /// The MCAP writer's I/O errors as what they are ("No space left on
    /// device"), not as its own words for them.
    fn from(e: mcap::McapError) -> BagError {
        match e {
            mcap::McapError::Io(e) => BagError::Io(e),
            other => BagError::Mcap(other),
        }
    }
}

struct Channel {
    /// Its MCAP channel, added to the file with its first message (so that
    /// a channel taken early changes nothing in the file).
    id: Option<u16>,
    topic: String,
    ros_type: String,
    count: u64,
}

/// A topic of an open [`Bag`] whose messages are `T`s: what
/// [`Bag::channel`] gives and [`Bag::write_to`] writes on, with no lookup
/// of the topic's name per message.
pub struct BagChannel<T> {
    /// The channel's place in [`Bag`]'s `slots`.
    slot: usize,
    message: std::marker::PhantomData<fn(&T)>,
}

// Copy whatever `T` is (a derive would ask `T: Copy`).
impl<T> Clone for BagChannel<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for BagChannel<T> {}

/// Chunk size for a bag of `topics` topics: 1 MiB, or 512 bytes per topic
/// when that is more (at most 8 MiB). The writer keeps, for every chunk
/// until the end, an index entry per topic in it; with 15 000 per-robot
/// topics (5000 robots) and 1 MiB chunks those entries took 165 MB of
/// memory for a 200-tick generation.
fn chunk_bytes(topics: usize) -> u64 {
    (topics as u64 * 512).clamp(1 << 20, 8 << 20)
}

/// The zstd level of every chunk: -3, the MCAP C++ library's
/// `CompressionLevel::Fast` (its `Default`, 1, is what rosbag2 writes
/// unless told otherwise). On our traffic it compresses about a third
/// faster than 1 for a bag about 6% larger (BENCHMARKS.md, "The main
/// job"); any zstd reader reads either.
const ZSTD_LEVEL: i32 = -3;

/// A writer that knows its position: asking it costs no system call. The
/// MCAP writer asks for it once per message index, one per topic and
/// chunk, which through a `BufWriter<File>` is a flush and an `lseek`
/// each (15 000 of each per chunk at 5000 robots).
struct Positioned<W> {
    inner: W,
    position: u64,
}

impl<W: io::Write> io::Write for Positioned<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.position += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl<W: io::Seek> io::Seek for Positioned<W> {
    fn seek(&mut self, to: io::SeekFrom) -> io::Result<u64> {
        self.position = self.inner.seek(to)?;
        Ok(self.position)
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.position)
    }
}

/// An open bag. Write messages with [`Bag::write`], then [`Bag::finish`].
pub struct Bag {
    dir: PathBuf,
    writer: mcap::Writer<Positioned<BufWriter<File>>>,
    schemas: BTreeMap<String, u16>,
    /// Each topic's place in `slots`, by name (sorted, as `metadata.yaml` lists them).
    channels: BTreeMap<String, usize>,
    slots: Vec<Channel>,
    /// The CDR of the message being written.
    encoded: Vec<u8>,
    sequence: u32,
    first_ns: Option<u64>,
    last_ns: u64,
}

impl Bag {
    /// Creates `dir` (the bag folder, e.g. `results/exp1a/bag`) and its MCAP
    /// file; `config_yaml` goes into the file as metadata `kilobots_config`.
    /// `topics` is about how many topics the bag will hold: it sizes the chunks.
    pub fn create(dir: &Path, config_yaml: &str, topics: usize) -> Result<Bag, BagError> {
        release_free_memory();
        std::fs::create_dir_all(dir)?;
        let file = Positioned { inner: BufWriter::new(File::create(dir.join("bag_0.mcap"))?), position: 0 };
        let opts = mcap::WriteOptions::new()
            .profile("ros2")
            .library("kilobots")
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(ZSTD_LEVEL as u32)
            .chunk_size(Some(chunk_bytes(topics)))
            // No zstd worker threads: they held 10 MB more resident memory at
            // 15 000 topics, for no gain in wall time (BENCHMARKS.md, "Fixed cost and memory at 5000 robots").
            .compression_threads(0);
        let mut writer = opts.create(file)?;
        let metadata = mcap::records::Metadata {
            name: "kilobots_config".into(),
            metadata: BTreeMap::from([("config.yaml".to_string(), config_yaml.to_string())]),
        };
        writer.write_metadata(&metadata)?;
        Ok(Bag {
            dir: dir.to_path_buf(),
            writer,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            slots: Vec::new(),
            encoded: Vec::new(),
            sequence: 0,
            first_ns: None,
            last_ns: 0,
        })
    }

    /// The slot of `topic`.
    fn slot(&mut self, topic: &str, ros_type: &str) -> usize {
        if let Some(&slot) = self.channels.get(topic) {
            return slot;
        }
        self.slots.push(Channel { id: None, topic: topic.to_string(), ros_type: ros_type.to_string(), count: 0 });
        self.channels.insert(topic.to_string(), self.slots.len() - 1);
        self.slots.len() - 1
    }

    /// The MCAP channel of `slot`, its schema and channel records written
    /// into the file when its first message is.
    fn mcap_channel(&mut self, slot: usize) -> Result<u16, BagError> {
        if let Some(id) = self.slots[slot].id {
            return Ok(id);
        }
        let (topic, ros_type) = (self.slots[slot].topic.clone(), self.slots[slot].ros_type.clone());
        let (topic, ros_type) = (topic.as_str(), ros_type.as_str());
        let schema = match self.schemas.get(ros_type) {
            Some(&id) => id,
            None => {
                let text = ros2msg_schema(ros_type).ok_or_else(|| BagError::NoDefinition(ros_type.to_string()))?;
                let id = self.writer.add_schema(ros_type, "ros2msg", text.as_bytes())?;
                self.schemas.insert(ros_type.to_string(), id);
                id
            }
        };
        // As rosbag2 writes a channel: its offered QoS (where the topic table
        // knows the topic) and its type's RIHS01 hash.
        let hash = kilobot_msgs::type_hash::rihs01(ros_type).unwrap_or_default();
        let mut metadata = BTreeMap::from([("topic_type_hash".to_string(), hash)]);
        if let Some(t) = Topic::parse(topic) {
            metadata.insert("offered_qos_profiles".to_string(), t.delivery().rosbag2_qos_yaml());
        }
        let id = self.writer.add_channel(schema, topic, "cdr", &metadata)?;
        self.slots[slot].id = Some(id);
        Ok(id)
    }

    /// The channel of `topic` for messages of type `T` (in the file from
    /// its first message on). Writing many messages on a few topics, take
    /// each topic's channel once and [`Bag::write_to`] it.
    pub fn channel<T: WireType>(&mut self, topic: &str) -> BagChannel<T> {
        BagChannel { slot: self.slot(topic, T::ROS_TYPE), message: std::marker::PhantomData }
    }

    /// Writes `msg` on `topic` at `time_ns`, under its own ROS type.
    pub fn write<T: WireType>(&mut self, topic: &str, time_ns: u64, msg: &T) -> Result<(), BagError> {
        let channel = self.channel::<T>(topic);
        self.write_to(channel, time_ns, msg)
    }

    /// Writes `msg` at `time_ns` on a channel of this bag.
    pub fn write_to<T: WireType>(&mut self, channel: BagChannel<T>, time_ns: u64, msg: &T) -> Result<(), BagError> {
        let mut data = std::mem::take(&mut self.encoded);
        let written = kilobot_msgs::cdr::encode_into(msg, &mut data)
            .map_err(BagError::from)
            .and_then(|()| self.write_slot(channel.slot, time_ns, &data));
        self.encoded = data;
        written
    }

    /// Writes an already serialised message (CDR with its 4-byte header) of
    /// ROS type `ros_type` (`pkg/msg/Type`).
    pub fn write_cdr(&mut self, topic: &str, ros_type: &str, time_ns: u64, data: &[u8]) -> Result<(), BagError> {
        let slot = self.slot(topic, ros_type);
        self.write_slot(slot, time_ns, data)
    }

    fn write_slot(&mut self, slot: usize, time_ns: u64, data: &[u8]) -> Result<(), BagError> {
        let channel_id = self.mcap_channel(slot)?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer.write_to_known_channel(&header, data)?;
        self.sequence = self.sequence.wrapping_add(1);
        self.first_ns = Some(self.first_ns.map_or(time_ns, |f| f.min(time_ns)));
        self.last_ns = self.last_ns.max(time_ns);
        self.slots[slot].count += 1;
        Ok(())
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.slots.iter().map(|c| c.count).sum()
    }

    /// Writes the MCAP summary and `metadata.yaml`.
    pub fn finish(mut self) -> Result<(), BagError> {
        release_free_memory();
        // As rosbag2's MCAP storage does, so that the file alone says what `ros2 bag info` says.
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([
                ("serialized_metadata".to_string(), self.metadata_yaml()),
                ("ROS_DISTRO".to_string(), ROS_DISTRO.to_string()),
            ]),
        };
        self.writer.write_metadata(&record)?;
        drop(record);
        self.writer.finish()?;
        // metadata.yaml last, once the bag is whole; the text made again
        // rather than kept: at 15 000 topics it is 11 MB, and holding a copy
        // of it through the summary was the run's peak memory.
        Ok(std::fs::write(self.dir.join("metadata.yaml"), self.metadata_yaml())?)
    }

    /// `metadata.yaml` (rosbag2 version 9) of what was written.
    fn metadata_yaml(&self) -> String {
        let start = self.first_ns.unwrap_or(0);
        let mut y = String::new();
        y.push_str("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n");
        y.push_str(&format!("  duration:\n    nanoseconds: {}\n", self.last_ns.saturating_sub(start)));
        y.push_str(&format!("  starting_time:\n    nanoseconds_since_epoch: {start}\n"));
        y.push_str(&format!("  message_count: {}\n  topics_with_message_count:\n", self.message_count()));
        // The topics with messages: those the file has channels for.
        for c in self.channels.values().map(|&slot| &self.slots[slot]).filter(|c| c.id.is_some()) {
            let topic = &c.topic;
            let qos = match Topic::parse(topic) {
                Some(t) => t.delivery().rosbag2_qos_yaml(),
                None => "[]".to_string(),
            };
            let hash = kilobot_msgs::type_hash::rihs01(&c.ros_type).unwrap_or_else(|| "\"\"".into());
            // One line a topic, in flow style like the QoS (the same data for a YAML reader).
            y.push_str(&format!(
                "    - {{topic_metadata: {{name: {topic}, type: {}, serialization_format: cdr, offered_qos_profiles: {qos}, type_description_hash: {hash}}}, message_count: {}}}\n",
                c.ros_type, c.count
            ));
        }
        y.push_str("  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - bag_0.mcap\n  files:\n    - path: bag_0.mcap\n");
        y.push_str(&format!(
            "      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {}\n      message_count: {}\n",
            self.last_ns.saturating_sub(start),
            self.message_count()
        ));
        y.push_str(&format!("  custom_data: {{}}\n  ros_distro: {ROS_DISTRO}\n"));
        // Grown by doubling, it held up to twice its length (16 MB for 11 MB at 15 000 topics).
        y.shrink_to_fit();
        y
    }
}

/// Hands the memory the run freed back to the system: when the bag is
/// created (the evolution's worker threads freed theirs in arenas the
/// recording does not reuse: rapier2d at 5000 robots peaked at 122 MB, 103
/// MB with this) and before the bag's end makes its copies of
/// `metadata.yaml` (three at once, inside the MCAP writer, 8 MB each at
/// 15 000 topics: 103 MB with a 67 MB heap, kinematic). BENCHMARKS.md,
/// "Fixed cost and memory at 5000 robots". A bag written beside the run calls it before
/// each trial it writes, for the memory the finished trials freed.
pub fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages of the allocator's arenas to the kernel.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// What `kilobots inspect` shows of a bag.
#[derive(Clone, Debug, PartialEq)]
pub struct BagInfo {
    /// (topic, ROS type, message count), sorted by topic.
    pub topics: Vec<(String, String, u64)>,
    pub message_count: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// The resolved config stored in the bag, if any.
    pub config: Option<String>,
}

/// Reads a bag's summary (a bag folder with `bag_0.mcap`, or an `.mcap`
/// file), after checking every chunk: it decompresses and its CRC matches.
pub fn inspect(path: &Path) -> Result<BagInfo, BagError> {
    let (file, bytes) = read_mcap(path)?;
    inspect_bytes(&file, &bytes)
}

/// [`inspect`] of a bag's MCAP file already in memory; `file` names it in errors.
pub fn inspect_bytes(file: &Path, bytes: &[u8]) -> Result<BagInfo, BagError> {
    verify_chunks(file, bytes)?;
    summary_of(file, bytes)
}

/// Every chunk of the file decompresses to its recorded size and CRC, its
/// records parse, and the message indexes after it point inside it, one
/// entry per message.
fn verify_chunks(file: &Path, bytes: &[u8]) -> Result<(), BagError> {
    use mcap::records::Record;
    struct Open {
        index: usize,
        start_ns: u64,
        end_ns: u64,
        size: u64,
        messages: u64,
        indexed: u64,
    }
    let damaged =
        |c: &Open, why: String| BagError::BadChunk { path: file.into(), index: c.index, start_ns: c.start_ns, why };
    let close = |c: &Open| match c.indexed == c.messages {
        true => Ok(()),
        false => Err(damaged(c, format!("{} messages, its indexes list {}", c.messages, c.indexed))),
    };
    let reader =
        mcap::read::LinearReader::new(bytes).map_err(|source| BagError::NotMcap { path: file.into(), source })?;
    let mut open: Option<Open> = None;
    let mut chunks = 0;
    for record in reader {
        let record = record.map_err(|source| BagError::NotMcap { path: file.into(), source })?;
        match record {
            Record::Chunk { header, data } => {
                if let Some(c) = open.take() {
                    close(&c)?;
                }
                let mut c = Open {
                    index: chunks,
                    start_ns: header.message_start_time,
                    end_ns: header.message_end_time,
                    size: header.uncompressed_size,
                    messages: 0,
                    indexed: 0,
                };
                chunks += 1;
                let raw = chunk_records(&header.compression, &data, header.uncompressed_size)
                    .map_err(|why| damaged(&c, why))?;
                let crc = crc32fast::hash(&raw);
                if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
                    return Err(damaged(&c, format!("CRC {crc:08x}, the header says {:08x}", header.uncompressed_crc)));
                }
                let records =
                    mcap::read::ChunkReader::new(header.clone(), &data).map_err(|e| damaged(&c, e.to_string()))?;
                for r in records {
                    if let Record::Message { .. } = r.map_err(|e| damaged(&c, e.to_string()))? {
                        c.messages += 1;
                    }
                }
                open = Some(c);
            }
            Record::MessageIndex(index) => {
                let Some(c) = open.as_mut() else { continue };
                for e in &index.records {
                    if e.offset >= c.size || e.log_time < c.start_ns || e.log_time > c.end_ns {
                        let why =
                            format!("an index entry (time {}, offset {}) points outside it", e.log_time, e.offset);
                        return Err(damaged(c, why));
                    }
                }
                c.indexed += index.records.len() as u64;
            }
            _ => {
                if let Some(c) = open.take() {
                    close(&c)?;
                }
            }
        }
    }
    if let Some(c) = open.take() {
        close(&c)?;
    }
    Ok(())
}

/// A chunk's records, decompressed without trusting its header: read up
/// to the size the header gives and a byte past it, the memory growing
/// with what really comes out (a damaged or hostile header that claims
/// gigabytes allocates nothing for them), then held to that size.
fn chunk_records(compression: &str, data: &[u8], size: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut raw = Vec::new();
    match compression {
        "" => raw.extend_from_slice(data),
        "zstd" => {
            let decoder =
                zstd::stream::read::Decoder::with_buffer(data).map_err(|e| format!("does not decompress ({e})"))?;
            decoder
                .take(size.saturating_add(1))
                .read_to_end(&mut raw)
                .map_err(|e| format!("does not decompress ({e})"))?;
        }
        other => return Err(format!("unknown compression '{other}'")),
    }
    match raw.len() as u64 == size {
        true => Ok(raw),
        false => Err(format!(
            "{}{} bytes, the header says {size}",
            raw.len(),
            if raw.len() as u64 > size { "+" } else { "" }
        )),
    }
}

/// Whether `records` (a chunk's) are whole records one after another,
/// each (opcode, 8-byte length, body) ending inside them; else where the
/// first that does not starts.
fn records_fit(records: &[u8]) -> Result<(), usize> {
    let mut at = 0;
    while at < records.len() {
        let len = records.get(at + 1..at + 9).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")));
        match len.and_then(|len| usize::try_from(len).ok()).and_then(|len| (at + 9).checked_add(len)) {
            Some(end) if end <= records.len() => at = end,
            _ => return Err(at),
        }
    }
    Ok(())
}

/// The first chunk of an MCAP file whose records are not the size its
/// header gives, do not decompress or are not whole records, as (its
/// index, its first message time, why), and where the records before it
/// end; `None` and the end of the last whole record (of the file, for a
/// whole file) where every chunk is sound. A record cut short (a killed
/// recording) ends the walk there. The MCAP readers size their buffers
/// from chunk headers, so what they read is walked first.
fn first_unsound_chunk(bytes: &[u8]) -> (Option<(usize, u64, String)>, usize) {
    let mut at = mcap::MAGIC.len();
    let mut chunks = 0;
    if bytes.get(..at) != Some(mcap::MAGIC) {
        return (None, 0);
    }
    while let Some(head) = bytes.get(at..at + 9) {
        let op = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        let Some(end) =
            usize::try_from(len).ok().and_then(|len| (at + 9).checked_add(len)).filter(|&e| e <= bytes.len())
        else {
            break;
        };
        if op == mcap::records::op::CHUNK {
            let chunk = mcap::read::parse_record(op, &bytes[at + 9..end]);
            let Ok(mcap::records::Record::Chunk { header, data }) = chunk else {
                return (Some((chunks, 0, "its header does not parse".into())), at);
            };
            let records = chunk_records(&header.compression, &data, header.uncompressed_size)
                .and_then(|raw| records_fit(&raw).map_err(|at| format!("a record at {at} runs past the chunk's end")));
            if let Err(why) = records {
                return (Some((chunks, header.message_start_time, why)), at);
            }
            chunks += 1;
        }
        at = end;
    }
    // A whole file ends in the magic again.
    if bytes.get(at..) == Some(mcap::MAGIC) {
        at = bytes.len();
    }
    (None, at)
}

fn summary_of(file: &Path, bytes: &[u8]) -> Result<BagInfo, BagError> {
    let file = file.to_path_buf();
    let summary = mcap::Summary::read(bytes)
        .map_err(|source| BagError::NotMcap { path: file.clone(), source })?
        .ok_or_else(|| BagError::NoSummary(file.clone()))?;
    let stats = summary.stats.clone().ok_or_else(|| BagError::NoStatistics(file.clone()))?;
    let mut topics: Vec<(String, String, u64)> = summary
        .channels
        .values()
        .map(|c| {
            let ty = c.schema.as_ref().map_or(String::new(), |s| s.name.clone());
            (c.topic.clone(), ty, stats.channel_message_counts.get(&c.id).copied().unwrap_or(0))
        })
        .collect();
    topics.sort();
    let config = summary
        .metadata_indexes
        .iter()
        .filter(|m| m.name == "kilobots_config")
        .find_map(|m| mcap::read::metadata(bytes, m).ok())
        .and_then(|m| m.metadata.get("config.yaml").cloned());
    Ok(BagInfo {
        topics,
        message_count: stats.message_count,
        start_ns: stats.message_start_time,
        end_ns: stats.message_end_time,
        config,
    })
}

/// Every message of a bag, per topic in file order, as raw CDR.
pub fn messages_by_topic(path: &Path) -> Result<BTreeMap<String, Vec<Vec<u8>>>, BagError> {
    let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in BagReader::open(path)?.messages()? {
        let m = m?;
        out.entry(m.topic).or_default().push(m.data.to_vec());
    }
    Ok(out)
}

/// The `.mcap` file of a bag folder (or the file itself), and its bytes.
fn read_mcap(path: &Path) -> Result<(PathBuf, Vec<u8>), BagError> {
    let file = if path.is_dir() { path.join("bag_0.mcap") } else { path.to_path_buf() };
    let bytes = std::fs::read(&file).map_err(|source| BagError::Read { path: file.clone(), source })?;
    Ok((file, bytes))
}

/// A bag read into memory, for going through its messages in file order.
pub struct BagReader {
    file: PathBuf,
    bytes: Vec<u8>,
}

/// One recorded message: its topic, log time (sim time, ns) and CDR bytes with their header.
#[derive(Clone, Debug, PartialEq)]
pub struct BagMessage<'a> {
    pub topic: String,
    pub log_time: u64,
    pub data: std::borrow::Cow<'a, [u8]>,
}

impl BagReader {
    /// Reads a bag folder (with `bag_0.mcap`) or an `.mcap` file.
    pub fn open(path: &Path) -> Result<BagReader, BagError> {
        let (file, bytes) = read_mcap(path)?;
        Ok(BagReader { file, bytes })
    }

    /// A bag's MCAP file already in memory; `file` names it in errors.
    pub fn from_bytes(file: PathBuf, bytes: Vec<u8>) -> BagReader {
        BagReader { file, bytes }
    }

    /// Every message, in file order; a damaged chunk anywhere is an error
    /// before the first message.
    pub fn messages(&self) -> Result<impl Iterator<Item = Result<BagMessage<'_>, BagError>>, BagError> {
        let sound = match first_unsound_chunk(&self.bytes) {
            (Some((index, start_ns, why)), _) => {
                return Err(BagError::BadChunk { path: self.file.clone(), index, start_ns, why });
            }
            // A file cut short is read up to its last whole record.
            (None, sound) => &self.bytes[..sound],
        };
        let stream =
            mcap::MessageStream::new(sound).map_err(|source| BagError::NotMcap { path: self.file.clone(), source })?;
        Ok(stream.map(|m| {
            let m = m.map_err(BagError::Records)?;
            Ok(BagMessage { topic: m.channel.topic.clone(), log_time: m.log_time, data: m.data })
        }))
    }
}

/// Reads what a cut-short bag (a killed run) still holds: every message of
/// every complete chunk, without the summary section.
pub fn recover(path: &Path) -> Result<BagInfo, BagError> {
    let (file, bytes) = read_mcap(path)?;
    recover_bytes(&file, &bytes)
}

/// [`recover`] of a bag's MCAP file already in memory; `file` names it in errors.
pub fn recover_bytes(file: &Path, bytes: &[u8]) -> Result<BagInfo, BagError> {
    use mcap::records::Record;
    let file = file.to_path_buf();
    // What can be read: the records up to the first damaged chunk.
    let (_, sound) = first_unsound_chunk(bytes);
    let bytes = &bytes[..sound];
    let reader = mcap::read::ChunkFlattener::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
        .map_err(|source| BagError::NotMcap { path: file.clone(), source })?;
    let mut channels: BTreeMap<u16, (String, u16)> = BTreeMap::new();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let (mut start, mut end, mut config) = (u64::MAX, 0u64, None);
    for record in reader {
        // A cut-short file ends in a partial record: stop there.
        let Ok(record) = record else { break };
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name.clone());
            }
            Record::Channel(c) => {
                channels.insert(c.id, (c.topic.clone(), c.schema_id));
            }
            Record::Message { header, .. } => {
                *counts.entry(header.channel_id).or_default() += 1;
                start = start.min(header.log_time);
                end = end.max(header.log_time);
            }
            Record::Metadata(m) if m.name == "kilobots_config" => config = m.metadata.get("config.yaml").cloned(),
            _ => {}
        }
    }
    let mut topics: Vec<(String, String, u64)> = channels
        .iter()
        .map(|(id, (topic, schema))| {
            (topic.clone(), schemas.get(schema).cloned().unwrap_or_default(), counts.get(id).copied().unwrap_or(0))
        })
        .collect();
    topics.sort();
    let message_count = counts.values().sum();
    if channels.is_empty() && config.is_none() {
        return Err(BagError::NothingReadable(file));
    }
    Ok(BagInfo { topics, message_count, start_ns: if message_count == 0 { 0 } else { start }, end_ns: end, config })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_msgs::LightReading;

    /// Each chunk holds exactly what zstd at [`ZSTD_LEVEL`] makes of the
    /// chunk's records compressed in one piece, and their CRC: writing
    /// message by message (many small writes) changes no byte.
    #[test]
    fn zstd_chunks_hold_what_one_piece_compresses() {
        let dir = tempfile::tempdir().unwrap();
        let mut bag = Bag::create(dir.path(), "seed: 1\n", 10).unwrap();
        let channels: Vec<BagChannel<LightReading>> = (0..10).map(|i| bag.channel(&format!("/kb_{i}/light"))).collect();
        for tick in 0..30_000u64 {
            let light = (tick as f64 * 0.37).sin().abs();
            bag.write_to(channels[tick as usize % 10], tick * 1000, &LightReading { tick, light }).unwrap();
        }
        bag.finish().unwrap();
        let bytes = std::fs::read(dir.path().join("bag_0.mcap")).unwrap();
        let mut chunks = 0;
        for record in mcap::read::LinearReader::new(&bytes).unwrap() {
            if let mcap::records::Record::Chunk { header, data } = record.unwrap() {
                assert_eq!(header.compression, "zstd");
                let raw = zstd::bulk::decompress(&data, header.uncompressed_size as usize).unwrap();
                let one_piece = zstd::bulk::compress(&raw, ZSTD_LEVEL).unwrap();
                assert!(one_piece == *data, "chunk {chunks} is not its records compressed at once");
                assert_eq!(header.uncompressed_crc, crc32fast::hash(&raw), "chunk {chunks}'s CRC");
                chunks += 1;
            }
        }
        assert!(chunks >= 1);
        let info = inspect(dir.path()).unwrap();
        assert_eq!(info.message_count, 30_000);
        assert_eq!(info.topics.len(), 10);
    }

    /// A chunk whose header claims 4 GB of records is damaged, said so by
    /// `inspect` and the reader, and ends what `recover` reads, without
    /// 4 GB being allocated (the fuzzers' limit is 2 GB).
    #[test]
    fn a_chunk_that_claims_more_than_it_holds_is_damaged_not_allocated() {
        let dir = tempfile::tempdir().unwrap();
        let mut bag = Bag::create(dir.path(), "seed: 1\n", 1).unwrap();
        let channel = bag.channel::<LightReading>("/kb_0/light");
        for tick in 0..100u64 {
            bag.write_to(channel, tick, &LightReading { tick, light: 0.5 }).unwrap();
        }
        bag.finish().unwrap();
        let mut bytes = std::fs::read(dir.path().join("bag_0.mcap")).unwrap();
        let chunk = (8..bytes.len()).find(|&i| bytes[i] == mcap::records::op::CHUNK).unwrap();
        // After the opcode and length: start and end times, then the uncompressed size.
        bytes[chunk + 25..chunk + 33].copy_from_slice(&(1u64 << 32).to_le_bytes());
        let name = Path::new("claims.mcap");
        let err = inspect_bytes(name, &bytes).unwrap_err().to_string();
        assert!(err.contains("chunk 0") && err.contains("the header says 4294967296"), "{err}");
        let recovered = recover_bytes(name, &bytes).unwrap();
        assert_eq!(recovered.message_count, 0);
        assert_eq!(recovered.config.as_deref(), Some("seed: 1\n"));
        let reader = BagReader::from_bytes(name.into(), bytes);
        assert!(matches!(reader.messages(), Err(BagError::BadChunk { index: 0, .. })));
    }

    /// A channel taken but never written is not in the file or in metadata.yaml.
    #[test]
    fn a_channel_without_messages_leaves_no_trace() {
        let dir = tempfile::tempdir().unwrap();
        let mut bag = Bag::create(dir.path(), "", 2).unwrap();
        let unused: BagChannel<LightReading> = bag.channel("/unused");
        let used = bag.channel("/used");
        bag.write_to(used, 5, &LightReading { tick: 1, light: 0.5 }).unwrap();
        let _ = unused;
        bag.finish().unwrap();
        let info = inspect(dir.path()).unwrap();
        assert_eq!(info.topics, [("/used".to_string(), LightReading::ROS_TYPE.to_string(), 1)]);
        let yaml = std::fs::read_to_string(dir.path().join("metadata.yaml")).unwrap();
        assert!(yaml.contains("/used") && !yaml.contains("/unused"), "{yaml}");
    }
}
