//! Token-level mutations of the text formats (scene TOML, OBJ): numbers replaced with extreme
//! values, lines duplicated, deleted or inserted from a dictionary, values swapped between keys,
//! strings (TOML) or words (OBJ) replaced.

use crate::formats::Format;

/// What a number in the text may become.
pub const EXTREME: &[&str] = &[
    "1e39",
    "-1e39",
    "nan",
    "inf",
    "-inf",
    "1e-45",
    "0",
    "4294967295",
    "18446744073709551615",
    "-1",
    "-0.0",
    "0.0",
    "1",
    "2",
    "3",
    "7",
    "255",
    "4096",
    "4097",
    "8192",
    "8193",
    "16384",
    "16385",
    "65536",
    "2147483647",
    "-2147483648",
    "9223372036854775807",
    "3.4028235e38",
    "1.1754944e-38",
    "1e-7",
    "0.5",
    "90.0",
    "180.0",
    "-90.0",
    "360.0",
    "1e308",
];

/// Lines a scene mutation may insert: keys and tables of the schema with values that matter.
const SCENE_LINES: &[&str] = &[
    "[output]",
    "width = 1",
    "height = 1",
    "width = 17",
    "height = 3",
    "format = \"rgba32float\"",
    "format = \"rgba16float\"",
    "format = \"rgba8unorm\"",
    "clear_color = [nan, 0.0, 0.0, 1.0]",
    "depth_clear = 0.0",
    "depth_clear = -1.0",
    "[camera]",
    "position = [0.0, 0.0, 0.0]",
    "target = [0.0, 0.0, 0.0]",
    "up = [0.0, 0.0, 1.0]",
    "up = [0.0, 0.0, 0.0]",
    "fov_y_degrees = 179.999",
    "fov_y_degrees = 1e-6",
    "near = 1e-30",
    "far = 1e30",
    "near = 10.0",
    "[sky]",
    "procedural = \"debug\"",
    "procedural = \"direction\"",
    "procedural = \"daylight\"",
    "size = 1",
    "size = 3",
    "mip_levels = 0",
    "mip_levels = 3",
    "filter = \"linear\"",
    "filter = \"nearest\"",
    "mipmap_filter = \"linear\"",
    "order = \"last\"",
    "cull = \"none\"",
    "cull = \"front\"",
    "front_face = \"cw\"",
    "depth_compare = \"always\"",
    "depth_compare = \"never\"",
    "depth_write = true",
    "image = \"../png/pano_gray16.png\"",
    "layout = \"equirect\"",
    "layout = \"hcross\"",
    "layout = \"faces\"",
    "faces_dir = \"../png/faces\"",
    "[lighting]",
    "ambient = [1e30, 0.0, -1.0]",
    "[[light]]",
    "type = \"point\"",
    "type = \"directional\"",
    "direction = [0.0, -1.0, 0.0]",
    "direction = [1e-45, 0.0, 0.0]",
    "shadows = true",
    "shadow_map_size = 1",
    "shadow_map_size = 3",
    "intensity = 1e30",
    "[[object]]",
    "mesh = \"sphere\"",
    "mesh = \"cube\"",
    "mesh = \"plane\"",
    "obj = \"../obj/cube.obj\"",
    "obj = \"../obj/quad_uv.obj\"",
    "material = \"reflective\"",
    "material = \"unlit\"",
    "env = \"dynamic\"",
    "env_size = 1",
    "env_size = 5",
    "env_mip_levels = 0",
    "env_mipmap_filter = \"linear\"",
    "texture = \"../png/checker.png\"",
    "texture = \"../hdr/square.hdr\"",
    "texture_format = \"rgba32float\"",
    "address_mode = \"mirror-repeat\"",
    "uv_scale = [1e30, -1e30]",
    "scale = 0.0",
    "scale = [1e-30, 1e30, -1.0]",
    "rotation_degrees = [1e30, 0.0, 0.0]",
    "flip_normals = true",
    "fresnel = 1.0",
    "specular = 1e30",
    "shininess = 0",
    "shininess = 4294967295",
    "blend = \"alpha\"",
    "blend = \"custom\"",
    "blend_color = { src_factor = \"one\", dst_factor = \"one\", operation = \"max\" }",
    "blend_alpha = { src_factor = \"dst-alpha\", dst_factor = \"src-alpha-saturated\" }",
    "blend_constant = [1e30, -1.0, 0.0, nan]",
    "depth_write = false",
    "[bake]",
    "at = [0.0, 0.0, 0.0]",
    "[check]",
    "max_share = nan",
    "x = 1",
    "[output",
    "[[object]",
    "a = [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
    "b = { c = { d = { e = { f = { g = 1 } } } } }",
];

/// Strings a scene's string may become: paths into the corpus and odd ones.
const SCENE_STRINGS: &[&str] = &[
    "../png/checker.png",
    "../png/hstrip_rgb8.png",
    "../png/hcross_gray8.png",
    "../png/pano_gray16.png",
    "../png/faces",
    "../png/faces/px.png",
    "../jpeg/hcross_gray.jpg",
    "../jpeg/pano_rgb.jpg",
    "../hdr/pano.hdr",
    "../hdr/hstrip.hdr",
    "../exr/pano_rgba.exr",
    "../exr/hcross_rgb.exr",
    "../obj/cube.obj",
    "../obj/tetrahedron.obj",
    "../obj",
    "../scene",
    "",
    ".",
    "..",
    "/",
    "does-not-exist.png",
    "\\u0000",
    "hstrip",
    "vcross",
    "equirect",
    "faces",
    "rgba16float",
    "rgba8unorm-srgb",
    "custom",
    "dynamic",
    "reflective",
    "point",
    "none",
    "last",
    "linear",
    "mirror-repeat",
    "one-minus-constant",
    "reverse-subtract",
    "min",
];

const OBJ_LINES: &[&str] = &[
    "v 0 0 0",
    "v 1 0 0",
    "v 0 1 0",
    "v 1e39 0 0",
    "v 1 2 3 0",
    "v 1 2 3 1e-45",
    "v 1 2 3 0.5 0.5 0.5",
    "v 1 2",
    "v nan 0 0",
    "vt 0.5",
    "vt 0 0 0",
    "vt 1e30 -1e30",
    "vn 0 0 0",
    "vn 1e30 1e30 1e30",
    "vn 1e-30 1e-30 1e-30",
    "f 1 2 3",
    "f -1 -2 -3",
    "f 1/1/1 2/2/2 3/3/3",
    "f 1//1 2//2 3//3",
    "f 1/1 2/2 3/3",
    "f 1 2",
    "f 1 1 1",
    "f 0 1 2",
    "f 4294967295 1 2",
    "f 1 2 3 4 5 6 7 8 9 10 11 12",
    "f 1/ 2/ 3/",
    "f 1/2/3/4 1 2",
    "o object",
    "g group",
    "s 1",
    "s off",
    "l 1 2 3",
    "p 1",
    "mtllib x.mtl",
    "usemtl m",
    "vp 0.5",
    "\u{feff}v 0 0 0",
    "f 1 2 \\",
    "# comment",
    "\r",
];

const OBJ_WORDS: &[&str] =
    &["-1", "0", "1", "1/1/1", "1//1", "//", "/", "-0", "+1", "1e39", "nan", "f", "v", "vt", "vn", "2/-1", "0x10"];

#[derive(Clone, Debug)]
pub enum TextOp {
    /// The `nth` number becomes `EXTREME[value]`.
    Number {
        nth: u16,
        value: u8,
    },
    DupLine {
        nth: u16,
    },
    DelLine {
        nth: u16,
    },
    /// Swaps what follows the key (TOML: after `=`, OBJ: after the keyword) of two lines.
    SwapValues {
        a: u16,
        b: u16,
    },
    /// Inserts a dictionary line before line `nth`.
    InsertLine {
        nth: u16,
        line: u16,
    },
    /// The `nth` quoted string (TOML) or word (OBJ) becomes a dictionary entry.
    ReplaceString {
        nth: u16,
        with: u16,
    },
}

impl TextOp {
    pub fn apply(&self, format: Format, data: &mut Vec<u8>) {
        let text = String::from_utf8_lossy(data).into_owned();
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        let pick = |n: u16, len: usize| (len > 0).then(|| usize::from(n) % len);
        let (dict_lines, dict_strings) = match format {
            Format::Scene => (SCENE_LINES, SCENE_STRINGS),
            _ => (OBJ_LINES, OBJ_WORDS),
        };
        let out: String = match *self {
            TextOp::Number { nth, value } => {
                let spans = number_spans(&text);
                let Some(k) = pick(nth, spans.len()) else { return };
                let (s, e) = spans[k];
                format!("{}{}{}", &text[..s], EXTREME[usize::from(value) % EXTREME.len()], &text[e..])
            }
            TextOp::DupLine { nth } => {
                let Some(k) = pick(nth, lines.len()) else { return };
                let mut v = lines.clone();
                v.insert(k, lines[k]);
                v.concat()
            }
            TextOp::DelLine { nth } => {
                let Some(k) = pick(nth, lines.len()) else { return };
                let mut v = lines.clone();
                v.remove(k);
                v.concat()
            }
            TextOp::SwapValues { a, b } => {
                let sep = |l: &str| match format {
                    Format::Scene => l.find('=').map(|i| i + 1),
                    _ => l.trim_start().find(char::is_whitespace).map(|i| i + l.len() - l.trim_start().len()),
                };
                let keyed: Vec<(usize, usize)> =
                    lines.iter().enumerate().filter_map(|(i, l)| sep(l).map(|s| (i, s))).collect();
                let (Some(x), Some(y)) = (pick(a, keyed.len()), pick(b, keyed.len())) else { return };
                let ((ia, sa), (ib, sb)) = (keyed[x], keyed[y]);
                let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                let (va, vb) = (lines[ia][sa..].trim_end_matches('\n'), lines[ib][sb..].trim_end_matches('\n'));
                let end = |l: &str| if l.ends_with('\n') { "\n" } else { "" };
                v[ia] = format!("{}{}{}", &lines[ia][..sa], vb, end(lines[ia]));
                v[ib] = format!("{}{}{}", &lines[ib][..sb], va, end(lines[ib]));
                v.concat()
            }
            TextOp::InsertLine { nth, line } => {
                let k = pick(nth, lines.len() + 1).unwrap_or(0);
                let new = format!("{}\n", dict_lines[usize::from(line) % dict_lines.len()]);
                let mut v: Vec<&str> = lines.clone();
                if k == lines.len() && !text.is_empty() && !text.ends_with('\n') {
                    v.push("\n");
                }
                v.insert(k.min(v.len()), &new);
                v.concat()
            }
            TextOp::ReplaceString { nth, with } => {
                let spans = if format == Format::Scene { string_spans(&text) } else { word_spans(&text) };
                let Some(k) = pick(nth, spans.len()) else { return };
                let (s, e) = spans[k];
                format!("{}{}{}", &text[..s], dict_strings[usize::from(with) % dict_strings.len()], &text[e..])
            }
        };
        *data = out.into_bytes();
    }
}

/// Byte ranges of the numbers in `text` (not parts of names such as `rgba8unorm`).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let glued = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !starts || glued {
            i += 1;
            continue;
        }
        let s = i;
        i += 1;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.' || b[i] == b'_') {
            i += 1;
        }
        if i < b.len() && matches!(b[i], b'e' | b'E') {
            let mut j = i + 1;
            if j < b.len() && matches!(b[j], b'-' | b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
        }
        if i < b.len() && b[i].is_ascii_alphabetic() {
            continue;
        }
        spans.push((s, i));
    }
    spans
}

/// Byte ranges of the contents of double-quoted strings (without the quotes).
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut open = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i + 1),
            ('"', Some(s)) => {
                spans.push((s, i));
                open = None;
            }
            ('\n', Some(_)) => open = None,
            _ => {}
        }
    }
    spans
}

/// Byte ranges of the whitespace-separated words.
fn word_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, text.len()));
    }
    spans
}
