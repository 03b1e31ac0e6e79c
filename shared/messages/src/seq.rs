//! Sequence and checksum monitoring of one publisher's stream, as every receiver does it
//! (ARCHITECTURE.md "Faults between services": detection in the receivers).
//!
//! [`SeqMonitor`] classifies each received message by its `header.seq` and CRC before any
//! service logic sees it:
//! - **new**: newer than anything seen; a jump of `n + 1` reports `n` samples missing;
//! - **late**: older than the newest but never seen (it fills a gap: `missing` goes down);
//! - **duplicate**: a sequence number seen before;
//! - **corrupt**: the CRC does not match (its `seq` is not trusted either).
//!
//! A corrupt message leaves a hole in the sequence numbers that is not a loss: the gap the
//! next good message reveals is first attributed to the corrupt messages received since the
//! last good one, and only the rest counts as missing. So with corruption alone `missing`
//! stays 0 and `corrupt` equals what was corrupted.
//!
//! Fixed size, allocation-free: a 64-sample window of the sequence numbers seen behind the
//! newest (a message later than that is counted late without filling its gap).

use crate::Message;

/// How far behind the newest a late message is still matched against its gap (samples).
pub const LATE_WINDOW: u64 = 64;

/// What one received message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqVerdict {
    /// Newer than every message seen; `missing` samples were skipped before it (new losses,
    /// after attributing holes to corrupt messages).
    New { missing: u64 },
    /// Older than the newest, never seen before: arrived out of order. `filled`: it was
    /// counted missing when its gap opened and no longer is.
    Late { filled: bool },
    /// Seen before.
    Duplicate,
    /// CRC mismatch.
    Corrupt,
}

/// Counters of a monitor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqCounters {
    /// Messages received (every verdict).
    pub received: u64,
    /// New messages.
    pub new: u64,
    /// Sequence numbers never received (so far; late arrivals take theirs back).
    pub missing: u64,
    /// Gaps opened (jumps in the sequence).
    pub gaps: u64,
    pub duplicates: u64,
    /// Late (out-of-order) arrivals.
    pub late: u64,
    /// CRC failures.
    pub corrupt: u64,
}

/// Monitor of one publisher's `seq` stream.
#[derive(Debug, Clone, Copy, Default)]
pub struct SeqMonitor {
    /// The sequence number expected first (0 for every padnav publisher); `None`: whatever
    /// comes first (a subscriber joining a stream under way, heartbeats).
    first: Option<u64>,
    newest: Option<u64>,
    /// Bit `i` set: `newest - i` was received (or accounted to a corrupt message).
    window: u64,
    /// Corrupt messages since the last good new one.
    corrupt_pending: u64,
    counters: SeqCounters,
}

impl SeqMonitor {
    /// A monitor expecting the stream to start at `first_seq`.
    pub fn new(first_seq: u64) -> Self {
        SeqMonitor {
            first: Some(first_seq),
            ..Default::default()
        }
    }

    /// A monitor that takes the first message it receives as the start of the stream.
    pub fn joining() -> Self {
        SeqMonitor::default()
    }

    pub fn counters(&self) -> SeqCounters {
        self.counters
    }

    /// The newest sequence number received.
    pub fn newest(&self) -> Option<u64> {
        self.newest
    }

    /// Classify one message.
    pub fn push<M: Message>(&mut self, m: &M) -> SeqVerdict {
        self.counters.received += 1;
        if !m.crc_ok() {
            self.counters.corrupt += 1;
            self.corrupt_pending += 1;
            return SeqVerdict::Corrupt;
        }
        self.push_seq(m.header().seq)
    }

    /// Classify a message known only by its CRC check and sequence number (a recording).
    pub fn push_checked(&mut self, crc_ok: bool, seq: u64) -> SeqVerdict {
        if !crc_ok {
            self.counters.received += 1;
            self.counters.corrupt += 1;
            self.corrupt_pending += 1;
            return SeqVerdict::Corrupt;
        }
        self.counters.received += 1;
        self.push_seq(seq)
    }

    /// Classify a sequence number whose message passed its CRC (not counted as received:
    /// [`SeqMonitor::push`] and [`SeqMonitor::push_checked`] do that).
    pub fn push_seq(&mut self, seq: u64) -> SeqVerdict {
        let (skipped, shift) = match self.newest {
            None => (self.first.map_or(0, |f| seq.saturating_sub(f)), 64),
            Some(n) if seq > n => (seq - n - 1, seq - n),
            Some(n) => {
                let d = n - seq;
                if d == 0 {
                    self.counters.duplicates += 1;
                    return SeqVerdict::Duplicate;
                }
                let mut filled = false;
                if d < LATE_WINDOW {
                    let bit = 1u64 << d;
                    if self.window & bit != 0 {
                        self.counters.duplicates += 1;
                        return SeqVerdict::Duplicate;
                    }
                    self.window |= bit;
                    filled = self.counters.missing > 0;
                    self.counters.missing = self.counters.missing.saturating_sub(1);
                }
                self.counters.late += 1;
                return SeqVerdict::Late { filled };
            }
        };
        self.window = if shift >= 64 { 0 } else { self.window << shift };
        self.window |= 1;
        // holes left by corrupt messages are those messages, not losses: the last ones of
        // the gap, marked seen
        let by_corrupt = skipped.min(self.corrupt_pending);
        self.corrupt_pending = 0;
        for i in 1..=by_corrupt.min(63) {
            self.window |= 1 << i;
        }
        let missing = skipped - by_corrupt;
        if missing > 0 {
            self.counters.gaps += 1;
            self.counters.missing += missing;
        }
        self.newest = Some(seq);
        self.counters.new += 1;
        SeqVerdict::New { missing }
    }

    /// The stream ended with `last_seq`: count what never came after the newest received.
    /// Returns the samples missing at the tail.
    pub fn finish(&mut self, last_seq: u64) -> u64 {
        let tail = match self.newest {
            Some(n) if last_seq > n => last_seq - n,
            Some(_) => 0,
            None => self.first.map_or(0, |f| (last_seq + 1).saturating_sub(f)),
        };
        let by_corrupt = tail.min(self.corrupt_pending);
        self.corrupt_pending = 0;
        let missing = tail - by_corrupt;
        if missing > 0 {
            self.counters.gaps += 1;
            self.counters.missing += missing;
        }
        if tail > 0 {
            self.newest = Some(last_seq);
            self.window = 0;
        }
        missing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ImuSample;

    fn msg(seq: u64) -> ImuSample {
        let mut s = ImuSample::default();
        s.header.seq = seq;
        s.seal();
        s
    }

    fn corrupt(seq: u64) -> ImuSample {
        let mut s = msg(seq);
        s.gyro_counts[0] ^= 1;
        s
    }

    #[test]
    fn gaps_late_fills_and_duplicates_are_told_apart() {
        let mut m = SeqMonitor::new(0);
        assert_eq!(m.push(&msg(0)), SeqVerdict::New { missing: 0 });
        assert_eq!(m.push(&msg(3)), SeqVerdict::New { missing: 2 });
        assert_eq!(m.push(&msg(1)), SeqVerdict::Late { filled: true });
        assert_eq!(m.push(&msg(1)), SeqVerdict::Duplicate);
        assert_eq!(m.push(&msg(3)), SeqVerdict::Duplicate);
        let c = m.counters();
        assert_eq!(
            (c.missing, c.gaps, c.late, c.duplicates, c.new),
            (1, 1, 1, 2, 2)
        );
        // 2 never came; the tail 4..=6 neither
        assert_eq!(m.finish(6), 3);
        assert_eq!(m.counters().missing, 4);
    }

    #[test]
    fn holes_of_corrupt_messages_are_not_losses() {
        let mut m = SeqMonitor::new(0);
        m.push(&msg(0));
        assert_eq!(m.push(&corrupt(1)), SeqVerdict::Corrupt);
        assert_eq!(m.push(&corrupt(2)), SeqVerdict::Corrupt);
        assert_eq!(m.push(&msg(3)), SeqVerdict::New { missing: 0 });
        // a corrupt message then a real loss
        m.push(&corrupt(4));
        assert_eq!(m.push(&msg(7)), SeqVerdict::New { missing: 2 });
        // the last sample corrupt: not a loss at the tail
        m.push(&corrupt(8));
        assert_eq!(m.finish(8), 0);
        let c = m.counters();
        assert_eq!((c.corrupt, c.missing, c.gaps), (4, 2, 1));
    }

    #[test]
    fn a_late_message_beyond_the_window_is_late_without_filling() {
        let mut m = SeqMonitor::new(0);
        m.push(&msg(0));
        m.push(&msg(2));
        m.push_seq(2 + LATE_WINDOW);
        assert_eq!(m.push(&msg(1)), SeqVerdict::Late { filled: false });
        let c = m.counters();
        assert_eq!((c.late, c.missing), (1, LATE_WINDOW));
        // a stream whose first message is late counts the leading gap
        let mut m = SeqMonitor::new(0);
        assert_eq!(m.push(&msg(5)), SeqVerdict::New { missing: 5 });
    }
}
