//! Recordings and live CCSDS packets as CSV, and a recording's sequence accounting
//! (`padnav tlm`).
//!
//! CSV columns: `t_recv_ns` (recording: telemetry's receive time; UDP: this tool's), then
//! `seq_count` for packets, then every field of the topic's schema (`padnav_messages::schema`,
//! the same declarations the XTCE file is generated from), named as there (`header.seq`,
//! `gyro_counts[0]`, …), with units in the schema. Floats are written in Rust's shortest
//! round-trip form, so a value read back is the recorded value bit for bit.

use anyhow::{bail, Context, Result};
use padnav_messages::schema::{schema, Value};
use padnav_messages::Topic;
use padnav_telemetry::record::{read_recording, topic_of, Recording};
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

pub fn parse_topic(s: &str) -> Result<Topic> {
    Topic::from_name(s).with_context(|| {
        let names: Vec<&str> = Topic::ALL.iter().map(|t| t.name()).collect();
        format!("unknown topic `{s}` (topics: {})", names.join(", "))
    })
}

/// The CSV header of a topic.
pub fn csv_header(topic: Topic, packets: bool) -> String {
    let mut h = String::from("t_recv_ns");
    if packets {
        h.push_str(",seq_count");
    }
    for f in schema(topic) {
        h.push(',');
        h.push_str(f.name);
    }
    h
}

fn push_values(line: &mut String, values: impl Iterator<Item = Value>) {
    use std::fmt::Write as _;
    for v in values {
        let _ = write!(line, ",{v}");
    }
}

/// One CSV row of a recorded payload (native layout).
pub fn csv_row(topic: Topic, t_recv_ns: u64, payload: &[u8]) -> String {
    let mut line = t_recv_ns.to_string();
    push_values(
        &mut line,
        schema(topic)
            .iter()
            .filter_map(|f| f.ty.read_ne(payload.get(f.offset..)?)),
    );
    line
}

/// Where the rows of each topic go.
pub struct Sinks {
    only: Option<Topic>,
    csv: Option<PathBuf>,
    packets: bool,
    open: BTreeMap<Topic, Box<dyn Write>>,
    rows: BTreeMap<Topic, u64>,
}

impl Sinks {
    pub fn new(only: Option<Topic>, csv: Option<PathBuf>, packets: bool) -> Result<Sinks> {
        if only.is_none() && csv.is_none() {
            bail!("name a --topic to print its CSV, or give --csv DIR for one file per topic");
        }
        if let (None, Some(d)) = (only, &csv) {
            std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
        }
        Ok(Sinks {
            only,
            csv,
            packets,
            open: BTreeMap::new(),
            rows: BTreeMap::new(),
        })
    }

    fn row(&mut self, topic: Topic, line: &str) -> Result<()> {
        if self.only.is_some_and(|t| t != topic) {
            return Ok(());
        }
        if !self.open.contains_key(&topic) {
            let mut w: Box<dyn Write> = match (&self.csv, self.only) {
                (None, _) => Box::new(std::io::BufWriter::new(std::io::stdout())),
                (Some(p), Some(_)) => Box::new(std::io::BufWriter::new(
                    std::fs::File::create(p)
                        .with_context(|| format!("creating {}", p.display()))?,
                )),
                (Some(d), None) => {
                    let p = d.join(format!("{}.csv", topic.name().replace('/', "_")));
                    Box::new(std::io::BufWriter::new(
                        std::fs::File::create(&p)
                            .with_context(|| format!("creating {}", p.display()))?,
                    ))
                }
            };
            writeln!(w, "{}", csv_header(topic, self.packets))?;
            self.open.insert(topic, w);
        }
        if let Some(w) = self.open.get_mut(&topic) {
            writeln!(w, "{line}")?;
        }
        *self.rows.entry(topic).or_default() += 1;
        Ok(())
    }

    pub fn finish(mut self) -> Result<BTreeMap<Topic, u64>> {
        for w in self.open.values_mut() {
            w.flush().context("writing the CSV")?;
        }
        Ok(self.rows)
    }
}

/// Read a recording, reporting a truncated tail on stderr.
pub fn load(path: &Path) -> Result<Recording> {
    let f = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let rec = read_recording(std::io::BufReader::new(f))
        .with_context(|| format!("reading {}", path.display()))?;
    if let Some(t) = &rec.truncation {
        eprintln!(
            "warning: {}: {t} ({} bytes after the last complete record)",
            path.display(),
            rec.trailing_bytes
        );
    }
    Ok(rec)
}

pub fn decode_recording(path: &Path, sinks: &mut Sinks) -> Result<()> {
    let rec = load(path)?;
    let mut unknown = 0u64;
    for r in &rec.records {
        let Some(topic) = topic_of(r.topic) else {
            unknown += 1;
            continue;
        };
        sinks.row(topic, &csv_row(topic, r.t_recv_ns, &r.payload))?;
    }
    if unknown > 0 {
        eprintln!("warning: {unknown} records of topics this build does not know were skipped");
    }
    Ok(())
}

pub fn decode_udp(port: u16, seconds: Option<f64>, sinks: &mut Sinks) -> Result<()> {
    use padnav_telemetry::ccsds;
    let sock = std::net::UdpSocket::bind(("127.0.0.1", port))
        .with_context(|| format!("binding UDP port {port}"))?;
    sock.set_read_timeout(Some(std::time::Duration::from_millis(100)))?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, std::sync::Arc::clone(&stop))
            .context("installing the signal handler")?;
    }
    let t0 = std::time::Instant::now();
    let mut buf = [0u8; 65_536];
    let (mut bad, mut total) = (0u64, 0u64);
    let mut last: BTreeMap<u16, u16> = BTreeMap::new();
    let mut jumps = 0u64;
    let tty = std::io::stderr().is_terminal();
    eprintln!("listening on 127.0.0.1:{port} (Ctrl-C to stop)");
    while !stop.load(std::sync::atomic::Ordering::Relaxed)
        && seconds.is_none_or(|s| t0.elapsed().as_secs_f64() < s)
    {
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(e) => return Err(e).context("receiving"),
        };
        total += 1;
        let t = padnav_bus::clock::monotonic_ns();
        match ccsds::decode(&buf[..n]) {
            Ok(p) => {
                if let Some(prev) = last.insert(p.apid, p.seq_count) {
                    if p.seq_count != (prev + 1) % ccsds::SEQ_COUNT_MODULUS {
                        jumps += 1;
                        tracing::warn!(
                            apid = p.apid,
                            prev,
                            now = p.seq_count,
                            "sequence count jumps"
                        );
                    }
                }
                let mut line = format!("{t},{}", p.seq_count);
                push_values(&mut line, p.values().map(|(_, v)| v));
                sinks.row(p.topic, &line)?;
            }
            Err(e) => {
                bad += 1;
                tracing::warn!("datagram {total} ({n} bytes) rejected: {e}");
            }
        }
        if tty && total % 100 == 0 {
            eprint!("\r{total} datagrams, {bad} rejected, {jumps} count jumps   ");
        }
    }
    eprintln!("\r{total} datagrams, {bad} rejected, {jumps} sequence-count jumps");
    Ok(())
}
