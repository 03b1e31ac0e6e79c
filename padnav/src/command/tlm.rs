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
use crate::tlm::{decode_recording, decode_udp, parse_topic, send, stats, Sinks};
use anyhow::{bail, Result};

pub fn run(cmd: &TlmCommand) -> Result<()> {
    match cmd {
        TlmCommand::Stats { recording } => {
            crate::say_raw!("{}", stats(recording)?);
            Ok(())
        }
        TlmCommand::Send(a) => send(a),
        TlmCommand::Decode(a) => {
            let only = a.topic.as_deref().map(parse_topic).transpose()?;
            let mut sinks = Sinks::new(only, a.csv.clone(), a.udp.is_some())?;
            match (&a.recording, &a.udp) {
                (Some(p), _) => decode_recording(p, &mut sinks)?,
                (None, Some(at)) => decode_udp(at, a.seconds, &mut sinks)?,
                (None, None) => bail!("give a recording or --udp [ADDR:]PORT"),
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
