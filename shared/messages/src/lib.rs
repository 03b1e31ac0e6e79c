//! Every topic and payload of padnav, declared once.
//!
//! Each payload is `#[repr(C)]`, fixed size, without pointers or padding (`bytemuck::Pod`
//! proves the latter at compile time), zero-copy sendable through iceoryx2 shared memory,
//! and starts with the common [`Header`]. Units are in the field names (`_rad`, `_mps`,
//! `_ns`, …) and frames in the names and doc comments: `_b` body, `_s` sensor, `_n` local
//! NED of the launch site, `_e` WGS-84 ECEF. Matrices are row-major `[[row0], [row1], [row2]]`.
//!
//! | topic | payload | rate | publisher |
//! |---|---|---|---|
//! | `imu/samples` | [`ImuSample`] | 100 Hz | sensor |
//! | `optical/azimuth` | [`OpticalAzimuth`] | 1 Hz on the pad | sensor |
//! | `sim/truth` | [`Truth`] | 100 Hz | sensor (sim only) |
//! | `align/state` | [`AlignState`] | 100 Hz on the pad | alignment |
//! | `align/handoff` | [`AlignHandoff`] | once, at liftoff | alignment |
//! | `nav/state` | [`NavState`] | 100 Hz in flight | navigation |
//! | `health/heartbeat` | [`Heartbeat`] | 10 Hz | every service |
//! | `sequence/events` | [`SequenceEvent`] | on event | flightctl, alignment, navigation |
//! | `control/command` | [`ControlCommand`] | on command | flightctl |

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

pub mod imu;
pub mod schema;
pub mod seq;
pub mod status;

/// The common header every payload starts with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[repr(C)]
pub struct Header {
    /// Per-topic sequence number, +1 per published message from 0 (gaps are detectable).
    pub seq: u64,
    /// The IMU sample (its `ImuSample::header.seq`) this message derives from.
    pub sample_seq: u64,
    /// Mission time of that IMU sample (ns since sensor power-on).
    pub t_sample_ns: i64,
    /// Monotonic clock at publish (ns, `CLOCK_MONOTONIC`); 0 in-process when not stamped.
    pub t_pub_ns: u64,
    /// Monotonic clock (ns, `CLOCK_MONOTONIC`) when the publisher had this message's input in
    /// hand: for a derived message (alignment, navigation), when it received the IMU sample
    /// `sample_seq`; for the sensor's samples in real time, the sample's release deadline.
    /// 0 when not stamped (fast-mode sensor, in-process). With `t_pub_ns` and the receive
    /// times this gives every hop's latency and every service's compute time.
    pub t_in_ns: u64,
    /// CRC-32 (IEEE 802.3) over the whole payload with this field set to 0.
    pub crc: u32,
    /// Status/validity bits, see [`status`].
    pub status: u32,
}

/// A payload type that travels on a topic.
pub trait Message: Pod + ZeroCopySend + core::fmt::Debug + Send + 'static {
    /// The topic this payload is published on.
    const TOPIC: Topic;
    /// The common header.
    fn header(&self) -> &Header;
    /// The common header, mutable.
    fn header_mut(&mut self) -> &mut Header;

    /// CRC-32 over the payload bytes with `header.crc` zeroed.
    fn compute_crc(&self) -> u32 {
        let mut copy = *self;
        copy.header_mut().crc = 0;
        crc32fast::hash(bytemuck::bytes_of(&copy))
    }
    /// Stamp the CRC (call last, after every other field is set).
    fn seal(&mut self) {
        let c = self.compute_crc();
        self.header_mut().crc = c;
    }
    /// Whether the stored CRC matches the payload.
    fn crc_ok(&self) -> bool {
        self.compute_crc() == self.header().crc
    }
}

/// The CRC check of a payload known only as bytes (a recording, a packet): the header's
/// `crc` field (CRC-32 over the payload with the field zeroed) against the bytes; `false`
/// for a payload shorter than the header.
pub fn raw_crc_ok(payload: &[u8]) -> bool {
    let at = core::mem::offset_of!(Header, crc);
    if payload.len() < core::mem::size_of::<Header>() {
        return false;
    }
    let stored = u32::from_le_bytes([
        payload[at],
        payload[at + 1],
        payload[at + 2],
        payload[at + 3],
    ]);
    let mut h = crc32fast::Hasher::new();
    h.update(&payload[..at]);
    h.update(&[0; 4]);
    h.update(&payload[at + 4..]);
    h.finalize() == stored
}

/// The `header.seq` of a payload known only as bytes (`None` if shorter than the header).
pub fn raw_seq(payload: &[u8]) -> Option<u64> {
    let b: [u8; 8] = payload.get(..8)?.try_into().ok()?;
    Some(u64::from_le_bytes(b))
}

/// Topics of the padnav bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u16)]
pub enum Topic {
    ImuSamples = 1,
    OpticalAzimuth = 2,
    SimTruth = 3,
    AlignState = 4,
    AlignHandoff = 5,
    NavState = 6,
    HealthHeartbeat = 7,
    SequenceEvents = 8,
    ControlCommand = 9,
}

impl Topic {
    /// Every topic, in id order.
    pub const ALL: [Topic; 9] = [
        Topic::ImuSamples,
        Topic::OpticalAzimuth,
        Topic::SimTruth,
        Topic::AlignState,
        Topic::AlignHandoff,
        Topic::NavState,
        Topic::HealthHeartbeat,
        Topic::SequenceEvents,
        Topic::ControlCommand,
    ];

    /// The topic's name as users write it (`imu/samples`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Topic::ImuSamples => "imu/samples",
            Topic::OpticalAzimuth => "optical/azimuth",
            Topic::SimTruth => "sim/truth",
            Topic::AlignState => "align/state",
            Topic::AlignHandoff => "align/handoff",
            Topic::NavState => "nav/state",
            Topic::HealthHeartbeat => "health/heartbeat",
            Topic::SequenceEvents => "sequence/events",
            Topic::ControlCommand => "control/command",
        }
    }

    /// Parse a topic name.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Numeric id (also the telemetry record's topic id).
    pub const fn id(self) -> u16 {
        self as u16
    }
}

macro_rules! impl_message {
    ($t:ty, $topic:expr) => {
        impl Message for $t {
            const TOPIC: Topic = $topic;
            #[inline]
            fn header(&self) -> &Header {
                &self.header
            }
            #[inline]
            fn header_mut(&mut self) -> &mut Header {
                &mut self.header
            }
        }
    };
}

/// One 100 Hz IMU output: **cumulative** AF-converter pulse counts since power-on, per
/// axis of the sensor frame S. Consumers difference consecutive samples; a lost message
/// therefore loses time resolution, never integrated angle or velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::ImuSample")]
#[repr(C)]
pub struct ImuSample {
    pub header: Header,
    /// Cumulative gyro pulses per S axis: `floor(Θ_S(t) / gyro_quantum_rad)`.
    pub gyro_counts: [i64; 3],
    /// Cumulative accelerometer pulses per S axis: `floor(V_S(t) / accel_quantum_mps)`.
    pub accel_counts: [i64; 3],
    /// Gyro pulse weight (rad/pulse); 2 arcsec on Naro-1.
    pub gyro_quantum_rad: f64,
    /// Accelerometer pulse weight (m/s per pulse); 1.7 mm/s on Naro-1.
    pub accel_quantum_mps: f64,
}
impl_message!(ImuSample, Topic::ImuSamples);

/// Optical (theodolite) measurement of the vehicle's azimuth on the pad.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::OpticalAzimuth")]
#[repr(C)]
pub struct OpticalAzimuth {
    pub header: Header,
    /// Measured yaw of B in N (rad).
    pub yaw_rad: f64,
    /// 1σ of the measurement (rad).
    pub sigma_rad: f64,
}
impl_message!(OpticalAzimuth, Topic::OpticalAzimuth);

/// Simulation truth at an IMU sample time (sim mode only; never used by the flight software).
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::Truth")]
#[repr(C)]
pub struct Truth {
    pub header: Header,
    /// Position of the IMU in ECEF (m).
    pub r_e_m: [f64; 3],
    /// Earth-relative velocity in ECEF (m/s).
    pub v_e_mps: [f64; 3],
    /// `C_B^E`, row-major.
    pub c_b_e: [[f64; 3]; 3],
    /// Geodetic latitude, longitude (rad) and height (m).
    pub lat_rad: f64,
    pub lon_rad: f64,
    pub h_m: f64,
    /// Earth-relative velocity in local NED (m/s).
    pub v_ned_mps: [f64; 3],
    /// 3-2-1 Euler angles of B in local NED: roll, pitch, yaw (rad).
    pub rpy_rad: [f64; 3],
    /// Specific force in B (m/s²) at the sample time.
    pub f_b_mps2: [f64; 3],
}
impl_message!(Truth, Topic::SimTruth);

/// The alignment's state, every sample on the pad.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::AlignState")]
#[repr(C)]
pub struct AlignState {
    pub header: Header,
    /// Phase: see [`status::AlignPhase`].
    pub phase: u32,
    /// Filter: 0 = PI loop, 1 = Kalman filter.
    pub filter: u32,
    /// Estimated `C_B^N`, row-major.
    pub c_b_n: [[f64; 3]; 3],
    /// 3-2-1 Euler angles of the estimate (rad).
    pub rpy_rad: [f64; 3],
    /// Gyro bias estimate in B (rad/s).
    pub bias_gyro_b_radps: [f64; 3],
    /// Accelerometer bias estimate in B (m/s²); horizontal components unobservable, 0.
    pub bias_accel_b_mps2: [f64; 3],
    /// Vertical accelerometer bias estimate (m/s², along N down-axis sense of `f_z`).
    pub bias_accel_vertical_mps2: f64,
    /// Vertical velocity estimate (m/s, down positive).
    pub vz_mps: f64,
    /// Filtered attitude error `e_f` driving the loop (rad, N).
    pub err_filtered_rad: [f64; 3],
    /// Samples consumed since power-on; samples rejected (corrupt, implausible, stale).
    pub samples_used: u64,
    pub samples_rejected: u64,
}
impl_message!(AlignState, Topic::AlignState);

/// The alignment's frozen state at the liftoff sample: what navigation starts from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::AlignHandoff")]
#[repr(C)]
pub struct AlignHandoff {
    /// `header.sample_seq` is the IMU sample the state is valid at (end of that sample's
    /// interval); navigation integrates every sample after it. `header.crc` is the checksum.
    pub header: Header,
    /// Filter that produced it: 0 = PI loop, 1 = Kalman filter.
    pub filter: u32,
    /// Liftoff source: 1 = commanded by the sequencer, 2 = detected from the accelerometers.
    pub liftoff_source: u32,
    /// Estimated `C_B^N` at the launch site, row-major.
    pub c_b_n: [[f64; 3]; 3],
    /// Gyro bias estimate in B (rad/s).
    pub bias_gyro_b_radps: [f64; 3],
    /// Accelerometer bias estimate in B (m/s²); horizontal components 0 (unobservable).
    pub bias_accel_b_mps2: [f64; 3],
    /// Vertical accelerometer bias estimate (m/s²).
    pub bias_accel_vertical_mps2: f64,
    /// Pad survey position: geodetic latitude, longitude (rad) and height (m).
    pub lat_rad: f64,
    pub lon_rad: f64,
    pub h_m: f64,
    /// Quality: 1σ tilt (rad) and azimuth (rad) uncertainty; last |V̂z| (m/s); last |e_f| (rad).
    pub tilt_sigma_rad: f64,
    pub yaw_sigma_rad: f64,
    pub vz_mps: f64,
    pub residual_rad: f64,
}
impl_message!(AlignHandoff, Topic::AlignHandoff);

/// Navigation state, every sample in flight.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::NavState")]
#[repr(C)]
pub struct NavState {
    pub header: Header,
    /// Position in ECEF (m).
    pub r_e_m: [f64; 3],
    /// Earth-relative velocity in ECEF (m/s).
    pub v_e_mps: [f64; 3],
    /// `C_B^E`, row-major.
    pub c_b_e: [[f64; 3]; 3],
    /// Geodetic latitude, longitude (rad), height (m).
    pub lat_rad: f64,
    pub lon_rad: f64,
    pub h_m: f64,
    /// Velocity in local NED (m/s).
    pub v_ned_mps: [f64; 3],
    /// 3-2-1 Euler angles of B in local NED (rad).
    pub rpy_rad: [f64; 3],
    /// Samples integrated since the handoff; samples missing (gaps bridged by cumulative counts).
    pub samples_integrated: u64,
    pub samples_missing: u64,
}
impl_message!(NavState, Topic::NavState);

/// Liveness of a service, 10 Hz.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::Heartbeat")]
#[repr(C)]
pub struct Heartbeat {
    pub header: Header,
    /// Service id: see [`status::ServiceId`].
    pub service: u32,
    /// 0 = starting, 1 = ready (attached to its publishers), 2 = running, 3 = stopping.
    pub state: u32,
    /// Last IMU sample processed.
    pub last_sample_seq: u64,
    /// Process id.
    pub pid: u64,
    /// What the service's last output said, for an operator's live display (flightctl's
    /// real-time status line): alignment = [horizontal filtered attitude error `|e_f|`
    /// (rad), vertical velocity estimate (m/s, down positive)]; navigation = [height above
    /// the WGS-84 ellipsoid (m), speed relative to the Earth (m/s)]; 0 for the others and
    /// before the first output.
    pub status: [f64; 2],
}
impl_message!(Heartbeat, Topic::HealthHeartbeat);

/// A sequence event (countdown, liftoff, staging) or a fault detection.
///
/// A detection (`kind` ≥ [`status::EventKind::FIRST_DETECTION`]) names the topic it was
/// seen on and carries the detecting service's running count of that kind on that topic,
/// so the last event of each (source, kind, topic) is the total and a lost event is visible
/// as a jump in `count`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::SequenceEvent")]
#[repr(C)]
pub struct SequenceEvent {
    pub header: Header,
    /// Event kind: see [`status::EventKind`].
    pub kind: u32,
    /// Source service id.
    pub source: u32,
    /// Topic id ([`Topic::id`]) a detection was seen on; 0 for sequence events.
    pub topic: u32,
    /// Severity: see [`status::Severity`].
    pub severity: u32,
    /// Event-specific value (the sample number; for a gap its length in samples; for a
    /// restart the attempt number; for degraded navigation the gap in samples).
    pub value: f64,
    /// Detections: this source's count of this kind on this topic, this one included.
    pub count: u64,
}
impl_message!(SequenceEvent, Topic::SequenceEvents);

/// A command to the services: from flightctl (the sequence), or from an operator's tool
/// (`padnav faults switch`) while the run goes on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("padnav::ControlCommand")]
#[repr(C)]
pub struct ControlCommand {
    pub header: Header,
    /// Command kind: see [`status::CommandKind`].
    pub kind: u32,
    /// Target service id (0 = all).
    pub target: u32,
    /// Command argument (e.g. the liftoff sample number).
    pub arg: u64,
    /// Sender: [`status::ServiceId::Flightctl`] or [`status::ServiceId::Operator`]; each
    /// numbers its commands in `header.seq` on its own.
    pub source: u32,
    pub _reserved: u32,
}
impl_message!(ControlCommand, Topic::ControlCommand);

/// Row-major array ↔ nalgebra-free helpers are in the services; here only the layout.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_detects_every_single_bit_flip() {
        let mut s = ImuSample {
            gyro_counts: [1, -2, 3],
            accel_counts: [40_000, 5, -6],
            gyro_quantum_rad: 9.696e-6,
            accel_quantum_mps: 0.0017,
            ..Default::default()
        };
        s.header.seq = 42;
        s.seal();
        assert!(s.crc_ok());
        let bytes = bytemuck::bytes_of(&s).to_vec();
        for bit in 0..bytes.len() * 8 {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            let m: ImuSample = bytemuck::pod_read_unaligned(&b);
            assert!(!m.crc_ok(), "flip of bit {bit} went undetected");
        }
    }

    #[test]
    fn raw_checks_agree_with_the_typed_ones() {
        let mut s = ImuSample::default();
        s.header.seq = 77;
        s.gyro_counts = [5, 6, 7];
        s.seal();
        let mut b = bytemuck::bytes_of(&s).to_vec();
        assert!(raw_crc_ok(&b));
        assert_eq!(raw_seq(&b), Some(77));
        b[60] ^= 4;
        assert!(!raw_crc_ok(&b));
        assert!(!raw_crc_ok(&b[..20]));
    }

    #[test]
    fn topic_names_roundtrip_and_ids_are_unique() {
        for t in Topic::ALL {
            assert_eq!(Topic::from_name(t.name()), Some(t));
        }
        let mut ids: Vec<u16> = Topic::ALL.iter().map(|t| t.id()).collect();
        ids.dedup();
        assert_eq!(ids.len(), Topic::ALL.len());
    }

    #[test]
    fn payloads_are_small_fixed_size() {
        assert_eq!(core::mem::size_of::<Header>(), 48);
        assert!(core::mem::size_of::<ImuSample>() <= 128);
        assert!(core::mem::size_of::<NavState>() <= 512);
    }
}
