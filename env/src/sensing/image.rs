//! 8-bit RGB pictures and their PNG files.

use std::path::Path;

use super::SensingError;

/// An 8-bit RGB image, row-major, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `height × width × 3` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The image as PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, SensingError> {
        if self.data.len() != self.width * self.height * 3 {
            return Err(SensingError::Shape {
                what: "rgb image".into(),
                expected: self.width * self.height * 3,
                got: self.data.len(),
            });
        }
        let mut bytes = Vec::new();
        let png_err = |e: png::EncodingError| SensingError::parameter("rgb image", "png", png_reason(&e));
        {
            let mut enc = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(png_err)?;
            writer.write_image_data(&self.data).map_err(png_err)?;
        }
        Ok(bytes)
    }
}

fn png_reason(e: &png::EncodingError) -> &'static str {
    match e {
        png::EncodingError::LimitsExceeded => "too large for PNG",
        _ => "PNG encoding failed",
    }
}

/// Writes `image` as a PNG at `path`, atomically.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<(), SensingError> {
    let bytes = image.to_png()?;
    crate::io::write_atomic(path, &bytes).map_err(|e| SensingError::io(path, e))
}
