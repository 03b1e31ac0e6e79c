//! XTCE 1.2 (OMG XTCE 1.2, namespace `http://www.omg.org/spec/XTCE/20180204`) definition of
//! the downlink and the uplink, generated from the declarations the encoders walk —
//! `padnav_messages::schema` (fields, units, enumerations, bit sets) for the telemetry,
//! [`crate::uplink::TELECOMMANDS`] for the telecommands — so the two cannot disagree.
//!
//! Layout of the document (the form Yamcs' XTCE loader ingests):
//! - `TelemetryMetaData/ParameterTypeSet`: the primary-header bit fields; the secondary
//!   header's time as an `AbsoluteTimeParameterType` (CUC T-field: a 48-bit count of 2^-16 s
//!   from the `TAI` epoch 1958-01-01, P-field 0x1E implicit, stated in its ancillary data);
//!   one integer or float type per distinct (type, unit) pair, big-endian
//!   (`byteOrder="mostSignificantByteFirst"`); one `EnumeratedParameterType` per
//!   enumeration (`enum_<Name>`, every value named); a one-bit `BooleanParameterType` for the
//!   named bits; the CRC, with its algorithm in `ErrorDetectCorrect`.
//! - `ParameterSet`: one parameter per schema field. XTCE's `NameType` forbids `/ . : [ ]`,
//!   so the name is `<topic>.<field>` with `/`, `.`, `[` turned into `_` and `]` dropped
//!   (`imu/samples` + `gyro_counts[0]` → `imu_samples_gyro_counts_0`); the original
//!   `imu/samples.gyro_counts[0]` is kept as an alias in the `padnav` namespace. A bit-set
//!   field (`header.status`) is one boolean parameter per named bit
//!   (`imu_samples_header_status_valid`) and a spare integer per run of unnamed bits, most
//!   significant first, as they lie in the big-endian word.
//! - `ContainerSet`: an abstract `ccsds_packet` container with the primary and secondary
//!   headers, and one `SequenceContainer` per topic, based on it and restricted by
//!   `ccsds_apid`, ending with the packet's `ccsds_crc16`.
//! - `CommandMetaData`: the argument types with their `ValidRangeSet`, an abstract
//!   `padnav_tc` meta-command holding the primary header (fixed values, the sequence count
//!   and the packet length as arguments) and one meta-command per telecommand: its function
//!   code (a fixed value) and its arguments. The trailing CRC-16 is the ground link's to
//!   append (Yamcs' `GenericCommandPostprocessor` with `errorDetection: CRC-16-CCIIT`
//!   appends exactly it); the packet length each command assigns counts it.

use crate::ccsds::apid;
use crate::timecode::P_FIELD;
use crate::uplink::{ArgType, TC_APID, TELECOMMANDS};
use padnav_messages::schema::{
    bit_sets, enumerations, payload_type_name, schema, BitSet, Enumeration, Field, FieldKind,
    FieldType,
};
use padnav_messages::Topic;
use std::fmt::Write;

/// XTCE 1.2 namespace.
pub const XTCE_NAMESPACE: &str = "http://www.omg.org/spec/XTCE/20180204";
/// Name of the root SpaceSystem.
pub const SPACE_SYSTEM: &str = "padnav";
/// Name of the abstract CCSDS header container.
pub const HEADER_CONTAINER: &str = "ccsds_packet";
/// Name of the secondary header's time parameter.
pub const TIME_PARAMETER: &str = "ccsds_time";
/// Name of the abstract telecommand every command is based on.
pub const TC_BASE: &str = "padnav_tc";

/// Primary-header fields: (parameter name, bits, description) — CCSDS 133.0-B-2 §4.1.3.
const HEADER_FIELDS: [(&str, u32, &str); 7] = [
    ("ccsds_version", 3, "packet version number, 0"),
    ("ccsds_type", 1, "packet type, 0 = telemetry"),
    (
        "ccsds_sec_hdr_flag",
        1,
        "secondary header flag, 1 = the CUC time follows",
    ),
    (
        "ccsds_apid",
        11,
        "application process id, 0x100 + padnav topic id",
    ),
    ("ccsds_seq_flags", 2, "sequence flags, 3 = unsegmented"),
    (
        "ccsds_seq_count",
        14,
        "per-APID packet sequence count, wraps at 16384",
    ),
    ("ccsds_length", 16, "packet data length minus one, octets"),
];
/// Trailing CRC parameter.
const CRC_PARAMETER: &str = "ccsds_crc16";
/// The CRC's `ErrorDetectCorrect`: CRC-16/CCITT-FALSE (ECSS-E-ST-70-41C Annex B.1).
const CRC_ALGORITHM: &str = "<ErrorDetectCorrect><CRC width=\"16\"><Polynomial>1021</Polynomial><InitRemainder>FFFF</InitRemainder><FinalXOR>0000</FinalXOR></CRC></ErrorDetectCorrect>";

/// XTCE-safe name of a topic (`imu/samples` → `imu_samples`).
pub fn topic_name(topic: Topic) -> String {
    safe_name(topic.name())
}

/// XTCE parameter name of a field of a topic.
pub fn parameter_name(topic: Topic, field: &Field) -> String {
    safe_name(&format!("{}.{}", topic.name(), field.name))
}

/// Name of the enumerated type of an enumeration.
pub fn enum_type_name(e: &Enumeration) -> String {
    format!("enum_{}", e.name)
}

/// One slice of a bit-set field as it lies in the big-endian word, most significant first:
/// a named bit, or a run of unnamed (spare) bits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BitSlice {
    Named {
        bit: u32,
        name: &'static str,
        description: &'static str,
    },
    Spare {
        hi: u32,
        lo: u32,
    },
}

/// The slices of a `bits`-wide field of bit set `b`, most significant bit first.
pub fn bit_slices(b: &BitSet, bits: u32) -> Vec<BitSlice> {
    let mut out = Vec::new();
    let mut run: Option<(u32, u32)> = None;
    for bit in (0..bits).rev() {
        match b.bits.iter().find(|x| x.bit == bit) {
            Some(x) => {
                if let Some((hi, lo)) = run.take() {
                    out.push(BitSlice::Spare { hi, lo });
                }
                out.push(BitSlice::Named {
                    bit,
                    name: x.name,
                    description: x.description,
                });
            }
            None => run = Some((run.map_or(bit, |r| r.0), bit)),
        }
    }
    if let Some((hi, lo)) = run {
        out.push(BitSlice::Spare { hi, lo });
    }
    out
}

/// Parameter name of one slice of a bit-set field.
pub fn bit_parameter_name(topic: Topic, field: &Field, s: &BitSlice) -> String {
    match s {
        BitSlice::Named { name, .. } => format!("{}_{name}", parameter_name(topic, field)),
        BitSlice::Spare { hi, lo } => format!("{}_spare_{hi}_{lo}", parameter_name(topic, field)),
    }
}

fn safe_name(s: &str) -> String {
    s.chars()
        .filter(|c| *c != ']')
        .map(|c| match c {
            '/' | '.' | '[' | ':' | ' ' => '_',
            c => c,
        })
        .collect()
}

/// Name of the parameter type for a (type, unit) pair (`f64_m_s_2` for f64 in m/s^2).
fn type_name(ty: FieldType, unit: &str) -> String {
    if unit.is_empty() {
        ty.name().to_string()
    } else {
        let u: String = unit
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        format!("{}_{u}", ty.name())
    }
}

/// The type a plain or enumerated field refers to.
fn field_type_ref(f: &Field) -> String {
    match f.kind {
        FieldKind::Enum(e) => enum_type_name(e),
        _ => type_name(f.ty, f.unit),
    }
}

/// Escape text for an XML attribute or element.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

fn unit_set(o: &mut String, unit: &str) {
    if unit.is_empty() {
        o.push_str("        <UnitSet/>\n");
    } else {
        let _ = writeln!(o, "        <UnitSet><Unit>{}</Unit></UnitSet>", esc(unit));
    }
}

fn integer_encoding(bits: u32, signed: bool, inner: &str) -> String {
    let enc = if signed { "twosComplement" } else { "unsigned" };
    if inner.is_empty() {
        format!("<IntegerDataEncoding sizeInBits=\"{bits}\" encoding=\"{enc}\" byteOrder=\"mostSignificantByteFirst\"/>")
    } else {
        format!("<IntegerDataEncoding sizeInBits=\"{bits}\" encoding=\"{enc}\" byteOrder=\"mostSignificantByteFirst\">{inner}</IntegerDataEncoding>")
    }
}

fn integer_type(o: &mut String, kind: &str, name: &str, bits: u32, signed: bool, unit: &str) {
    integer_type_with(o, kind, name, bits, signed, unit, "", "");
}

#[allow(clippy::too_many_arguments)]
fn integer_type_with(
    o: &mut String,
    kind: &str,
    name: &str,
    bits: u32,
    signed: bool,
    unit: &str,
    encoding_inner: &str,
    after: &str,
) {
    let _ = writeln!(
        o,
        "      <{kind} name=\"{name}\" signed=\"{signed}\" sizeInBits=\"{bits}\">"
    );
    unit_set(o, unit);
    let _ = writeln!(
        o,
        "        {}",
        integer_encoding(bits, signed, encoding_inner)
    );
    o.push_str(after);
    let _ = writeln!(o, "      </{kind}>");
}

fn float_type(o: &mut String, kind: &str, name: &str, unit: &str, after: &str) {
    let _ = writeln!(o, "      <{kind} name=\"{name}\" sizeInBits=\"64\">");
    unit_set(o, unit);
    o.push_str(
        "        <FloatDataEncoding sizeInBits=\"64\" encoding=\"IEEE754_1985\" byteOrder=\"mostSignificantByteFirst\"/>\n",
    );
    o.push_str(after);
    let _ = writeln!(o, "      </{kind}>");
}

fn enumerated_type(o: &mut String, e: &Enumeration) {
    let _ = writeln!(
        o,
        "      <EnumeratedParameterType name=\"{}\" shortDescription=\"{}\">",
        enum_type_name(e),
        esc(e.description)
    );
    o.push_str("        <UnitSet/>\n");
    let _ = writeln!(o, "        {}", integer_encoding(32, false, ""));
    o.push_str("        <EnumerationList>\n");
    for v in e.values {
        let _ = writeln!(
            o,
            "          <Enumeration value=\"{}\" label=\"{}\" shortDescription=\"{}\"/>",
            v.value,
            esc(v.name),
            esc(v.description)
        );
    }
    o.push_str("        </EnumerationList>\n      </EnumeratedParameterType>\n");
}

/// The parameters (name, type, description, alias) one field becomes, in wire order.
fn field_parameters(t: Topic, f: &Field) -> Vec<(String, String, String, String)> {
    let alias = format!("{}.{}", t.name(), f.name);
    match f.kind {
        FieldKind::Bits(b) => bit_slices(b, 8 * f.size() as u32)
            .into_iter()
            .map(|s| {
                let name = bit_parameter_name(t, f, &s);
                match s {
                    BitSlice::Named {
                        name: bn,
                        description,
                        ..
                    } => (
                        name,
                        "bit".to_string(),
                        format!("{}: {description}", f.description),
                        format!("{alias}.{bn}"),
                    ),
                    BitSlice::Spare { hi, lo } => (
                        name,
                        format!("spare_u{}", hi - lo + 1),
                        format!("{}: bits {hi}..{lo}, unused (0)", f.description),
                        format!("{alias}.spare_{hi}_{lo}"),
                    ),
                }
            })
            .collect(),
        _ => vec![(
            parameter_name(t, f),
            field_type_ref(f),
            f.description.to_string(),
            alias,
        )],
    }
}

/// One parameter's value as a ground system decodes it from a packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParameterValue {
    /// An integer or an enumeration's raw value.
    Int(i128),
    Float(f64),
    /// One named bit.
    Bit(bool),
}

/// Every parameter of a message (its native payload) with the value a ground system reads
/// for it through this XTCE, in container order (the witnesses' expected values).
pub fn parameter_values(topic: Topic, payload: &[u8]) -> Vec<(String, ParameterValue)> {
    use padnav_messages::schema::Value;
    let mut out = Vec::new();
    for f in schema(topic) {
        let Some(v) = payload.get(f.offset..).and_then(|b| f.ty.read_ne(b)) else {
            continue;
        };
        let int = match v {
            Value::U32(x) => i128::from(x),
            Value::U64(x) => i128::from(x),
            Value::I64(x) => i128::from(x),
            Value::F64(x) => {
                out.push((parameter_name(topic, f), ParameterValue::Float(x)));
                continue;
            }
        };
        match f.kind {
            FieldKind::Bits(b) => {
                for s in bit_slices(b, 8 * f.size() as u32) {
                    let pv = match s {
                        BitSlice::Named { bit, .. } => ParameterValue::Bit((int >> bit) & 1 == 1),
                        BitSlice::Spare { hi, lo } => {
                            ParameterValue::Int((int >> lo) & ((1i128 << (hi - lo + 1)) - 1))
                        }
                    };
                    out.push((bit_parameter_name(topic, f, &s), pv));
                }
            }
            _ => out.push((parameter_name(topic, f), ParameterValue::Int(int))),
        }
    }
    out
}

/// The XTCE document (UTF-8 XML) describing every downlink packet and every telecommand.
pub fn xtce_document() -> String {
    let mut o = String::with_capacity(512 * 1024);
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        o,
        "<SpaceSystem xmlns=\"{XTCE_NAMESPACE}\" name=\"{SPACE_SYSTEM}\" shortDescription=\"padnav CCSDS space-packet downlink and telecommand uplink, generated from padnav_messages::schema and padnav_telemetry::uplink\">"
    );
    o.push_str("  <TelemetryMetaData>\n    <ParameterTypeSet>\n");

    // header bit fields: one type per width
    let mut widths: Vec<u32> = HEADER_FIELDS.iter().map(|h| h.1).collect();
    widths.sort_unstable();
    widths.dedup();
    for bits in widths {
        integer_type(
            &mut o,
            "IntegerParameterType",
            &format!("ccsds_u{bits}"),
            bits,
            false,
            "",
        );
    }
    integer_type_with(
        &mut o,
        "IntegerParameterType",
        "ccsds_crc16_type",
        16,
        false,
        "",
        CRC_ALGORITHM,
        "",
    );
    // the secondary header's time code: 4 coarse + 2 fine octets = a 48-bit count of 2^-16 s
    let _ = writeln!(
        o,
        "      <AbsoluteTimeParameterType name=\"ccsds_cuc_time\" shortDescription=\"CCSDS 301.0-B-4 unsegmented time code T-field (4 coarse + 2 fine octets, 2^-16 s) from 1958-01-01 TAI; P-field {P_FIELD:#04x} implicit\">"
    );
    let _ = writeln!(
        o,
        "        <AncillaryDataSet><AncillaryData name=\"cuc_p_field\">{P_FIELD:#04x}</AncillaryData></AncillaryDataSet>"
    );
    let _ = writeln!(
        o,
        "        <Encoding units=\"seconds\" scale=\"{}\" offset=\"0\">{}</Encoding>",
        1.0 / 65_536.0,
        integer_encoding(48, false, "")
    );
    o.push_str("        <ReferenceTime><Epoch>TAI</Epoch></ReferenceTime>\n");
    o.push_str("      </AbsoluteTimeParameterType>\n");
    // one type per (field type, unit) of the plain fields
    let mut types: Vec<(FieldType, &str)> = Vec::new();
    let mut spares: Vec<u32> = Vec::new();
    for t in Topic::ALL {
        for f in schema(t) {
            match f.kind {
                FieldKind::Plain => {
                    if !types.contains(&(f.ty, f.unit)) {
                        types.push((f.ty, f.unit));
                    }
                }
                FieldKind::Bits(b) => {
                    for s in bit_slices(b, 8 * f.size() as u32) {
                        if let BitSlice::Spare { hi, lo } = s {
                            if !spares.contains(&(hi - lo + 1)) {
                                spares.push(hi - lo + 1);
                            }
                        }
                    }
                }
                FieldKind::Enum(_) => {}
            }
        }
    }
    for (ty, unit) in &types {
        let name = type_name(*ty, unit);
        match ty {
            FieldType::U32 => integer_type(&mut o, "IntegerParameterType", &name, 32, false, unit),
            FieldType::U64 => integer_type(&mut o, "IntegerParameterType", &name, 64, false, unit),
            FieldType::I64 => integer_type(&mut o, "IntegerParameterType", &name, 64, true, unit),
            FieldType::F64 => float_type(&mut o, "FloatParameterType", &name, unit, ""),
        }
    }
    for e in enumerations() {
        enumerated_type(&mut o, e);
    }
    if !bit_sets().is_empty() {
        o.push_str("      <BooleanParameterType name=\"bit\" zeroStringValue=\"false\" oneStringValue=\"true\" shortDescription=\"one named bit of a bit-set field\">\n");
        o.push_str("        <UnitSet/>\n");
        let _ = writeln!(o, "        {}", integer_encoding(1, false, ""));
        o.push_str("      </BooleanParameterType>\n");
    }
    for bits in spares {
        integer_type(
            &mut o,
            "IntegerParameterType",
            &format!("spare_u{bits}"),
            bits,
            false,
            "",
        );
    }
    o.push_str("    </ParameterTypeSet>\n    <ParameterSet>\n");

    for (name, bits, desc) in HEADER_FIELDS {
        let _ = writeln!(
            o,
            "      <Parameter name=\"{name}\" parameterTypeRef=\"ccsds_u{bits}\" shortDescription=\"{}\"/>",
            esc(desc)
        );
    }
    let _ = writeln!(
        o,
        "      <Parameter name=\"{TIME_PARAMETER}\" parameterTypeRef=\"ccsds_cuc_time\" shortDescription=\"the instant of the message's own sample (secondary header)\"/>"
    );
    let _ = writeln!(
        o,
        "      <Parameter name=\"{CRC_PARAMETER}\" parameterTypeRef=\"ccsds_crc16_type\" shortDescription=\"CRC-16-CCITT (0x1021, init 0xFFFF) over primary header, secondary header and user data\"/>"
    );
    for t in Topic::ALL {
        for f in schema(t) {
            for (name, tref, desc, alias) in field_parameters(t, f) {
                let _ = writeln!(
                    o,
                    "      <Parameter name=\"{name}\" parameterTypeRef=\"{tref}\" shortDescription=\"{}\">",
                    esc(&desc)
                );
                let _ = writeln!(
                    o,
                    "        <AliasSet><Alias nameSpace=\"{SPACE_SYSTEM}\" alias=\"{}\"/></AliasSet>",
                    esc(&alias)
                );
                o.push_str("      </Parameter>\n");
            }
        }
    }
    o.push_str("    </ParameterSet>\n    <ContainerSet>\n");

    let _ = writeln!(
        o,
        "      <SequenceContainer name=\"{HEADER_CONTAINER}\" abstract=\"true\" shortDescription=\"CCSDS 133.0-B-2 space packet primary header and the CUC secondary header\">"
    );
    o.push_str("        <EntryList>\n");
    for (name, _, _) in HEADER_FIELDS {
        let _ = writeln!(o, "          <ParameterRefEntry parameterRef=\"{name}\"/>");
    }
    let _ = writeln!(
        o,
        "          <ParameterRefEntry parameterRef=\"{TIME_PARAMETER}\"/>"
    );
    o.push_str("        </EntryList>\n      </SequenceContainer>\n");
    for t in Topic::ALL {
        let _ = writeln!(
            o,
            "      <SequenceContainer name=\"{}\" shortDescription=\"{} ({}), APID {:#05x}\">",
            topic_name(t),
            esc(t.name()),
            payload_type_name(t),
            apid(t)
        );
        o.push_str("        <EntryList>\n");
        for f in schema(t) {
            for (name, _, _, _) in field_parameters(t, f) {
                let _ = writeln!(o, "          <ParameterRefEntry parameterRef=\"{name}\"/>");
            }
        }
        let _ = writeln!(
            o,
            "          <ParameterRefEntry parameterRef=\"{CRC_PARAMETER}\"/>"
        );
        o.push_str("        </EntryList>\n");
        let _ = writeln!(
            o,
            "        <BaseContainer containerRef=\"{HEADER_CONTAINER}\">"
        );
        let _ = writeln!(
            o,
            "          <RestrictionCriteria><Comparison parameterRef=\"ccsds_apid\" value=\"{}\"/></RestrictionCriteria>",
            apid(t)
        );
        o.push_str("        </BaseContainer>\n      </SequenceContainer>\n");
    }
    o.push_str("    </ContainerSet>\n  </TelemetryMetaData>\n");
    command_metadata(&mut o);
    o.push_str("</SpaceSystem>\n");
    o
}

/// Name of the argument type of a telecommand argument.
fn arg_type_name(command: &str, arg: &str) -> String {
    format!("tc_{command}_{arg}_type")
}

/// `CommandMetaData`: every telecommand of [`TELECOMMANDS`].
fn command_metadata(o: &mut String) {
    o.push_str("  <CommandMetaData>\n    <ArgumentTypeSet>\n");
    integer_type(o, "IntegerArgumentType", "tc_u14", 14, false, "");
    integer_type(o, "IntegerArgumentType", "tc_u16", 16, false, "");
    for c in &TELECOMMANDS {
        for a in c.args {
            let name = arg_type_name(c.name(), a.name);
            match a.ty {
                ArgType::U32 => {
                    let range = format!(
                        "        <ValidRangeSet><ValidRange minInclusive=\"{}\" maxInclusive=\"{}\"/></ValidRangeSet>\n",
                        a.min as u64, a.max as u64
                    );
                    integer_type_with(
                        o,
                        "IntegerArgumentType",
                        &name,
                        32,
                        false,
                        a.unit,
                        "",
                        &range,
                    );
                }
                ArgType::F64 => {
                    let range = format!(
                        "        <ValidRangeSet><ValidRange minInclusive=\"{:e}\" maxInclusive=\"{:e}\"/></ValidRangeSet>\n",
                        a.min, a.max
                    );
                    float_type(o, "FloatArgumentType", &name, a.unit, &range);
                }
            }
        }
    }
    o.push_str("    </ArgumentTypeSet>\n    <MetaCommandSet>\n");
    // the abstract telecommand: the primary header
    let _ = writeln!(
        o,
        "      <MetaCommand name=\"{TC_BASE}\" abstract=\"true\" shortDescription=\"CCSDS 133.0-B-2 telecommand space packet: version 0, type 1, no secondary header, APID {TC_APID:#05x}, unsegmented; then the function code, the arguments and a CRC-16-CCITT (0x1021, init 0xFFFF) over everything before it, which the ground link appends (Yamcs: GenericCommandPostprocessor, errorDetection CRC-16-CCIIT); ccsds_length counts it\">"
    );
    o.push_str("        <ArgumentList>\n");
    o.push_str("          <Argument name=\"ccsds_seq_count\" argumentTypeRef=\"tc_u14\" initialValue=\"0\" shortDescription=\"packet sequence count, set by the ground\"/>\n");
    o.push_str("          <Argument name=\"ccsds_length\" argumentTypeRef=\"tc_u16\" shortDescription=\"packet data length minus one, octets (fixed per command)\"/>\n");
    o.push_str("        </ArgumentList>\n");
    let _ = writeln!(o, "        <CommandContainer name=\"{TC_BASE}_packet\">");
    o.push_str("          <EntryList>\n");
    // version 000, type 1, secondary header 0, APID: one 16-bit word
    let _ = writeln!(
        o,
        "            <FixedValueEntry name=\"ccsds_packet_id\" binaryValue=\"{:04X}\" sizeInBits=\"16\"/>",
        0x1000 | TC_APID
    );
    o.push_str("            <FixedValueEntry name=\"ccsds_seq_flags\" binaryValue=\"03\" sizeInBits=\"2\"/>\n");
    o.push_str("            <ArgumentRefEntry argumentRef=\"ccsds_seq_count\"/>\n");
    o.push_str("            <ArgumentRefEntry argumentRef=\"ccsds_length\"/>\n");
    o.push_str("          </EntryList>\n        </CommandContainer>\n      </MetaCommand>\n");
    for c in &TELECOMMANDS {
        let _ = writeln!(
            o,
            "      <MetaCommand name=\"{}\" shortDescription=\"{} (allowed: {})\">",
            c.name(),
            esc(c.description),
            esc(c.allowed)
        );
        let _ = writeln!(o, "        <BaseMetaCommand metaCommandRef=\"{TC_BASE}\">");
        let _ = writeln!(
            o,
            "          <ArgumentAssignmentList><ArgumentAssignment argumentName=\"ccsds_length\" argumentValue=\"{}\"/></ArgumentAssignmentList>",
            c.packet_len() - crate::ccsds::PRIMARY_HEADER_LEN - 1
        );
        o.push_str("        </BaseMetaCommand>\n");
        if !c.args.is_empty() {
            o.push_str("        <ArgumentList>\n");
            for a in c.args {
                let _ = writeln!(
                    o,
                    "          <Argument name=\"{}\" argumentTypeRef=\"{}\" shortDescription=\"{}\"/>",
                    a.name,
                    arg_type_name(c.name(), a.name),
                    esc(a.description)
                );
            }
            o.push_str("        </ArgumentList>\n");
        }
        let _ = writeln!(o, "        <CommandContainer name=\"{}_packet\">", c.name());
        o.push_str("          <EntryList>\n");
        let _ = writeln!(
            o,
            "            <FixedValueEntry name=\"function_code\" binaryValue=\"{:04X}\" sizeInBits=\"16\"/>",
            c.code as u16
        );
        for a in c.args {
            let _ = writeln!(
                o,
                "            <ArgumentRefEntry argumentRef=\"{}\"/>",
                a.name
            );
        }
        o.push_str("          </EntryList>\n");
        let _ = writeln!(
            o,
            "          <BaseContainer containerRef=\"{TC_BASE}_packet\"/>"
        );
        o.push_str("        </CommandContainer>\n      </MetaCommand>\n");
    }
    o.push_str("    </MetaCommandSet>\n  </CommandMetaData>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::{HashMap, HashSet};

    const NS: &str = XTCE_NAMESPACE;

    fn size_of_type(t: &roxmltree::Node) -> u32 {
        if t.has_tag_name((NS, "BooleanParameterType")) {
            return 1;
        }
        if let Some(s) = t.attribute("sizeInBits") {
            return s.parse().unwrap();
        }
        t.descendants()
            .find(|n| n.tag_name().name() == "IntegerDataEncoding")
            .and_then(|n| n.attribute("sizeInBits"))
            .unwrap()
            .parse()
            .unwrap()
    }

    #[test]
    fn document_is_well_formed_and_lists_every_topic_field_enumeration_and_bit() {
        let doc = xtce_document();
        let xml = roxmltree::Document::parse(&doc).expect("well-formed XML");
        let root = xml.root_element();
        assert!(root.has_tag_name((NS, "SpaceSystem")));
        assert_eq!(root.attribute("name"), Some(SPACE_SYSTEM));
        let tm = root
            .children()
            .find(|n| n.has_tag_name((NS, "TelemetryMetaData")))
            .unwrap();

        // XTCE NameType: no '/', '.', ':', '[', ']' or space (XTCE 1.2 schema, NameType pattern)
        let bad = |s: &str| s.contains(['/', '.', ':', '[', ']', ' ']);
        let mut types = HashMap::new();
        let type_set = tm
            .descendants()
            .find(|n| n.has_tag_name((NS, "ParameterTypeSet")))
            .unwrap();
        for n in type_set.children().filter(|n| n.is_element()) {
            let name = n.attribute("name").unwrap();
            assert!(!bad(name), "type name {name}");
            if let Some(enc) = n
                .descendants()
                .find(|c| c.tag_name().name().ends_with("DataEncoding"))
            {
                assert_eq!(enc.attribute("byteOrder"), Some("mostSignificantByteFirst"));
            }
            assert!(
                types.insert(name.to_string(), n).is_none(),
                "duplicate type {name}"
            );
        }
        // every enumeration once, with every value's name
        for e in enumerations() {
            let t = &types[&enum_type_name(e)];
            assert!(t.has_tag_name((NS, "EnumeratedParameterType")));
            let labels: Vec<(String, String)> = t
                .descendants()
                .filter(|n| n.has_tag_name((NS, "Enumeration")))
                .map(|n| {
                    (
                        n.attribute("value").unwrap().to_string(),
                        n.attribute("label").unwrap().to_string(),
                    )
                })
                .collect();
            let want: Vec<(String, String)> = e
                .values
                .iter()
                .map(|v| (v.value.to_string(), v.name.to_string()))
                .collect();
            assert_eq!(labels, want, "{}", e.name);
        }
        assert!(
            enumerations().len() >= 9,
            "service, state, kind, severity, command, …"
        );
        // the time: absolute, 48 bits of 2^-16 s from the TAI epoch, P-field stated
        let time = &types["ccsds_cuc_time"];
        assert!(time.has_tag_name((NS, "AbsoluteTimeParameterType")));
        assert_eq!(size_of_type(time), 48);
        assert!(doc.contains("<Epoch>TAI</Epoch>"));
        assert!(doc.contains("<AncillaryData name=\"cuc_p_field\">0x1e</AncillaryData>"));

        let mut params = HashMap::new();
        let mut aliases = HashSet::new();
        for p in tm
            .descendants()
            .filter(|n| n.has_tag_name((NS, "Parameter")))
        {
            let name = p.attribute("name").unwrap();
            assert!(!bad(name), "parameter name {name}");
            let tref = p.attribute("parameterTypeRef").unwrap();
            assert!(types.contains_key(tref), "{name}: type {tref} undefined");
            assert!(
                params.insert(name.to_string(), tref.to_string()).is_none(),
                "dup {name}"
            );
            for a in p.descendants().filter(|n| n.has_tag_name((NS, "Alias"))) {
                aliases.insert(a.attribute("alias").unwrap().to_string());
            }
        }

        let containers: HashMap<&str, roxmltree::Node> = tm
            .descendants()
            .filter(|n| n.has_tag_name((NS, "SequenceContainer")))
            .map(|n| (n.attribute("name").unwrap(), n))
            .collect();
        let header = containers[HEADER_CONTAINER];
        assert_eq!(header.attribute("abstract"), Some("true"));
        let header_bits: u32 = header
            .descendants()
            .filter(|n| n.has_tag_name((NS, "ParameterRefEntry")))
            .map(|e| size_of_type(&types[&params[e.attribute("parameterRef").unwrap()]]))
            .sum();
        assert_eq!(header_bits, 96, "primary (6) and secondary (6) headers");

        assert_eq!(containers.len(), Topic::ALL.len() + 1);
        for t in Topic::ALL {
            let c = containers
                .get(topic_name(t).as_str())
                .unwrap_or_else(|| panic!("no container for {}", t.name()));
            let entries: Vec<&str> = c
                .descendants()
                .filter(|n| n.has_tag_name((NS, "ParameterRefEntry")))
                .map(|n| n.attribute("parameterRef").unwrap())
                .collect();
            let fields = schema(t);
            // every field in order (a bit set as its slices), with a type of its size and
            // signedness, then the CRC
            let mut at = 0usize;
            for f in fields {
                let expected = field_parameters(t, f);
                let mut bits = 0u32;
                for (name, tref, _, alias) in &expected {
                    assert_eq!(entries[at], name, "{}", f.name);
                    assert_eq!(&params[name], tref);
                    assert!(aliases.contains(alias), "{alias}");
                    bits += size_of_type(&types[tref]);
                    at += 1;
                }
                assert_eq!(bits as usize, 8 * f.size(), "{}", f.name);
                let ty = &types[&expected[0].1];
                match f.kind {
                    FieldKind::Plain => {
                        let is_float = ty.has_tag_name((NS, "FloatParameterType"));
                        assert_eq!(is_float, f.ty == FieldType::F64, "{}", f.name);
                        if !is_float {
                            assert_eq!(
                                ty.attribute("signed"),
                                Some((f.ty == FieldType::I64).to_string().as_str())
                            );
                        }
                        if !f.unit.is_empty() {
                            let unit = ty
                                .descendants()
                                .find(|n| n.has_tag_name((NS, "Unit")))
                                .unwrap();
                            assert_eq!(unit.text(), Some(f.unit), "{}", f.name);
                        }
                    }
                    FieldKind::Enum(_) => {
                        assert!(
                            ty.has_tag_name((NS, "EnumeratedParameterType")),
                            "{}",
                            f.name
                        )
                    }
                    FieldKind::Bits(b) => {
                        for bit in b.bits {
                            assert!(
                                expected.iter().any(|e| e.0.ends_with(bit.name)),
                                "{}: bit {}",
                                f.name,
                                bit.name
                            );
                        }
                    }
                }
            }
            assert_eq!(entries.len(), at + 1);
            assert_eq!(entries.last(), Some(&CRC_PARAMETER));
            let base = c
                .children()
                .find(|n| n.has_tag_name((NS, "BaseContainer")))
                .unwrap();
            assert_eq!(base.attribute("containerRef"), Some(HEADER_CONTAINER));
            let cmp = base
                .descendants()
                .find(|n| n.has_tag_name((NS, "Comparison")))
                .unwrap();
            assert_eq!(cmp.attribute("parameterRef"), Some("ccsds_apid"));
            assert_eq!(cmp.attribute("value"), Some(apid(t).to_string().as_str()));
        }
    }

    #[test]
    fn status_bits_lie_most_significant_first() {
        let bits = &padnav_messages::status::STATUS_BITS;
        let s = bit_slices(bits, 32);
        // the spare bits above the highest named one come first
        let top = bits.bits.iter().map(|b| b.bit).max().unwrap();
        assert_eq!(
            s[0],
            BitSlice::Spare {
                hi: 31,
                lo: top + 1
            }
        );
        let named: Vec<u32> = s
            .iter()
            .filter_map(|x| match x {
                BitSlice::Named { bit, .. } => Some(*bit),
                _ => None,
            })
            .collect();
        let want: Vec<u32> = (0..=top).rev().collect();
        assert_eq!(named, want, "every declared bit, most significant first");
    }

    #[test]
    fn every_telecommand_is_a_meta_command_with_ranged_arguments() {
        let doc = xtce_document();
        let xml = roxmltree::Document::parse(&doc).unwrap();
        let cmds: HashMap<&str, roxmltree::Node> = xml
            .descendants()
            .filter(|n| n.has_tag_name((NS, "MetaCommand")))
            .map(|n| (n.attribute("name").unwrap(), n))
            .collect();
        assert_eq!(cmds.len(), TELECOMMANDS.len() + 1);
        assert_eq!(cmds[TC_BASE].attribute("abstract"), Some("true"));
        for c in &TELECOMMANDS {
            let m = cmds[c.name()];
            let code = m
                .descendants()
                .find(|n| n.attribute("name") == Some("function_code"))
                .unwrap();
            assert_eq!(
                u16::from_str_radix(code.attribute("binaryValue").unwrap(), 16).unwrap(),
                c.code as u16
            );
            let bits: u64 = 16 + c.args.iter().map(|a| 8 * a.ty.size() as u64).sum::<u64>() + 16;
            assert_eq!(bits as usize, 8 * (c.packet_len() - 6), "{}", c.name());
            for a in c.args {
                let t = xml
                    .descendants()
                    .find(|n| n.attribute("name") == Some(arg_type_name(c.name(), a.name).as_str()))
                    .unwrap();
                let r = t
                    .descendants()
                    .find(|n| n.has_tag_name((NS, "ValidRange")))
                    .unwrap();
                let lo: f64 = r.attribute("minInclusive").unwrap().parse().unwrap();
                let hi: f64 = r.attribute("maxInclusive").unwrap().parse().unwrap();
                assert!((lo - a.min).abs() <= 1e-12 * a.min.abs().max(1.0));
                assert!((hi - a.max).abs() <= 1e-12 * a.max.abs().max(1.0));
            }
        }
        for name in [
            "noop",
            "fault_on",
            "fault_off",
            "optical_azimuth",
            "countdown_hold",
            "countdown_resume",
        ] {
            assert!(cmds.contains_key(name), "{name}");
        }
    }
}
