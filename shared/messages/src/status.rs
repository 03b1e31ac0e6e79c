//! Status bits and enumerations carried in message fields, each declared once (with
//! [`enumeration!`] / [`bit_set!`]): the Rust values, their names and descriptions, and the
//! tables the XTCE and the decoders export come from these declarations.

bit_set! {
    /// `Header::status`: status and validity bits of a message.
    pub const STATUS_BITS = {
        /// The sample is valid (cleared by a producer that knows it is not).
        VALID = 0, "valid";
        /// The IMU saturated on at least one axis during the interval.
        SATURATED = 1, "saturated";
        /// The producer is degraded (e.g. navigation bridged a gap beyond its history).
        DEGRADED = 2, "degraded";
        /// The vehicle has lifted off (set from the liftoff sample on).
        IN_FLIGHT = 3, "in_flight";
        /// The producer resumed from a saved state after a restart.
        RESUMED = 4, "resumed";
        /// The producer's IMU input is faulty now (a frozen stream or a stuck axis); the
        /// state is held on the last good input.
        IMU_FAULT = 5, "imu_fault";
        /// The alignment's azimuth comes from gyrocompassing: no optical azimuth arrived.
        AZIMUTH_GYROCOMPASS = 6, "azimuth_gyrocompass";
    }
}

enumeration! {
    /// Alignment phase (`AlignState::phase`).
    pub enum AlignPhase {
        /// Coarse alignment: tilt from the mean specific force, azimuth from the theodolite.
        Coarse = 0, "coarse";
        /// Fine alignment: the PI loop (or the Kalman baseline) running.
        Fine = 1, "fine";
        /// The state at liftoff was handed to the navigation; the alignment has stopped.
        HandedOff = 2, "handed_off";
    }
}

enumeration! {
    /// Fine-alignment filter (`AlignState::filter`, `AlignHandoff::filter`).
    pub enum FilterId {
        /// The paper's PI loop.
        Pi = 0, "pi";
        /// The Kalman filter baseline.
        Kf = 1, "kf";
        /// The PI loop with its gains scheduled from wide to the paper's.
        PiScheduled = 2, "pi_scheduled";
    }
}

enumeration! {
    /// How liftoff became known (`AlignHandoff::liftoff_source`).
    pub enum LiftoffSource {
        /// Commanded by the sequencer at T0.
        Commanded = 1, "commanded";
        /// Detected from the accelerometers (sustained specific force).
        Detected = 2, "detected";
    }
}

enumeration! {
    /// Service ids (`Heartbeat::service`, `SequenceEvent::source`, `ControlCommand::target`
    /// and `source`).
    pub enum ServiceId {
        /// Every service (a command's target).
        All = 0, "all";
        /// The sensor: the 100 Hz clock master (simulator or file source).
        Sensor = 1, "sensor";
        /// Coarse and fine alignment on the pad.
        Alignment = 2, "alignment";
        /// Strapdown navigation in flight.
        Navigation = 3, "navigation";
        /// The recorder and downlink.
        Telemetry = 4, "telemetry";
        /// The sequencer.
        Flightctl = 5, "flightctl";
        /// An operator's tool on the bus (`padnav faults switch`): commands only.
        Operator = 6, "operator";
        /// The ground segment: a telecommand received on the uplink, checked and routed onto
        /// `control/command` by flightctl (commands only).
        Ground = 7, "ground";
    }
}

impl ServiceId {
    /// The service with this name (`sensor`, `alignment`, …; not `all`).
    pub fn named(n: &str) -> Option<ServiceId> {
        ServiceId::from_name(n).filter(|s| *s != ServiceId::All)
    }
}

enumeration! {
    /// Heartbeat states (`Heartbeat::state`), in the order a service goes through them.
    pub enum HeartbeatState {
        /// Creating its ports.
        Starting = 0, "starting";
        /// Attached to every publisher and every subscriber attached: ready for the countdown.
        Ready = 1, "ready";
        /// Working.
        Running = 2, "running";
        /// Finished its work (`last_sample_seq` = the last sample it processed); waits for Stop.
        Done = 3, "done";
        /// Stopping after Stop.
        Stopping = 4, "stopping";
    }
}

/// [`HeartbeatState`] as the `u32` the heartbeat carries.
pub mod hb {
    use super::HeartbeatState;
    pub const STARTING: u32 = HeartbeatState::Starting as u32;
    pub const READY: u32 = HeartbeatState::Ready as u32;
    pub const RUNNING: u32 = HeartbeatState::Running as u32;
    pub const DONE: u32 = HeartbeatState::Done as u32;
    pub const STOPPING: u32 = HeartbeatState::Stopping as u32;
}

enumeration! {
    /// Sequence event kinds (`SequenceEvent::kind`); from 20 on, detections.
    pub enum EventKind {
        /// Coarse alignment started.
        CoarseStart = 1, "coarse_start";
        /// Fine alignment started.
        FineStart = 2, "fine_start";
        /// Liftoff commanded (T0).
        LiftoffCommanded = 3, "liftoff_commanded";
        /// Liftoff seen in the accelerometers.
        LiftoffDetected = 4, "liftoff_detected";
        /// Stage-1 cutoff.
        Stage1Cutoff = 5, "stage1_cutoff";
        /// Kick motor ignition.
        KickIgnition = 6, "kick_ignition";
        /// Kick motor burnout.
        KickBurnout = 7, "kick_burnout";
        /// Satellite separation.
        SatelliteSeparation = 8, "satellite_separation";
        /// The run's end.
        EndOfRun = 9, "end_of_run";
        /// The sensor holds its clock before sample `value` (fast mode, at a process fault's
        /// time) until flightctl resumes it.
        Held = 10, "held";
        /// A telecommand from the ground was checked (flightctl): `value` is its result
        /// ([`TelecommandResult`]: 0 accepted, else the reason it was rejected), `count` the
        /// running count of telecommands with that result; the `uplink/telecommand` message
        /// beside it carries the rest.
        Telecommand = 11, "telecommand";
        /// Samples missing in the sequence numbers (`value` = the gap's length).
        Gap = 20, "gap";
        /// A sequence number seen again: ignored.
        Duplicate = 21, "duplicate";
        /// A sample older than the newest seen, arriving late: ignored.
        OutOfOrder = 22, "out_of_order";
        /// Checksum mismatch: rejected.
        Crc = 23, "crc";
        /// No sample within the deadline (real time).
        Stale = 24, "stale";
        /// Values beyond the plausibility limits: rejected.
        Implausible = 25, "implausible";
        /// NaN or infinity in a value field: rejected.
        NonFinite = 26, "non_finite";
        /// The IMU counts stopped changing on every axis (a frozen stream).
        Frozen = 27, "frozen";
        /// The IMU flagged saturation in a sample's status.
        Saturated = 28, "saturated";
        /// A service's heartbeat stopped arriving.
        HeartbeatLoss = 29, "heartbeat_loss";
        /// A service's process died (flightctl; `value` = its service id).
        DeadNode = 30, "dead_node";
        /// A service was restarted (flightctl; `value` = attempt).
        Restarted = 31, "restarted";
        /// A producer flagged itself degraded (`value` = samples it could not account for).
        Degraded = 32, "degraded";
        /// A fault injection was switched on or off by command (`value` = fault index).
        FaultCommand = 33, "fault_command";
        /// A gyro axis departs from the Earth rate + bias a still pad must show (the
        /// alignment's stuck-axis monitor; `value` = the S axis, 0..=2).
        StuckAxis = 34, "stuck_axis";
    }
}

enumeration! {
    /// Severity of an event (`SequenceEvent::severity`).
    pub enum Severity {
        /// A sequence event, or a fault absorbed with no effect (duplicate, late sample).
        Info = 0, "info";
        /// Data rejected or missing, bridged without loss of integrated motion.
        Warning = 1, "warning";
        /// A service or sensor channel failed; the flight goes on degraded.
        Error = 2, "error";
        /// Navigation cannot account for motion.
        Critical = 3, "critical";
    }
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

    /// Whether this kind is a detection.
    pub fn is_detection(self) -> bool {
        self as u32 >= Self::FIRST_DETECTION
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

enumeration! {
    /// Command kinds (`ControlCommand::kind`).
    pub enum CommandKind {
        /// Stop: finish and exit.
        Stop = 1, "stop";
        /// Liftoff at IMU sample `arg` (the countdown's T0, armed before the start).
        Liftoff = 2, "liftoff";
        /// Start publishing (sensor) / processing: every node is attached and ready.
        Start = 3, "start";
        /// The sensor has published its last sample, `arg`: drain what is queued and finish
        /// (a consumer that lost the last samples would otherwise wait for them).
        EndOfStream = 4, "end_of_stream";
        /// Switch fault `arg` of the scenario's `[[faults]]` list on (fault injection).
        FaultOn = 5, "fault_on";
        /// Switch fault `arg` off.
        FaultOff = 6, "fault_off";
        /// Sensor, fast mode: hold the clock before publishing sample `arg` (a process fault
        /// is due then) and announce it with a `held` event.
        Hold = 7, "hold";
        /// Sensor: resume after a hold.
        Resume = 8, "resume";
        /// Nothing: a no-op telecommand from the ground, routed to show the path works.
        Noop = 9, "noop";
        /// Alignment: an optical azimuth of the vehicle sent by the ground, `values` =
        /// [yaw of B in local NED (rad), its 1σ (rad)]; used like the theodolite's.
        GroundAzimuth = 10, "ground_azimuth";
        /// The countdown holds before liftoff sample `arg` (real time): liftoff is disarmed
        /// until a `CountdownResume`; the pad phase goes on.
        CountdownHold = 11, "countdown_hold";
        /// The countdown resumes: liftoff is armed again, at sample `arg`.
        CountdownResume = 12, "countdown_resume";
    }
}

enumeration! {
    /// Telecommand function codes of the uplink (`uplink/telecommand::command`; the packet
    /// layout and argument ranges are in `padnav_telemetry::uplink`).
    pub enum TelecommandCode {
        /// Unreadable: the datagram was rejected before its code was read.
        Unreadable = 0, "unreadable";
        /// Do nothing; acknowledged (checks the path end to end).
        Noop = 1, "noop";
        /// Switch fault `fault_index` of the run's `[[faults]]` on.
        FaultOn = 2, "fault_on";
        /// Switch fault `fault_index` off.
        FaultOff = 3, "fault_off";
        /// An optical azimuth measurement of the vehicle on the pad (value and 1σ).
        OpticalAzimuth = 4, "optical_azimuth";
        /// Hold the countdown (real time, before liftoff).
        CountdownHold = 5, "countdown_hold";
        /// Resume a held countdown.
        CountdownResume = 6, "countdown_resume";
    }
}

enumeration! {
    /// What became of a telecommand (`uplink/telecommand::result`).
    pub enum TelecommandResult {
        /// Checked and routed onto `control/command`.
        Accepted = 0, "accepted";
        /// The CRC-16 does not match the packet.
        BadCrc = 1, "bad_crc";
        /// Not the telecommand APID.
        UnknownApid = 2, "unknown_apid";
        /// Shorter or longer than its header or its command says.
        BadLength = 3, "bad_length";
        /// An argument outside its declared range.
        OutOfRange = 4, "out_of_range";
        /// A command not allowed in the run's phase or mode (e.g. a hold after liftoff).
        NotAllowedNow = 5, "not_allowed_now";
        /// A function code no command has.
        UnknownCommand = 6, "unknown_command";
        /// Not a version-0, unsegmented telecommand packet without secondary header.
        BadHeader = 7, "bad_header";
    }
}

enumeration! {
    /// Mode of time of a run (`run/identity::mode`).
    pub enum RunMode {
        /// As fast as possible, lossless.
        Fast = 0, "fast";
        /// The sensor paces the IMU rate.
        Realtime = 1, "realtime";
    }
}

enumeration! {
    /// Fix quality of a GPS receiver's solution (`gps/fix::quality`).
    pub enum GpsFixQuality {
        /// No fix: the receiver tracks too few satellites (an outage); position and velocity
        /// are 0 and their 1σ infinite.
        NoFix = 0, "no_fix";
        /// A standalone 3-D fix (code-phase position, Doppler velocity).
        Fix3d = 1, "fix_3d";
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_detection_kind_is_declared_and_named_once() {
        let dets: Vec<_> = EventKind::ALL
            .into_iter()
            .filter(|k| k.is_detection())
            .collect();
        assert_eq!(dets, EventKind::DETECTIONS.to_vec());
        for k in EventKind::ALL {
            assert_eq!(EventKind::from_u32(k as u32), Some(k));
            assert_eq!(EventKind::from_name(k.name()), Some(k));
        }
        let mut names: Vec<_> = EventKind::ALL.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), EventKind::ALL.len());
    }

    #[test]
    fn heartbeat_state_numbers_are_the_declared_ones() {
        assert_eq!(hb::DONE, 3);
        assert_eq!(hb::STOPPING, 4);
        assert_eq!(HeartbeatState::from_u32(3), Some(HeartbeatState::Done));
        assert_eq!(
            HeartbeatState::ENUMERATION.name_of(4),
            Some("stopping"),
            "the exported table names the same numbers"
        );
    }

    #[test]
    fn status_bits_are_named() {
        assert_eq!(STATUS_BITS.names_of(VALID | IN_FLIGHT), "valid|in_flight");
        assert_eq!(STATUS_BITS.names_of(1 << 9), "bit9");
    }
}
