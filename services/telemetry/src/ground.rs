//! The ground link flightctl owns: the telecommand uplink (UDP, [`crate::uplink`]), the
//! countdown a ground hold stops, and the run's identity and time correlation for the
//! downlink.
//!
//! Why flightctl and not the telemetry service: telemetry is optional to the flight software
//! (a killed recorder must not stop the flight, `padnav_runtime::plan::OPTIONAL`), and
//! `control/command` has one publisher the services wait for at start; flightctl is that
//! publisher, knows the phase (started, the armed liftoff, the sensor's last sample) that
//! decides whether a command is allowed now, and owns the countdown a hold stops. Its
//! sequencing loop polls the uplink's non-blocking socket once per pass (at most
//! [`MAX_TC_PER_POLL`] datagrams), so nothing on the 100 Hz path waits on the ground. The
//! telemetry service records and downlinks what this link publishes (`uplink/telecommand`,
//! `run/identity`, `time/correlation`, the routed `control/command`) while it lives; the
//! counts are flightctl's either way.
//!
//! Face: publishes `uplink/telecommand` (one per datagram: accepted or rejected with its
//! reason, running counts), a `sequence/events` `telecommand` event beside it, the accepted
//! command on `control/command` with source `ground`, and `run/identity` and
//! `time/correlation` at the start and every [`ANNOUNCE_PERIOD`].

use crate::timecode::{self, MissionClock};
use crate::uplink::{self, Received, Rejected};
use padnav_bus::{Bus, BusError, Publish};
use padnav_config::Scenario;
use padnav_messages::status::{
    CommandKind, EventKind, RunMode, ServiceId, Severity, TelecommandCode, TelecommandResult,
};
use padnav_messages::{
    ControlCommand, RunIdentity, SequenceEvent, TelecommandAck, TimeCorrelation, Topic,
};
use padnav_runtime::{event_pub, Mode};
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// Identity and time correlation go out at the start and then this often: a ground station
/// that joins late knows the run within 10 s.
pub const ANNOUNCE_PERIOD: Duration = Duration::from_secs(10);
/// Most datagrams taken per pass of flightctl's loop (a pass is ≤ 100 ms): a flood of
/// telecommands costs the sequencer bounded work; the rest wait in the socket buffer.
pub const MAX_TC_PER_POLL: usize = 32;
/// A hold is accepted only this long before the armed liftoff (s): every service takes the
/// command within a drain period (20 ms) in real time, far inside it, so no service has
/// lifted off when the others hold.
pub const HOLD_MIN_LEAD_S: f64 = 2.0;
/// A ground azimuth is accepted only this long before liftoff (s), for the same reason.
pub const AZIMUTH_MIN_LEAD_S: f64 = 1.0;

/// Errors of opening the link.
#[derive(Debug, thiserror::Error)]
pub enum GroundError {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("uplink.port = {port}: cannot listen on {addr}: {source} (set [uplink] port = 0 for any free port, or enabled = false)")]
    Bind {
        addr: SocketAddr,
        port: u16,
        #[source]
        source: std::io::Error,
    },
    #[error("uplink.addr: `{0}` is not an IP address")]
    Addr(String),
    #[error(transparent)]
    Time(#[from] timecode::TimeError),
}

/// Where flightctl's sequence is, as the checks need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Phase {
    /// The Start command went out.
    pub started: bool,
    /// The sensor's last sample, from its heartbeat.
    pub last_sample: u64,
}

/// Running counts of the uplink.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct UplinkCounts {
    pub accepted: u64,
    pub rejected: u64,
    /// Per [`TelecommandResult`] value (index = the value; 0 = accepted).
    pub by_result: [u64; 8],
}

/// The uplink's socket: bound as `[uplink]` says (see [`bind`]).
#[derive(Debug)]
pub struct UplinkSocket {
    socket: UdpSocket,
    local: SocketAddr,
}

impl UplinkSocket {
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }
}

/// Bind the uplink: `port` absent → `default` or, if another process holds it, a free port
/// (warned); `Some(0)` → a free port; `Some(p)` → exactly `p` or an error naming the key.
/// Non-blocking.
pub fn bind(addr: &str, port: Option<u16>, default: u16) -> Result<UplinkSocket, GroundError> {
    let ip: IpAddr = addr
        .parse()
        .map_err(|_| GroundError::Addr(addr.to_string()))?;
    let try_bind = |p: u16| {
        let at = SocketAddr::new(ip, p);
        UdpSocket::bind(at).map_err(|source| GroundError::Bind {
            addr: at,
            port: p,
            source,
        })
    };
    let socket = match port {
        Some(p) => try_bind(p)?,
        None => match try_bind(default) {
            Ok(s) => s,
            Err(GroundError::Bind { source, .. })
                if source.kind() == std::io::ErrorKind::AddrInUse =>
            {
                let s = try_bind(0)?;
                tracing::warn!(
                    "uplink: {ip}:{default} is in use (another run?); this run listens on {} instead ({} says which)",
                    s.local_addr().map(|a| a.to_string()).unwrap_or_default(),
                    Topic::RunIdentity.name()
                );
                s
            }
            Err(e) => return Err(e),
        },
    };
    socket
        .set_nonblocking(true)
        .map_err(|source| GroundError::Bind {
            addr: SocketAddr::new(ip, port.unwrap_or(default)),
            port: port.unwrap_or(default),
            source,
        })?;
    let local = socket.local_addr().map_err(|source| GroundError::Bind {
        addr: SocketAddr::new(ip, port.unwrap_or(default)),
        port: port.unwrap_or(default),
        source,
    })?;
    Ok(UplinkSocket { socket, local })
}

/// FNV-1a, 64 bits (Fowler–Noll–Vo; offset basis and prime of the FNV reference).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET_BASIS, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// The countdown as the ground can change it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Countdown {
    /// The armed liftoff sample; None while held.
    armed: Option<u64>,
    /// While held: the samples that were left to liftoff at the hold.
    remaining: u64,
}

/// The ground link (module doc).
pub struct GroundLink<B: Bus> {
    uplink: Option<UplinkSocket>,
    /// The ground's own `control/command` publisher: its commands number apart from
    /// flightctl's (the recording accounts each source's `header.seq` on its own).
    cmd: B::Pub<ControlCommand>,
    ack: B::Pub<TelecommandAck>,
    ident: B::Pub<RunIdentity>,
    corr: B::Pub<TimeCorrelation>,
    identity: RunIdentity,
    clock: MissionClock,
    mode: Mode,
    period_ns: u64,
    rate_hz: f64,
    n_faults: usize,
    countdown: Countdown,
    counts: UplinkCounts,
    last_announce: Option<Instant>,
    buf: Vec<u8>,
}

impl<B: Bus> GroundLink<B> {
    /// Create the link's publishers (call with flightctl's other publishers, before its
    /// subscribers) and, in real time with `[uplink] enabled`, bind the uplink. `liftoff` is
    /// the countdown's T0 as the scenario plans it.
    pub fn open(bus: &B, sc: &Scenario, mode: Mode, liftoff: u64) -> Result<Self, GroundError> {
        let ack = bus.publisher::<TelecommandAck>(&event_pub(mode, Topic::UplinkTelecommand))?;
        // like flightctl's: delivery is the services' business (they take commands between
        // samples), none is required
        let cmd = bus.publisher::<ControlCommand>(&padnav_bus::PubConfig {
            expected_subscribers: 0,
            optional_subscribers: 0,
            ..event_pub(mode, Topic::ControlCommand)
        })?;
        let ident = bus.publisher::<RunIdentity>(&event_pub(mode, Topic::RunIdentity))?;
        let corr = bus.publisher::<TimeCorrelation>(&event_pub(mode, Topic::TimeCorrelation))?;
        let period_ns = (sc.dt_s() * 1e9).round() as u64;
        let mut time = sc.time.clone();
        time.resolve_utc_start(timecode::wall_clock_unix_ns());
        let clock = MissionClock::from_config(&time, period_ns)?;
        let uplink = if mode == Mode::Realtime && sc.uplink.enabled {
            let u = bind(
                &sc.uplink.addr,
                sc.uplink.port,
                padnav_config::ground::DEFAULT_UPLINK_PORT,
            )?;
            tracing::info!(addr = %u.local_addr(), "uplink listening for telecommands");
            Some(u)
        } else {
            None
        };
        let version = |s: &str| s.parse::<u32>().unwrap_or(0);
        let mut identity = RunIdentity {
            run_id_fnv64: fnv1a64(bus.run_id().as_str().as_bytes()),
            scenario_fnv64: toml::to_string(sc)
                .map(|t| fnv1a64(t.as_bytes()))
                .unwrap_or(0),
            version: [
                version(env!("CARGO_PKG_VERSION_MAJOR")),
                version(env!("CARGO_PKG_VERSION_MINOR")),
                version(env!("CARGO_PKG_VERSION_PATCH")),
            ],
            mode: match mode {
                Mode::Fast => RunMode::Fast as u32,
                Mode::Realtime => RunMode::Realtime as u32,
            },
            seed: sc.run.seed,
            imu_rate_hz: sc.imu.rate_hz,
            liftoff_sample: liftoff,
            uplink_port: uplink
                .as_ref()
                .map_or(0, |u| u32::from(u.local_addr().port())),
            flightctl_pid: std::process::id(),
            ..Default::default()
        };
        identity.header.status = padnav_messages::status::VALID;
        Ok(GroundLink {
            uplink,
            cmd,
            ack,
            ident,
            corr,
            identity,
            clock,
            mode,
            period_ns,
            rate_hz: sc.imu.rate_hz,
            n_faults: sc.faults.len(),
            countdown: Countdown {
                armed: Some(liftoff),
                remaining: 0,
            },
            counts: UplinkCounts::default(),
            last_announce: None,
            buf: vec![0; 4096],
        })
    }

    /// The uplink's address, if it listens.
    pub fn uplink_addr(&self) -> Option<SocketAddr> {
        self.uplink.as_ref().map(UplinkSocket::local_addr)
    }

    /// The liftoff sample armed now (None while a ground hold lasts).
    pub fn liftoff_sample(&self) -> Option<u64> {
        self.countdown.armed
    }

    /// The counts so far.
    pub fn counts(&self) -> &UplinkCounts {
        &self.counts
    }

    /// The run's identity as it goes out.
    pub fn identity(&self) -> &RunIdentity {
        &self.identity
    }

    /// One pass of flightctl's loop: announce when due, take the telecommands waiting
    /// (at most [`MAX_TC_PER_POLL`]), check each, route the accepted ones onto
    /// `control/command`, acknowledge every one (the event on flightctl's `ev`). Never
    /// blocks on the socket.
    pub fn poll<E>(&mut self, phase: Phase, ev: &mut E) -> Result<(), BusError>
    where
        E: Publish<SequenceEvent>,
    {
        if phase.started
            && self
                .last_announce
                .is_none_or(|t| t.elapsed() >= ANNOUNCE_PERIOD)
        {
            self.announce(phase)?;
        }
        for _ in 0..MAX_TC_PER_POLL {
            let Some(u) = self.uplink.as_ref() else {
                return Ok(());
            };
            let (n, from) = match u.socket.recv_from(&mut self.buf) {
                Ok(x) => x,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(()),
                Err(e) => {
                    tracing::warn!("uplink: receiving: {e}");
                    return Ok(());
                }
            };
            // a datagram that filled the buffer was longer than any telecommand: the check
            // sees it whole-length-wrong either way
            let len = n.min(uplink::MAX_TC_LEN + 1);
            let verdict = uplink::decode(&self.buf[..len]);
            self.handle(verdict, phase, from, ev)?;
        }
        Ok(())
    }

    fn header_at(&self, phase: Phase) -> padnav_messages::Header {
        let t_sample_ns =
            (phase.last_sample.saturating_mul(self.period_ns)).min(i64::MAX as u64) as i64;
        padnav_messages::Header::valid(0, phase.last_sample, t_sample_ns)
    }

    /// Publish the identity and the time correlation now.
    pub fn announce(&mut self, phase: Phase) -> Result<(), BusError> {
        self.identity.liftoff_sample = self.countdown.armed.unwrap_or(0);
        let mut id = self.identity;
        id.header = self.header_at(phase);
        self.ident.publish(&mut id)?;
        self.ident.flush()?;
        let h = self.header_at(phase);
        let mut c = TimeCorrelation {
            header: h,
            utc_start_unix_ns: self
                .clock
                .utc_start_unix_ns()
                .clamp(i64::MIN as i128, i64::MAX as i128) as i64,
            tai_minus_utc_s: self.clock.tai_minus_utc_s(),
            cuc_epoch_s: self.clock.cuc(0).seconds(),
            cuc_p_field: u32::from(timecode::P_FIELD),
            cuc_octets: 42,
            wall_utc_unix_ns: timecode::wall_clock_unix_ns()
                .clamp(i64::MIN as i128, i64::MAX as i128) as i64,
        };
        self.corr.publish(&mut c)?;
        self.corr.flush()?;
        self.last_announce = Some(Instant::now());
        Ok(())
    }

    /// The phase check of an intact telecommand: the command to route, or why not now.
    fn route(
        &mut self,
        got: &Received,
        phase: Phase,
    ) -> Result<ControlCommand, (TelecommandResult, String)> {
        use TelecommandResult as R;
        let not_now = |why: &str| Err((R::NotAllowedNow, why.to_string()));
        let lead = |s: f64| (s * self.rate_hz).round() as u64;
        let before_liftoff = |min_lead: u64| match self.countdown.armed {
            None => true,
            Some(t0) => phase.last_sample.saturating_add(min_lead) < t0,
        };
        let mut c = ControlCommand {
            header: self.header_at(phase),
            target: ServiceId::All as u32,
            source: ServiceId::Ground as u32,
            ..Default::default()
        };
        match got.code {
            Some(TelecommandCode::Noop) => c.kind = CommandKind::Noop as u32,
            Some(code @ (TelecommandCode::FaultOn | TelecommandCode::FaultOff)) => {
                if !phase.started {
                    return not_now("before the start");
                }
                let i = got.args[0] as usize;
                if i >= self.n_faults {
                    return Err((
                        R::OutOfRange,
                        format!("fault_index {i}: the run has {} fault(s)", self.n_faults),
                    ));
                }
                c.kind = if code == TelecommandCode::FaultOn {
                    CommandKind::FaultOn as u32
                } else {
                    CommandKind::FaultOff as u32
                };
                c.arg = i as u64;
            }
            Some(TelecommandCode::OpticalAzimuth) => {
                if !phase.started || !before_liftoff(lead(AZIMUTH_MIN_LEAD_S)) {
                    return not_now(
                        "only on the pad, after the start, at least 1 s before liftoff",
                    );
                }
                c.kind = CommandKind::GroundAzimuth as u32;
                c.target = ServiceId::Alignment as u32;
                c.values = [got.args[0], got.args[1]];
            }
            Some(TelecommandCode::CountdownHold) => {
                if self.mode != Mode::Realtime {
                    return not_now("a countdown hold needs real time");
                }
                let Some(t0) = self.countdown.armed else {
                    return not_now("the countdown is held already");
                };
                if !phase.started || !before_liftoff(lead(HOLD_MIN_LEAD_S)) {
                    return not_now("only after the start and at least 2 s before liftoff");
                }
                self.countdown = Countdown {
                    armed: None,
                    remaining: t0 - phase.last_sample,
                };
                c.kind = CommandKind::CountdownHold as u32;
                c.arg = t0;
            }
            Some(TelecommandCode::CountdownResume) => {
                if self.countdown.armed.is_some() {
                    return not_now("the countdown is not held");
                }
                let t0 = phase.last_sample + self.countdown.remaining;
                self.countdown.armed = Some(t0);
                c.kind = CommandKind::CountdownResume as u32;
                c.arg = t0;
            }
            Some(TelecommandCode::Unreadable) | None => {
                return Err((R::UnknownCommand, "no command".into()));
            }
        }
        Ok(c)
    }

    fn handle<E>(
        &mut self,
        verdict: Result<Received, Rejected>,
        phase: Phase,
        from: SocketAddr,
        ev: &mut E,
    ) -> Result<(), BusError>
    where
        E: Publish<SequenceEvent>,
    {
        let (got, outcome) = match verdict {
            Ok(got) => {
                let r = self.route(&got, phase);
                (got, r)
            }
            Err(rej) => (rej.got, Err((rej.result, rej.detail))),
        };
        let result = match &outcome {
            Ok(_) => TelecommandResult::Accepted,
            Err((r, _)) => *r,
        };
        let countdown_changed = matches!(
            (&outcome, got.code),
            (
                Ok(_),
                Some(TelecommandCode::CountdownHold | TelecommandCode::CountdownResume)
            )
        );
        let mut routed = None;
        match outcome {
            Ok(mut c) => {
                self.counts.accepted += 1;
                self.cmd.publish(&mut c)?;
                self.cmd.flush()?;
                tracing::info!(%from, command = got.code.map_or("?", |c| c.name()), seq = got.seq_count, "telecommand accepted and routed");
                routed = Some(c);
            }
            Err((r, detail)) => {
                self.counts.rejected += 1;
                tracing::warn!(%from, reason = r.name(), "telecommand rejected: {detail}");
            }
        }
        self.counts.by_result[(result as usize).min(7)] += 1;
        let code = got.code.unwrap_or(TelecommandCode::Unreadable);
        let by = |r: TelecommandResult| self.counts.by_result[r as usize];
        let mut ack = TelecommandAck {
            header: self.header_at(phase),
            apid: u32::from(got.apid),
            seq_count: u32::from(got.seq_count),
            command: code as u32,
            result: result as u32,
            length_octets: got.length.min(u32::MAX as usize) as u32,
            fault_index: match code {
                TelecommandCode::FaultOn | TelecommandCode::FaultOff => {
                    got.args[0].min(f64::from(u32::MAX)) as u32
                }
                _ => 0,
            },
            azimuth_rad: if code == TelecommandCode::OpticalAzimuth {
                got.args[0]
            } else {
                0.0
            },
            azimuth_sigma_rad: if code == TelecommandCode::OpticalAzimuth {
                got.args[1]
            } else {
                0.0
            },
            liftoff_sample: routed.map_or(0, |c| if countdown_changed { c.arg } else { 0 }),
            accepted: self.counts.accepted,
            rejected: self.counts.rejected,
            rejected_bad_crc: by(TelecommandResult::BadCrc),
            rejected_unknown_apid: by(TelecommandResult::UnknownApid),
            rejected_bad_length: by(TelecommandResult::BadLength),
            rejected_out_of_range: by(TelecommandResult::OutOfRange),
            rejected_not_allowed_now: by(TelecommandResult::NotAllowedNow),
            rejected_unknown_command: by(TelecommandResult::UnknownCommand),
            rejected_bad_header: by(TelecommandResult::BadHeader),
        };
        self.ack.publish(&mut ack)?;
        self.ack.flush()?;
        let mut e = padnav_runtime::event(
            EventKind::Telecommand,
            ServiceId::Flightctl,
            phase.last_sample,
            ack.header.t_sample_ns,
            result as u32 as f64,
        );
        e.topic = u32::from(Topic::UplinkTelecommand.id());
        e.severity = if result == TelecommandResult::Accepted {
            Severity::Info as u32
        } else {
            Severity::Warning as u32
        };
        e.count = by(result);
        ev.publish(&mut e)?;
        ev.flush()?;
        if countdown_changed && phase.started {
            self.announce(phase)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_reference_values() {
        // FNV-1a 64 test vectors of the FNV reference (draft-eastlake-fnv): "" and "a"
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn the_default_port_falls_back_a_named_one_is_refused() {
        let held = UdpSocket::bind("127.0.0.1:0").unwrap();
        let p = held.local_addr().unwrap().port();
        // absent port: the default taken → a free one
        let u = bind("127.0.0.1", None, p).unwrap();
        assert_ne!(u.local_addr().port(), p);
        assert_ne!(u.local_addr().port(), 0);
        // a named port held by another: refused, naming the key
        let e = bind("127.0.0.1", Some(p), 10025).unwrap_err().to_string();
        assert!(
            e.contains("uplink.port") && e.contains(&p.to_string()),
            "{e}"
        );
        assert!(bind("127.0.0.1", Some(0), 10025).is_ok());
        assert!(bind("nowhere", Some(0), 10025)
            .unwrap_err()
            .to_string()
            .contains("uplink.addr"));
    }
}
