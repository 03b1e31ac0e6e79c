//! The bus's errors: each names its topic (or service) and what went wrong.

use core::time::Duration;

use padnav_messages::Topic;

/// Every failure of the bus, named.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BusError {
    /// The run id is empty, too long or holds a character outside `[A-Za-z0-9_.-]`.
    #[error("invalid run id {0:?}: 1..=64 characters of [A-Za-z0-9_.-]")]
    InvalidRunId(String),
    /// A port or bus configuration is out of its documented range.
    #[error("bus configuration: {0}")]
    Config(String),
    /// The iceoryx2 config file could not be loaded.
    #[error("iceoryx2 config file {path}: {reason}")]
    ConfigFile { path: String, reason: String },
    /// An iceoryx2 call failed (`what` is the operation, `detail` iceoryx2's error).
    #[error("iceoryx2 {what} on {service}: {detail}")]
    Iceoryx {
        service: String,
        what: &'static str,
        detail: String,
    },
    /// A publish reached fewer subscribers than the publisher was told to expect: in fast
    /// mode this is a lost sample (an unattached, dead or dropped subscriber).
    #[error("{}: publish of seq {seq} reached {reached} of {expected} expected subscribers", .topic.name())]
    Undelivered {
        topic: Topic,
        seq: u64,
        reached: usize,
        expected: usize,
    },
    /// A subscriber's buffer stayed full for the whole back-pressure deadline: the
    /// subscriber is dead or stuck. The sample was discarded for that subscriber only.
    #[error("{}: a subscriber did not make room within {deadline:?} (dead or stuck) at seq {seq}", .topic.name())]
    Backpressure {
        topic: Topic,
        seq: u64,
        deadline: Duration,
    },
    /// Fewer subscribers than expected attached within the handshake timeout.
    #[error("{}: {attached} of {expected} subscribers attached within {timeout:?}", .topic.name())]
    HandshakeTimeout {
        topic: Topic,
        attached: usize,
        expected: usize,
        timeout: Duration,
    },
    /// Fewer publishers than a subscriber expects appeared within its attach timeout.
    #[error("{}: {found} of {expected} publishers appeared within {timeout:?}", .topic.name())]
    PublisherTimeout {
        topic: Topic,
        found: usize,
        expected: usize,
        timeout: Duration,
    },
    /// Two payload types claim the same topic on one in-process bus.
    #[error("{}: already carries another payload type", .topic.name())]
    TopicTypeClash { topic: Topic },
}

impl BusError {
    /// Shorthand for [`BusError::Iceoryx`].
    pub(crate) fn iox(service: &str, what: &'static str, detail: impl core::fmt::Debug) -> Self {
        let e = BusError::Iceoryx {
            service: service.to_string(),
            what,
            detail: format!("{detail:?}"),
        };
        // returned: the caller prints it, once
        tracing::debug!(target: "padnav_bus", "{e}");
        e
    }
}
