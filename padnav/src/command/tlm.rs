//! `padnav tlm decode <recording | --udp PORT> [--topic T] [--csv F]` and
//! `padnav tlm stats <recording>`: recordings and live CCSDS packets as CSV, and the
//! sequence accounting of a recording.
//!
//! CSV columns: `t_recv_ns` (recording: telemetry's receive time; UDP: this tool's), then
//! `seq_count` for packets, then every field of the topic's schema (`padnav_messages::schema`,
//! the same declarations the XTCE file is generated from), named as there (`header.seq`,
//! `gyro_counts[0]`, …), with units in the schema. Floats are written in Rust's shortest
//! round-trip form, so a value read back is the recorded value bit for bit.

use crate::cli::TlmCommand;
use crate::tlm::{decode_recording, decode_udp, load, parse_topic, Sinks};
use anyhow::{bail, Result};
use padnav_telemetry::accounting::Accounting;
use padnav_telemetry::record::topic_of;

pub fn run(cmd: &TlmCommand) -> Result<()> {
    match cmd {
        TlmCommand::Stats { recording } => {
            let rec = load(recording)?;
            let mut acc = Accounting::new();
            for r in &rec.records {
                if let Some(t) = topic_of(r.topic) {
                    acc.push_raw(t, &r.payload);
                }
            }
            println!(
                "{} — {} records{}",
                recording.display(),
                rec.records.len(),
                rec.truncation
                    .as_ref()
                    .map(|t| format!(" (truncated: {t})"))
                    .unwrap_or_default()
            );
            print!("{}", acc.table());
            Ok(())
        }
        TlmCommand::Decode(a) => {
            let only = a.topic.as_deref().map(parse_topic).transpose()?;
            let mut sinks = Sinks::new(only, a.csv.clone(), a.udp.is_some())?;
            match (&a.recording, a.udp) {
                (Some(p), _) => decode_recording(p, &mut sinks)?,
                (None, Some(port)) => decode_udp(port, a.seconds, &mut sinks)?,
                (None, None) => bail!("give a recording or --udp PORT"),
            }
            let rows = sinks.finish()?;
            if a.csv.is_some() {
                for (t, n) in rows {
                    eprintln!("{:<20} {n} rows", t.name());
                }
            }
            Ok(())
        }
    }
}
