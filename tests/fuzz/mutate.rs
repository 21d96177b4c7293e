//! Inputs as proptest strategies: arbitrary bytes, or a seed file of the corpus with a list of
//! mutations (which proptest shrinks by dropping mutations and simplifying their arguments).

use std::fmt;
use std::sync::Arc;

use proptest::prelude::*;

use crate::corpus::Corpus;
use crate::formats::Format;
use crate::text::TextOp;

/// Byte values that break length fields, signs and terminators.
const INTERESTING: [u8; 8] = [0x00, 0xff, 0x7f, 0x80, 0x01, 0xfe, 0x20, 0x0a];

/// Claimed image sides: those of the default run stay small enough to decode fast; a campaign adds
/// sizes up to 4096 in process (larger ones run only in memory-capped probes, see `probe.rs`).
const DIMS_DEFAULT: [u32; 12] = [0, 1, 2, 3, 4, 5, 6, 8, 12, 16, 64, 255];
const DIMS_CAMPAIGN: [u32; 16] = [0, 1, 2, 3, 4, 5, 6, 8, 12, 16, 64, 255, 256, 1023, 2048, 4096];

/// Where in the file: the header (the first `Format::header_len` bytes) or the rest.
#[derive(Clone, Copy, Debug)]
pub struct At {
    pub in_header: bool,
    pub offset: u32,
}

impl At {
    /// A position in `0..=len` (`0..len` when `insert` is false and the file is not empty).
    fn resolve(self, header: usize, len: usize, insert: bool) -> usize {
        let span = |lo: usize, hi: usize| lo + (self.offset as usize) % (hi - lo + usize::from(insert)).max(1);
        if (self.in_header && header > 0) || header >= len {
            span(0, header.max(1).min(len.max(1))).min(len)
        } else {
            span(header, len).min(len)
        }
    }
}

#[derive(Clone, Debug)]
pub enum Op {
    FlipBit {
        at: At,
        bit: u8,
    },
    Interesting {
        at: At,
        value: u8,
    },
    Byte {
        at: At,
        value: u8,
    },
    InsertRun {
        at: At,
        byte: u8,
        len: u16,
    },
    InsertBytes {
        at: At,
        bytes: Vec<u8>,
    },
    Delete {
        at: At,
        len: u16,
    },
    Truncate {
        at: At,
    },
    /// Inserts `len` bytes of corpus file `other` from `from` at `at`; with `replace_tail` the rest
    /// of this file after `at` is replaced instead.
    Splice {
        other: u16,
        from: u32,
        len: u16,
        at: At,
        replace_tail: bool,
    },
    /// The header claims a `w` x `h` image (`w`, `h` index the dimension table; `ratio` picks a
    /// layout's aspect: none, 6:1, 1:6, 4:3, 3:4, 2:1), and with `tiny_body` the body is cut to a
    /// few bytes.
    Dims {
        w: u8,
        h: u8,
        ratio: u8,
        tiny_body: bool,
    },
    Text(TextOp),
}

/// One fuzz input, before it is turned into bytes.
#[derive(Clone)]
pub enum Input {
    Raw(Vec<u8>),
    Mutated { seed: usize, ops: Vec<Op>, fix_crc: bool },
}

impl fmt::Debug for Input {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Input::Raw(b) => write!(f, "Raw({} bytes: {})", b.len(), crate::engine::hex(b, 256)),
            Input::Mutated { seed, ops, fix_crc } => {
                write!(f, "Mutated {{ seed: {seed}, fix_crc: {fix_crc}, ops: {ops:?} }}")
            }
        }
    }
}

impl Input {
    pub fn bytes(&self, corpus: &Corpus, campaign: bool) -> Vec<u8> {
        match self {
            Input::Raw(b) => b.clone(),
            Input::Mutated { seed, ops, fix_crc } => {
                let mut data = corpus.files[*seed % corpus.files.len()].1.clone();
                for op in ops {
                    apply(op, corpus, &mut data, campaign);
                }
                if *fix_crc && corpus.format == Format::Png {
                    crate::pngwrite::fix_crcs(&mut data);
                }
                data
            }
        }
    }
}

fn apply(op: &Op, corpus: &Corpus, data: &mut Vec<u8>, campaign: bool) {
    let format = corpus.format;
    let header = format.header_len(data);
    let len = data.len();
    match op {
        Op::FlipBit { at, bit } if len > 0 => data[at.resolve(header, len, false).min(len - 1)] ^= 1 << (bit % 8),
        Op::Interesting { at, value } if len > 0 => {
            data[at.resolve(header, len, false).min(len - 1)] = INTERESTING[usize::from(*value) % INTERESTING.len()];
        }
        Op::Byte { at, value } if len > 0 => data[at.resolve(header, len, false).min(len - 1)] = *value,
        Op::InsertRun { at, byte, len: n } => {
            let p = at.resolve(header, len, true);
            data.splice(p..p, std::iter::repeat_n(*byte, usize::from(*n)));
        }
        Op::InsertBytes { at, bytes } => {
            let p = at.resolve(header, len, true);
            data.splice(p..p, bytes.iter().copied());
        }
        Op::Delete { at, len: n } if len > 0 => {
            let p = at.resolve(header, len, false);
            data.drain(p..(p + usize::from(*n)).min(len));
        }
        Op::Truncate { at } => data.truncate(at.resolve(header, len, true)),
        Op::Splice { other, from, len: n, at, replace_tail } => {
            let src = &corpus.files[usize::from(*other) % corpus.files.len()].1;
            if src.is_empty() {
                return;
            }
            let s = *from as usize % src.len();
            let piece = &src[s..(s + usize::from(*n)).min(src.len())];
            let p = at.resolve(header, len, true);
            let end = if *replace_tail { len } else { p };
            data.splice(p..end, piece.iter().copied());
        }
        Op::Dims { w, h, ratio, tiny_body } => {
            let dims: &[u32] = if campaign { &DIMS_CAMPAIGN } else { &DIMS_DEFAULT };
            let pick = |i: u8| dims[usize::from(i) % dims.len()];
            let (w, h) = match ratio % 6 {
                0 => (pick(*w), pick(*h)),
                1 => (6 * pick(*h), pick(*h)),
                2 => (pick(*w), 6 * pick(*w)),
                3 => (4 * pick(*h), 3 * pick(*h)),
                4 => (3 * pick(*w), 4 * pick(*w)),
                _ => (2 * pick(*h), pick(*h)),
            };
            let (w, h) = if campaign { (w.min(4096), h.min(4096)) } else { (w, h) };
            if format.claim_dims(data, w, h) && *tiny_body {
                let keep = format.header_len(data) + 16;
                data.truncate(keep);
            }
        }
        Op::Text(t) => t.apply(format, data),
        _ => {}
    }
}

fn at() -> impl Strategy<Value = At> {
    (prop::bool::weighted(0.2), any::<u32>()).prop_map(|(in_header, offset)| At { in_header, offset })
}

fn text_op() -> impl Strategy<Value = TextOp> {
    prop_oneof![
        4 => (any::<u16>(), any::<u8>()).prop_map(|(nth, value)| TextOp::Number { nth, value }),
        1 => any::<u16>().prop_map(|nth| TextOp::DupLine { nth }),
        1 => any::<u16>().prop_map(|nth| TextOp::DelLine { nth }),
        1 => (any::<u16>(), any::<u16>()).prop_map(|(a, b)| TextOp::SwapValues { a, b }),
        3 => (any::<u16>(), any::<u16>()).prop_map(|(nth, line)| TextOp::InsertLine { nth, line }),
        2 => (any::<u16>(), any::<u16>()).prop_map(|(nth, with)| TextOp::ReplaceString { nth, with }),
    ]
}

fn op(format: Format) -> BoxedStrategy<Op> {
    let (bytes, text, dims) = if format.is_text() { (1, 32, 0) } else { (4, 0, 1) };
    let options: Vec<(u32, BoxedStrategy<Op>)> = vec![
        (4 * bytes, (at(), 0..8u8).prop_map(|(at, bit)| Op::FlipBit { at, bit }).boxed()),
        (3 * bytes, (at(), any::<u8>()).prop_map(|(at, value)| Op::Interesting { at, value }).boxed()),
        (2 * bytes, (at(), any::<u8>()).prop_map(|(at, value)| Op::Byte { at, value }).boxed()),
        (bytes, (at(), any::<u8>(), 1..64u16).prop_map(|(at, byte, len)| Op::InsertRun { at, byte, len }).boxed()),
        (
            bytes,
            (at(), prop::collection::vec(any::<u8>(), 1..16))
                .prop_map(|(at, bytes)| Op::InsertBytes { at, bytes })
                .boxed(),
        ),
        (bytes, (at(), 1..64u16).prop_map(|(at, len)| Op::Delete { at, len }).boxed()),
        (2, at().prop_map(|at| Op::Truncate { at }).boxed()),
        (
            2,
            (any::<u16>(), any::<u32>(), 1..512u16, at(), any::<bool>())
                .prop_map(|(other, from, len, at, replace_tail)| Op::Splice { other, from, len, at, replace_tail })
                .boxed(),
        ),
        (
            2 * dims,
            (any::<u8>(), any::<u8>(), any::<u8>(), prop::bool::weighted(0.5))
                .prop_map(|(w, h, ratio, tiny_body)| Op::Dims { w, h, ratio, tiny_body })
                .boxed(),
        ),
        (text, text_op().prop_map(Op::Text).boxed()),
    ];
    prop::strategy::Union::new_weighted(options.into_iter().filter(|(w, _)| *w > 0).collect()).boxed()
}

/// Arbitrary bytes (1 in 8) or a mutated seed; PNG checksums are mostly recomputed afterwards.
pub fn input(corpus: &Arc<Corpus>) -> BoxedStrategy<Input> {
    let seeds = corpus.files.len();
    prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..4096).prop_map(Input::Raw),
        7 => (0..seeds, prop::collection::vec(op(corpus.format), 0..6), prop::bool::weighted(0.75))
            .prop_map(|(seed, ops, fix_crc)| Input::Mutated { seed, ops, fix_crc }),
    ]
    .boxed()
}
