//! Reading a recording as a stream, one record at a time, in bounded memory, with
//! resynchronization after damage.
//!
//! [`RecordReader`] reads the header, then yields the records in file order. A record
//! whose length, topic or CRC does not check is not the end of the file: the reader looks
//! for the next position where a whole record checks out (a plausible length, a known
//! topic with its payload size, a matching CRC) and goes on from there, counting the bytes
//! it skipped and the damaged stretches ([`ReadStats`]). A file that ends inside a record,
//! or without the end record, is reported as truncated after its last complete record.
//! Memory is the size of one read buffer, whatever the recording's length.

use crate::record::{RawRecord, RecordError, Recording, TopicEntry, END_TOPIC, MAGIC, VERSION};
use std::io::Read;

/// Bytes read from the file at a time.
const CHUNK: usize = 1 << 16;
/// The largest record the format allows: the biggest payload plus the record's framing
/// (a length field beyond this is damage, not a record).
const MAX_RECORD: usize = padnav_messages::schema::MAX_PAYLOAD_SIZE + 16 + 64;

/// One record, borrowed from the reader's buffer until the next call.
#[derive(Debug, Clone, Copy)]
pub struct RecordRef<'a> {
    pub topic: u16,
    pub flags: u16,
    pub t_recv_ns: u64,
    pub payload: &'a [u8],
}

impl RecordRef<'_> {
    /// The payload as message `M` (None if the topic or size differ).
    pub fn decode<M: padnav_messages::Message>(&self) -> Option<M> {
        (self.topic == M::TOPIC.id() && self.payload.len() == core::mem::size_of::<M>())
            .then(|| bytemuck::pod_read_unaligned(self.payload))
    }
}

/// What reading found besides the records.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadStats {
    /// Records read whole.
    pub records: u64,
    /// Damaged stretches skipped (each resynchronized at the next good record).
    pub damaged: u64,
    /// Bytes skipped in them.
    pub skipped_bytes: u64,
    /// Where the first damage began (byte offset).
    pub first_damage_at: Option<u64>,
    /// The file was closed (its end record read).
    pub closed: bool,
    /// Why the readable part ends early, if it does (a cut, a missing end record, an end
    /// record that disagrees with the records read).
    pub truncation: Option<String>,
    /// Bytes after the last complete record that are not a record.
    pub trailing_bytes: u64,
}

/// A streaming reader of one recording file.
pub struct RecordReader<R: Read> {
    r: R,
    buf: Vec<u8>,
    /// Start of unread bytes in `buf`.
    at: usize,
    /// File offset of `buf[0]`.
    base: u64,
    eof: bool,
    topics: Vec<TopicEntry>,
    stats: ReadStats,
    done: bool,
}

fn le16(b: &[u8]) -> u16 {
    u16::from_le_bytes([b[0], b[1]])
}
fn le32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}
fn le64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Whether a whole record starts at `b[0]`: `Some(len)` (the bytes after the length field)
/// when its length is plausible, its topic is in the table with that payload size (or it
/// is the end record) and its CRC matches; `None` when it is damage, `Some(0)` when more
/// bytes are needed to tell.
fn check(b: &[u8], topics: &[TopicEntry]) -> Option<usize> {
    if b.len() < 4 {
        return Some(0);
    }
    let len = le32(b) as usize;
    if !(16..=MAX_RECORD).contains(&len) {
        return None;
    }
    if b.len() < 6 {
        return Some(0);
    }
    let topic = le16(&b[4..]);
    let body = len - 4;
    let size_ok = if topic == END_TOPIC {
        body == 12 + 8
    } else {
        topics
            .iter()
            .any(|t| t.id == topic && t.payload_len as usize + 12 == body)
    };
    if !size_ok {
        return None;
    }
    if b.len() < 4 + len {
        return Some(0);
    }
    let crc = le32(&b[len..]);
    (crc32fast::hash(&b[4..len]) == crc).then_some(len)
}

impl<R: Read> RecordReader<R> {
    /// Read the header (a bad magic, another version or a damaged header is an error).
    pub fn new(mut r: R) -> Result<Self, RecordError> {
        let mut head = Vec::with_capacity(512);
        let mut fixed = [0u8; 12];
        r.read_exact(&mut fixed)
            .map_err(|_| RecordError::BadMagic)?;
        if &fixed[..8] != MAGIC {
            return Err(RecordError::BadMagic);
        }
        let v = le16(&fixed[8..]);
        if v != VERSION {
            return Err(RecordError::Version(v));
        }
        let n = le16(&fixed[10..]);
        head.extend_from_slice(&fixed);
        let mut topics = Vec::with_capacity(n as usize);
        let short = |_| RecordError::Header("file ends inside the header".into());
        for _ in 0..n {
            let mut a = [0u8; 8];
            r.read_exact(&mut a).map_err(short)?;
            head.extend_from_slice(&a);
            let id = le16(&a);
            let payload_len = le32(&a[2..]);
            let nl = le16(&a[6..]) as usize;
            let mut name = vec![0u8; nl];
            r.read_exact(&mut name).map_err(short)?;
            head.extend_from_slice(&name);
            let mut tl = [0u8; 2];
            r.read_exact(&mut tl).map_err(short)?;
            head.extend_from_slice(&tl);
            let mut ty = vec![0u8; le16(&tl) as usize];
            r.read_exact(&mut ty).map_err(short)?;
            head.extend_from_slice(&ty);
            topics.push(TopicEntry {
                id,
                payload_len,
                name: String::from_utf8_lossy(&name).into_owned(),
                type_name: String::from_utf8_lossy(&ty).into_owned(),
            });
        }
        let mut crc = [0u8; 4];
        r.read_exact(&mut crc).map_err(short)?;
        if crc32fast::hash(&head) != le32(&crc) {
            return Err(RecordError::Header("header CRC mismatch".into()));
        }
        Ok(RecordReader {
            r,
            buf: Vec::with_capacity(CHUNK + MAX_RECORD),
            at: 0,
            base: head.len() as u64 + 4,
            eof: false,
            topics,
            stats: ReadStats::default(),
            done: false,
        })
    }

    /// The file's topic table.
    pub fn topics(&self) -> &[TopicEntry] {
        &self.topics
    }

    /// What reading found so far (complete once [`RecordReader::next_record`] returned
    /// `None`).
    pub fn stats(&self) -> &ReadStats {
        &self.stats
    }

    /// Keep at least `need` unread bytes in the buffer unless the file ends first.
    fn fill(&mut self, need: usize) -> std::io::Result<()> {
        if self.buf.len() - self.at >= need || self.eof {
            return Ok(());
        }
        // drop what was consumed
        self.buf.drain(..self.at);
        self.base += self.at as u64;
        self.at = 0;
        while self.buf.len() < need.max(CHUNK) && !self.eof {
            let old = self.buf.len();
            self.buf.resize(old + CHUNK, 0);
            let n = self.r.read(&mut self.buf[old..])?;
            self.buf.truncate(old + n);
            if n == 0 {
                self.eof = true;
            }
        }
        Ok(())
    }

    fn offset(&self) -> u64 {
        self.base + self.at as u64
    }

    /// The next record, or `None` at the end (see [`RecordReader::stats`] for what ended it).
    pub fn next_record(&mut self) -> Result<Option<RecordRef<'_>>, RecordError> {
        if self.done {
            return Ok(None);
        }
        loop {
            self.fill(4 + MAX_RECORD)?;
            let left = self.buf.len() - self.at;
            if left == 0 {
                self.finish(None);
                return Ok(None);
            }
            match check(&self.buf[self.at..], &self.topics) {
                Some(0) => {
                    // the file ends inside this record: the cut of a killed recorder
                    let at = self.offset();
                    self.stats.trailing_bytes = left as u64;
                    self.finish(Some(format!(
                        "incomplete record at byte {at} ({left} bytes, the file ends inside it)"
                    )));
                    return Ok(None);
                }
                Some(len) => {
                    let start = self.at;
                    self.at += 4 + len;
                    let topic = le16(&self.buf[start + 4..]);
                    if topic == END_TOPIC {
                        let n = le64(&self.buf[start + 16..]);
                        self.fill(1)?;
                        let after = (self.buf.len() - self.at) as u64;
                        let note = (n != self.stats.records || after > 0).then(|| {
                            format!(
                                "end record counts {n} records, {} read{}, {after} bytes after it",
                                self.stats.records,
                                if self.stats.damaged > 0 {
                                    " (some in damaged stretches)"
                                } else {
                                    ""
                                }
                            )
                        });
                        self.stats.closed = true;
                        self.stats.trailing_bytes = after;
                        self.done = true;
                        if self.stats.truncation.is_none() {
                            self.stats.truncation = note;
                        }
                        return Ok(None);
                    }
                    self.stats.records += 1;
                    let b = &self.buf[start + 4..start + len];
                    let rec = RecordRef {
                        topic,
                        flags: le16(&b[2..]),
                        t_recv_ns: le64(&b[4..]),
                        payload: &b[12..],
                    };
                    return Ok(Some(rec));
                }
                None => {
                    // damage: find the next position where a whole record checks out
                    let from = self.offset();
                    self.stats.damaged += 1;
                    self.stats.first_damage_at.get_or_insert(from);
                    let mut skipped = 0u64;
                    loop {
                        self.at += 1;
                        skipped += 1;
                        self.fill(4 + MAX_RECORD)?;
                        if self.buf.len() == self.at {
                            break;
                        }
                        match check(&self.buf[self.at..], &self.topics) {
                            None => continue,
                            // Some(0): a record may start here but the file ends first
                            Some(_) => break,
                        }
                    }
                    self.stats.skipped_bytes += skipped;
                    tracing::warn!(
                        at = from,
                        skipped,
                        "recording damaged: skipped to the next record that checks out"
                    );
                }
            }
        }
    }

    fn finish(&mut self, why: Option<String>) {
        self.done = true;
        if self.stats.truncation.is_none() {
            self.stats.truncation = why.or_else(|| {
                (!self.stats.closed).then(|| {
                    format!(
                        "no end record: the recorder stopped without closing the file, after {} complete records",
                        self.stats.records
                    )
                })
            });
        }
    }
}

/// Read a whole recording into memory (tools and tests; a run's products stream it with
/// [`RecordReader`]). Damage is skipped and reported, not an error.
pub fn read_recording<R: Read>(r: R) -> Result<Recording, RecordError> {
    let mut rd = RecordReader::new(r)?;
    let topics = rd.topics().to_vec();
    let mut records = Vec::new();
    while let Some(x) = rd.next_record()? {
        records.push(RawRecord {
            topic: x.topic,
            flags: x.flags,
            t_recv_ns: x.t_recv_ns,
            payload: x.payload.to_vec(),
        });
    }
    let st = rd.stats();
    let mut notes = Vec::new();
    if st.damaged > 0 {
        notes.push(format!(
            "{} damaged stretch(es), {} bytes skipped (the first at byte {})",
            st.damaged,
            st.skipped_bytes,
            st.first_damage_at.unwrap_or(0)
        ));
    }
    notes.extend(st.truncation.clone());
    Ok(Recording {
        topics,
        records,
        trailing_bytes: st.trailing_bytes as usize,
        truncation: (!notes.is_empty()).then(|| notes.join("; ")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Recorder;
    use padnav_messages::{ImuSample, Message, NavState};

    fn recording(n: u64) -> Vec<u8> {
        let mut rec = Recorder::new(Vec::new()).unwrap();
        for k in 0..n {
            let mut s = ImuSample::default();
            s.header.seq = k;
            s.gyro_counts = [k as i64, 2, 3];
            s.seal();
            rec.write(&s, 1000 + k).unwrap();
            if k % 10 == 0 {
                let mut m = NavState {
                    h_m: k as f64,
                    ..Default::default()
                };
                m.header.seq = k / 10;
                m.seal();
                rec.write(&m, 2000 + k).unwrap();
            }
        }
        rec.finish().unwrap();
        rec.into_inner()
    }

    fn read_all(b: &[u8]) -> (Vec<(u16, u64)>, ReadStats) {
        let mut r = RecordReader::new(b).unwrap();
        let mut v = Vec::new();
        while let Some(x) = r.next_record().unwrap() {
            v.push((x.topic, padnav_messages::raw_seq(x.payload).unwrap()));
        }
        (v, r.stats().clone())
    }

    #[test]
    fn a_clean_file_reads_whole_and_closed() {
        let b = recording(100);
        let (v, st) = read_all(&b);
        assert_eq!(v.len(), 110);
        assert!(
            st.closed && st.truncation.is_none() && st.damaged == 0,
            "{st:?}"
        );
    }

    #[test]
    fn one_flipped_byte_loses_one_record_not_the_rest() {
        let b = recording(1000);
        let whole = read_all(&b).0;
        // single-byte flips all over the records' area (the header is ~300 bytes): at most
        // the record a flip hits is lost
        let mut damaged_reads = 0;
        for pos in (600..b.len() - 40).step_by(97) {
            let mut c = b.clone();
            c[pos] ^= 0x5a;
            let (v, st) = read_all(&c);
            assert!(
                v.len() + 1 >= whole.len(),
                "flip at {pos}: {} of {} records read, {st:?}",
                v.len(),
                whole.len()
            );
            // what was read is what was written, in order
            let mut j = 0;
            for x in &v {
                while whole[j] != *x {
                    j += 1;
                }
            }
            if st.damaged > 0 {
                damaged_reads += 1;
                assert!(st.skipped_bytes > 0 && st.first_damage_at.is_some());
            }
        }
        assert!(damaged_reads > 10, "the flips were seen: {damaged_reads}");
    }

    #[test]
    fn a_cut_file_reads_to_its_last_complete_record_and_says_so() {
        let b = recording(100);
        let cut = &b[..b.len() - 40];
        let (v, st) = read_all(cut);
        assert!(v.len() >= 107 && v.len() < 110, "{}", v.len());
        assert!(!st.closed);
        let t = st.truncation.unwrap_or_default();
        assert!(
            t.contains("incomplete record") || t.contains("no end record"),
            "{t}"
        );
    }

    #[test]
    fn garbage_is_an_error_or_nothing_never_a_panic() {
        assert!(RecordReader::new(&b"not a recording at all"[..]).is_err());
        let mut b = recording(10);
        b.truncate(14);
        assert!(RecordReader::new(&b[..]).is_err());
    }
}
