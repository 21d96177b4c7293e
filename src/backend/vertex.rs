//! Vertex fetch (docs/DESIGN.md §13.4): an attribute's bytes as the shader's 32-bit components,
//! WebGPU's vertex formats with their conversions (normalized formats as Vulkan's
//! `c / (2^b - 1)` and `max(c / (2^(b-1) - 1), -1)`, half floats widened exactly).

use half::f16;

/// Attribute `format` at byte `at` of `bytes`: its components as bit patterns (f32 bits for float
/// and normalized formats) and how many there are. Bytes past the end read as zero, as robust buffer
/// access on a GPU does.
#[must_use]
pub(crate) fn decode(format: wgpu::VertexFormat, bytes: &[u8], at: u64) -> Vec<u32> {
    use wgpu::VertexFormat as F;
    let size = format.size() as usize;
    let mut raw = [0u8; 32];
    if let Ok(start) = usize::try_from(at) {
        if let Some(src) = start.checked_add(size).and_then(|end| bytes.get(start..end)) {
            raw[..size].copy_from_slice(src);
        }
    }
    let u8s = |n: usize| (0..n).map(|i| raw[i]).collect::<Vec<u8>>();
    let u16s = |n: usize| (0..n).map(|i| u16::from_le_bytes([raw[2 * i], raw[2 * i + 1]])).collect::<Vec<u16>>();
    let u32s = |n: usize| {
        (0..n)
            .map(|i| u32::from_le_bytes([raw[4 * i], raw[4 * i + 1], raw[4 * i + 2], raw[4 * i + 3]]))
            .collect::<Vec<u32>>()
    };
    let unorm8 = |v: u8| (f32::from(v) / 255.0).to_bits();
    let snorm8 = |v: u8| (f32::from(v as i8) / 127.0).max(-1.0).to_bits();
    let unorm16 = |v: u16| (f32::from(v) / 65535.0).to_bits();
    let snorm16 = |v: u16| (f32::from(v as i16) / 32767.0).max(-1.0).to_bits();
    let half = |v: u16| f16::from_bits(v).to_f32().to_bits();
    match format {
        F::Uint8 | F::Uint8x2 | F::Uint8x4 => u8s(components(format)).into_iter().map(u32::from).collect(),
        F::Sint8 | F::Sint8x2 | F::Sint8x4 => {
            u8s(components(format)).into_iter().map(|v| v as i8 as i32 as u32).collect()
        }
        F::Unorm8 | F::Unorm8x2 | F::Unorm8x4 => u8s(components(format)).into_iter().map(unorm8).collect(),
        F::Snorm8 | F::Snorm8x2 | F::Snorm8x4 => u8s(components(format)).into_iter().map(snorm8).collect(),
        F::Uint16 | F::Uint16x2 | F::Uint16x4 => u16s(components(format)).into_iter().map(u32::from).collect(),
        F::Sint16 | F::Sint16x2 | F::Sint16x4 => {
            u16s(components(format)).into_iter().map(|v| v as i16 as i32 as u32).collect()
        }
        F::Unorm16 | F::Unorm16x2 | F::Unorm16x4 => u16s(components(format)).into_iter().map(unorm16).collect(),
        F::Snorm16 | F::Snorm16x2 | F::Snorm16x4 => u16s(components(format)).into_iter().map(snorm16).collect(),
        F::Float16 | F::Float16x2 | F::Float16x4 => u16s(components(format)).into_iter().map(half).collect(),
        F::Float32 | F::Float32x2 | F::Float32x3 | F::Float32x4 => u32s(components(format)),
        F::Uint32 | F::Uint32x2 | F::Uint32x3 | F::Uint32x4 => u32s(components(format)),
        F::Sint32 | F::Sint32x2 | F::Sint32x3 | F::Sint32x4 => u32s(components(format)),
        F::Unorm10_10_10_2 => {
            let v = u32s(1)[0];
            let c10 = |s: u32| (((v >> s) & 0x3ff) as f32 / 1023.0).to_bits();
            vec![c10(0), c10(10), c10(20), (((v >> 30) & 3) as f32 / 3.0).to_bits()]
        }
        F::Unorm8x4Bgra => {
            let b = u8s(4);
            vec![unorm8(b[2]), unorm8(b[1]), unorm8(b[0]), unorm8(b[3])]
        }
        // Refused when the pipeline is made (f64 attributes need SHADER_F64, not advertised).
        _ => Vec::new(),
    }
}

/// How many components `format` has.
#[must_use]
pub(crate) fn components(format: wgpu::VertexFormat) -> usize {
    use wgpu::VertexFormat as F;
    match format {
        F::Uint8 | F::Sint8 | F::Unorm8 | F::Snorm8 | F::Uint16 | F::Sint16 | F::Unorm16 | F::Snorm16 | F::Float16 => 1,
        F::Float32 | F::Uint32 | F::Sint32 | F::Float64 => 1,
        F::Uint8x2 | F::Sint8x2 | F::Unorm8x2 | F::Snorm8x2 | F::Uint16x2 | F::Sint16x2 | F::Unorm16x2 => 2,
        F::Snorm16x2 | F::Float16x2 | F::Float32x2 | F::Uint32x2 | F::Sint32x2 | F::Float64x2 => 2,
        F::Float32x3 | F::Uint32x3 | F::Sint32x3 | F::Float64x3 => 3,
        _ => 4,
    }
}

/// Whether the shader sees `format` as floats, unsigned or signed integers.
#[must_use]
pub(crate) fn kind(format: wgpu::VertexFormat) -> super::shader::ScalarKind {
    use super::shader::ScalarKind;
    use wgpu::VertexFormat as F;
    match format {
        F::Uint8 | F::Uint8x2 | F::Uint8x4 | F::Uint16 | F::Uint16x2 | F::Uint16x4 => ScalarKind::U32,
        F::Uint32 | F::Uint32x2 | F::Uint32x3 | F::Uint32x4 => ScalarKind::U32,
        F::Sint8 | F::Sint8x2 | F::Sint8x4 | F::Sint16 | F::Sint16x2 | F::Sint16x4 => ScalarKind::I32,
        F::Sint32 | F::Sint32x2 | F::Sint32x3 | F::Sint32x4 => ScalarKind::I32,
        _ => ScalarKind::F32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each conversion against its formula at the codes where formulas go wrong: the ends, the
    /// most negative snorm code (clamped to -1), a half float's subnormal, and bytes past the end.
    #[test]
    fn vertex_formats_convert_as_webgpu_defines() {
        let f = |v: &[u32]| v.iter().map(|&b| f32::from_bits(b)).collect::<Vec<f32>>();
        assert_eq!(f(&decode(wgpu::VertexFormat::Unorm8x4, &[0, 255, 51, 128], 0)), [0.0, 1.0, 0.2, 128.0 / 255.0]);
        assert_eq!(f(&decode(wgpu::VertexFormat::Snorm8x2, &[0x80, 0x7f], 0)), [-1.0, 1.0]);
        assert_eq!(f(&decode(wgpu::VertexFormat::Snorm16, &[0x01, 0x80], 0)), [-1.0]);
        assert_eq!(f(&decode(wgpu::VertexFormat::Float16x2, &[0x01, 0x00, 0x00, 0x3c], 0)), [2f32.powi(-24), 1.0]);
        assert_eq!(decode(wgpu::VertexFormat::Sint16x2, &[0xff, 0xff, 2, 0], 0), [u32::MAX, 2]);
        assert_eq!(
            f(&decode(wgpu::VertexFormat::Unorm8x4Bgra, &[1, 2, 3, 4], 0)),
            f(&decode(wgpu::VertexFormat::Unorm8x4, &[3, 2, 1, 4], 0))
        );
        let v = 1023 | (512 << 10) | (3 << 30);
        assert_eq!(
            f(&decode(wgpu::VertexFormat::Unorm10_10_10_2, &u32::to_le_bytes(v), 0)),
            [1.0, 512.0 / 1023.0, 0.0, 1.0]
        );
        // Past the end: zeros, never a panic.
        assert_eq!(decode(wgpu::VertexFormat::Float32x3, &[0; 8], 0), [0, 0, 0]);
        assert_eq!(decode(wgpu::VertexFormat::Float32x3, &[0; 8], u64::MAX), [0, 0, 0]);
    }
}
