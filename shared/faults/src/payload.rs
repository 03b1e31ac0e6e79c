//! The payload byte edits of the bus faults, on a sealed message in place: bits flipped past
//! its CRC, a field overwritten or shifted, the fields a value fault may touch (from the
//! topic's schema). Nothing allocates but [`value_fields`], which runs at construction.

use padnav_messages::schema::{schema, Field, FieldType};
use padnav_messages::{Message, Topic};
use padnav_plan::faults::MAX_CORRUPT_BITS;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Extra flips tried when a corrupted message still passes its CRC (probability 2⁻³² per
/// try for patterns of 4+ bits; CRC-32 catches every pattern of up to 3 bits).
const MAX_EXTRA_FLIPS: u32 = 64;

/// A uniform index below `n`; no draw for `n == 1`.
pub(crate) fn pick(rng: &mut ChaCha8Rng, n: usize) -> Option<usize> {
    match n {
        0 => None,
        1 => Some(0),
        _ => Some(rng.random_range(0..n)),
    }
}

/// Flip `bits` distinct bits anywhere in the sealed message, then more while its CRC still
/// matches, so the result always fails `crc_ok()`.
pub(crate) fn flip_bits<M: Message>(m: &mut M, bits: u32, rng: &mut ChaCha8Rng) {
    let bytes = bytemuck::bytes_of_mut(m);
    let nbits = bytes.len() * 8;
    let mut chosen = [usize::MAX; MAX_CORRUPT_BITS as usize];
    let want = (bits as usize).min(chosen.len()).min(nbits);
    let mut k = 0;
    while k < want {
        let b = rng.random_range(0..nbits);
        if chosen[..k].contains(&b) {
            continue;
        }
        chosen[k] = b;
        bytes[b / 8] ^= 1 << (b % 8);
        k += 1;
    }
    let mut extra = 0;
    while m.crc_ok() && extra < MAX_EXTRA_FLIPS {
        let bytes = bytemuck::bytes_of_mut(m);
        let b = rng.random_range(0..nbits);
        bytes[b / 8] ^= 1 << (b % 8);
        extra += 1;
    }
}

pub(crate) fn write_f64<M: Message>(m: &mut M, off: usize, v: f64) {
    if let Some(dst) = bytemuck::bytes_of_mut(m).get_mut(off..off + 8) {
        dst.copy_from_slice(&v.to_ne_bytes());
    }
}

pub(crate) fn add_to_field<M: Message>(m: &mut M, off: usize, ty: FieldType, delta: f64) {
    let Some(dst) = bytemuck::bytes_of_mut(m).get_mut(off..off + 8) else {
        return;
    };
    let mut raw = [0u8; 8];
    raw.copy_from_slice(dst);
    match ty {
        FieldType::F64 => {
            let v = f64::from_ne_bytes(raw) + delta;
            dst.copy_from_slice(&v.to_ne_bytes());
        }
        FieldType::I64 => {
            // a count spike is at least one count
            let mut d = delta.round() as i64;
            if d == 0 {
                d = if delta < 0.0 { -1 } else { 1 };
            }
            let v = i64::from_ne_bytes(raw).saturating_add(d);
            dst.copy_from_slice(&v.to_ne_bytes());
        }
        FieldType::U32 | FieldType::U64 => {}
    }
}

/// The fields a `nan` (`allow_counts` false: `f64` only) or `spike` (`f64` and `count`
/// fields) may change: a field name, an array's name (any of its elements), or every such
/// field of the payload. Header fields never.
pub(crate) fn value_fields(
    topic: Topic,
    field: Option<&str>,
    allow_counts: bool,
) -> Result<Vec<&'static Field>, String> {
    let eligible = |f: &Field| {
        !f.name.starts_with("header.")
            && (f.ty == FieldType::F64
                || (allow_counts && f.ty == FieldType::I64 && f.unit == "count"))
    };
    let what = if allow_counts {
        "f64 or count fields"
    } else {
        "f64 fields"
    };
    // a heartbeat's only floats are its display status (`Heartbeat::status`), which no
    // flight software reads: nothing there for a value fault to test
    if topic == Topic::HealthHeartbeat {
        return Err(format!(
            "`{}` has no {what} a fault may change (its `status` is for display only)",
            topic.name()
        ));
    }
    let all: Vec<&'static Field> = schema(topic).iter().filter(|f| eligible(f)).collect();
    let names = || {
        let v: Vec<&str> = all.iter().map(|f| f.name).collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let Some(name) = field else {
        if all.is_empty() {
            return Err(format!("`{}` has no {what}", topic.name()));
        }
        return Ok(all);
    };
    let matching: Vec<&'static Field> = schema(topic)
        .iter()
        .filter(|f| {
            f.name == name
                || f.name
                    .strip_prefix(name)
                    .is_some_and(|rest| rest.starts_with('['))
        })
        .collect();
    if matching.is_empty() {
        return Err(format!(
            "`{name}` is not a field of `{}`; its {what} are {}",
            topic.name(),
            names()
        ));
    }
    if let Some(bad) = matching.iter().find(|f| !eligible(f)) {
        return Err(format!(
            "`{}` of `{}` is a {} field, not one of its {what} ({})",
            bad.name,
            topic.name(),
            bad.ty.name(),
            names()
        ));
    }
    Ok(matching)
}
