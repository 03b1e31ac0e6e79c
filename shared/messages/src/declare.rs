//! The declaration macros: what a topic, an enumeration or a bit field is declared with,
//! once, in [`crate::topics`] and [`crate::status`]. Everything else about them — the Rust
//! types, the field schema (units, descriptions, offsets), the topic table (publishers,
//! subscribers, rate, delivery) and the named values the XTCE and the CSV decoder export —
//! is generated from that one declaration, so the copies cannot drift.

/// `FieldType` of a scalar Rust type name.
macro_rules! field_type {
    (u32) => {
        $crate::schema::FieldType::U32
    };
    (u64) => {
        $crate::schema::FieldType::U64
    };
    (i64) => {
        $crate::schema::FieldType::I64
    };
    (f64) => {
        $crate::schema::FieldType::F64
    };
}

/// `FieldKind` from a field's optional `values E` / `bits B` annotation.
macro_rules! field_kind {
    () => {
        $crate::schema::FieldKind::Plain
    };
    (values Topic) => {
        $crate::schema::FieldKind::Enum(&$crate::TOPIC_ENUMERATION)
    };
    (values $e:ident) => {
        $crate::schema::FieldKind::Enum(&$crate::status::$e::ENUMERATION)
    };
    (bits $b:ident) => {
        $crate::schema::FieldKind::Bits(&$crate::status::$b)
    };
}

/// One flattened field of a payload: name (with its index suffix), type, unit, offset,
/// description, kind.
macro_rules! field {
    ($ty:ident, $n:ident, $suffix:literal, $i:expr, $k:ident, $u:literal, $d:expr, $kind:expr) => {
        $crate::schema::Field {
            name: concat!(stringify!($n), $suffix),
            ty: field_type!($k),
            unit: $u,
            offset: core::mem::offset_of!($ty, $n) + $i * field_type!($k).size(),
            description: $d,
            kind: $kind,
        }
    };
}

/// A payload struct and its schema, from a list of fields:
/// `/// doc` + `name: T, unit "u" [, values Enum | , bits Set];` with `T` one of
/// `u32 | u64 | i64 | f64`, `[T; 2]`, `[T; 3]` or `[[T; 3]; 3]` (row-major). The doc comment
/// is the field's description (in the schema, the XTCE and the CSV docs). The common
/// [`crate::Header`] comes first, implicitly.
macro_rules! payload {
    // start: the header's fields open the schema
    (@start $ty:ident, $tyname:literal, $topic:ident, [$(#[$sdoc:meta])*]; $($fields:tt)*) => {
        payload!(@munch $ty, $tyname, $topic, [$(#[$sdoc])*]; [];
            [
                $crate::schema::Field::header($crate::schema::HeaderField::Seq, core::mem::offset_of!($ty, header.seq)),
                $crate::schema::Field::header($crate::schema::HeaderField::SampleSeq, core::mem::offset_of!($ty, header.sample_seq)),
                $crate::schema::Field::header($crate::schema::HeaderField::TSampleNs, core::mem::offset_of!($ty, header.t_sample_ns)),
                $crate::schema::Field::header($crate::schema::HeaderField::TPubNs, core::mem::offset_of!($ty, header.t_pub_ns)),
                $crate::schema::Field::header($crate::schema::HeaderField::TInNs, core::mem::offset_of!($ty, header.t_in_ns)),
                $crate::schema::Field::header($crate::schema::HeaderField::Crc, core::mem::offset_of!($ty, header.crc)),
                $crate::schema::Field::header($crate::schema::HeaderField::Status, core::mem::offset_of!($ty, header.status)),
            ]; $($fields)*);
    };
    // done: the struct and its impls
    (@munch $ty:ident, $tyname:literal, $topic:ident, [$(#[$sdoc:meta])*];
        [$($sfields:tt)*]; [$($schema:tt)*];) => {
        $(#[$sdoc])*
        #[derive(
            Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable,
            iceoryx2::prelude::ZeroCopySend,
        )]
        #[type_name($tyname)]
        #[repr(C)]
        pub struct $ty {
            /// The common header (sequence, sample, times, CRC, status).
            pub header: $crate::Header,
            $($sfields)*
        }
        impl $crate::Message for $ty {
            const TOPIC: $crate::Topic = $crate::Topic::$topic;
            #[inline]
            fn header(&self) -> &$crate::Header {
                &self.header
            }
            #[inline]
            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
        }
        impl $crate::schema::Schema for $ty {
            const FIELDS: &'static [$crate::schema::Field] = &[$($schema)*];
        }
    };
    // [[T; 3]; 3], row-major
    (@munch $ty:ident, $tyname:literal, $topic:ident, [$($sdoc:tt)*]; [$($sfields:tt)*]; [$($schema:tt)*];
        $(#[doc = $d:literal])* $n:ident : [[$k:ident; 3]; 3], unit $u:literal
        $(, values $ev:ident)? $(, bits $bv:ident)? ; $($rest:tt)*) => {
        payload!(@elements ["[0][0]" 0, "[0][1]" 1, "[0][2]" 2,
                            "[1][0]" 3, "[1][1]" 4, "[1][2]" 5,
                            "[2][0]" 6, "[2][1]" 7, "[2][2]" 8];
            $ty, $tyname, $topic, [$($sdoc)*];
            [$($sfields)* $(#[doc = $d])* pub $n: [[$k; 3]; 3],]; [$($schema)*];
            ($n, $k, $u, $crate::schema::doc(concat!($($d),*)), field_kind!($(values $ev)? $(bits $bv)?));
            $($rest)*);
    };
    // [T; 2] or [T; 3]
    (@munch $ty:ident, $tyname:literal, $topic:ident, [$($sdoc:tt)*]; [$($sfields:tt)*]; [$($schema:tt)*];
        $(#[doc = $d:literal])* $n:ident : [$k:ident; $len:tt], unit $u:literal
        $(, values $ev:ident)? $(, bits $bv:ident)? ; $($rest:tt)*) => {
        payload!(@vector $len;
            $ty, $tyname, $topic, [$($sdoc)*];
            [$($sfields)* $(#[doc = $d])* pub $n: [$k; $len],]; [$($schema)*];
            ($n, $k, $u, $crate::schema::doc(concat!($($d),*)), field_kind!($(values $ev)? $(bits $bv)?));
            $($rest)*);
    };
    (@vector 2; $($field:tt)*) => { payload!(@elements ["[0]" 0, "[1]" 1]; $($field)*); };
    (@vector 3; $($field:tt)*) => { payload!(@elements ["[0]" 0, "[1]" 1, "[2]" 2]; $($field)*); };
    // scalar
    (@munch $ty:ident, $tyname:literal, $topic:ident, [$($sdoc:tt)*]; [$($sfields:tt)*]; [$($schema:tt)*];
        $(#[doc = $d:literal])* $n:ident : $k:ident, unit $u:literal
        $(, values $ev:ident)? $(, bits $bv:ident)? ; $($rest:tt)*) => {
        payload!(@elements ["" 0];
            $ty, $tyname, $topic, [$($sdoc)*];
            [$($sfields)* $(#[doc = $d])* pub $n: $k,]; [$($schema)*];
            ($n, $k, $u, $crate::schema::doc(concat!($($d),*)), field_kind!($(values $ev)? $(bits $bv)?));
            $($rest)*);
    };
    // a field's schema entries, one per element (name suffix, index into the field), then the
    // next field
    (@elements [$($suffix:literal $i:literal),*];
        $ty:ident, $tyname:literal, $topic:ident, [$($sdoc:tt)*]; [$($sfields:tt)*]; [$($schema:tt)*];
        ($n:ident, $k:ident, $u:literal, $d:expr, $kind:expr);
        $($rest:tt)*) => {
        payload!(@munch $ty, $tyname, $topic, [$($sdoc)*]; [$($sfields)*];
            [$($schema)* $(field!($ty, $n, $suffix, $i, $k, $u, $d, $kind),)*];
            $($rest)*);
    };
}

/// A table of named values, [`crate::schema::Enumeration`] (`values: EnumValue { value }`)
/// or [`crate::schema::BitSet`] (`bits: Bit { bit }`): its name and doc lines, then per
/// entry `(number, name, [doc lines])`; the descriptions are the docs, trimmed.
macro_rules! named_table {
    (
        $table:ident { $list:ident: $entry:ident { $number:ident } },
        $name:expr, [$($doc:literal),*],
        [$(($v:expr, $vname:literal, [$($vdoc:literal),*])),*]
    ) => {
        $crate::schema::$table {
            name: $name,
            description: $crate::schema::doc(concat!($($doc),*)),
            $list: &[$($crate::schema::$entry {
                $number: $v,
                name: $vname,
                description: $crate::schema::doc(concat!($($vdoc),*)),
            }),*],
        }
    };
}

/// The topic table: for every topic its id, name, payload (declared in place with
/// [`payload!`]), rate, publishers, subscribers and delivery class. Generates [`crate::Topic`]
/// and [`crate::TOPICS`].
macro_rules! topics {
    ($(
        $(#[doc = $doc:literal])*
        topic $variant:ident = $id:literal, $name:literal {
            rate: $rate:literal,
            publishers: [$($p:ident),* $(,)?],
            subscribers: [$($s:ident),* $(,)?],
            delivery: $delivery:ident,
            batched: $batched:literal,
            catchup: $catchup:literal $(,)?
        }
        payload $ty:ident ($tyname:literal) { $($fields:tt)* }
    )*) => {
        /// The topics of the padnav bus (ids are also the recording's topic ids and, + 0x100,
        /// the downlink's APIDs).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u16)]
        pub enum Topic {
            $( $(#[doc = $doc])* $variant = $id, )*
        }

        impl Topic {
            /// Every topic, in id order.
            pub const ALL: [Topic; [$(Topic::$variant),*].len()] = [$(Topic::$variant),*];
        }

        /// The topics as named values (a detection's `topic` field; 0 = none).
        pub const TOPIC_ENUMERATION: $crate::schema::Enumeration = named_table!(
            Enumeration { values: EnumValue { value } },
            "Topic", ["topic ids (0 = no topic)"],
            [(0, "none", ["no topic"]) $(, ($id, $name, [$($doc),*]))*]
        );

        /// Every topic's declaration, in id order (index = id − 1).
        pub const TOPICS: [$crate::TopicSpec; Topic::ALL.len()] = [$(
            $crate::TopicSpec {
                topic: Topic::$variant,
                name: $name,
                description: $crate::schema::doc(concat!($($doc),*)),
                payload: stringify!($ty),
                type_name: $tyname,
                size: core::mem::size_of::<$ty>(),
                fields: <$ty as $crate::schema::Schema>::FIELDS,
                rate: $rate,
                publishers: &[$($crate::status::ServiceId::$p),*],
                subscribers: &[$($crate::status::ServiceId::$s),*],
                delivery: $crate::Delivery::$delivery,
                batched: $batched,
                catchup: $catchup,
            },
        )*];

        $( payload!(@start $ty, $tyname, $variant, [$(#[doc = $doc])*]; $($fields)*); )*
    };
}

/// An enumeration carried in a `u32` field: the Rust enum, its names and descriptions
/// ([`crate::schema::Enumeration`]), `name()`, `from_u32()`, `from_name()`.
/// `/// doc` + `Variant = value, "name";` per value.
macro_rules! enumeration {
    (
        $(#[doc = $doc:literal])*
        pub enum $e:ident {
            $( $(#[doc = $vdoc:literal])* $v:ident = $n:literal, $vname:literal; )*
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u32)]
        pub enum $e {
            $( $(#[doc = $vdoc])* $v = $n, )*
        }

        impl $e {
            /// Every value, in declaration order.
            pub const ALL: [$e; [$($e::$v),*].len()] = [$($e::$v),*];
            /// The named values, for the XTCE and the decoders.
            pub const ENUMERATION: $crate::schema::Enumeration = named_table!(
                Enumeration { values: EnumValue { value } },
                stringify!($e), [$($doc),*],
                [$(($n, $vname, [$($vdoc),*])),*]
            );
            /// The name users read (`sensor`, `gap`, …).
            pub const fn name(self) -> &'static str {
                match self {
                    $( $e::$v => $vname, )*
                }
            }
            /// The value with this number.
            pub const fn from_u32(v: u32) -> Option<$e> {
                match v {
                    $( $n => Some($e::$v), )*
                    _ => None,
                }
            }
            /// The value with this name.
            pub fn from_name(name: &str) -> Option<$e> {
                Self::ALL.into_iter().find(|x| x.name() == name)
            }
        }
    };
}

/// A bit field carried in a `u32` field: one `pub const NAME: u32 = 1 << bit` per bit and
/// the set's [`crate::schema::BitSet`] (names and descriptions for the XTCE and the decoders).
macro_rules! bit_set {
    (
        $(#[doc = $doc:literal])*
        pub const $set:ident = {
            $( $(#[doc = $bdoc:literal])* $b:ident = $bit:literal, $bname:literal; )*
        }
    ) => {
        $(
            $(#[doc = $bdoc])*
            pub const $b: u32 = 1 << $bit;
        )*
        $(#[doc = $doc])*
        pub const $set: $crate::schema::BitSet = named_table!(
            BitSet { bits: Bit { bit } },
            stringify!($set), [$($doc),*],
            [$(($bit, $bname, [$($bdoc),*])),*]
        );
    };
}
