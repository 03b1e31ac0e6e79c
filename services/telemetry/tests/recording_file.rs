//! A recording written to a real file reads back whole; a file cut at any byte reads up to
//! its last complete record and reports the truncation (a cut exactly between records too:
//! the end record is missing).

use padnav_messages::{ImuSample, Message};
use padnav_telemetry::reader::read_recording;
use padnav_telemetry::record::Recorder;
use std::io::Write;

#[test]
fn a_file_cut_anywhere_reads_up_to_its_last_complete_record() {
    let path = std::env::temp_dir().join(format!("padnav-rec-{}.pnr", std::process::id()));
    let mut rec = Recorder::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    for k in 0..50u64 {
        let mut s = ImuSample {
            gyro_counts: [k as i64, 0, 0],
            ..Default::default()
        };
        s.header.seq = k;
        s.seal();
        rec.write(&s, k).unwrap();
    }
    rec.finish().unwrap();
    rec.into_inner().flush().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let whole = read_recording(&bytes[..]).unwrap();
    assert_eq!(whole.records.len(), 50);
    assert!(whole.truncation.is_none());
    // record: len + topic + flags + t_recv + payload + crc; the end record has 8 payload bytes
    let record_len = 20 + core::mem::size_of::<ImuSample>();
    let end_len = 20 + 8;
    let header_len = bytes.len() - 50 * record_len - end_len;
    for cut in header_len..bytes.len() {
        let r = read_recording(&bytes[..cut]).unwrap();
        let complete = ((cut - header_len) / record_len).min(50);
        assert_eq!(r.records.len(), complete, "cut at byte {cut}");
        let t = r
            .truncation
            .as_deref()
            .unwrap_or_else(|| panic!("cut at byte {cut} not reported"));
        if (cut - header_len).is_multiple_of(record_len) && complete <= 50 {
            assert!(t.contains("no end record"), "cut at byte {cut}: {t}");
        }
        for (i, x) in r.records.iter().enumerate() {
            let s: ImuSample = x.decode().unwrap();
            assert!(s.crc_ok() && s.header.seq == i as u64);
        }
    }
    let _ = std::fs::remove_file(&path);
}
