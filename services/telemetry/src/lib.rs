//! padnav-telemetry — records every sample of every topic losslessly and accounts for
//! every sequence number.
//!
//! Face of the service: subscribes to every topic; writes the recording
//! ([`record`], format documented there); keeps per-topic sequence accounting
//! ([`accounting`]) and prints it at the end; downlinks every message as a CCSDS space
//! packet time-tagged with its sample's instant ([`ccsds`], [`downlink`], [`timecode`]),
//! described by a generated XTCE ([`xtce`]).
//!
//! The ground segment's other half lives here too, as library code others call: the
//! telecommand uplink and the run's identity and time correlation ([`uplink`],
//! [`ground`], owned by flightctl — see there why), and the CCSDS orbit messages of a run
//! ([`odm`]).

pub mod accounting;
pub mod ccsds;
pub mod downlink;
pub mod ground;
pub mod latency;
pub mod listen;
pub mod node;
pub mod odm;
pub mod reader;
pub mod record;
pub mod shell;
pub mod sink;
pub mod timecode;
pub mod uplink;
pub mod xtce;

/// The downlink a scenario's `[telemetry]` section asks for (None when disabled), its
/// packets time-tagged by `clock`.
pub fn downlink_from(
    t: &padnav_config::Telemetry,
    clock: timecode::MissionClock,
) -> std::io::Result<Option<downlink::Downlink>> {
    if !t.downlink {
        return Ok(None);
    }
    let ip: std::net::IpAddr = t.downlink_addr.parse().map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("telemetry.downlink_addr: {e}"),
        )
    })?;
    downlink::Downlink::new(
        std::net::SocketAddr::new(ip, t.downlink_port),
        t.decimation_by_id(),
        clock,
    )
    .map(Some)
}

/// File name of the XTCE packet definition in a run's output folder.
pub const XTCE_FILE: &str = "padnav.xtce.xml";

/// File name of the recording in a run's output folder.
pub const RECORDING_FILE: &str = "recording.pnr";

/// File of segment `n` of a run's recording: a recorder restarted after a kill writes the
/// next segment, `recording.1.pnr`, `recording.2.pnr`, … (segment 0 is [`RECORDING_FILE`]).
pub fn segment_file(n: usize) -> String {
    if n == 0 {
        RECORDING_FILE.to_string()
    } else {
        format!("recording.{n}.pnr")
    }
}

/// The first segment number of `dir` with no file yet.
pub fn next_segment(dir: &std::path::Path) -> usize {
    (0..)
        .find(|n| !dir.join(segment_file(*n)).exists())
        .unwrap_or(0)
}

/// A run's whole recording: every segment in `dir`, in order, as one (see
/// [`record::merge_segments`]).
pub fn read_run_recording(dir: &std::path::Path) -> Result<record::Recording, String> {
    let mut segments = Vec::new();
    for n in 0..next_segment(dir) {
        let path = dir.join(segment_file(n));
        let f =
            std::fs::File::open(&path).map_err(|e| format!("opening {}: {e}", path.display()))?;
        let r = reader::read_recording(std::io::BufReader::new(f))
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        segments.push(r);
    }
    if segments.is_empty() {
        return Err(format!("no {} in {}", RECORDING_FILE, dir.display()));
    }
    Ok(record::merge_segments(segments))
}
/// The latency and jitter summary beside the recording (JSON, [`latency::LatencySummary`]).
pub const LATENCY_FILE: &str = "latency.json";
/// The telemetry service's own counters and CPU cost (JSON, [`TelemetryCost`]).
pub const COST_FILE: &str = "telemetry.json";

/// What the telemetry service cost and did, written to [`COST_FILE`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TelemetryCost {
    pub records: u64,
    /// Records dropped because the disk did not keep up ([`sink::QueuedSink`]): the
    /// recording is incomplete by this many (0 in a complete one).
    #[serde(default)]
    pub records_dropped: u64,
    pub packets_sent: u64,
    pub send_errors: u64,
    /// User + system CPU time of the process, start to end (s).
    pub cpu_s: f64,
    /// Wall time of the process, start to end (s).
    pub wall_s: f64,
    /// `cpu_s / wall_s` × 100: the share of one core.
    pub cpu_percent_of_one_core: f64,
}

/// User + system CPU time this process has used (s), from `getrusage(RUSAGE_SELF)`.
pub fn process_cpu_s() -> f64 {
    // SAFETY: getrusage writes only into the zeroed struct we pass.
    let mut u: libc::rusage = unsafe { core::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::reader::read_recording;
    use super::record::*;
    use padnav_messages::{ImuSample, Message, NavState};

    /// Why reading `r` stopped early ("" when it did not).
    fn truncation(r: &Recording) -> &str {
        r.truncation.as_deref().unwrap_or("")
    }

    #[test]
    fn roundtrip_and_truncated_tail() {
        let mut rec = Recorder::new(Vec::new()).unwrap();
        for k in 0..10u64 {
            let mut s = ImuSample::default();
            s.header.seq = k;
            s.gyro_counts = [k as i64, 2, 3];
            s.seal();
            rec.write(&s, 1000 + k).unwrap();
        }
        let mut n = NavState {
            h_m: 12.5,
            ..Default::default()
        };
        n.seal();
        rec.write(&n, 5).unwrap();
        let unclosed = rec.into_inner();
        let r = read_recording(&unclosed[..]).unwrap();
        assert_eq!(r.records.len(), 11);
        assert!(truncation(&r).contains("no end record"));
        let mut rec = Recorder::new(Vec::new()).unwrap();
        for x in read_recording(&unclosed[..]).unwrap().records {
            rec.write_raw(x.topic, x.flags, x.t_recv_ns, &x.payload)
                .unwrap();
        }
        rec.finish().unwrap();
        let bytes = rec.into_inner();
        let r = read_recording(&bytes[..]).unwrap();
        assert_eq!(r.records.len(), 11);
        assert!(r.truncation.is_none());
        let s3: ImuSample = r.records[3].decode().unwrap();
        assert_eq!(s3.gyro_counts[0], 3);
        assert!(s3.crc_ok());
        assert_eq!(r.records[10].decode::<NavState>().unwrap().h_m, 12.5);
        // cut inside the last record: reads the 10 complete ones and reports the tail
        let cut = &unclosed[..unclosed.len() - 7];
        let r = read_recording(cut).unwrap();
        assert_eq!(r.records.len(), 10);
        assert!(truncation(&r).contains("incomplete record"));
        assert!(r.trailing_bytes > 0);
    }
}
