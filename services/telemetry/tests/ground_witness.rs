//! Tools nobody here wrote check the downlink and its XTCE: `tests/ground/witness.py`
//! validates the generated XTCE against the XTCE 1.2 schema (lxml, the SpaceSystem.xsd that
//! LASP's space_packet_parser ships), parses every primary header with `spacepackets`,
//! checks every CRC with the standard library's CRC-CCITT, decodes every CUC time code itself
//! and every packet with space_packet_parser through the XTCE, and compares each parameter
//! with the message it came from (floats bit for bit). The packets travel a real UDP socket.
//! The Python packages are a CI requirement (`.ci/run` installs them): without them this test
//! fails, saying so.

use padnav_messages::status::{
    AlignPhase, CommandKind, EventKind, FilterId, GpsFixQuality, HeartbeatState, LiftoffSource,
    RunMode, ServiceId, Severity, TelecommandCode, TelecommandResult,
};
use padnav_messages::{schema::schema, Message, Topic};
use padnav_telemetry::downlink::{Downlink, TOPICS};
use padnav_telemetry::timecode::MissionClock;
use padnav_telemetry::xtce::{parameter_values, xtce_document, ParameterValue};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Run the witness on a config; its JSON summary, or the test fails with its words.
pub fn witness(config: &Path) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ground/witness.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(config)
        .output()
        .expect("python3 runs (the CI machine has Python)");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the independent witness failed (exit {:?}):\n{stderr}",
        out.status.code()
    );
    serde_json::from_slice(&out.stdout).expect("witness summary is JSON")
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("padnav-witness-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A message of `M` with random bytes, its enumerated fields set to declared values (a
/// ground system would flag others), then sealed.
fn random<M: Message>(rng: &mut ChaCha8Rng, k: u64) -> M {
    let mut m: M = bytemuck::Zeroable::zeroed();
    for b in bytemuck::bytes_of_mut(&mut m) {
        *b = rng.random();
    }
    let bytes = bytemuck::bytes_of_mut(&mut m);
    for f in schema(M::TOPIC) {
        if let padnav_messages::schema::FieldKind::Enum(e) = f.kind {
            let v = e.values[rng.random_range(0..e.values.len())].value;
            bytes[f.offset..f.offset + 4].copy_from_slice(&v.to_ne_bytes());
        }
    }
    let h = m.header_mut();
    h.sample_seq = k;
    // every other message names its sample only by number (a heartbeat's way)
    h.t_sample_ns = if k.is_multiple_of(2) {
        (k * 10_000_000) as i64
    } else {
        0
    };
    m.seal();
    m
}

#[test]
fn spacepackets_crc_cuc_and_space_packet_parser_agree_with_every_packet() {
    let dir = scratch("packets");
    let xtce = dir.join("padnav.xtce.xml");
    std::fs::write(&xtce, xtce_document()).unwrap();
    let utc_start = "2026-12-19T00:00:00.25Z";
    let t = padnav_config::Time {
        utc_start: Some(utc_start.into()),
        tai_minus_utc_s: 37,
    };
    let clock = MissionClock::from_config(&t, 10_000_000).unwrap();
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut dl = Downlink::new(rx.local_addr().unwrap(), [1; TOPICS], clock).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut expected = Vec::new();
    let mut capture = Vec::new();
    let mut buf = [0u8; 4096];
    for k in 0..12u64 {
        macro_rules! one {
            ($($ty:ty),*) => {$({
                let m: $ty = random(&mut rng, 1000 + k);
                assert!(dl.send(&m));
                let n = rx.recv(&mut buf).expect("the datagram within 5 s");
                capture.extend_from_slice(&(n as u32).to_be_bytes());
                capture.extend_from_slice(&buf[..n]);
                let vals: serde_json::Map<String, serde_json::Value> =
                    parameter_values(<$ty as Message>::TOPIC, bytemuck::bytes_of(&m))
                        .into_iter()
                        .map(|(name, v)| {
                            let s = match v {
                                ParameterValue::Int(i) => format!("i:{i}"),
                                ParameterValue::Float(x) => format!("f:{:016x}", x.to_bits()),
                                ParameterValue::Bit(b) => format!("b:{}", u8::from(b)),
                            };
                            (name, serde_json::Value::String(s))
                        })
                        .collect();
                expected.push(serde_json::Value::Object(vals));
            })*};
        }
        use padnav_messages::*;
        one!(
            ImuSample,
            OpticalAzimuth,
            Truth,
            AlignState,
            AlignHandoff,
            NavState,
            Heartbeat,
            SequenceEvent,
            ControlCommand,
            TelecommandAck,
            RunIdentity,
            TimeCorrelation,
            GpsFix
        );
    }
    std::fs::write(dir.join("capture.bin"), &capture).unwrap();
    std::fs::write(
        dir.join("expected.json"),
        serde_json::to_string(&expected).unwrap(),
    )
    .unwrap();
    let cfg = serde_json::json!({
        "xtce": xtce,
        "capture": dir.join("capture.bin"),
        "expected": dir.join("expected.json"),
        "utc_start": utc_start,
        "tai_minus_utc_s": 37,
        "period_ns": 10_000_000u64,
        "tolerance_s": 0.001,
    });
    let cfg_path = dir.join("witness.json");
    std::fs::write(&cfg_path, cfg.to_string()).unwrap();
    let s = witness(&cfg_path);
    assert_eq!(s["xsd"], "valid");
    assert_eq!(s["packets"], 12 * Topic::ALL.len() as u64);
    // a 2^-16 s code truncates: the decoded time is never more than 15.3 µs early
    assert!(s["max_time_error_s"].as_f64().unwrap() < 1.6e-5, "{s}");
    assert_eq!(s["by_apid"].as_object().unwrap().len(), Topic::ALL.len());
    // the enumerations, the bits, the time and the commands are declared
    let enums = [
        AlignPhase::ENUMERATION,
        FilterId::ENUMERATION,
        LiftoffSource::ENUMERATION,
        ServiceId::ENUMERATION,
        HeartbeatState::ENUMERATION,
        EventKind::ENUMERATION,
        Severity::ENUMERATION,
        CommandKind::ENUMERATION,
        TelecommandCode::ENUMERATION,
        TelecommandResult::ENUMERATION,
        RunMode::ENUMERATION,
        GpsFixQuality::ENUMERATION,
        padnav_messages::TOPIC_ENUMERATION,
    ];
    assert_eq!(s["enumerated_parameter_types"], enums.len() as u64, "{s}");
    assert_eq!(s["absolute_time_parameter_types"], 1);
    assert_eq!(
        s["bit_parameters"],
        (Topic::ALL.len() * padnav_messages::status::STATUS_BITS.bits.len()) as u64
    );
    let cmds: Vec<&str> = s["meta_commands"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    for c in [
        "noop",
        "fault_on",
        "fault_off",
        "optical_azimuth",
        "countdown_hold",
        "countdown_resume",
    ] {
        assert!(cmds.contains(&c), "{c} in {cmds:?}");
    }
    assert!(s["valid_ranges"].as_u64().unwrap() >= 3);
    eprintln!("witness summary: {s}");
    if std::env::var_os("PADNAV_KEEP_WITNESS").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
