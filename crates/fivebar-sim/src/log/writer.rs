//! Writing a run's log as it goes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use prost::Message;

use super::metadata::metadata;
use super::proto::Record;
use super::scene::Scene;
use super::schema::{RECORD_SCHEMA_NAME, record_descriptor, scene_schema};
use super::{METADATA_NAME, RECORD, SCENE, nanos};
use crate::SimError;
use crate::record::Sample;
use crate::scenario::Scenario;

/// An open log, written tick by tick: what [`crate::run`] writes, for loops of your own (a
/// processor-in-the-loop run, a real rig) that want the same file.
pub struct RunLog {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    buf: Vec<u8>,
    record: u16,
    scene: Option<(u16, Scene)>,
    /// Record messages written.
    sequence: u32,
    /// Scene messages written.
    scenes: u32,
    per_chunk: u32,
    /// Control ticks per scene message (the scene's rate divides the control rate down).
    scene_every: u32,
}

impl RunLog {
    fn err(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> SimError {
        SimError::Log {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }

    /// Creates the file and writes schemas, channels and metadata; fails before any run.
    pub fn create(path: &Path, s: &Scenario) -> Result<Self, SimError> {
        let err = |e: mcap::McapError| Self::err(path, e);
        let file = File::create(path).map_err(|e| Self::err(path, e))?;
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // Chunks are closed every simulated second; this bound is only a backstop.
            .chunk_size(Some(4 << 20))
            // Message indexes (16 bytes a message, a tenth of the log) are optional in MCAP:
            // a chunk holds one simulated second and its chunk index gives its time span, so
            // readers seek by chunk and decode it whole.
            .emit_message_indexes(false)
            // zstd's fastest level: on these float-heavy records its chunks are 2-3 % larger
            // than at the default level 3, and a logged run is a sixth faster.
            .compression_level(1)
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
        let per_chunk = (s.control_rate.round() as u32).max(1);
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            buf: Vec::with_capacity(4096),
            record,
            scene,
            sequence: 0,
            scenes: 0,
            per_chunk,
            scene_every: (s.control_rate / s.scene_rate.max(1e-9)).round().max(1.0) as u32,
        })
    }

    fn put(&mut self, channel_id: u16, sequence: u32, log_time: u64) -> Result<(), SimError> {
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time,
            publish_time: log_time,
        };
        let result = self.writer.write_to_known_channel(&header, &self.buf);
        result.map_err(|e| Self::err(&self.path, e))
    }

    /// Writes one tick (and the scene when it is due), closing the chunk once a simulated
    /// second is full.
    pub fn write(&mut self, x: &Sample) -> Result<(), SimError> {
        let log_time = nanos(x.t);
        self.buf.clear();
        Record(*x)
            .encode(&mut self.buf)
            .map_err(|e| Self::err(&self.path, e))?;
        self.put(self.record, self.sequence, log_time)?;
        if let Some((channel, scene)) = &self.scene
            && self.sequence.is_multiple_of(self.scene_every)
        {
            let channel = *channel;
            // The first scene of every chunk.
            let with_path = self.sequence % self.per_chunk < self.scene_every;
            scene
                .write(&mut self.buf, x, with_path)
                .map_err(|e| Self::err(&self.path, e))?;
            self.put(channel, self.scenes, log_time)?;
            self.scenes += 1;
        }
        self.sequence += 1;
        if self.sequence.is_multiple_of(self.per_chunk) {
            self.writer.flush().map_err(|e| Self::err(&self.path, e))?;
        }
        Ok(())
    }

    /// Writes the summary and footer.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.writer.finish().map_err(|e| Self::err(&self.path, e))?;
        Ok(())
    }
}
