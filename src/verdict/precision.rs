//! Precision profiles: how far a conformant Vulkan implementation may be from exact arithmetic
//! (docs/DESIGN.md §11.1, from the Vulkan spec's required limits and the CTS's tolerances).

use crate::error::{Error, Result};

/// The precision a verdict allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Precision {
    /// The profile's name, as `verify` prints it.
    pub name: &'static str,
    /// `subPixelPrecisionBits`: vertex positions keep this many fraction bits (an edge and every
    /// attribute may move by up to `2^-bits` pixel per axis).
    pub sub_pixel_bits: u32,
    /// `subTexelPrecisionBits`: fraction bits of texel coordinates (`uvwBits` in CTS).
    pub sub_texel_bits: u32,
    /// `mipmapPrecisionBits`: fraction bits of the level of detail (`lodBits`).
    pub mipmap_bits: u32,
    /// Float bits of the texture unit's coordinate arithmetic (`coordBits`), applied to the
    /// direction and to the face coordinates.
    pub coord_bits: u32,
    /// Float bits of derivatives (`derivateBits`).
    pub derivative_bits: u32,
    /// Slack in output codes on top of either-neighbour rounding: the CTS's colour threshold of the
    /// format less 2 bits (4 codes at 8 bits), or 0 for the spec text's arithmetic.
    pub code_slack: u8,
}

impl Precision {
    /// The spec's minimum limits with the CTS's slack: what a CTS-conformant driver is held to.
    pub const VULKAN_CORE: Self = Self {
        name: "vulkan-core",
        sub_pixel_bits: 4,
        sub_texel_bits: 4,
        mipmap_bits: 4,
        coord_bits: 16,
        derivative_bits: 10,
        code_slack: 4,
    };

    /// The 2022 roadmap and Vulkan 1.4 limits with the spec text's arithmetic (about 1 part in 10^5,
    /// the output rounded to either neighbouring code): what a careful implementation achieves.
    pub const VULKAN_2022: Self = Self {
        name: "vulkan-2022",
        sub_pixel_bits: 4,
        sub_texel_bits: 8,
        mipmap_bits: 6,
        coord_bits: 16,
        derivative_bits: 16,
        code_slack: 0,
    };

    /// Explicit bits: `SUBPIXEL,SUBTEXEL,MIPMAP` (the coordinate and derivative bits and the slack of
    /// `vulkan-2022`).
    pub fn from_bits(sub_pixel_bits: u32, sub_texel_bits: u32, mipmap_bits: u32) -> Result<Self> {
        for (what, b) in [("sub-pixel", sub_pixel_bits), ("sub-texel", sub_texel_bits), ("mipmap", mipmap_bits)] {
            if !(1..=16).contains(&b) {
                return Err(Error::InvalidArgument(format!("{what} precision {b} must be within 1..=16 bits")));
            }
        }
        Ok(Self { name: "explicit", sub_pixel_bits, sub_texel_bits, mipmap_bits, ..Self::VULKAN_2022 })
    }

    /// One line for reports: the profile and its numbers.
    #[must_use]
    pub fn describe(&self) -> String {
        format!(
            "{}: subPixelPrecisionBits {}, subTexelPrecisionBits {}, mipmapPrecisionBits {}, coordinate bits {}, \
             derivative bits {}, output slack {} codes",
            self.name,
            self.sub_pixel_bits,
            self.sub_texel_bits,
            self.mipmap_bits,
            self.coord_bits,
            self.derivative_bits,
            self.code_slack
        )
    }
}

impl std::str::FromStr for Precision {
    type Err = Error;
    /// `vulkan-core`, `vulkan-2022`, or explicit bits `SUBPIXEL,SUBTEXEL,MIPMAP` such as `4,8,6`.
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "vulkan-core" => Ok(Self::VULKAN_CORE),
            "vulkan-2022" => Ok(Self::VULKAN_2022),
            _ => {
                let bits: Vec<u32> = s.split(',').filter_map(|p| p.trim().parse().ok()).collect();
                match bits[..] {
                    [a, b, c] if s.split(',').count() == 3 => Self::from_bits(a, b, c),
                    _ => Err(Error::InvalidArgument(format!(
                        "unknown precision `{s}`: vulkan-core, vulkan-2022 or bits SUBPIXEL,SUBTEXEL,MIPMAP such as 4,8,6"
                    ))),
                }
            }
        }
    }
}

/// `2^-bits`.
pub(crate) fn ulp_bits(bits: u32) -> f64 {
    // Built from its bits: exact, with no libm call.
    f64::from_bits((1023 - u64::from(bits.min(1022))) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_parse_by_name_and_bits() {
        assert_eq!("vulkan-core".parse::<Precision>().unwrap(), Precision::VULKAN_CORE);
        assert_eq!("vulkan-2022".parse::<Precision>().unwrap(), Precision::VULKAN_2022);
        let p: Precision = "4,8,6".parse().unwrap();
        assert_eq!((p.sub_pixel_bits, p.sub_texel_bits, p.mipmap_bits), (4, 8, 6));
        // Bits no named profile has, each where it was given, under the explicit name.
        let p: Precision = "3, 5,7".parse().unwrap();
        assert_eq!((p.name, p.sub_pixel_bits, p.sub_texel_bits, p.mipmap_bits), ("explicit", 3, 5, 7));
        let d = p.describe();
        for part in ["explicit:", "subPixelPrecisionBits 3", "subTexelPrecisionBits 5", "mipmapPrecisionBits 7"] {
            assert!(d.contains(part), "{d}");
        }
        // Three numbers among more fields are not three bits.
        for bad in ["vulkan", "4,8", "4,8,6,1", "0,8,6", "4,x,6", "4,x,8,6", "4,8,,6"] {
            assert!(bad.parse::<Precision>().is_err(), "{bad}");
        }
    }

    /// `ulp_bits(b)` is `2^-b` exactly, from 0 bits (1.0) to the smallest normal f64, where it
    /// stays (the margins' unit: a wrong one widens or narrows every interval of the judge).
    #[test]
    fn ulp_bits_is_two_to_the_minus_bits() {
        assert_eq!(ulp_bits(0), 1.0);
        assert_eq!(ulp_bits(4), 1.0 / 16.0);
        assert_eq!(ulp_bits(24), 1.0 / 16_777_216.0);
        assert_eq!(ulp_bits(1022), f64::MIN_POSITIVE);
        assert_eq!(ulp_bits(5000), f64::MIN_POSITIVE);
    }
}
