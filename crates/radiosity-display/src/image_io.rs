//! Images and their files: linear radiance to OpenEXR, tone-mapped sRGB to PNG.

use std::io::{Cursor, Write};
use std::path::Path;

use glam::Vec3;

use crate::atomic::write_atomically;
use crate::bake::{Exposure, format_from_path, srgb_u8};
use crate::error::{Error, Result};

/// Linear RGB image of outgoing radiance, W·sr⁻¹·m⁻², row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<Vec3>,
    /// Named layers beside the pixels (the light groups'), each as many pixels.
    layers: Vec<(String, Vec<Vec3>)>,
}

impl Image {
    /// An image of `width × height` pixels, row-major from the top-left; refuses a pixel count
    /// that does not match the size.
    pub fn new(width: u32, height: u32, pixels: Vec<Vec3>) -> Result<Self> {
        if u64::from(width) * u64::from(height) != pixels.len() as u64 {
            return Err(Error::Mismatch(format!(
                "{} pixels do not fill an image of {width}×{height}",
                pixels.len()
            )));
        }
        Ok(Self {
            width,
            height,
            pixels,
            layers: Vec::new(),
        })
    }

    /// The image with named `layers` beside its pixels (each light group's radiance, whose
    /// sum the pixels hold), written to OpenEXR as channels `<name>.R`, `.G`, `.B` and left
    /// out of PNG. Refuses a layer of another pixel count, an empty name, or a name given
    /// twice.
    pub fn with_layers(mut self, layers: Vec<(String, Vec<Vec3>)>) -> Result<Self> {
        for (k, (name, pixels)) in layers.iter().enumerate() {
            if pixels.len() != self.pixels.len() {
                return Err(Error::Mismatch(format!(
                    "layer {name:?} has {} pixels, the image {}",
                    pixels.len(),
                    self.pixels.len()
                )));
            }
            if name.is_empty() || layers[..k].iter().any(|(other, _)| other == name) {
                return Err(Error::Mismatch(format!(
                    "layer name {name:?} is empty or given twice"
                )));
            }
        }
        self.layers = layers;
        Ok(self)
    }

    /// The named layers beside the pixels, in order (empty unless
    /// [`Image::with_layers`] gave some).
    pub fn layers(&self) -> &[(String, Vec<Vec3>)] {
        &self.layers
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The `width × height` pixels, row-major from the top-left.
    pub fn pixels(&self) -> &[Vec3] {
        &self.pixels
    }

    /// The pixels, giving up the image.
    pub fn into_pixels(self) -> Vec<Vec3> {
        self.pixels
    }

    /// The pixel at column `x`, row `y` (row 0 at the top). Panics outside the image, as
    /// slice indexing does (`image`'s `get_pixel` likewise).
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the image"
        );
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Automatic exposure: the scale that puts the 99th percentile of the lit pixels'
    /// luminance at 1, so a few bright emitters clip and the rest keeps its contrast.
    pub fn auto_exposure(&self) -> f32 {
        let mut lum: Vec<f32> = self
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

    /// Writes the image to `path` in the format its extension names
    /// ([`ImageFormat::from_path`]), PNG with automatic exposure and clamping; whole or not at
    /// all.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.save_with(path, &ImageOptions::default())
    }

    /// Writes the image to `path` in the format its extension names, with `options` (which
    /// only PNG uses: EXR keeps linear radiance).
    pub fn save_with(&self, path: impl AsRef<Path>, options: &ImageOptions) -> Result<()> {
        let path = path.as_ref();
        match ImageFormat::from_path(path)? {
            ImageFormat::Exr => write_exr(path, self),
            ImageFormat::Png => {
                let scale = options.exposure.scale(|| self.auto_exposure());
                write_png(path, self, scale, options.tonemap)
            }
        }
    }
}

/// The file formats an [`Image`] is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// OpenEXR (`.exr`), 32-bit float RGB: linear radiance as it is.
    Exr,
    /// PNG (`.png`), 8-bit sRGB after exposure and a tone curve.
    Png,
}

impl ImageFormat {
    /// Every format, in the order of [`ImageFormat::EXTENSIONS`].
    pub const ALL: [ImageFormat; 2] = [Self::Exr, Self::Png];
    /// The extensions understood, without dots, lower case (any case is accepted).
    pub const EXTENSIONS: &'static [&'static str] = &["exr", "png"];

    /// The format `path`'s extension names (like `image::ImageFormat::from_path`).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        format_from_path(path.as_ref(), "image", Self::EXTENSIONS, &Self::ALL)
    }
}

/// How to write an image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageOptions {
    /// PNG only: from radiance to display value before the tone curve.
    pub exposure: Exposure,
    /// PNG only: the tone curve.
    pub tonemap: Tonemap,
}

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
    radiosity_geom::luminance(c)
}

/// Writes linear radiance as a 32-bit float RGB OpenEXR file, with the layers as further
/// channels `<name>.R`, `.G`, `.B`.
fn write_exr(path: &Path, image: &Image) -> Result<()> {
    if !image.layers.is_empty() {
        return write_layered_exr(path, image);
    }
    let data: Vec<f32> = image.pixels.iter().flat_map(|p| p.to_array()).collect();
    let buffer = ::image::Rgb32FImage::from_raw(image.width, image.height, data);
    encode(
        path,
        buffer.map(::image::DynamicImage::ImageRgb32F),
        ::image::ImageFormat::OpenExr,
    )
}

/// [`write_exr`] of an image with layers, through the `exr` crate: one EXR layer whose
/// channels are R, G, B (the total) and each layer's `<name>.R`, `.G`, `.B`, 32-bit float,
/// lossless (ZIP) compression.
fn write_layered_exr(path: &Path, image: &Image) -> Result<()> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Layer, LayerAttributes, SmallVec,
        WritableImage,
    };
    let channel = |name: String, pixels: &[Vec3], c: usize| {
        AnyChannel::new(
            name.as_str(),
            FlatSamples::F32(pixels.iter().map(|p| p[c]).collect()),
        )
    };
    let mut channels = Vec::with_capacity(3 * (1 + image.layers.len()));
    for (c, suffix) in ["R", "G", "B"].iter().enumerate() {
        channels.push(channel((*suffix).to_owned(), &image.pixels, c));
        for (name, pixels) in &image.layers {
            channels.push(channel(format!("{name}.{suffix}"), pixels, c));
        }
    }
    let layer = Layer::new(
        (image.width as usize, image.height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut bytes = Cursor::new(Vec::new());
    exr::prelude::Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| Error::Encode {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    write_atomically(path, |w| w.write_all(bytes.get_ref()))
}

/// Writes an 8-bit sRGB PNG: radiance × `exposure_scale`, then `tonemap`, then the sRGB
/// transfer function.
fn write_png(path: &Path, image: &Image, exposure_scale: f32, tonemap: Tonemap) -> Result<()> {
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| (*p * exposure_scale).to_array())
        .map(|c| srgb_u8(tonemap.apply(c)))
        .collect();
    let buffer = ::image::RgbImage::from_raw(image.width, image.height, data);
    encode(
        path,
        buffer.map(::image::DynamicImage::ImageRgb8),
        ::image::ImageFormat::Png,
    )
}

/// Encodes `image` as `format` and writes it to `path`. `None` is the image crate refusing
/// pixels that do not fill the size; an [`Image`]'s fields always agree, so that is an
/// encoder's refusal in other words.
fn encode(
    path: &Path,
    image: Option<::image::DynamicImage>,
    format: ::image::ImageFormat,
) -> Result<()> {
    let encode_error = |message: String| Error::Encode {
        path: path.to_owned(),
        message,
    };
    let image =
        image.ok_or_else(|| encode_error("the pixels do not fill the image's size".to_owned()))?;
    let mut bytes = Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, format)
        .map_err(|e| encode_error(e.to_string()))?;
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
        let img = Image::new(101, 1, pixels).unwrap();
        assert!((img.auto_exposure() - 1.0 / 99.0).abs() < 1e-6);
        assert!(Image::new(2, 2, vec![Vec3::ZERO; 3]).is_err());
    }
}
