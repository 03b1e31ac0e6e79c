//! The recording file format (version 5: `AlignHandoff` gained its covariance blocks;
//! version 3: `ControlCommand` gained its `source`; version 2: the message header gained
//! `t_in_ns`), written by the telemetry service.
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
//! aarch64, little-endian). A record whose length, topic or CRC does not check ends the
//! readable part: a killed recorder leaves a file that reads up to its last complete record,
//! and the reader says how many bytes were left over.

use padnav_messages::{Message, Topic};
use std::io::{Read, Write};

/// File magic.
pub const MAGIC: &[u8; 8] = b"PADNAVTL";
/// Format version.
pub const VERSION: u16 = 5;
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

/// Read a whole recording; a damaged tail is reported, not an error.
pub fn read_recording<R: Read>(mut r: R) -> Result<Recording, RecordError> {
    let mut all = Vec::new();
    r.read_to_end(&mut all)?;
    let mut p = 0usize;
    let take =
        |p: &mut usize, n: usize, all: &[u8]| -> Result<std::ops::Range<usize>, RecordError> {
            if *p + n > all.len() {
                return Err(RecordError::Header("file ends inside the header".into()));
            }
            let r = *p..*p + n;
            *p += n;
            Ok(r)
        };
    if all.len() < 8 || &all[..8] != MAGIC {
        return Err(RecordError::BadMagic);
    }
    p += 8;
    let v = u16::from_le_bytes(all[take(&mut p, 2, &all)?].try_into().unwrap_or_default());
    if v != VERSION {
        return Err(RecordError::Version(v));
    }
    let n = u16::from_le_bytes(all[take(&mut p, 2, &all)?].try_into().unwrap_or_default());
    let mut topics = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let id = u16::from_le_bytes(all[take(&mut p, 2, &all)?].try_into().unwrap_or_default());
        let payload_len =
            u32::from_le_bytes(all[take(&mut p, 4, &all)?].try_into().unwrap_or_default());
        let nl =
            u16::from_le_bytes(all[take(&mut p, 2, &all)?].try_into().unwrap_or_default()) as usize;
        let name = String::from_utf8_lossy(&all[take(&mut p, nl, &all)?]).into_owned();
        let tl =
            u16::from_le_bytes(all[take(&mut p, 2, &all)?].try_into().unwrap_or_default()) as usize;
        let type_name = String::from_utf8_lossy(&all[take(&mut p, tl, &all)?]).into_owned();
        topics.push(TopicEntry {
            id,
            payload_len,
            name,
            type_name,
        });
    }
    let crc_at = p;
    let crc = u32::from_le_bytes(all[take(&mut p, 4, &all)?].try_into().unwrap_or_default());
    if crc32fast::hash(&all[..crc_at]) != crc {
        return Err(RecordError::Header("header CRC mismatch".into()));
    }
    let mut records = Vec::new();
    let mut truncation = None;
    let mut closed = false;
    while p < all.len() {
        let start = p;
        if all.len() - p < 4 {
            truncation = Some(format!("partial record length at byte {start}"));
            break;
        }
        let len = u32::from_le_bytes(all[p..p + 4].try_into().unwrap_or_default()) as usize;
        if len < 16 || all.len() - p - 4 < len {
            truncation = Some(format!(
                "incomplete record at byte {start} (needs {len} bytes, {} left)",
                all.len() - p - 4
            ));
            break;
        }
        let body = &all[p + 4..p + 4 + len - 4];
        let crc = u32::from_le_bytes(all[p + len..p + 4 + len].try_into().unwrap_or_default());
        if crc32fast::hash(body) != crc {
            truncation = Some(format!("record CRC mismatch at byte {start}"));
            break;
        }
        let topic = u16::from_le_bytes([body[0], body[1]]);
        if topic == END_TOPIC && body.len() == 12 + 8 {
            let n = u64::from_le_bytes(body[12..20].try_into().unwrap_or_default());
            p += 4 + len;
            if n != records.len() as u64 || p != all.len() {
                truncation = Some(format!(
                    "end record at byte {start} counts {n} records, {} read, {} bytes after it",
                    records.len(),
                    all.len() - p
                ));
            }
            closed = true;
            break;
        }
        let expected = topics
            .iter()
            .find(|t| t.id == topic)
            .map(|t| t.payload_len as usize);
        if expected != Some(body.len() - 12) {
            truncation = Some(format!(
                "record at byte {start} has unknown topic {topic} or wrong size"
            ));
            break;
        }
        records.push(RawRecord {
            topic,
            flags: u16::from_le_bytes([body[2], body[3]]),
            t_recv_ns: u64::from_le_bytes(body[4..12].try_into().unwrap_or_default()),
            payload: body[12..].to_vec(),
        });
        p += 4 + len;
    }
    let trailing_bytes = if truncation.is_some() {
        all.len() - p
    } else {
        0
    };
    if !closed && truncation.is_none() {
        truncation = Some(format!(
            "no end record: the recorder stopped without closing the file, after {} complete records",
            records.len()
        ));
    }
    Ok(Recording {
        topics,
        records,
        trailing_bytes,
        truncation,
    })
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
