//! The ground segment against real runs on real UDP sockets (loopback): a ground station's
//! telecommands, built here byte by byte with this file's own CRC (not padnav's encoder),
//! command a real-time `padnav run`; its downlink's time codes, headers and CRCs are checked
//! by the independent witness (`services/telemetry/tests/ground/witness.py`: spacepackets,
//! binascii's CRC, space_packet_parser with the run's XTCE, the XTCE 1.2 schema); two
//! concurrent runs on different ports do not mix; the OPM and OEM of a run follow the ODM
//! standard's keywords and units and carry the summary's state.

use padnav_config::Scenario;
use padnav_messages::schema::schema;
use padnav_messages::status::{CommandKind, ServiceId, TelecommandResult};
use padnav_messages::{ControlCommand, Message, TelecommandAck, Topic};
use std::net::UdpSocket;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod common;
use common::{
    assert_success, mission, padnav, run_dir, run_summary, scenario_file, spawn_realtime, Scratch,
};

/// APID of the run/identity packets (0x100 + topic id, the downlink's table).
const IDENTITY_APID: u16 = 0x100 + Topic::RunIdentity as u16;
const ACK_APID: u16 = 0x100 + Topic::UplinkTelecommand as u16;
/// The telecommand APID the XTCE declares.
const TC_APID: u16 = 0x180;

/// CRC-16/CCITT-FALSE, bit by bit (poly 0x1021, init 0xFFFF): this test's own.
fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// A telecommand by hand: primary header (version 0, type 1, no secondary header, `apid`,
/// unsegmented, `seq`), function code, arguments, CRC.
fn tc(apid: u16, seq: u16, code: u16, args: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend_from_slice(&(0x1000 | apid).to_be_bytes());
    v.extend_from_slice(&(0xC000 | seq).to_be_bytes());
    v.extend_from_slice(&((2 + args.len() + 2 - 1) as u16).to_be_bytes());
    v.extend_from_slice(&code.to_be_bytes());
    v.extend_from_slice(args);
    let c = crc16(&v);
    v.extend_from_slice(&c.to_be_bytes());
    v
}

fn f64s(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_be_bytes()).collect()
}

/// The ground station's receiver: every datagram, in arrival order.
struct Ground {
    port: u16,
    got: Arc<Mutex<Vec<Vec<u8>>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Ground {
    fn new() -> Ground {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_millis(50)))
            .unwrap();
        let port = sock.local_addr().unwrap().port();
        let got = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (g, s) = (got.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while !s.load(Ordering::Relaxed) {
                if let Ok(n) = sock.recv(&mut buf) {
                    g.lock().unwrap().push(buf[..n].to_vec());
                }
            }
        });
        Ground {
            port,
            got,
            stop,
            thread: Some(thread),
        }
    }

    /// The uplink port the run announces in its first run/identity packet.
    fn uplink_port(&self, within: Duration) -> u16 {
        let at = 12 + field_offset(Topic::RunIdentity, "uplink_port");
        let t = Instant::now();
        while t.elapsed() < within {
            if let Some(d) = self
                .got
                .lock()
                .unwrap()
                .iter()
                .find(|d| apid(d) == IDENTITY_APID)
            {
                return u32::from_be_bytes(d[at..at + 4].try_into().unwrap()) as u16;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("no run/identity packet within {within:?}");
    }

    fn finish(mut self) -> Vec<Vec<u8>> {
        std::thread::sleep(Duration::from_millis(300));
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().unwrap();
        }
        std::mem::take(&mut *self.got.lock().unwrap())
    }
}

fn apid(d: &[u8]) -> u16 {
    (u16::from(d[0] & 0x07) << 8) | u16::from(d[1])
}

fn field_offset(t: Topic, name: &str) -> usize {
    schema(t)
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{}.{name}", t.name()))
        .offset
}

/// Run the independent witness on `datagrams` with the run's XTCE and time.
fn witness(dir: &Path, run: &Path, datagrams: &[Vec<u8>], sc: &Scenario) -> serde_json::Value {
    let mut capture = Vec::new();
    for d in datagrams {
        capture.extend_from_slice(&(d.len() as u32).to_be_bytes());
        capture.extend_from_slice(d);
    }
    let cap = dir.join("capture.bin");
    std::fs::write(&cap, capture).unwrap();
    let cfg = serde_json::json!({
        "xtce": run.join(padnav_telemetry::XTCE_FILE),
        "capture": cap,
        "utc_start": sc.time.utc_start.clone().unwrap(),
        "tai_minus_utc_s": sc.time.tai_minus_utc_s,
        "period_ns": (sc.dt_s() * 1e9).round() as u64,
        "tolerance_s": 0.001,
    });
    let p = dir.join("witness.json");
    std::fs::write(&p, cfg.to_string()).unwrap();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../services/telemetry/tests/ground/witness.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .arg(&p)
        .output()
        .expect("python3 runs");
    assert_success(&out, "the independent witness");
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A short real-time mission with the downlink to `port`, the uplink on any free port, the
/// run's UTC fixed.
fn downlinked_mission(pad_s: f64, flight_s: f64, port: u16) -> Scenario {
    let mut sc = mission(2.0, pad_s, flight_s);
    sc.telemetry.downlink_port = port;
    sc.uplink.port = Some(0);
    sc.time.utc_start = Some("2026-12-19T00:00:00Z".into());
    sc
}

/// A ground station commands a real-time run: a no-op, five bad telecommands (bad CRC,
/// unknown APID, short, an azimuth out of range, a fault index beyond the run's list), a
/// fault switched off, an optical azimuth, a countdown hold and resume. Each is acknowledged
/// with its result and counted by reason; the bad ones change nothing; the fault stops; the
/// liftoff moves by the hold; every downlinked packet's CUC decodes to its sample's instant
/// within 1 ms (the witness).
#[test]
fn a_ground_station_commands_a_realtime_run_and_reads_its_time() {
    let scratch = Scratch::new("ground");
    let ground = Ground::new();
    let sc = downlinked_mission(8.0, 3.0, ground.port);
    let (run, dir) = spawn_realtime(&scratch, &sc, "tc", &["--fault", "imu/samples:drop:p=0.05"]);
    let port = ground.uplink_port(Duration::from_secs(60));
    assert_ne!(port, 0, "the run announces its uplink");
    let t0 = Instant::now();
    let up = UdpSocket::bind("127.0.0.1:0").unwrap();
    let send = |d: &[u8]| {
        up.send_to(d, ("127.0.0.1", port)).unwrap();
        std::thread::sleep(Duration::from_millis(60));
    };
    let until = |s: f64| {
        let t = Duration::from_secs_f64(s);
        if let Some(w) = t.checked_sub(t0.elapsed()) {
            std::thread::sleep(w);
        }
    };
    let fault_off_0 = tc(TC_APID, 2, 3, &0u32.to_be_bytes());
    until(0.3);
    send(&tc(TC_APID, 1, 1, &[]));
    let mut bad_crc = fault_off_0.clone();
    bad_crc[9] ^= 0x40;
    send(&bad_crc);
    send(&tc(0x181, 3, 3, &0u32.to_be_bytes()));
    send(&fault_off_0[..fault_off_0.len() - 1]);
    send(&tc(TC_APID, 5, 4, &f64s(&[4.0, 1e-5])));
    send(&tc(TC_APID, 6, 3, &7u32.to_be_bytes()));
    until(1.6);
    send(&tc(TC_APID, 7, 3, &0u32.to_be_bytes()));
    send(&tc(TC_APID, 8, 4, &f64s(&[0.1, 1e-5])));
    until(2.6);
    send(&tc(TC_APID, 9, 5, &[]));
    until(3.6);
    send(&tc(TC_APID, 10, 6, &[]));
    let out = run.wait_with_output().unwrap();
    let datagrams = ground.finish();
    // the drop fault leaves samples missing: the run is DEGRADED (exit 4), not FAILED
    assert_eq!(
        out.status.code(),
        Some(4),
        "the run: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = run_dir(&dir);
    let rec = padnav_telemetry::read_run_recording(&d).unwrap();

    // every telecommand acknowledged, in order, with its result and the running counts
    let acks: Vec<TelecommandAck> = rec.records.iter().filter_map(|r| r.decode()).collect();
    use TelecommandResult as R;
    let results: Vec<u32> = acks.iter().map(|a| a.result).collect();
    let want = [
        R::Accepted,
        R::BadCrc,
        R::UnknownApid,
        R::BadLength,
        R::OutOfRange,
        R::OutOfRange,
        R::Accepted,
        R::Accepted,
        R::Accepted,
        R::Accepted,
    ]
    .map(|r| r as u32);
    assert_eq!(results, want, "acknowledgements in order");
    assert!(acks.iter().all(|a| a.crc_ok()));
    let last = acks.last().unwrap();
    assert_eq!((last.accepted, last.rejected), (5, 5));
    assert_eq!(
        [
            last.rejected_bad_crc,
            last.rejected_unknown_apid,
            last.rejected_bad_length,
            last.rejected_out_of_range,
            last.rejected_not_allowed_now,
            last.rejected_unknown_command,
            last.rejected_bad_header
        ],
        [1, 1, 1, 2, 0, 0, 0]
    );
    assert_eq!(acks[2].apid, 0x181);
    assert_eq!(acks[5].fault_index, 7);

    // only the accepted ones became commands, with the ground as their source
    let mut ground_cmds = Vec::new();
    let mut fault_off_at = None;
    let mut newest_imu = 0u64;
    for r in &rec.records {
        if let Some(c) = r.decode::<ControlCommand>() {
            if c.source == ServiceId::Ground as u32 {
                ground_cmds.push(c);
                if c.kind == CommandKind::FaultOff as u32 {
                    fault_off_at = Some(newest_imu);
                }
            }
        }
        if let Some(s) = r.decode::<padnav_messages::ImuSample>() {
            newest_imu = newest_imu.max(s.header.seq);
        }
    }
    let kinds: Vec<u32> = ground_cmds.iter().map(|c| c.kind).collect();
    assert_eq!(
        kinds,
        [
            CommandKind::Noop,
            CommandKind::FaultOff,
            CommandKind::GroundAzimuth,
            CommandKind::CountdownHold,
            CommandKind::CountdownResume
        ]
        .map(|k| k as u32),
        "the rejected telecommands made no command"
    );
    assert_eq!(ground_cmds[1].arg, 0);
    assert_eq!(ground_cmds[2].values, [0.1, 1e-5]);
    let o = padnav::chain::decode(&rec);
    let imu = o.accounting.get(Topic::ImuSamples).unwrap();
    let off_at = fault_off_at.unwrap();
    // the bad fault_off attempts changed nothing: samples were still dropped after them,
    // until the good one; none after it (a few samples of slack for the command's way)
    assert!(
        imu.gaps.iter().any(|(a, _)| *a > 60 && *a < off_at),
        "drops went on after the rejected telecommands: {:?}",
        imu.gaps
    );
    for (a, b) in &imu.gaps {
        assert!(
            *b <= off_at + 5,
            "samples {a}..={b} dropped after fault_off at {off_at}"
        );
    }
    // the ground's azimuth was taken by the alignment, like the theodolite's
    let faults: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("faults-alignment.json")).unwrap())
            .unwrap();
    let optical_msgs = o.accounting.get(Topic::OpticalAzimuth).unwrap().received;
    let accepted = faults.to_string();
    assert!(
        accepted.contains(&format!("\"optical_accepted\",{}", optical_msgs + 1))
            || accepted.contains(&format!("\"optical_accepted\":{}", optical_msgs + 1)),
        "the alignment accepted the {optical_msgs} theodolite readings and the ground's: {accepted}"
    );
    // the hold moved the liftoff: the handoff is at the resumed countdown's T0
    let hold = ground_cmds[3];
    let resume = ground_cmds[4];
    assert_eq!(hold.arg, sc.pad_samples());
    let held = resume.arg - sc.pad_samples();
    assert!((60..=160).contains(&held), "held {held} samples (~1 s)");
    let handoff = o.handoff.expect("a handoff");
    assert_eq!(handoff.header.sample_seq, resume.arg);
    assert_eq!(acks[9].liftoff_sample, resume.arg);
    let last_nav = o.nav.last().unwrap();
    assert_eq!(last_nav.header.sample_seq, resume.arg + sc.flight_samples());

    // the downlink, checked by tools nobody here wrote
    let s = witness(scratch.path(), &d, &datagrams, &sc);
    assert_eq!(s["xsd"], "valid");
    let n = s["packets"].as_u64().unwrap();
    assert_eq!(n as usize, datagrams.len());
    assert!(n > 2000, "{n} packets");
    assert!(
        s["max_time_error_s"].as_f64().unwrap() <= 0.001,
        "every packet's time within 1 ms: {s}"
    );
    assert_eq!(s["by_apid"][format!("{ACK_APID:#05x}")]["packets"], 10);
    println!(
        "{n} packets, max |CUC − instant| {} s; acks {results:?}; held {held} samples",
        s["max_time_error_s"]
    );
}

/// Two real-time runs at once, each with its downlink to its own ground station and its
/// uplink on its own port: each station hears one run only (one identity, counts from 0
/// without a jump), and a telecommand to one run is acknowledged by that run alone.
#[test]
fn two_concurrent_runs_on_different_ports_do_not_mix() {
    let scratch = Scratch::new("ground-two");
    let (ga, gb) = (Ground::new(), Ground::new());
    let (sa, sb) = (
        downlinked_mission(3.0, 1.0, ga.port),
        downlinked_mission(3.0, 1.0, gb.port),
    );
    let (ra, da) = spawn_realtime(&scratch, &sa, "a", &[]);
    let (rb, db) = spawn_realtime(&scratch, &sb, "b", &[]);
    let (pa, pb) = (
        ga.uplink_port(Duration::from_secs(60)),
        gb.uplink_port(Duration::from_secs(60)),
    );
    assert_ne!(pa, pb, "two uplinks, two ports");
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .send_to(&tc(TC_APID, 1, 1, &[]), ("127.0.0.1", pa))
        .unwrap();
    let (oa, ob) = (
        ra.wait_with_output().unwrap(),
        rb.wait_with_output().unwrap(),
    );
    assert_success(&oa, "run a");
    assert_success(&ob, "run b");
    let (xa, xb) = (ga.finish(), gb.finish());
    let id_at = 12 + field_offset(Topic::RunIdentity, "run_id_fnv64");
    let mut ids = Vec::new();
    for (dir, got) in [(&da, &xa), (&db, &xb)] {
        let name = run_dir(dir)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        // FNV-1a 64 of the run folder's name, computed here
        let fnv = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        });
        let mut count = std::collections::HashMap::new();
        for d in got.iter() {
            let c = u16::from_be_bytes([d[2], d[3]]) & 0x3FFF;
            let prev = count.insert(apid(d), c);
            assert_eq!(
                c,
                prev.map_or(0, |p| (p + 1) % 16384),
                "APID {:#x} of {name}: a foreign or lost packet",
                apid(d)
            );
            if apid(d) == IDENTITY_APID {
                let id = u64::from_be_bytes(d[id_at..id_at + 8].try_into().unwrap());
                assert_eq!(id, fnv, "{name}'s station hears another run's identity");
            }
        }
        assert!(count.contains_key(&IDENTITY_APID));
        ids.push(fnv);
    }
    assert_ne!(ids[0], ids[1]);
    let acks = |got: &[Vec<u8>]| got.iter().filter(|d| apid(d) == ACK_APID).count();
    assert_eq!(
        (acks(&xa), acks(&xb)),
        (1, 0),
        "the no-op reached run a only"
    );
}

/// The OPM of a run carries the summary's state at separation, and the OPM and OEM have
/// the ODM standard's required keywords (CCSDS 502.0-B-2 tables 3-1..3-3, 5-1..5-3) in
/// order, its units (km, km/s) and its epoch format.
#[test]
fn orbit_messages_follow_the_odm_and_carry_the_summary_state() {
    let scratch = Scratch::new("ground-odm");
    let mut sc = mission(2.0, 5.0, 20.0);
    sc.time.utc_start = Some("2026-12-19T00:00:00Z".into());
    let dir = scratch.join("odm");
    let out = padnav()
        .args(["run", "--scenario"])
        .arg(scenario_file(&scratch, &sc, "odm"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert_success(&out, "padnav run");
    let d = run_dir(&dir);
    let summary = run_summary(&d);
    let sep = &summary["navigation"]["separation"];
    // the epoch of the last state: liftoff at 5 s, 20 s of flight
    assert_eq!(sep["epoch_utc"], "2026-12-19T00:00:25.000000000");
    let epoch_re = |s: &str| {
        s.len() >= 19
            && s.as_bytes()[4] == b'-'
            && s.as_bytes()[10] == b'T'
            && s[..4].bytes().all(|c| c.is_ascii_digit())
            && !s.ends_with('Z')
    };
    for (file, who, kind) in [
        ("separation-navigation.opm", "navigation", "OPM"),
        ("separation-truth.opm", "truth", "OPM"),
        ("ascent-navigation.oem", "navigation", "OEM"),
        ("ascent-truth.oem", "truth", "OEM"),
    ] {
        let text = std::fs::read_to_string(d.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let kv: Vec<(String, String)> = text
            .lines()
            .filter(|l| l.contains(" = ") && !l.starts_with("COMMENT"))
            .map(|l| {
                let (k, v) = l.split_once(" = ").unwrap();
                (k.trim().to_string(), v.trim().to_string())
            })
            .collect();
        let keys: Vec<&str> = kv.iter().map(|(k, _)| k.as_str()).collect();
        let get = |k: &str| kv.iter().find(|(x, _)| x == k).map(|(_, v)| v.as_str());
        // the standard's mandatory keywords, in its order: the version, the header and
        // metadata both messages share, then the message's own
        let (version, own): (&str, &[&str]) = if kind == "OPM" {
            (
                "CCSDS_OPM_VERS",
                &["EPOCH", "X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT"],
            )
        } else {
            ("CCSDS_OEM_VERS", &["START_TIME", "STOP_TIME"])
        };
        let shared = [
            "CREATION_DATE",
            "ORIGINATOR",
            "OBJECT_NAME",
            "OBJECT_ID",
            "CENTER_NAME",
            "REF_FRAME",
            "TIME_SYSTEM",
        ];
        let required = std::iter::once(&version).chain(&shared).chain(own);
        let mut at = 0;
        for k in required {
            let i = keys[at..]
                .iter()
                .position(|x| x == k)
                .unwrap_or_else(|| panic!("{file}: {k} missing or out of order"));
            at += i + 1;
        }
        assert_eq!(get(&format!("CCSDS_{kind}_VERS")), Some("2.0"));
        assert_eq!(get("CENTER_NAME"), Some("EARTH"));
        assert!(
            [
                "EME2000", "GCRF", "GRC", "ICRF", "ITRF2000", "ITRF-93", "ITRF-97", "MCI", "TDR",
                "TEME", "TOD"
            ]
            .contains(&get("REF_FRAME").unwrap()),
            "{file}: REF_FRAME"
        );
        assert_eq!(get("TIME_SYSTEM"), Some("UTC"));
        assert!(epoch_re(get("CREATION_DATE").unwrap()));
        if kind == "OPM" {
            assert_eq!(get("EPOCH"), sep["epoch_utc"].as_str(), "{file}");
            let (r, v) = (&sep[format!("{who}_r_e_m")], &sep[format!("{who}_v_e_mps")]);
            // a component in km (km/s) with its unit: the summary's m (m/s) / 1000
            let component = |key: &str, unit: &str, summary: &serde_json::Value| {
                let (x, u) = get(key).unwrap().split_once(' ').unwrap();
                assert_eq!(u, unit, "{file}: {key} unit");
                let want = summary.as_f64().unwrap() / 1e3;
                assert!(
                    (x.parse::<f64>().unwrap() - want).abs() < 1e-9,
                    "{file}: {key} {x} vs {want}"
                );
            };
            for (i, (kp, kv_)) in [("X", "X_DOT"), ("Y", "Y_DOT"), ("Z", "Z_DOT")]
                .iter()
                .enumerate()
            {
                component(kp, "[km]", &r[i]);
                component(kv_, "[km/s]", &v[i]);
            }
        } else {
            assert!(text.contains("\nMETA_START\n") && text.contains("\nMETA_STOP\n"));
            let (start, stop) = (get("START_TIME").unwrap(), get("STOP_TIME").unwrap());
            assert_eq!(stop, sep["epoch_utc"].as_str().unwrap());
            let lines: Vec<Vec<&str>> = text
                .split("META_STOP")
                .nth(1)
                .unwrap()
                .lines()
                .filter(|l| !l.is_empty() && !l.starts_with("COMMENT"))
                .map(|l| l.split_whitespace().collect())
                .collect();
            // 1 Hz over 20 s of flight and the last state
            assert!(lines.len() >= 20, "{file}: {} ephemeris lines", lines.len());
            let mut prev = String::new();
            for l in &lines {
                assert_eq!(l.len(), 7, "{file}: epoch and six components");
                assert!(epoch_re(l[0]) && l[0] >= start && l[0] <= stop && l[0] > prev.as_str());
                prev = l[0].to_string();
                // km: a launch vehicle's position is 6,300–7,500 km from the centre
                let r: f64 = l[1..4]
                    .iter()
                    .map(|x| x.parse::<f64>().unwrap().powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!((6_300.0..7_500.0).contains(&r), "{file}: |r| {r} km");
            }
            assert_eq!(lines.first().unwrap()[0], start);
        }
    }
}
