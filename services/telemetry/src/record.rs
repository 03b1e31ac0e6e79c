//! The recording file format (version 8: `AlignHandoff` carries the IMU counts of its own
//! sample; version 7: `AlignHandoff` gained its covariance blocks and
//! `NavState` its 1σ; version 6: the topics `uplink/telecommand`, `run/identity`,
//! `time/correlation`, `ControlCommand::values`, the heartbeat's status split into named
//! fields and its build identity; version 4: `Heartbeat::status`; version 3:
//! `ControlCommand` gained its `source`; version 2: the message header gained `t_in_ns`),
//! written by the telemetry service.
//!
//! A record's time code is not stored: it is the `time/correlation` record's clock applied
//! to the message's own sample instant (`crate::timecode`), exactly as the downlink's
//! secondary header has it.
//!
//! ```text
//! file    := header record*
//! header  := magic "PADNAVTL" (8 bytes) | version u16 | topic_count u16 |
//!            topic_count × { id u16 | payload_len u32 | name_len u16 | name utf8 | type_len u16 | type utf8 } |
//!            header_crc u32 (CRC-32 of everything before it)
//! record  := record_len u32 (bytes after this field, up to and including crc) |
//!            topic_id u16 | flags u16 | t_recv_ns u64 | payload (payload_len of that topic) |
//!            crc u32 (CRC-32 of topic_id..payload)
//! end     := a record of topic_id 0 whose payload is the count of records before it (u64),
//!            written when the recorder closes the file
//! ```
//! A file without the end record was not closed (the recorder was killed or its machine
//! stopped): the reader reports that as a truncation after the last complete record.
//! All integers little-endian (the host's payload layout is `#[repr(C)]` on x86-64 /
//! aarch64, little-endian). A record whose length, topic or CRC does not check is skipped:
//! the reader ([`crate::reader`]) resynchronizes at the next record that checks out and
//! says what it skipped; a killed recorder leaves a file that reads up to its last complete
//! record, and the reader says how many bytes were left over.

use padnav_messages::{Message, Topic};
use std::io::Write;

/// File magic.
pub const MAGIC: &[u8; 8] = b"PADNAVTL";
/// Format version (8: `align/handoff` carries its covariance blocks and its sample's IMU
/// counts).
pub const VERSION: u16 = 8;
/// Topic id of the end record (no topic has id 0).
pub const END_TOPIC: u16 = 0;
/// Bytes of a record around the payload: len u32 + topic u16 + flags u16 + t_recv u64 + crc u32.
pub const RECORD_OVERHEAD: usize = 4 + 2 + 2 + 8 + 4;

/// One topic of the file's table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicEntry {
    pub id: u16,
    pub payload_len: u32,
    pub name: String,
    pub type_name: String,
}

/// The topic table of this build (every topic declared in `padnav_messages::topics`).
pub fn topic_table() -> Vec<TopicEntry> {
    Topic::ALL
        .iter()
        .map(|t| {
            let spec = t.spec();
            TopicEntry {
                id: t.id(),
                payload_len: spec.size as u32,
                name: spec.name.to_string(),
                type_name: spec.type_name.to_string(),
            }
        })
        .collect()
}

/// Recording errors.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("recording I/O: {0}")]
    Io(#[from] std::io::Error),
    #[error("not a padnav recording (bad magic)")]
    BadMagic,
    #[error("recording version {0} is not supported (this build reads version {VERSION})")]
    Version(u16),
    #[error("recording header is corrupt: {0}")]
    Header(String),
}

/// Writes records to any `Write` (the service gives it a buffered file).
pub struct Recorder<W: Write> {
    w: W,
    buf: Vec<u8>,
    records: u64,
}

impl<W: Write> Recorder<W> {
    /// Write the header.
    pub fn new(mut w: W) -> Result<Self, RecordError> {
        let mut h = Vec::with_capacity(512);
        h.extend_from_slice(MAGIC);
        h.extend_from_slice(&VERSION.to_le_bytes());
        let table = topic_table();
        h.extend_from_slice(&(table.len() as u16).to_le_bytes());
        for t in &table {
            h.extend_from_slice(&t.id.to_le_bytes());
            h.extend_from_slice(&t.payload_len.to_le_bytes());
            h.extend_from_slice(&(t.name.len() as u16).to_le_bytes());
            h.extend_from_slice(t.name.as_bytes());
            h.extend_from_slice(&(t.type_name.len() as u16).to_le_bytes());
            h.extend_from_slice(t.type_name.as_bytes());
        }
        let crc = crc32fast::hash(&h);
        h.extend_from_slice(&crc.to_le_bytes());
        w.write_all(&h)?;
        w.flush()?;
        Ok(Recorder {
            w,
            buf: Vec::with_capacity(1024),
            records: 0,
        })
    }

    /// Append one message with its receive time.
    pub fn write<M: Message>(&mut self, m: &M, t_recv_ns: u64) -> Result<(), RecordError> {
        self.write_raw(M::TOPIC.id(), 0, t_recv_ns, bytemuck::bytes_of(m))
    }

    /// Append raw payload bytes for a topic id.
    pub fn write_raw(
        &mut self,
        topic: u16,
        flags: u16,
        t_recv_ns: u64,
        payload: &[u8],
    ) -> Result<(), RecordError> {
        self.buf.clear();
        let len = (2 + 2 + 8 + payload.len() + 4) as u32;
        self.buf.extend_from_slice(&len.to_le_bytes());
        self.buf.extend_from_slice(&topic.to_le_bytes());
        self.buf.extend_from_slice(&flags.to_le_bytes());
        self.buf.extend_from_slice(&t_recv_ns.to_le_bytes());
        self.buf.extend_from_slice(payload);
        let crc = crc32fast::hash(&self.buf[4..]);
        self.buf.extend_from_slice(&crc.to_le_bytes());
        self.w.write_all(&self.buf)?;
        self.records += 1;
        Ok(())
    }

    pub fn records(&self) -> u64 {
        self.records
    }

    /// Close the file: write the end record (the count of records before it) and flush.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        let n = self.records;
        self.write_raw(END_TOPIC, 0, 0, &n.to_le_bytes())?;
        self.records = n;
        self.flush()
    }

    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.w.flush()?;
        Ok(())
    }

    pub fn into_inner(self) -> W {
        self.w
    }
}

/// One decoded record.
#[derive(Debug, Clone, PartialEq)]
pub struct RawRecord {
    pub topic: u16,
    pub flags: u16,
    pub t_recv_ns: u64,
    pub payload: Vec<u8>,
}

impl RawRecord {
    /// The payload as message `M` (None if the topic or size differ).
    pub fn decode<M: Message>(&self) -> Option<M> {
        (self.topic == M::TOPIC.id() && self.payload.len() == core::mem::size_of::<M>())
            .then(|| bytemuck::pod_read_unaligned(&self.payload))
    }
}

/// A whole recording read back.
#[derive(Debug, Clone)]
pub struct Recording {
    pub topics: Vec<TopicEntry>,
    pub records: Vec<RawRecord>,
    /// Bytes after the last complete record (0 for a cleanly closed file).
    pub trailing_bytes: usize,
    /// Why reading stopped early, if it did.
    pub truncation: Option<String>,
}

/// Segments of one run (a recorder killed and restarted) as one recording: the records of
/// each in order. A segment that ends without its end record is the kill: that is said in
/// `truncation` with the segment's number; the gap it left is in the sequence accounting of
/// the merged records, exactly (the restarted recorder took the sensor's IMU history, so
/// part of it is filled again and shows as duplicates). `segments` of one: unchanged.
pub fn merge_segments(mut segments: Vec<Recording>) -> Recording {
    if segments.len() == 1 {
        return segments.remove(0);
    }
    let n = segments.len();
    let mut out = Recording {
        topics: segments[0].topics.clone(),
        records: Vec::with_capacity(segments.iter().map(|s| s.records.len()).sum()),
        trailing_bytes: 0,
        truncation: None,
    };
    let mut notes = Vec::new();
    for (i, s) in segments.into_iter().enumerate() {
        out.records.extend(s.records);
        out.trailing_bytes += s.trailing_bytes;
        if let Some(t) = s.truncation {
            if i + 1 < n {
                notes.push(format!(
                    "segment {i} ends early (its recorder was killed; segment {} follows): {t}",
                    i + 1
                ));
            } else {
                notes.push(format!("segment {i}: {t}"));
            }
        }
    }
    out.truncation = (!notes.is_empty()).then(|| notes.join("; "));
    out
}

/// The topic of an id.
pub fn topic_of(id: u16) -> Option<Topic> {
    Topic::from_id(id)
}
