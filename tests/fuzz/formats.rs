//! The input formats: where each keeps its header (so mutations can favour the body), and how to
//! make a header claim other dimensions.

use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Scene,
    Obj,
    Png,
    Jpeg,
    Hdr,
    Exr,
    Ktx2,
    Dds,
}

impl Format {
    pub const ALL: [Format; 8] =
        [Format::Scene, Format::Obj, Format::Png, Format::Jpeg, Format::Hdr, Format::Exr, Format::Ktx2, Format::Dds];

    pub fn name(self) -> &'static str {
        match self {
            Format::Scene => "scene",
            Format::Obj => "obj",
            Format::Png => "png",
            Format::Jpeg => "jpeg",
            Format::Hdr => "hdr",
            Format::Exr => "exr",
            Format::Ktx2 => "ktx2",
            Format::Dds => "dds",
        }
    }

    /// The cube-map containers, whose targets load cube textures rather than images.
    pub fn is_container(self) -> bool {
        matches!(self, Format::Ktx2 | Format::Dds)
    }

    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.name() == name)
    }

    pub fn ext(self) -> &'static str {
        match self {
            Format::Scene => "toml",
            Format::Obj => "obj",
            Format::Png => "png",
            Format::Jpeg => "jpg",
            Format::Hdr => "hdr",
            Format::Exr => "exr",
            Format::Ktx2 => "ktx2",
            Format::Dds => "dds",
        }
    }

    pub fn is_text(self) -> bool {
        matches!(self, Format::Scene | Format::Obj)
    }

    /// Its seed folder, `tests/fuzz/corpus/<name>`.
    pub fn corpus_dir(self) -> PathBuf {
        corpus_root().join(self.name())
    }

    /// How many leading bytes are header: the part a mutation hits less often.
    pub fn header_len(self, data: &[u8]) -> usize {
        let n = match self {
            Format::Scene | Format::Obj => 0,
            Format::Png => 33,
            Format::Jpeg => jpeg_sof(data).map_or(64, |(at, len)| at + 2 + len),
            Format::Hdr => hdr_resolution_line(data).map_or(64, |(_, end)| end),
            Format::Exr => exr_attributes(data).1,
            // The header and its level index (levelCount at 40, 24 bytes a level).
            Format::Ktx2 => {
                let levels = data.get(40..44).map_or(1, |b| u32::from_le_bytes(b.try_into().expect("4 bytes")));
                80 + 24 * levels.clamp(1, 16) as usize
            }
            // Magic, DDS_HEADER and DDS_HEADER_DXT10.
            Format::Dds => 148,
        };
        n.min(data.len())
    }

    /// Rewrites the header to claim a `w` x `h` image (clamped to what the header can hold); false
    /// where this file has no header to rewrite.
    pub fn claim_dims(self, data: &mut Vec<u8>, w: u32, h: u32) -> bool {
        match self {
            Format::Scene | Format::Obj => false,
            Format::Png => {
                if data.len() < 33 {
                    return false;
                }
                data[16..20].copy_from_slice(&w.min(i32::MAX as u32).to_be_bytes());
                data[20..24].copy_from_slice(&h.min(i32::MAX as u32).to_be_bytes());
                let crc = crate::pngwrite::crc32(&[&data[12..29]]);
                data[29..33].copy_from_slice(&crc.to_be_bytes());
                true
            }
            Format::Jpeg => {
                let Some((at, len)) = jpeg_sof(data) else { return false };
                if len < 7 || at + 9 > data.len() {
                    return false;
                }
                data[at + 5..at + 7].copy_from_slice(&(h.min(65535) as u16).to_be_bytes());
                data[at + 7..at + 9].copy_from_slice(&(w.min(65535) as u16).to_be_bytes());
                true
            }
            Format::Hdr => {
                let Some((start, end)) = hdr_resolution_line(data) else { return false };
                let line = format!("-Y {h} +X {w}\n");
                data.splice(start..end, line.into_bytes());
                true
            }
            Format::Ktx2 => {
                if data.len() < 28 {
                    return false;
                }
                data[20..24].copy_from_slice(&w.to_le_bytes());
                data[24..28].copy_from_slice(&h.to_le_bytes());
                true
            }
            Format::Dds => {
                if data.len() < 20 {
                    return false;
                }
                data[12..16].copy_from_slice(&h.to_le_bytes());
                data[16..20].copy_from_slice(&w.to_le_bytes());
                true
            }
            Format::Exr => {
                let (windows, _) = exr_attributes(data);
                for at in &windows {
                    let b = [0i32, 0, w.min(i32::MAX as u32) as i32 - 1, h.min(i32::MAX as u32) as i32 - 1];
                    for (k, v) in b.iter().enumerate() {
                        data[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
                    }
                }
                !windows.is_empty()
            }
        }
    }
}

pub fn corpus_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/corpus")
}

/// The first start-of-frame segment: (offset of its 0xFF, segment length).
fn jpeg_sof(data: &[u8]) -> Option<(usize, usize)> {
    let mut at = 2;
    while at + 4 <= data.len() {
        if data[at] != 0xff {
            return None;
        }
        let marker = data[at + 1];
        let len = usize::from(u16::from_be_bytes([data[at + 2], data[at + 3]]));
        if (0xc0..=0xcf).contains(&marker) && !matches!(marker, 0xc4 | 0xc8 | 0xcc) {
            return Some((at, len));
        }
        if marker == 0xda {
            return None;
        }
        at += 2 + len;
    }
    None
}

/// The resolution line of a Radiance header: (start, end after its newline).
fn hdr_resolution_line(data: &[u8]) -> Option<(usize, usize)> {
    let blank = data.windows(2).position(|w| w == b"\n\n")?;
    let start = blank + 2;
    let end = data[start..].iter().position(|&b| b == b'\n')? + start + 1;
    Some((start, end))
}

/// OpenEXR: the offsets of the box2i values of `dataWindow` and `displayWindow`, and where the
/// attribute list ends (after its terminating NUL).
fn exr_attributes(data: &[u8]) -> (Vec<usize>, usize) {
    let mut windows = Vec::new();
    let mut at = 8;
    let cstr =
        |from: usize| data.get(from..)?.iter().position(|&b| b == 0).map(|n| (&data[from..from + n], from + n + 1));
    while at < data.len() {
        let Some((name, after_name)) = cstr(at) else { break };
        if name.is_empty() {
            return (windows, after_name);
        }
        let Some((kind, after_kind)) = cstr(after_name) else { break };
        let Some(size) = data.get(after_kind..after_kind + 4) else { break };
        let size = i32::from_le_bytes(size.try_into().expect("4 bytes"));
        let value = after_kind + 4;
        if size < 0 || value + size as usize > data.len() {
            break;
        }
        if kind == b"box2i" && size == 16 && (name == b"dataWindow" || name == b"displayWindow") {
            windows.push(value);
        }
        at = value + size as usize;
    }
    (windows, at.min(data.len()))
}
