//! Assembles PNG frames into an animated PNG (APNG), cropped to a region, with the `png` crate
//! Bevy already builds: for the README's animation of the candle room.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A region of a frame, in pixels: its top-left corner and size.
#[derive(Clone, Copy, Debug)]
pub struct Crop {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// One frame's RGB pixels inside `crop`.
fn read_cropped(path: &Path, crop: Crop) -> Result<Vec<u8>, String> {
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let mut pixels = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let info = reader
        .next_frame(&mut pixels)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let channels = info.color_type.samples();
    if info.bit_depth != png::BitDepth::Eight || channels < 3 {
        return Err(format!("{}: not an 8-bit RGB image", path.display()));
    }
    if crop.x + crop.width > info.width || crop.y + crop.height > info.height {
        return Err(format!(
            "{}: the crop does not fit the frame",
            path.display()
        ));
    }
    let mut out = Vec::with_capacity((crop.width * crop.height * 3) as usize);
    for y in crop.y..crop.y + crop.height {
        let row = &pixels[y as usize * info.line_size..];
        for x in crop.x..crop.x + crop.width {
            let p = x as usize * channels;
            // The two low bits are the tone mapper's dither noise, which PNG's filters cannot
            // predict: dropping them halves the file and does not show.
            out.extend(row[p..p + 3].iter().map(|v| v & 0xFC));
        }
    }
    Ok(out)
}

/// Writes `frames` (PNG files) cropped to `crop` as an APNG at `path` that loops forever at
/// `fps` frames per second. Returns its size in bytes.
pub fn write_apng(frames: &[PathBuf], crop: Crop, fps: u16, path: &Path) -> Result<u64, String> {
    let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), crop.width, crop.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::High);
    encoder
        .set_animated(frames.len() as u32, 0)
        .map_err(|e| e.to_string())?;
    encoder.set_frame_delay(1, fps).map_err(|e| e.to_string())?;
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    for frame in frames {
        writer
            .write_image_data(&read_cropped(frame, crop)?)
            .map_err(|e| e.to_string())?;
    }
    writer.finish().map_err(|e| e.to_string())?;
    std::fs::metadata(path)
        .map(|m| m.len())
        .map_err(|e| e.to_string())
}
