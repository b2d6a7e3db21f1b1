//! rosbag2 MCAP files: streamed record by record in bounded memory (a bag is never read
//! whole), as a bare `.mcap` or a rosbag2 directory (`metadata.yaml` and its `.mcap`
//! files in order); and written, with schemas and channels, for the simulator's runs.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{MessageHeader, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::schema::{Schema, Value};

/// The longest record (a chunk, a message) tscx reads: 256 MiB.
pub const MAX_RECORD: usize = 256 << 20;

/// A bag that cannot be read, naming the file and where.
#[derive(Debug, Clone, PartialEq)]
pub struct BagError {
    /// The file at fault.
    pub file: String,
    /// What is wrong, and where in the file.
    pub message: String,
}

impl std::fmt::Display for BagError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file, self.message)
    }
}

impl std::error::Error for BagError {}

/// A channel's topic and how its messages are to be read.
#[derive(Debug, Clone)]
pub struct Channel {
    /// The channel's topic.
    pub topic: String,
    /// The schema's type name, e.g. `nav_msgs/msg/Odometry`.
    pub type_name: String,
    /// `Ok` when the messages are CDR with a `ros2msg` schema; otherwise why not.
    pub schema: Result<Arc<Schema>, String>,
}

/// One message as stored.
#[derive(Debug, Clone)]
pub struct Message {
    /// The channel it was recorded on.
    pub channel: u16,
    /// Nanoseconds (the bag's receive time).
    pub log_time: u64,
    /// The CDR payload.
    pub data: Vec<u8>,
}

/// The `.mcap` files of a bag, in order.
pub fn files(path: &Path) -> Result<Vec<PathBuf>, BagError> {
    let err = |m: String| BagError {
        file: path.display().to_string(),
        message: m,
    };
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let meta = path.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta).map_err(|e| {
        err(format!(
            "a rosbag2 directory holds metadata.yaml, and this one cannot be read: {e}"
        ))
    })?;
    if let Some(id) = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("storage_identifier:"))
        .map(str::trim)
    {
        if id != "mcap" {
            return Err(err(format!(
                "the bag is stored as `{id}`; tscx reads MCAP (convert it: `ros2 bag convert -i {} -o out.yaml` with `storage_id: mcap`)",
                path.display()
            )));
        }
    }
    // relative_file_paths:\n  - name_0.mcap\n  - name_1.mcap
    let mut out = Vec::new();
    let mut in_list = false;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("relative_file_paths:") {
            in_list = true;
            continue;
        }
        if in_list {
            match t.strip_prefix("- ") {
                Some(f) => out.push(path.join(f.trim().trim_matches('"').trim_matches('\''))),
                None => in_list = false,
            }
        }
    }
    if out.is_empty() {
        // No list: every .mcap file, ordered by the split index rosbag2 appends.
        let mut found: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| err(e.to_string()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        let index = |p: &PathBuf| {
            p.file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.rsplit('_').next())
                .and_then(|n| n.parse::<u64>().ok())
                .unwrap_or(0)
        };
        found.sort_by_key(|p| (index(p), p.clone()));
        out = found;
    }
    if out.is_empty() {
        return Err(err("the rosbag2 directory lists no .mcap file".into()));
    }
    Ok(out)
}

/// Reads the messages of one or more `.mcap` files in order, in bounded memory.
pub struct BagReader {
    files: Vec<PathBuf>,
    current: Option<(String, File, LinearReader)>,
    /// The channels seen so far in the current file, by id.
    pub channels: HashMap<u16, Channel>,
    schemas: HashMap<u16, (String, Result<Arc<Schema>, String>)>,
    /// `tscx.names` metadata: array element id → object id.
    pub names: BTreeMap<String, String>,
    /// Bytes read so far from the current file, for error positions.
    offset: u64,
    /// The byte range of the last read: the record the reader was given.
    last_read: (u64, u64),
    /// Counts the changes of `channels`: what a channel id means holds while it stays.
    generation: u64,
}

impl BagReader {
    /// Changes whenever `channels` does (a channel record, the next file).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Open a bag: a `.mcap` file, or a rosbag2 directory of them.
    pub fn open(path: &Path) -> Result<BagReader, BagError> {
        let mut files = files(path)?;
        files.reverse();
        let mut r = BagReader {
            files,
            current: None,
            channels: HashMap::new(),
            schemas: HashMap::new(),
            names: BTreeMap::new(),
            offset: 0,
            last_read: (0, 0),
            generation: 0,
        };
        r.next_file()?;
        Ok(r)
    }

    fn next_file(&mut self) -> Result<bool, BagError> {
        let Some(p) = self.files.pop() else {
            self.current = None;
            return Ok(false);
        };
        let name = p.display().to_string();
        let f = File::open(&p).map_err(|e| BagError {
            file: name.clone(),
            message: format!("cannot open: {e}"),
        })?;
        // Channel and schema ids are per file.
        self.channels.clear();
        self.generation += 1;
        self.schemas.clear();
        self.offset = 0;
        self.last_read = (0, 0);
        // A damaged length field must not make the reader allocate without bound; a damaged
        // chunk is refused before any of its messages is read, so that every message given
        // comes from an intact chunk (CRCs of 0 mean the writer did not compute them).
        let options = LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true);
        self.current = Some((name, f, LinearReader::new_with_options(options)));
        Ok(true)
    }

    /// The next message of any channel, or `None` at the end of the last file.
    pub fn next_message(&mut self) -> Result<Option<Message>, BagError> {
        let mut data = Vec::new();
        Ok(self
            .next_message_into(&mut data)?
            .map(|(channel, log_time)| Message {
                channel,
                log_time,
                data,
            }))
    }

    /// The same into a buffer that is reused: the message's channel and log time, its
    /// payload in `buf`.
    pub fn next_message_into(&mut self, buf: &mut Vec<u8>) -> Result<Option<(u16, u64)>, BagError> {
        buf.clear();
        self.append_next_message(buf)
    }

    /// The same, the payload appended to `buf`.
    fn append_next_message(&mut self, buf: &mut Vec<u8>) -> Result<Option<(u16, u64)>, BagError> {
        loop {
            let Some((name, file, reader)) = &mut self.current else {
                return Ok(None);
            };
            let (from, to) = self.last_read;
            let err = |m: String, _at: u64| BagError {
                file: name.clone(),
                message: format!("{m} (in bytes {from}..{to})"),
            };
            let Some(event) = reader.next_event() else {
                if !self.next_file()? {
                    return Ok(None);
                }
                continue;
            };
            match event.map_err(|e| err(format!("not a readable MCAP file: {e}"), self.offset))? {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = reader.insert(need);
                    let n = file
                        .read(buf)
                        .map_err(|e| err(format!("read error: {e}"), self.offset))?;
                    reader.notify_read(n);
                    // The reader asks for a whole record at a time: the bytes of the last
                    // request are where an error it then finds lies.
                    self.last_read = (self.offset, self.offset + n as u64);
                    self.offset += n as u64;
                }
                LinearReadEvent::Record { opcode, data } => {
                    // Messages are most records: their 22-byte header (channel, sequence,
                    // log time, publish time) is read here rather than through the
                    // general record parser.
                    if opcode == mcap::records::op::MESSAGE {
                        let Some(head) = data.get(..22) else {
                            return Err(err(
                                format!(
                                    "a damaged record: a message record of {} bytes",
                                    data.len()
                                ),
                                self.offset,
                            ));
                        };
                        let channel = u16::from_le_bytes([head[0], head[1]]);
                        let mut t = [0u8; 8];
                        t.copy_from_slice(&head[6..14]);
                        buf.extend_from_slice(&data[22..]);
                        return Ok(Some((channel, u64::from_le_bytes(t))));
                    }
                    let record = mcap::parse_record(opcode, data)
                        .map_err(|e| err(format!("a damaged record: {e}"), self.offset))?;
                    match record {
                        Record::Schema { header, data } => {
                            let schema = if header.encoding == "ros2msg" {
                                match std::str::from_utf8(&data) {
                                    Ok(text) => Schema::parse(&header.name, text)
                                        .map(Arc::new)
                                        .map_err(|e| e.to_string()),
                                    Err(_) => Err("the schema text is not UTF-8".into()),
                                }
                            } else {
                                Err(format!(
                                    "schema encoding `{}` (tscx reads ROS 2 `ros2msg` schemas)",
                                    header.encoding
                                ))
                            };
                            self.schemas.insert(header.id, (header.name, schema));
                        }
                        Record::Channel(c) => {
                            let (type_name, schema) = match self.schemas.get(&c.schema_id) {
                                Some((n, s)) => (n.clone(), s.clone()),
                                None => {
                                    (String::new(), Err("the channel has no schema".to_string()))
                                }
                            };
                            let schema = if c.message_encoding == "cdr" {
                                schema
                            } else {
                                Err(format!(
                                    "message encoding `{}` (tscx reads ROS 2 CDR)",
                                    c.message_encoding
                                ))
                            };
                            self.generation += 1;
                            self.channels.insert(
                                c.id,
                                Channel {
                                    topic: c.topic,
                                    type_name,
                                    schema,
                                },
                            );
                        }
                        Record::Message { header, data } => {
                            buf.extend_from_slice(&data);
                            return Ok(Some((header.channel_id, header.log_time)));
                        }
                        Record::Metadata(m) if m.name == "tscx.names" => {
                            self.names.extend(m.metadata);
                        }
                        _ => {}
                    }
                }
            }
        }
    }
}

/// Writes a bag: one channel per topic, CDR messages, `ros2msg` schemas with their
/// dependencies, zstd-compressed chunks as `ros2 bag record --storage mcap` writes them.
pub struct BagWriter {
    inner: mcap::Writer<BufWriter<File>>,
    channels: HashMap<String, (u16, Arc<Schema>)>,
    file: String,
}

impl BagWriter {
    /// Create a bag file at `path`.
    pub fn create(path: &Path) -> Result<BagWriter, BagError> {
        let err = |m: String| BagError {
            file: path.display().to_string(),
            message: m,
        };
        let f = File::create(path).map_err(|e| err(format!("cannot create: {e}")))?;
        let inner = mcap::WriteOptions::new()
            .profile("ros2")
            .library("tscx")
            .create(BufWriter::new(f))
            .map_err(|e| err(e.to_string()))?;
        Ok(BagWriter {
            inner,
            channels: HashMap::new(),
            file: path.display().to_string(),
        })
    }

    fn err(&self, message: impl std::fmt::Display) -> BagError {
        BagError {
            file: self.file.clone(),
            message: message.to_string(),
        }
    }

    /// Add a topic of a type whose schema text is given.
    pub fn topic(
        &mut self,
        topic: &str,
        type_name: &str,
        schema_text: &str,
    ) -> Result<(), BagError> {
        let schema = Schema::parse(type_name, schema_text).map_err(|e| self.err(e))?;
        let schema = Arc::new(schema);
        let sid = self
            .inner
            .add_schema(type_name, "ros2msg", schema_text.as_bytes())
            .map_err(|e| BagError {
                file: self.file.clone(),
                message: e.to_string(),
            })?;
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), String::new());
        let cid = (self.inner.add_channel(sid, topic, "cdr", &meta)).map_err(|e| BagError {
            file: self.file.clone(),
            message: e.to_string(),
        })?;
        self.channels.insert(topic.to_string(), (cid, schema));
        Ok(())
    }

    /// Names for array elements, read back by tscx (`tscx.names` metadata).
    pub fn names(&mut self, names: &BTreeMap<String, String>) -> Result<(), BagError> {
        let r = self.inner.write_metadata(&mcap::records::Metadata {
            name: "tscx.names".into(),
            metadata: names.clone(),
        });
        r.map_err(|e| self.err(e))
    }

    /// Write one message (`v` in its topic's schema) at a log time in nanoseconds.
    pub fn write(&mut self, topic: &str, log_time: u64, v: &Value) -> Result<(), BagError> {
        let Some((cid, schema)) = self.channels.get(topic) else {
            return Err(self.err(format!("topic `{topic}` was not added")));
        };
        let data = schema
            .encode(v)
            .map_err(|e| self.err(format!("topic `{topic}`: {e}")))?;
        let cid = *cid;
        let r = self.inner.write_to_known_channel(
            &MessageHeader {
                channel_id: cid,
                sequence: 0,
                log_time,
                publish_time: log_time,
            },
            &data,
        );
        r.map_err(|e| self.err(e))
    }

    /// Write the summary and close the file.
    pub fn finish(mut self) -> Result<(), BagError> {
        let r = self.inner.finish().map(|_| ());
        r.map_err(|e| self.err(e))
    }
}

/// The messages of a bag, read ahead on a thread of their own: reading the file,
/// decompressing its chunks and checking their CRCs overlap with decoding and
/// monitoring. Order, errors and channel records come through as the plain reader gives
/// them, and at most a few batches are buffered, so memory stays bounded.
pub struct Prefetch {
    rx: std::sync::mpsc::Receiver<Batch>,
    batch: Batch,
    next: usize,
    /// The channels of the current file as of the last message returned.
    pub channels: Arc<HashMap<u16, Channel>>,
    /// `tscx.names` metadata as of the last message returned.
    pub names: Arc<BTreeMap<String, String>>,
    generation: u64,
    done: bool,
}

/// A message read ahead: its channel, log time and payload.
pub type Next<'a> = (u16, u64, &'a [u8]);

/// Messages read ahead, with their payloads in one buffer.
#[derive(Default)]
struct Batch {
    entries: Vec<Entry>,
    data: Vec<u8>,
}

enum Entry {
    /// A message: channel, log time, and where its payload is in the batch's data.
    Message(u16, u64, std::ops::Range<usize>),
    /// The channels or names changed before the next message.
    Table(
        u64,
        Arc<HashMap<u16, Channel>>,
        Arc<BTreeMap<String, String>>,
    ),
    /// The reader stopped here.
    Error(BagError),
}

impl Entry {
    /// The reader's channels and names as they are now.
    fn table(reader: &BagReader) -> Entry {
        Entry::Table(
            reader.generation,
            Arc::new(reader.channels.clone()),
            Arc::new(reader.names.clone()),
        )
    }
}

/// Messages per batch, and payload bytes, before it is handed over.
const BATCH_MESSAGES: usize = 2048;
const BATCH_BYTES: usize = 1 << 20;

impl Prefetch {
    /// Read `reader`'s messages ahead on a new thread.
    pub fn spawn(mut reader: BagReader) -> Result<Prefetch, BagError> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(2);
        let file = reader
            .current
            .as_ref()
            .map(|(n, _, _)| n.clone())
            .unwrap_or_default();
        std::thread::Builder::new()
            .name("bag reader".into())
            .spawn(move || {
                let mut generation = u64::MAX;
                let mut names_len = usize::MAX;
                loop {
                    let mut b = Batch::default();
                    let mut end = false;
                    while b.entries.len() < BATCH_MESSAGES && b.data.len() < BATCH_BYTES {
                        let start = b.data.len();
                        match reader.append_next_message(&mut b.data) {
                            Ok(Some((ch, t))) => {
                                if reader.generation != generation
                                    || reader.names.len() != names_len
                                {
                                    generation = reader.generation;
                                    names_len = reader.names.len();
                                    b.entries.push(Entry::table(&reader));
                                }
                                b.entries.push(Entry::Message(ch, t, start..b.data.len()));
                            }
                            Ok(None) => {
                                // The channels of the last file, for what the bag carried.
                                b.entries.push(Entry::table(&reader));
                                end = true;
                                break;
                            }
                            Err(e) => {
                                b.entries.push(Entry::Error(e));
                                end = true;
                                break;
                            }
                        }
                    }
                    // A dropped receiver (the drive was abandoned) ends the thread.
                    if tx.send(b).is_err() || end {
                        return;
                    }
                }
            })
            .map_err(|e| BagError {
                file,
                message: format!("cannot start the reading thread: {e}"),
            })?;
        Ok(Prefetch {
            rx,
            batch: Batch::default(),
            next: 0,
            channels: Arc::new(HashMap::new()),
            names: Arc::new(BTreeMap::new()),
            generation: 0,
            done: false,
        })
    }

    /// Changes whenever `channels` does.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The payload of the message `next_message` returned last.
    pub fn payload(&self) -> &[u8] {
        match self
            .next
            .checked_sub(1)
            .and_then(|i| self.batch.entries.get(i))
        {
            Some(Entry::Message(_, _, r)) => self.batch.data.get(r.clone()).unwrap_or(&[]),
            _ => &[],
        }
    }

    /// The next message: its channel, log time and payload; `None` at the end.
    pub fn next_message(&mut self) -> Result<Option<Next<'_>>, BagError> {
        loop {
            if self.next == self.batch.entries.len() {
                if self.done {
                    return Ok(None);
                }
                match self.rx.recv() {
                    Ok(b) => {
                        self.batch = b;
                        self.next = 0;
                    }
                    Err(_) => {
                        self.done = true;
                        return Ok(None);
                    }
                }
                continue;
            }
            let i = self.next;
            self.next += 1;
            match &mut self.batch.entries[i] {
                Entry::Message(ch, t, range) => {
                    let (ch, t, range) = (*ch, *t, range.clone());
                    return Ok(Some((ch, t, &self.batch.data[range])));
                }
                Entry::Table(g, channels, names) => {
                    self.generation = *g;
                    self.channels = channels.clone();
                    self.names = names.clone();
                }
                Entry::Error(e) => {
                    let e = e.clone();
                    self.done = true;
                    self.batch.entries.clear();
                    self.next = 0;
                    return Err(e);
                }
            }
        }
    }
}
