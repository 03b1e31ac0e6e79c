//! The recorder's disk writes, off the flight software's path: the node hands whole
//! records to a [`QueuedSink`], which fills fixed blocks and passes them over a bounded
//! queue to a writer thread. When every block is queued, a record waits at most the sink's
//! `max_wait` for the writer to free one, then is dropped and counted (and later ones are
//! dropped at once until a block is free again) — a slow disk degrades the recording (the
//! verdict's **recording** check says how many), never the sensor, whose lossless
//! publisher would otherwise wait for the recorder to make room. Real time waits 0 (the
//! sample instants do not wait for a disk); fast mode waits [`FAST_MAX_WAIT`], so a fast
//! run that merely outpaces the disk (a loaded machine) loses nothing, as before.
//!
//! Memory is fixed at creation ([`BLOCKS`] × [`BLOCK_BYTES`] = 1 MiB, the size of the
//! buffered writer this replaces); nothing allocates per record.

use std::io::{self, Write};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Bytes of one block: 64 KiB, ≥ 60 records of the largest topic (a record is < 1 KiB).
pub const BLOCK_BYTES: usize = 64 * 1024;
/// Blocks in flight (queue and writer): 16 × 64 KiB = 1 MiB, ≈ 10 s of the 100 Hz mission
/// (≈ 100 kB/s of records).
pub const BLOCKS: usize = 16;
/// Longest wait at the end for the writer to put the queued blocks on disk: half of
/// flightctl's `STOP_GRACE_S` (10 s), so the service still ends before it is killed.
pub const FINAL_FLUSH: Duration = Duration::from_secs(5);
/// Fast mode's longest wait for a free block: half the sensor's fast-mode back-pressure
/// deadline (`padnav_bus::limits::FAST_BACKPRESSURE_DEADLINE`, 2 s), so the recorder makes
/// room for the sensor's next samples in time even when the disk is stalled.
pub const FAST_MAX_WAIT: Duration = Duration::from_secs(1);
/// Test hook: a delay (ms, at most [`MAX_TEST_DELAY_MS`]) after each block the writer puts
/// on disk, to play a slow disk. Unset in normal runs.
pub const TEST_DELAY_ENV: &str = "PADNAV_TEST_RECORDER_DELAY_MS";
/// Cap of [`TEST_DELAY_ENV`] (ms).
pub const MAX_TEST_DELAY_MS: u64 = 5000;

/// What the sink did, at its end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SinkReport {
    /// Records handed to the sink.
    pub records: u64,
    /// Records dropped because the disk did not keep up (queue and block full), or still
    /// queued when [`FINAL_FLUSH`] ran out.
    pub dropped: u64,
}

/// A `Write` that takes one whole record per `write` call (as `Recorder` writes them) and
/// never blocks on the disk; see the module.
pub struct QueuedSink {
    cur: Option<Vec<u8>>,
    cur_records: u64,
    full: Option<SyncSender<(Vec<u8>, u64)>>,
    free: Receiver<Vec<u8>>,
    records: u64,
    dropped: u64,
    /// Longest wait for a free block; see the module.
    max_wait: Duration,
    /// A wait ran out: drop without waiting until a block is free again.
    stalled: bool,
    written: Arc<AtomicU64>,
    /// Blocks passed to the writer and not yet written.
    queued: Arc<AtomicUsize>,
    writer: Option<std::thread::JoinHandle<io::Result<()>>>,
    done: Receiver<()>,
}

impl QueuedSink {
    /// Start the writer thread on `file`; a record waits at most `max_wait` for a free block.
    pub fn new<W: Write + Send + 'static>(
        mut file: W,
        max_wait: Duration,
    ) -> io::Result<QueuedSink> {
        let delay = std::env::var(TEST_DELAY_ENV)
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            .map(|ms| Duration::from_millis(ms.min(MAX_TEST_DELAY_MS)));
        let (full_tx, full_rx) = sync_channel::<(Vec<u8>, u64)>(BLOCKS);
        let (free_tx, free_rx) = sync_channel::<Vec<u8>>(BLOCKS);
        for _ in 0..BLOCKS - 1 {
            // every block but the one being filled waits in the free list
            let _ = free_tx.try_send(Vec::with_capacity(BLOCK_BYTES));
        }
        let (done_tx, done_rx) = sync_channel::<()>(1);
        let written = Arc::new(AtomicU64::new(0));
        let w = Arc::clone(&written);
        let queued = Arc::new(AtomicUsize::new(0));
        let q = Arc::clone(&queued);
        let writer = std::thread::Builder::new()
            .name("recorder-writer".into())
            .spawn(move || {
                let mut result = Ok(());
                while let Ok((mut block, n)) = full_rx.recv() {
                    if result.is_ok() {
                        result = file.write_all(&block).and_then(|()| file.flush());
                        if result.is_ok() {
                            w.fetch_add(n, Ordering::Relaxed);
                        }
                    }
                    if let Some(d) = delay {
                        std::thread::sleep(d);
                    }
                    q.fetch_sub(1, Ordering::Relaxed);
                    block.clear();
                    let _ = free_tx.try_send(block);
                }
                let _ = done_tx.send(());
                result
            })?;
        Ok(QueuedSink {
            cur: Some(Vec::with_capacity(BLOCK_BYTES)),
            cur_records: 0,
            full: Some(full_tx),
            free: free_rx,
            records: 0,
            dropped: 0,
            max_wait,
            stalled: false,
            written,
            queued,
            writer: Some(writer),
            done: done_rx,
        })
    }

    /// Records dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Pass the block being filled to the writer, if there is room; keep it otherwise.
    fn try_pass(&mut self) {
        let Some(tx) = self.full.as_ref() else { return };
        let Some(block) = self.cur.take() else { return };
        if block.is_empty() {
            self.cur = Some(block);
            return;
        }
        self.queued.fetch_add(1, Ordering::Relaxed);
        match tx.try_send((block, self.cur_records)) {
            Ok(()) => self.cur_records = 0,
            Err(TrySendError::Full((b, _)) | TrySendError::Disconnected((b, _))) => {
                self.queued.fetch_sub(1, Ordering::Relaxed);
                self.cur = Some(b);
            }
        }
    }

    /// A free block: at once, or within `max_wait` unless a wait already ran out.
    fn take_free(&mut self) -> Option<Vec<u8>> {
        if let Ok(b) = self.free.try_recv() {
            self.stalled = false;
            return Some(b);
        }
        if self.max_wait.is_zero() || self.stalled {
            return None;
        }
        let b = self.free.recv_timeout(self.max_wait).ok();
        self.stalled = b.is_none();
        b
    }

    /// End: pass what is left, wait up to [`FINAL_FLUSH`] for the writer to put it on disk,
    /// and report. Records still queued then are counted dropped; a write error is returned.
    pub fn finish(mut self) -> io::Result<SinkReport> {
        let deadline = Instant::now() + FINAL_FLUSH;
        while self.cur.as_ref().is_some_and(|b| !b.is_empty()) && Instant::now() < deadline {
            self.try_pass();
            if self.cur.as_ref().is_some_and(|b| !b.is_empty()) {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        // closing the queue ends the writer once it has written what is queued
        self.full = None;
        let left = deadline.saturating_duration_since(Instant::now());
        let finished = self.done.recv_timeout(left).is_ok();
        let written = self.written.load(Ordering::Relaxed);
        let report = SinkReport {
            records: self.records,
            dropped: self.records.saturating_sub(written),
        };
        if finished {
            if let Some(h) = self.writer.take() {
                match h.join() {
                    Ok(r) => r?,
                    Err(_) => {
                        return Err(io::Error::other("the recorder's writer thread panicked"))
                    }
                }
            }
        } else {
            tracing::warn!(
                "recording: the disk did not take every record within {} s of the end; {} records dropped in all",
                FINAL_FLUSH.as_secs(),
                report.dropped
            );
        }
        Ok(report)
    }
}

impl Write for QueuedSink {
    /// One whole record (or the recording's header): queued, or dropped and counted.
    fn write(&mut self, rec: &[u8]) -> io::Result<usize> {
        self.records += 1;
        if self
            .cur
            .as_ref()
            .is_some_and(|b| b.len() + rec.len() > b.capacity())
        {
            // the queue has room for every block but the one being filled: this succeeds
            self.try_pass();
        }
        if self.cur.is_none() {
            self.cur = self.take_free();
        }
        match self.cur.as_mut() {
            Some(b) if b.len() + rec.len() <= b.capacity() => {
                b.extend_from_slice(rec);
                self.cur_records += 1;
            }
            _ => self.dropped += 1,
        }
        Ok(rec.len())
    }

    /// Hand the block to the writer when the writer is idle (never waits): records reach
    /// the disk a pass after they came, and while the disk is busy the blocks fill up
    /// instead of queueing small ones, so the queue holds its full 1 MiB.
    fn flush(&mut self) -> io::Result<()> {
        if self.queued.load(Ordering::Relaxed) == 0 {
            self.try_pass();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// A disk that takes a while per write, collecting what it got.
    struct Slow(Arc<Mutex<Vec<u8>>>, Duration);
    impl Write for Slow {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            std::thread::sleep(self.1);
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// A queued sink whose records wait at most `max_wait`, over a [`Slow`] disk taking
    /// `per_write`; and what the disk got.
    fn over_slow_disk(
        per_write: Duration,
        max_wait: Duration,
    ) -> (QueuedSink, Arc<Mutex<Vec<u8>>>) {
        let got = Arc::new(Mutex::new(Vec::new()));
        let s = QueuedSink::new(Slow(Arc::clone(&got), per_write), max_wait).unwrap();
        (s, got)
    }

    /// Finish `s`, which lost nothing: it took `records` records and dropped none, and the
    /// disk got `want`, in order.
    fn finish_lossless(s: QueuedSink, got: &Mutex<Vec<u8>>, records: u64, want: &[u8]) {
        let r = s.finish().unwrap();
        assert_eq!(
            r,
            SinkReport {
                records,
                dropped: 0
            }
        );
        assert_eq!(*got.lock().unwrap(), want);
    }

    #[test]
    fn a_disk_that_keeps_up_gets_every_record_in_order() {
        let (mut s, got) = over_slow_disk(Duration::ZERO, Duration::ZERO);
        let mut want = Vec::new();
        for k in 0..10_000u32 {
            let rec = [k.to_le_bytes(), k.to_be_bytes()].concat();
            want.extend_from_slice(&rec);
            s.write_all(&rec).unwrap();
            // 10 blocks of 8 kB in all: fewer than BLOCKS, so none waits, whatever the
            // writer thread's scheduling
            if k % 1000 == 999 {
                s.flush().unwrap();
            }
        }
        finish_lossless(s, &got, 10_000, &want);
    }

    #[test]
    fn a_sink_that_may_wait_loses_nothing_to_a_disk_that_is_merely_slow() {
        // 5 ms per block write, 2 MB of records (twice the 1 MiB of blocks): the writer
        // frees a block within 5 ms, well inside the 1 s a record may wait
        let (mut s, got) = over_slow_disk(Duration::from_millis(5), FAST_MAX_WAIT);
        let mut want = Vec::new();
        for k in 0..3_500u32 {
            let mut rec = [0u8; 600];
            rec[..4].copy_from_slice(&k.to_le_bytes());
            want.extend_from_slice(&rec);
            s.write_all(&rec).unwrap();
            s.flush().unwrap();
        }
        finish_lossless(s, &got, 3_500, &want);
    }

    #[test]
    fn a_stalled_disk_drops_whole_records_counted_and_never_blocks() {
        // 50 ms per write: 100 000 records of 600 bytes (60 MB) cannot get through
        let (mut s, got) = over_slow_disk(Duration::from_millis(50), Duration::ZERO);
        let t0 = Instant::now();
        for k in 0..100_000u32 {
            let mut rec = [0u8; 600];
            rec[..4].copy_from_slice(&k.to_le_bytes());
            s.write_all(&rec).unwrap();
            s.flush().unwrap();
        }
        // the producer never waited for the disk: 100 000 writes in far less than one
        // write per record of the disk (100 000 × 50 ms = 5000 s)
        assert!(t0.elapsed() < Duration::from_secs(20), "{:?}", t0.elapsed());
        let r = s.finish().unwrap();
        let bytes = got.lock().unwrap().len() as u64;
        assert_eq!(bytes % 600, 0, "only whole records reach the disk");
        assert_eq!(r.records, 100_000);
        assert_eq!(
            r.records - r.dropped,
            bytes / 600,
            "every record written or counted dropped"
        );
        assert!(r.dropped > 0);
    }
}
