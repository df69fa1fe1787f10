//! Images to files: linear radiance to OpenEXR, tone-mapped sRGB to PNG.

use std::io::{Cursor, Write};
use std::path::Path;

use glam::Vec3;

use crate::atomic::write_atomically;
use crate::bake::srgb_u8;
use crate::error::{Error, Result};
use crate::raster::Image;

/// The curve that maps exposed radiance to display values in [0, 1] for PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tonemap {
    /// Clip at 1. The default: it keeps the radiosity's proportions below white.
    #[default]
    Clamp,
    /// x / (1 + x) (Reinhard et al. 2002).
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve (2015).
    Aces,
}

impl Tonemap {
    /// Every curve, in documentation order.
    pub const ALL: [Tonemap; 3] = [Self::Clamp, Self::Reinhard, Self::Aces];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clamp => "clamp",
            Self::Reinhard => "reinhard",
            Self::Aces => "aces",
        }
    }

    /// Applies the curve to one exposed value.
    pub fn apply(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            Tonemap::Clamp => x.min(1.0),
            Tonemap::Reinhard => x / (1.0 + x),
            Tonemap::Aces => {
                ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
            }
        }
    }
}

radiosity_scene::impl_names!(Tonemap, "tone-mapping curve");

/// Rec. 709 luminance of linear RGB.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// Automatic exposure for an image: the scale that puts the 99th percentile of the lit
/// pixels' luminance at 1, so a few bright emitters clip and the rest keeps its contrast.
pub fn auto_exposure(image: &Image) -> f32 {
    let mut lum: Vec<f32> = image
        .pixels
        .iter()
        .map(|&p| luminance(p))
        .filter(|l| *l > 0.0 && l.is_finite())
        .collect();
    if lum.is_empty() {
        return 1.0;
    }
    let k = ((lum.len() - 1) as f32 * 0.99) as usize;
    let (_, p99, _) = lum.select_nth_unstable_by(k, f32::total_cmp);
    1.0 / *p99
}

/// Writes linear radiance as a 32-bit float RGB OpenEXR file.
pub fn write_exr(path: &Path, image: &Image) -> Result<()> {
    let data: Vec<f32> = image.pixels.iter().flat_map(|p| p.to_array()).collect();
    let buffer = image::Rgb32FImage::from_raw(image.width, image.height, data)
        .expect("the pixel count matches the size");
    encode(
        path,
        image::DynamicImage::ImageRgb32F(buffer),
        image::ImageFormat::OpenExr,
    )
}

/// Writes an 8-bit sRGB PNG: radiance × `exposure_scale`, then `tonemap`, then the sRGB
/// transfer function.
pub fn write_png(path: &Path, image: &Image, exposure_scale: f32, tonemap: Tonemap) -> Result<()> {
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| (*p * exposure_scale).to_array())
        .map(|c| srgb_u8(tonemap.apply(c)))
        .collect();
    let buffer = image::RgbImage::from_raw(image.width, image.height, data)
        .expect("the pixel count matches the size");
    encode(
        path,
        image::DynamicImage::ImageRgb8(buffer),
        image::ImageFormat::Png,
    )
}

fn encode(path: &Path, image: image::DynamicImage, format: image::ImageFormat) -> Result<()> {
    let mut bytes = Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, format)
        .map_err(|e| Error::Encode {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    write_atomically(path, |w| w.write_all(bytes.get_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_curves_are_monotone_and_bounded() {
        for t in Tonemap::ALL {
            let mut last = -1.0;
            for i in 0..1000 {
                let y = t.apply(i as f32 * 0.01);
                assert!((0.0..=1.0).contains(&y) && y >= last, "{t:?}");
                last = y;
            }
            assert_eq!(t.apply(0.0), 0.0);
        }
        assert_eq!(Tonemap::Reinhard.apply(1.0), 0.5);
    }

    #[test]
    fn auto_exposure_puts_the_99th_percentile_at_one() {
        let mut pixels: Vec<Vec3> = (1..=100).map(|i| Vec3::splat(i as f32)).collect();
        pixels.push(Vec3::ZERO);
        let img = Image {
            width: 101,
            height: 1,
            pixels,
        };
        assert!((auto_exposure(&img) - 1.0 / 99.0).abs() < 1e-6);
    }
}
