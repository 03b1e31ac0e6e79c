//! Sequence accounting per topic: received, gaps (with ranges), duplicates, out of order.

use padnav_messages::Topic;

/// Names of the service ids (padnav_messages::status::ServiceId) for the table.
pub const SOURCE_NAMES: [&str; 8] = [
    "all",
    "sensor",
    "alignment",
    "navigation",
    "telemetry",
    "flightctl",
    "operator",
    "ground",
];

/// Gap ranges an account keeps (the count of missing samples goes on past it): a stream
/// with thousands of gaps must not hold them all.
pub const MAX_GAP_RANGES: usize = 64;

/// Accounting of one topic's `seq` stream.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SeqAccount {
    pub received: u64,
    /// Messages whose payload CRC failed (their `seq` is not trusted, not accounted).
    pub corrupt: u64,
    /// Gap ranges not kept ([`MAX_GAP_RANGES`]).
    pub gaps_not_listed: u64,
    pub first: Option<u64>,
    pub last: Option<u64>,
    /// Missing ranges `[from, to]` (inclusive) between received sequence numbers (the first
    /// [`MAX_GAP_RANGES`]).
    pub gaps: Vec<(u64, u64)>,
    pub missing: u64,
    pub duplicates: u64,
    pub out_of_order: u64,
}

impl SeqAccount {
    /// Account one received sequence number.
    pub fn push(&mut self, seq: u64) {
        self.received += 1;
        match self.last {
            None => {
                self.first = Some(seq);
                self.last = Some(seq);
            }
            Some(last) if seq == last => self.duplicates += 1,
            Some(last) if seq < last => {
                // a late sample fills (part of) a gap, or repeats an old one
                if let Some(i) = self.gaps.iter().position(|&(a, b)| a <= seq && seq <= b) {
                    let (a, b) = self.gaps[i];
                    self.gaps.remove(i);
                    if a < seq {
                        self.gaps.insert(i, (a, seq - 1));
                    }
                    if seq < b {
                        self.gaps.insert(i + usize::from(a < seq), (seq + 1, b));
                    }
                    self.missing = self.missing.saturating_sub(1);
                    self.out_of_order += 1;
                } else {
                    self.duplicates += 1;
                }
            }
            Some(last) => {
                // seq > last here, so seq - last ≥ 1 and nothing wraps
                let skipped = seq - last - 1;
                if skipped > 0 {
                    if self.gaps.len() < MAX_GAP_RANGES {
                        self.gaps.push((last + 1, seq - 1));
                    } else {
                        self.gaps_not_listed += 1;
                    }
                    self.missing = self.missing.saturating_add(skipped);
                }
                self.last = Some(seq);
            }
        }
    }
}

/// Accounting for every topic, per publisher: topics with several publishers
/// (`health/heartbeat`, `sequence/events`) count each publisher's `seq` stream apart.
#[derive(Debug, Clone, Default)]
pub struct Accounting {
    /// `(topic, publisher service id (0 for single-publisher topics), account)`.
    pub topics: Vec<(Topic, u32, SeqAccount)>,
}

/// The publishing service of a payload on a multi-publisher topic (0 otherwise).
pub fn source_of(topic: Topic, payload: &[u8]) -> u32 {
    use padnav_messages::{Heartbeat, SequenceEvent};
    match topic {
        Topic::HealthHeartbeat if payload.len() == core::mem::size_of::<Heartbeat>() => {
            bytemuck::pod_read_unaligned::<Heartbeat>(payload).service
        }
        Topic::SequenceEvents if payload.len() == core::mem::size_of::<SequenceEvent>() => {
            bytemuck::pod_read_unaligned::<SequenceEvent>(payload).source
        }
        // flightctl's sequence, an operator's and the ground's commands number apart
        Topic::ControlCommand
            if payload.len() == core::mem::size_of::<padnav_messages::ControlCommand>() =>
        {
            bytemuck::pod_read_unaligned::<padnav_messages::ControlCommand>(payload).source
        }
        _ => 0,
    }
}

impl Accounting {
    pub fn new() -> Self {
        Accounting {
            topics: Vec::with_capacity(16),
        }
    }
    /// Account one message of `topic` from `source` with `seq`.
    pub fn push_from(&mut self, topic: Topic, source: u32, seq: u64) {
        self.account(topic, source).push(seq);
    }
    /// Account a raw payload (seq is the header's first field). A payload whose CRC fails
    /// is counted corrupt under its topic: its sequence number and publisher are not
    /// trusted.
    pub fn push_raw(&mut self, topic: Topic, payload: &[u8]) {
        self.push_checked(topic, payload, padnav_messages::raw_crc_ok(payload));
    }

    /// [`Self::push_raw`] with the payload's CRC already checked (`intact`), for a reader
    /// that checks each record once for all its consumers.
    pub fn push_checked(&mut self, topic: Topic, payload: &[u8], intact: bool) {
        if !intact {
            self.account(topic, 0).corrupt += 1;
            return;
        }
        let seq = padnav_messages::raw_seq(payload).unwrap_or(0);
        self.push_from(topic, source_of(topic, payload), seq);
    }

    fn account(&mut self, topic: Topic, source: u32) -> &mut SeqAccount {
        let i = match self
            .topics
            .iter()
            .position(|(t, s, _)| *t == topic && *s == source)
        {
            Some(i) => i,
            None => {
                self.topics.push((topic, source, SeqAccount::default()));
                self.topics.sort_by_key(|(t, s, _)| (*t, *s));
                self.topics
                    .iter()
                    .position(|(t, s, _)| *t == topic && *s == source)
                    .unwrap_or(0)
            }
        };
        &mut self.topics[i].2
    }
    /// Account a message.
    pub fn push<M: padnav_messages::Message>(&mut self, m: &M) {
        self.push_raw(M::TOPIC, bytemuck::bytes_of(m));
    }
    /// The account of a single-publisher topic (or the first publisher's).
    pub fn get(&self, topic: Topic) -> Option<&SeqAccount> {
        self.topics
            .iter()
            .find(|(t, _, _)| *t == topic)
            .map(|(_, _, a)| a)
    }
    /// A table, one line per topic that carried anything.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<30} {:>9} {:>9} {:>9} {:>6} {:>5} {:>5} {:>7}\n",
            "topic", "received", "first", "last", "gaps", "dup", "ooo", "corrupt"
        );
        for (t, src, a) in &self.topics {
            if a.received == 0 && a.corrupt == 0 {
                continue;
            }
            let name = if *src == 0 {
                t.name().to_string()
            } else {
                format!(
                    "{} <{}",
                    t.name(),
                    SOURCE_NAMES.get(*src as usize).unwrap_or(&"?")
                )
            };
            let opt = |v: Option<u64>| v.map_or_else(|| "-".to_string(), |x| x.to_string());
            s += &format!(
                "{:<30} {:>9} {:>9} {:>9} {:>6} {:>5} {:>5} {:>7}\n",
                name,
                a.received,
                opt(a.first),
                opt(a.last),
                a.missing,
                a.duplicates,
                a.out_of_order,
                a.corrupt
            );
            for (from, to) in a.gaps.iter().take(8) {
                s += &format!("{:<30}   missing {from}..={to}\n", "");
            }
            let more = a.gaps.len().saturating_sub(8) as u64 + a.gaps_not_listed;
            if more > 0 {
                s += &format!("{:<30}   … and {more} more gaps\n", "");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_duplicates_and_late_samples() {
        let mut a = SeqAccount::default();
        for s in [0, 1, 2, 5, 5, 6, 4, 9] {
            a.push(s);
        }
        assert_eq!(a.received, 8);
        assert_eq!(a.gaps, vec![(3, 3), (7, 8)]);
        assert_eq!(a.missing, 3);
        assert_eq!(a.duplicates, 1);
        assert_eq!(a.out_of_order, 1);
    }
}
