//! Images a person (or another tool) can open: 8-bit RGB and 16-bit grey PNGs, and a canvas
//! with a small font for contact sheets and overlays.

mod canvas;
mod font;

pub use canvas::Canvas;

use std::path::Path;

/// Errors while writing an image.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be created or written.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// What failed.
        reason: String,
    },
    /// The file could not be read or is not the expected kind of PNG.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// What failed.
        reason: String,
    },
}

/// Reads a 16-bit grey PNG (as `write_gray16_png` writes them): width, height, values.
pub fn read_gray16_png(path: &Path) -> Result<(u32, u32, Vec<u16>), ImageError> {
    let (w, h, bytes) = read_png(path, png::ColorType::Grayscale, png::BitDepth::Sixteen)?;
    let values = bytes
        .chunks_exact(2)
        .take((w * h) as usize)
        .map(|c| u16::from_be_bytes([c[0], c[1]]))
        .collect();
    Ok((w, h, values))
}

/// Reads an 8-bit RGB PNG (as `write_rgb_png` writes them): width, height, row-major RGB8.
pub fn read_rgb_png(path: &Path) -> Result<(u32, u32, Vec<u8>), ImageError> {
    let (w, h, mut bytes) = read_png(path, png::ColorType::Rgb, png::BitDepth::Eight)?;
    bytes.truncate((w * h * 3) as usize);
    Ok((w, h, bytes))
}

/// Reads a PNG that must be of `colour` and `depth`: width, height and its raw bytes.
fn read_png(
    path: &Path,
    colour: png::ColorType,
    depth: png::BitDepth,
) -> Result<(u32, u32, Vec<u8>), ImageError> {
    let fail = |reason: String| ImageError::Read {
        path: path.display().to_string(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| fail(e.to_string()))?;
    let info = reader.info();
    if info.color_type != colour || info.bit_depth != depth {
        return Err(fail(format!(
            "is {:?} {:?}, expected {depth:?} {colour:?}",
            info.color_type, info.bit_depth
        )));
    }
    let (w, h) = (info.width, info.height);
    let mut buf = vec![
        0u8;
        reader
            .output_buffer_size()
            .ok_or_else(|| fail("too large".into()))?
    ];
    reader
        .next_frame(&mut buf)
        .map_err(|e| fail(e.to_string()))?;
    Ok((w, h, buf))
}

/// Writes a row-major RGB8 image.
pub fn write_rgb_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageError> {
    write_png(
        path,
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        rgb,
    )
}

/// Writes a row-major 16-bit greyscale image (PNG stores it big-endian).
pub fn write_gray16_png(
    path: &Path,
    width: u32,
    height: u32,
    values: &[u16],
) -> Result<(), ImageError> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
    write_png(
        path,
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

/// Metres to the 16-bit millimetre depth that RealSense tools read (0 = no return).
pub fn depth_to_millimetres(depth_m: &[f32]) -> Vec<u16> {
    depth_m
        .iter()
        .map(|&z| {
            if z > 0.0 && z.is_finite() {
                (z as f64 * 1000.0).round().min(65535.0) as u16
            } else {
                0
            }
        })
        .collect()
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<(), ImageError> {
    let fail = |reason: String| ImageError::Write {
        path: path.display().to_string(),
        reason,
    };
    let mut encoded = Vec::new();
    let mut encoder = png::Encoder::new(&mut encoded, width, height);
    encoder.set_color(color);
    encoder.set_depth(depth);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(|e| fail(e.to_string()))?;
    writer
        .write_image_data(data)
        .map_err(|e| fail(e.to_string()))?;
    writer.finish().map_err(|e| fail(e.to_string()))?;
    crate::files::write_atomically(path, &encoded).map_err(|e| fail(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_rounds_to_millimetres_and_keeps_no_return() {
        assert_eq!(
            depth_to_millimetres(&[0.0, 0.8004, 1.2346, f32::NAN]),
            vec![0, 800, 1235, 0]
        );
    }
}
