//! Status bits and enumerations carried in message fields.

/// `Header::status`: the sample is valid (cleared by a producer that knows it is not).
pub const VALID: u32 = 1 << 0;
/// `Header::status`: the IMU saturated on at least one axis during the interval.
pub const SATURATED: u32 = 1 << 1;
/// `Header::status`: the producer is degraded (e.g. navigation bridged a gap beyond its history).
pub const DEGRADED: u32 = 1 << 2;
/// `Header::status`: the vehicle has lifted off (set from the liftoff sample on).
pub const IN_FLIGHT: u32 = 1 << 3;
/// `Header::status`: the producer resumed from a saved state after a restart.
pub const RESUMED: u32 = 1 << 4;
/// `Header::status`: the producer's IMU input is faulty now (a frozen stream); the state
/// is held on the last good input.
pub const IMU_FAULT: u32 = 1 << 5;

/// Alignment phase (`AlignState::phase`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum AlignPhase {
    Coarse = 0,
    Fine = 1,
    HandedOff = 2,
}

/// Service ids (`Heartbeat::service`, `SequenceEvent::source`, `ControlCommand::target`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ServiceId {
    All = 0,
    Sensor = 1,
    Alignment = 2,
    Navigation = 3,
    Telemetry = 4,
    Flightctl = 5,
    /// An operator's tool on the bus (`padnav faults switch`): commands only.
    Operator = 6,
}

/// Sequence event kinds (`SequenceEvent::kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum EventKind {
    CoarseStart = 1,
    FineStart = 2,
    LiftoffCommanded = 3,
    LiftoffDetected = 4,
    Stage1Cutoff = 5,
    KickIgnition = 6,
    KickBurnout = 7,
    SatelliteSeparation = 8,
    EndOfRun = 9,
    /// The sensor holds its clock before sample `value` (fast mode, at a process fault's
    /// time) until flightctl resumes it.
    Held = 10,
    // ---- detections (a receiver saw something wrong; `SequenceEvent::topic` says where)
    /// Samples missing in the sequence numbers (`value` = the gap's length).
    Gap = 20,
    /// A sequence number seen again: ignored.
    Duplicate = 21,
    /// A sample older than the newest seen, arriving late: ignored.
    OutOfOrder = 22,
    /// Checksum mismatch: rejected.
    Crc = 23,
    /// No sample within the deadline (real time).
    Stale = 24,
    /// Values beyond the plausibility limits: rejected.
    Implausible = 25,
    /// NaN or infinity in a value field: rejected.
    NonFinite = 26,
    /// The IMU counts stopped changing on every axis (a frozen stream).
    Frozen = 27,
    /// The IMU flagged saturation in a sample's status.
    Saturated = 28,
    /// A service's heartbeat stopped arriving.
    HeartbeatLoss = 29,
    /// A service's process died (flightctl).
    DeadNode = 30,
    /// A service was restarted (flightctl; `value` = attempt).
    Restarted = 31,
    /// A producer flagged itself degraded (`value` = samples it could not account for).
    Degraded = 32,
    /// A fault injection was switched on or off by command (`value` = fault index).
    FaultCommand = 33,
    /// A gyro axis departs from the Earth rate + bias a still pad must show (the
    /// alignment's stuck-axis monitor; `value` = the S axis, 0..=2).
    StuckAxis = 34,
}

/// Severity of an event (`SequenceEvent::severity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u32)]
pub enum Severity {
    /// A sequence event, or a fault absorbed with no effect (duplicate, late sample).
    Info = 0,
    /// Data rejected or missing, bridged without loss of integrated motion.
    Warning = 1,
    /// A service or sensor channel failed; the flight goes on degraded.
    Error = 2,
    /// Navigation cannot account for motion.
    Critical = 3,
}

impl EventKind {
    /// First detection kind (kinds below are sequence events).
    pub const FIRST_DETECTION: u32 = 20;

    /// Every detection kind, in id order.
    pub const DETECTIONS: [EventKind; 15] = [
        EventKind::Gap,
        EventKind::Duplicate,
        EventKind::OutOfOrder,
        EventKind::Crc,
        EventKind::Stale,
        EventKind::Implausible,
        EventKind::NonFinite,
        EventKind::Frozen,
        EventKind::Saturated,
        EventKind::HeartbeatLoss,
        EventKind::DeadNode,
        EventKind::Restarted,
        EventKind::Degraded,
        EventKind::FaultCommand,
        EventKind::StuckAxis,
    ];

    /// The kind with this id.
    pub fn from_u32(v: u32) -> Option<EventKind> {
        use EventKind::*;
        [
            CoarseStart,
            FineStart,
            LiftoffCommanded,
            LiftoffDetected,
            Stage1Cutoff,
            KickIgnition,
            KickBurnout,
            SatelliteSeparation,
            EndOfRun,
            Held,
        ]
        .into_iter()
        .chain(Self::DETECTIONS)
        .find(|k| *k as u32 == v)
    }

    /// Whether this kind is a detection.
    pub fn is_detection(self) -> bool {
        self as u32 >= Self::FIRST_DETECTION
    }

    /// The name users read in reports and summaries (`gap`, `crc`, …).
    pub const fn name(self) -> &'static str {
        use EventKind::*;
        match self {
            CoarseStart => "coarse_start",
            FineStart => "fine_start",
            LiftoffCommanded => "liftoff_commanded",
            LiftoffDetected => "liftoff_detected",
            Stage1Cutoff => "stage1_cutoff",
            KickIgnition => "kick_ignition",
            KickBurnout => "kick_burnout",
            SatelliteSeparation => "satellite_separation",
            EndOfRun => "end_of_run",
            Held => "held",
            Gap => "gap",
            Duplicate => "duplicate",
            OutOfOrder => "out_of_order",
            Crc => "crc",
            Stale => "stale",
            Implausible => "implausible",
            NonFinite => "non_finite",
            Frozen => "frozen",
            Saturated => "saturated",
            HeartbeatLoss => "heartbeat_loss",
            DeadNode => "dead_node",
            Restarted => "restarted",
            Degraded => "degraded",
            FaultCommand => "fault_command",
            StuckAxis => "stuck_axis",
        }
    }

    /// The severity of this kind.
    pub const fn severity(self) -> Severity {
        use EventKind::*;
        match self {
            Duplicate | OutOfOrder | FaultCommand => Severity::Info,
            Gap | Crc | Stale | Implausible | NonFinite | Saturated | HeartbeatLoss | Restarted => {
                Severity::Warning
            }
            Frozen | StuckAxis | DeadNode => Severity::Error,
            Degraded => Severity::Critical,
            _ => Severity::Info,
        }
    }
}

/// Command kinds (`ControlCommand::kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandKind {
    Stop = 1,
    /// Liftoff at IMU sample `arg` (the countdown's T0, armed before the start).
    Liftoff = 2,
    /// Start publishing (sensor) / processing: every node is attached and ready.
    Start = 3,
    /// The sensor has published its last sample, `arg`: drain what is queued and finish
    /// (a consumer that lost the last samples would otherwise wait for them).
    EndOfStream = 4,
    /// Switch fault `arg` of the scenario's `[[faults]]` list on (fault injection).
    FaultOn = 5,
    /// Switch fault `arg` off.
    FaultOff = 6,
    /// Sensor, fast mode: hold the clock before publishing sample `arg` (a process fault is
    /// due then) and announce it with an [`EventKind::Held`] event.
    Hold = 7,
    /// Sensor: resume after a hold.
    Resume = 8,
}
