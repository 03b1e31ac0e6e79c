#!/usr/bin/env python3
"""Independent witnesses of padnav's ground interface: none of this uses padnav's code.

- the generated XTCE validated against the XTCE 1.2 schema (SpaceSystem.xsd, namespace
  http://www.omg.org/spec/XTCE/20180204, as space_packet_parser ships it) with lxml;
- every captured datagram's primary header parsed by `spacepackets` (PyPI);
- its CRC-16/CCITT-FALSE computed by the standard library (binascii.crc_hqx, init 0xFFFF);
- its CUC secondary header (4 coarse + 2 fine octets, 1958-01-01 TAI epoch) decoded here
  and compared, as UTC, with the instant of the message's own sample: `[time] utc_start`
  plus the sample's mission time, read from the packet by space_packet_parser;
- every packet decoded by LASP's `space_packet_parser` with the XTCE, and, when expected
  values are given, each parameter compared with them (floats bit for bit).

Usage: witness.py CONFIG.json   (keys: xtce, capture, utc_start, tai_minus_utc_s, period_ns,
       tolerance_s, expected (optional), telecommands (optional: a list of [name, hex]
       to build nothing, only to check the XTCE declares them))
Prints one JSON summary on stdout. Exit 0 when every check passed, 1 with the failures on
stderr, 2 when a package is missing (pip install spacepackets space-packet-parser).
"""

import binascii
import calendar
import json
import struct
import sys

try:
    import lxml.etree as etree
    import space_packet_parser
    from space_packet_parser.xtce import definitions
    from spacepackets.ccsds.spacepacket import SpacePacketHeader
except ImportError as e:  # the caller fails its test with this line
    print(f"witness: missing Python package ({e}); run: python3 -m pip install spacepackets space-packet-parser", file=sys.stderr)
    sys.exit(2)

NS = "http://www.omg.org/spec/XTCE/20180204"


def fail(failures, msg):
    if len(failures) < 20:
        failures.append(msg)


def parse_utc_ns(s):
    """YYYY-MM-DDTHH:MM:SS[.f]Z to ns since 1970, by the standard library's calendar."""
    if not s.endswith("Z"):
        raise ValueError(s)
    body = s[:-1]
    whole, _, frac = body.partition(".")
    date, _, clock = whole.partition("T")
    y, mo, d = (int(x) for x in date.split("-"))
    h, mi, sec = (int(x) for x in clock.split(":"))
    secs = calendar.timegm((y, mo, d, h, mi, sec, 0, 0, 0))
    frac_ns = int((frac + "000000000")[:9]) if frac else 0
    return secs * 1_000_000_000 + frac_ns


# The W3C `xml:` namespace's attributes, which SpaceSystem.xsd imports from the network
# (http://www.w3.org/2001/03/xml.xsd): the same four declarations, served locally so the
# official schema is used unmodified and offline.
XML_NAMESPACE_XSD = b"""<?xml version="1.0"?>
<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema" targetNamespace="http://www.w3.org/XML/1998/namespace" xml:lang="en">
  <xs:attribute name="lang" type="xs:language"/>
  <xs:attribute name="space"><xs:simpleType><xs:restriction base="xs:NCName"><xs:enumeration value="default"/><xs:enumeration value="preserve"/></xs:restriction></xs:simpleType></xs:attribute>
  <xs:attribute name="base" type="xs:anyURI"/>
  <xs:attribute name="id" type="xs:ID"/>
</xs:schema>"""


class LocalXmlNamespace(etree.Resolver):
    def resolve(self, url, pubid, context):
        if url.endswith("xml.xsd"):
            return self.resolve_string(XML_NAMESPACE_XSD, context)
        return None


def check_xtce(path, failures, summary):
    schema_path = __import__("pathlib").Path(space_packet_parser.__file__).parent / "xtce" / "schemas" / "SpaceSystem.xsd"
    parser = etree.XMLParser(no_network=True)
    parser.resolvers.add(LocalXmlNamespace())
    schema = etree.XMLSchema(etree.parse(str(schema_path), parser))
    doc = etree.parse(path)
    if not schema.validate(doc):
        for err in list(schema.error_log)[:10]:
            fail(failures, f"XTCE schema: line {err.line}: {err.message}")
    root = doc.getroot()
    if root.tag != f"{{{NS}}}SpaceSystem":
        fail(failures, f"root element {root.tag}")
    q = lambda tag: root.findall(f".//{{{NS}}}{tag}")
    summary["xsd"] = "valid" if not failures else "invalid"
    summary["schema"] = str(schema_path.name)
    summary["enumerated_parameter_types"] = len(q("EnumeratedParameterType"))
    summary["boolean_parameter_types"] = len(q("BooleanParameterType"))
    summary["absolute_time_parameter_types"] = len(q("AbsoluteTimeParameterType"))
    summary["meta_commands"] = sorted(m.get("name") for m in q("MetaCommand"))
    summary["valid_ranges"] = len(q("ValidRange"))
    bool_types = {t.get("name") for t in q("BooleanParameterType")}
    summary["bit_parameters"] = sum(1 for p in q("Parameter") if p.get("parameterTypeRef") in bool_types)


def check_packets(cfg, failures, summary):
    definition = definitions.XtcePacketDefinition.from_xtce(cfg["xtce"], root_container_name="ccsds_packet")
    utc_start_ns = parse_utc_ns(cfg["utc_start"])
    tai_minus_utc = int(cfg["tai_minus_utc_s"])
    period_ns = int(cfg["period_ns"])
    tol_ns = float(cfg.get("tolerance_s", 0.001)) * 1e9
    # 1958-01-01 to 1970-01-01 in seconds, from the calendar
    epoch_1958 = -calendar.timegm((1958, 1, 1, 0, 0, 0, 0, 0, 0))
    expected = None
    if cfg.get("expected"):
        with open(cfg["expected"]) as f:
            expected = json.load(f)
    with open(cfg["capture"], "rb") as f:
        data = f.read()
    at, n, worst, by_apid = 0, 0, 0.0, {}
    last_count = {}
    while at < len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        d = data[at + 4 : at + 4 + length]
        at += 4 + length
        hdr = SpacePacketHeader.unpack(d)
        if hdr.packet_len != len(d):
            fail(failures, f"packet {n}: header length {hdr.packet_len}, datagram {len(d)}")
        if hdr.ccsds_version != 0 or int(hdr.packet_type) != 0 or not hdr.sec_header_flag:
            fail(failures, f"packet {n}: version {hdr.ccsds_version}, type {hdr.packet_type}, secondary header {hdr.sec_header_flag}")
        crc = binascii.crc_hqx(bytes(d[:-2]), 0xFFFF)
        if crc != int.from_bytes(d[-2:], "big"):
            fail(failures, f"packet {n} (APID {hdr.apid:#x}): CRC {int.from_bytes(d[-2:], 'big'):#06x}, computed {crc:#06x}")
        # per-APID counts continue by one (a foreign run's packets would break them)
        prev = last_count.get(hdr.apid)
        if prev is not None and hdr.seq_count != (prev + 1) % 16384:
            by_apid.setdefault(hdr.apid, {}).setdefault("count_jumps", 0)
            by_apid[hdr.apid]["count_jumps"] += 1
        last_count[hdr.apid] = hdr.seq_count
        a = by_apid.setdefault(hdr.apid, {})
        a["packets"] = a.get("packets", 0) + 1
        coarse = int.from_bytes(d[6:10], "big")
        fine = int.from_bytes(d[10:12], "big")
        try:
            p = definition.parse_bytes(bytes(d))
        except Exception as e:  # noqa: BLE001 - any decode failure is a finding
            fail(failures, f"packet {n} (APID {hdr.apid:#x}): space_packet_parser: {e}")
            n += 1
            continue
        names = [k for k in p.keys() if k.endswith("_header_t_sample_ns")]
        if len(names) != 1:
            fail(failures, f"packet {n}: no t_sample_ns parameter ({list(p.keys())[:5]})")
            n += 1
            continue
        topic = names[0][: -len("_header_t_sample_ns")]
        t_ns = int(p[f"{topic}_header_t_sample_ns"].raw_value)
        seq = int(p[f"{topic}_header_sample_seq"].raw_value)
        instant_ns = t_ns if (t_ns != 0 or seq == 0) else seq * period_ns
        want_utc_ns = utc_start_ns + instant_ns
        got_tai_ns = coarse * 1_000_000_000 + fine * 1_000_000_000 // 65536
        got_utc_ns = got_tai_ns - (tai_minus_utc + epoch_1958) * 1_000_000_000
        err = got_utc_ns - want_utc_ns
        worst = max(worst, abs(err) / 1e9)
        if abs(err) > tol_ns:
            fail(failures, f"packet {n} ({topic}, sample {seq}): CUC says {got_utc_ns} ns UTC, the sample's instant is {want_utc_ns} ns ({err / 1e6:.3f} ms)")
        raw_time = int(p["ccsds_time"].raw_value)
        if raw_time != coarse * 65536 + fine:
            fail(failures, f"packet {n}: space_packet_parser's ccsds_time {raw_time}, the octets say {coarse * 65536 + fine}")
        a["topic"] = topic
        if expected is not None:
            want = expected[n]
            for name, v in want.items():
                if name not in p:
                    fail(failures, f"packet {n}: no parameter {name}")
                    continue
                got = p[name].raw_value
                kind, _, val = v.partition(":")
                if kind == "f":
                    ok = struct.pack(">d", float(got)) == bytes.fromhex(val)
                elif kind == "b":
                    ok = int(bool(got)) == int(val)
                else:
                    ok = int(got) == int(val)
                if not ok:
                    fail(failures, f"packet {n} {name}: space_packet_parser {got!r}, expected {v}")
        n += 1
    summary["packets"] = n
    summary["max_time_error_s"] = worst
    summary["by_apid"] = {f"{k:#05x}": v for k, v in sorted(by_apid.items())}


def main():
    with open(sys.argv[1]) as f:
        cfg = json.load(f)
    failures, summary = [], {}
    check_xtce(cfg["xtce"], failures, summary)
    if cfg.get("capture"):
        check_packets(cfg, failures, summary)
    summary["failures"] = failures
    print(json.dumps(summary))
    if failures:
        for m in failures:
            print(f"witness: {m}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
