//! Recordings and live CCSDS packets as CSV, and a recording's sequence accounting
//! (`padnav tlm`).
//!
//! CSV columns: `t_recv_ns` (recording: telemetry's receive time; UDP: this tool's), then
//! `seq_count` and `cuc_tai_s` (the secondary header's time: TAI seconds since 1958-01-01)
//! for packets, then every field of the topic's schema (`padnav_messages::schema`, the same
//! declarations the XTCE file is generated from), named as there (`header.seq`,
//! `gyro_counts[0]`, …), with units in the schema. Floats are written in Rust's shortest
//! round-trip form, so a value read back is the recorded value bit for bit.

use crate::cli::SendArgs;
use anyhow::{bail, Context, Result};
use padnav_messages::schema::{schema, Value};
use padnav_messages::Topic;
use padnav_telemetry::accounting::Accounting;
use padnav_telemetry::record::topic_of;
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
        h.push_str(",seq_count,cuc_tai_s");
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
/// Go through a recording one record at a time (bounded memory whatever its size); what
/// reading found (damage skipped, a truncation) is said on stderr at the end.
pub fn for_each_record(
    path: &Path,
    mut f: impl FnMut(Topic, u64, &[u8]) -> Result<()>,
) -> Result<padnav_telemetry::reader::ReadStats> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut rd = padnav_telemetry::reader::RecordReader::new(std::io::BufReader::with_capacity(
        1 << 16,
        file,
    ))
    .with_context(|| format!("reading {}", path.display()))?;
    let mut unknown = 0u64;
    while let Some(r) = rd
        .next_record()
        .with_context(|| format!("reading {}", path.display()))?
    {
        let Some(topic) = topic_of(r.topic) else {
            unknown += 1;
            continue;
        };
        f(topic, r.t_recv_ns, r.payload)?;
    }
    if unknown > 0 {
        eprintln!("warning: {unknown} records of topics this build does not know were skipped");
    }
    let st = rd.stats().clone();
    if st.damaged > 0 {
        eprintln!(
            "warning: {}: {} damaged stretch(es), {} bytes skipped (the first at byte {}); reading resumed at the next intact record",
            path.display(),
            st.damaged,
            st.skipped_bytes,
            st.first_damage_at.unwrap_or(0)
        );
    }
    if let Some(t) = &st.truncation {
        eprintln!("warning: {}: {t}", path.display());
    }
    Ok(st)
}

/// `padnav tlm stats`: a recording's sequence accounting, streamed.
pub fn stats(path: &Path) -> Result<String> {
    let mut acc = Accounting::new();
    let st = for_each_record(path, |t, _, payload| {
        acc.push_raw(t, payload);
        Ok(())
    })?;
    let mut out = format!(
        "{} — {} records{}{}\n",
        path.display(),
        st.records,
        if st.damaged > 0 {
            format!(", {} damaged bytes skipped", st.skipped_bytes)
        } else {
            String::new()
        },
        st.truncation
            .as_ref()
            .map(|t| format!(" (truncated: {t})"))
            .unwrap_or_default()
    );
    out.push_str(&acc.table());
    Ok(out)
}

/// `padnav tlm decode <recording>`: every record as a CSV row, streamed.
pub fn decode_recording(path: &Path, sinks: &mut Sinks) -> Result<()> {
    for_each_record(path, |topic, t_recv_ns, payload| {
        sinks.row(topic, &csv_row(topic, t_recv_ns, payload))
    })?;
    Ok(())
}

/// `[ADDR:]PORT`: an address and port, or a port on every interface.
fn listen_addr(s: &str) -> Result<std::net::SocketAddr> {
    if let Ok(port) = s.parse::<u16>() {
        return Ok((std::net::Ipv4Addr::UNSPECIFIED, port).into());
    }
    s.parse().with_context(|| {
        format!("--udp {s}: give PORT or ADDR:PORT (e.g. 10015, 127.0.0.1:10015, [::1]:10015)")
    })
}

pub fn decode_udp(at: &str, seconds: Option<f64>, sinks: &mut Sinks) -> Result<()> {
    use padnav_telemetry::{ccsds, listen};
    let addr = listen_addr(at)?;
    let mut l = listen::Listener::bind(addr).with_context(|| format!("binding UDP {addr}"))?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, std::sync::Arc::clone(&stop))
            .context("installing the signal handler")?;
    }
    let t0 = std::time::Instant::now();
    let mut buf = [0u8; 65_536];
    let mut total = 0u64;
    let mut stats = listen::ApidStats::default();
    let tty = std::io::stderr().is_terminal();
    eprintln!(
        "listening on {} (receive buffer {} bytes; Ctrl-C to stop)",
        l.local_addr(),
        l.rcvbuf_bytes()
    );
    while !stop.load(std::sync::atomic::Ordering::Relaxed)
        && seconds.is_none_or(|s| t0.elapsed().as_secs_f64() < s)
    {
        let Some(n) = l
            .recv(&mut buf, std::time::Duration::from_millis(100))
            .context("receiving")?
        else {
            continue;
        };
        total += 1;
        let t = padnav_bus::clock::monotonic_ns();
        match ccsds::decode(&buf[..n]) {
            Ok(p) => {
                stats.push(p.apid, p.seq_count);
                let mut line = format!("{t},{},{:?}", p.seq_count, p.time.seconds());
                push_values(&mut line, p.values().map(|(_, v)| v));
                sinks.row(p.topic, &line)?;
            }
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("datagram {total} ({n} bytes) rejected: {e}");
            }
        }
        if tty && total.is_multiple_of(100) {
            let missing: u64 = stats.by_apid.values().map(|c| c.missing).sum();
            eprint!(
                "\r{total} datagrams, {} rejected, {missing} missing   ",
                stats.rejected
            );
        }
    }
    if tty {
        eprintln!();
    }
    eprintln!("{total} datagrams on {}", l.local_addr());
    eprint!("{}", stats.table(l.kernel_drops()));
    Ok(())
}

/// `padnav tlm send`: one telecommand, built and sent.
pub fn send(a: &SendArgs) -> Result<()> {
    use padnav_telemetry::uplink;
    let name = a.command.replace('-', "_");
    let s = uplink::spec_named(&name).with_context(|| {
        let names: Vec<&str> = uplink::TELECOMMANDS.iter().map(|c| c.name()).collect();
        format!(
            "unknown telecommand `{}` (commands: {})",
            a.command,
            names.join(", ")
        )
    })?;
    let args = a
        .args
        .iter()
        .zip(s.args)
        .map(|(v, spec)| {
            v.parse::<f64>()
                .with_context(|| format!("{}: `{v}` is not a number", spec.name))
        })
        .collect::<Result<Vec<f64>>>()?;
    if a.args.len() != s.args.len() {
        let names: Vec<&str> = s.args.iter().map(|x| x.name).collect();
        bail!(
            "{} takes {} argument(s) ({}), {} given",
            s.name(),
            s.args.len(),
            names.join(", "),
            a.args.len()
        );
    }
    if a.seq >= padnav_telemetry::ccsds::SEQ_COUNT_MODULUS {
        bail!("--seq {}: must be in [0, 16383]", a.seq);
    }
    let to: std::net::SocketAddr =
        a.to.parse()
            .with_context(|| format!("--to {}: give ADDR:PORT", a.to))?;
    let mut buf = [0u8; uplink::MAX_TC_LEN];
    let n = uplink::encode(s, &args, a.seq, &mut buf)?;
    let bind: std::net::SocketAddr = if to.is_ipv4() {
        (std::net::Ipv4Addr::UNSPECIFIED, 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let sock = std::net::UdpSocket::bind(bind).context("opening a UDP socket")?;
    let sent = sock
        .send_to(&buf[..n], to)
        .with_context(|| format!("sending to {to}"))?;
    if sent != n {
        bail!("sent {sent} of {n} octets to {to}");
    }
    let hex: String = buf[..n].iter().map(|b| format!("{b:02x}")).collect();
    crate::say!(
        "sent {} (seq {}, {n} octets: {hex}) to {to}; its acknowledgement is the run's {} packet",
        s.name(),
        a.seq,
        padnav_messages::Topic::UplinkTelecommand.name()
    );
    Ok(())
}
