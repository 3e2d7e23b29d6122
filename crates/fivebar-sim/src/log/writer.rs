//! Writing a run's log as it goes, on a thread of its own.
//!
//! The control loop only hands its samples over: a batch of ticks at a time, through a
//! bounded channel, to a writer thread that owns the MCAP writer and does all of the
//! encoding (the record's protobuf, the scene's JSON, the MCAP records and zstd). The bytes
//! are those the same writer would make on the loop's own thread.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};

use super::metadata::metadata;
use super::proto::Record;
use super::scene::Scene;
use super::schema::{RECORD_SCHEMA_NAME, record_descriptor, scene_schema};
use super::{METADATA_NAME, RECORD, SCENE, nanos};
use crate::SimError;
use crate::record::Sample;
use crate::scenario::Scenario;

/// Batches per simulated second (per chunk): a batch is a quarter of a second of ticks, so
/// handing over costs one channel message (and one wake-up of the writer) per 100 ticks at
/// 400 Hz.
const BATCHES_PER_CHUNK: u32 = 4;

/// The loop waits for a closed chunk to be on disk only once it is this many batches into
/// the next second (half a second): a writer a little behind (a busy machine) has caught up
/// by then, so the loop rarely waits at all.
const FLUSH_WITHIN_BATCHES: u32 = 2;

/// Batches the channel holds before the loop waits for the writer: two seconds, so that a
/// writer held up for a moment (a busy machine) does not stop the loop.
const QUEUED_BATCHES: usize = 8;

fn log_error(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> SimError {
    SimError::Log {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

/// An open log, written tick by tick: what [`crate::run`] writes, for loops of your own (a
/// processor-in-the-loop run, a real rig) that want the same file.
///
/// The encoding runs on a writer thread. An error there (a full disk, say) comes back from
/// a later [`RunLog::write`] or from [`RunLog::finish`], as [`SimError::Log`]. Each chunk (a
/// simulated second) is on disk once the loop is half a second into the next one,
/// so a process killed part way leaves every second before that readable. Dropping a
/// `RunLog` finishes the file with every tick written so far.
pub struct RunLog {
    path: PathBuf,
    /// Ticks not yet handed to the writer.
    batch: Vec<Sample>,
    batch_len: usize,
    per_chunk: u32,
    /// Ticks written.
    ticks: u32,
    /// Chunks closed whose flush the writer has not yet confirmed.
    unconfirmed: u32,
    to_writer: Option<SyncSender<Vec<Sample>>>,
    /// One message per chunk the writer has put on disk.
    flushed: Receiver<()>,
    writer: Option<JoinHandle<Result<(), SimError>>>,
}

impl RunLog {
    /// Creates the file, failing before any run if it cannot be; the writer thread then
    /// writes the schemas, channels and metadata (an error there comes back as any other
    /// writer error).
    pub fn create(path: &Path, s: &Scenario) -> Result<Self, SimError> {
        let file = File::create(path).map_err(|e| log_error(path, e))?;
        let per_chunk = ticks_per_chunk(s);
        let (to_writer, batches) = sync_channel(QUEUED_BATCHES);
        let (confirm, flushed) = channel();
        let (s, owned) = (*s, path.to_path_buf());
        let writer = std::thread::Builder::new()
            .name("fivebar-log".into())
            .spawn(move || Encoder::create(owned, file, &s)?.run(&batches, &confirm))
            .map_err(|e| log_error(path, e))?;
        let batch_len = per_chunk.div_ceil(BATCHES_PER_CHUNK) as usize;
        Ok(Self {
            path: path.to_path_buf(),
            batch: Vec::with_capacity(batch_len),
            batch_len,
            per_chunk,
            ticks: 0,
            unconfirmed: 0,
            to_writer: Some(to_writer),
            flushed,
            writer: Some(writer),
        })
    }

    /// Writes one tick (and the scene when it is due); the writer closes the chunk once a
    /// simulated second is full.
    pub fn write(&mut self, x: &Sample) -> Result<(), SimError> {
        self.batch.push(*x);
        self.ticks += 1;
        let closes_chunk = self.ticks.is_multiple_of(self.per_chunk);
        if self.batch.len() >= self.batch_len || closes_chunk {
            while self.unconfirmed > 0 && self.flushed.try_recv().is_ok() {
                self.unconfirmed -= 1;
            }
            // Half a second on, the chunk closed last is on disk before the loop goes on.
            let into_second = self.ticks % self.per_chunk;
            let due =
                self.unconfirmed > 1 || into_second >= FLUSH_WITHIN_BATCHES * self.batch_len as u32;
            while self.unconfirmed > 0 && due {
                if self.flushed.recv().is_err() {
                    return Err(self.stopped());
                }
                self.unconfirmed -= 1;
            }
            self.hand_over()?;
            if closes_chunk {
                self.unconfirmed += 1;
            }
        }
        Ok(())
    }

    /// Writes the summary and footer.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.hand_over()?;
        self.close()
    }

    /// Sends the pending ticks to the writer.
    fn hand_over(&mut self) -> Result<(), SimError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(self.batch_len));
        let sent = match &self.to_writer {
            Some(w) => w.send(batch).is_ok(),
            None => false,
        };
        if sent { Ok(()) } else { Err(self.stopped()) }
    }

    /// The writer's error, once it has stopped early.
    fn stopped(&mut self) -> SimError {
        match self.close() {
            Err(e) => e,
            Ok(()) => log_error(
                &self.path,
                "the log's writer stopped after an earlier error",
            ),
        }
    }

    /// Ends the writer (it finishes the file) and returns its result.
    fn close(&mut self) -> Result<(), SimError> {
        self.to_writer = None;
        match self.writer.take().map(JoinHandle::join) {
            None | Some(Ok(Ok(()))) => Ok(()),
            Some(Ok(Err(e))) => Err(e),
            Some(Err(_)) => Err(log_error(&self.path, "the log's writer thread panicked")),
        }
    }
}

impl Drop for RunLog {
    fn drop(&mut self) {
        // An early return of the loop: the file is finished with every tick so far.
        if self.hand_over().is_ok() {
            let _ = self.close();
        }
    }
}

/// The writer thread's side: the MCAP writer and what it encodes.
struct Encoder {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    buf: Vec<u8>,
    record: u16,
    scene: Option<(u16, Scene)>,
    /// Record messages (ticks) written.
    ticks: u32,
    per_chunk: u32,
    /// Control ticks per scene message (the scene's rate divides the control rate down).
    scene_every: u32,
    /// The run's encoder, whose readings the record stores as counts.
    encoder: Option<fivebar_core::Encoder>,
}

/// Control ticks per chunk: a simulated second's.
fn ticks_per_chunk(s: &Scenario) -> u32 {
    (s.control_rate.round() as u32).max(1)
}

impl Encoder {
    fn create(path: PathBuf, file: File, s: &Scenario) -> Result<Self, SimError> {
        let err = |e: mcap::McapError| log_error(&path, e);
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // Chunks are closed every simulated second; this bound is only a backstop.
            .chunk_size(Some(4 << 20))
            // Message indexes (16 bytes a message, a tenth of the log) are optional in MCAP:
            // a chunk holds one simulated second and its chunk index gives its time span, so
            // readers seek by chunk and decode it whole.
            .emit_message_indexes(false)
            // zstd's default level: level 9 makes the chunks 5 % smaller but takes about 3 ms
            // a chunk, longer than the loop takes for a simulated second (2.6 ms), so the
            // writer would hold the loop up.
            .compression_level(3)
            // On the writer thread itself: zstd's own workers (mcap's default) would add
            // two threads and their hand-offs for chunks of 60 kB, for the same bytes.
            .compression_threads(0)
            .library(concat!("fivebar-sim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(err)?;
        let id = writer
            .add_schema(RECORD_SCHEMA_NAME, "protobuf", &record_descriptor())
            .map_err(err)?;
        let record = writer
            .add_channel(id, RECORD, "protobuf", &BTreeMap::new())
            .map_err(err)?;
        let scene = if s.scene_rate > 0.0 {
            let id = writer
                .add_schema("foxglove.SceneUpdate", "jsonschema", scene_schema())
                .map_err(err)?;
            let channel = writer
                .add_channel(id, SCENE, "json", &BTreeMap::new())
                .map_err(err)?;
            Some((channel, Scene::new(s)))
        } else {
            None
        };
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.into(),
                metadata: metadata(s),
            })
            .map_err(err)?;
        // Closing the first chunk now puts the schemas and channels on disk, so that even a
        // run killed in its first second leaves a log whose later chunks can be decoded.
        writer.flush().map_err(err)?;
        Ok(Self {
            path,
            writer,
            buf: Vec::with_capacity(4096),
            record,
            scene,
            ticks: 0,
            per_chunk: ticks_per_chunk(s),
            scene_every: (s.control_rate / s.scene_rate.max(1e-9)).round().max(1.0) as u32,
            encoder: fivebar_core::Encoder::new(s.encoder_counts).ok(),
        })
    }

    /// Writes every batch until the loop hangs up, then the summary and footer; confirms
    /// each chunk it closes. On an error the file is finished as far as it got (the mcap
    /// writer's drop) and the error returned.
    fn run(
        mut self,
        batches: &Receiver<Vec<Sample>>,
        flushed: &Sender<()>,
    ) -> Result<(), SimError> {
        for batch in batches {
            for x in &batch {
                if self.write(x)? {
                    // The loop may have stopped waiting (an error of its own): no matter.
                    let _ = flushed.send(());
                }
            }
        }
        self.writer
            .finish()
            .map(drop)
            .map_err(|e| log_error(&self.path, e))
    }

    /// Writes the message in `buf`. Its sequence is 0, which MCAP reads as "no sequence
    /// numbers": the log time says which tick a message is, and a counter that changes every
    /// message costs zstd some 1.3 kB per simulated second.
    fn put(&mut self, channel_id: u16, log_time: u64) -> Result<(), SimError> {
        let header = MessageHeader {
            channel_id,
            sequence: 0,
            log_time,
            publish_time: log_time,
        };
        let result = self.writer.write_to_known_channel(&header, &self.buf);
        result.map_err(|e| log_error(&self.path, e))
    }

    /// Writes one tick (and the scene when it is due), closing the chunk once a simulated
    /// second is full; returns whether it closed one.
    fn write(&mut self, x: &Sample) -> Result<bool, SimError> {
        let log_time = nanos(x.t);
        self.buf.clear();
        Record {
            sample: *x,
            encoder: self.encoder,
            uncounted: false,
        }
        .append_to(&mut self.buf);
        self.put(self.record, log_time)?;
        if let Some((channel, scene)) = &self.scene
            && self.ticks.is_multiple_of(self.scene_every)
        {
            let channel = *channel;
            // The first scene of every chunk.
            let with_path = self.ticks % self.per_chunk < self.scene_every;
            scene
                .write(&mut self.buf, x, with_path)
                .map_err(|e| log_error(&self.path, e))?;
            self.put(channel, log_time)?;
        }
        self.ticks += 1;
        let closes = self.ticks.is_multiple_of(self.per_chunk);
        if closes {
            self.writer.flush().map_err(|e| log_error(&self.path, e))?;
        }
        Ok(closes)
    }
}
