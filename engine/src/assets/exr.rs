//! OpenEXR → linear RGB f32 (skies, light maps, height maps), through the `exr` crate.
//!
//! Reads the first layer that has R, G and B channels, at its largest resolution level. Any
//! sample type (half, float, uint) and compression the crate supports (including DWAB, which
//! the Blender studio-light skies use) converts to f32. Alpha, if present, is dropped.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use exr::prelude::{ReadChannels, ReadLayers};

use super::error::{guard, AssetError, ErrorKind};

const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];
/// The largest side the loader takes (the device image limit on lavapipe and most GPUs).
pub const MAX_SIDE: usize = 16384;
/// The most pixels it takes: a 16384 × 8192 equirectangular sky (1.5 GiB as f32 RGB). A header
/// asking for more is rejected before any pixel memory is allocated.
pub const MAX_PIXELS: usize = 16384 * 8192;

/// A linear RGB image, row-major, top row first: pixel (x, y) is `data[y * width + x]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    pub path: PathBuf,
    pub width: usize,
    pub height: usize,
    pub data: Vec<[f32; 3]>,
    /// How many pixels have a NaN or infinite component. They are kept as read, not clamped,
    /// so that a consumer decides (the tonemapper counts them as underflow, stats report them).
    pub nonfinite: usize,
}

impl RgbImage {
    /// An image whose every pixel is NaN or infinite holds nothing to show or project: one
    /// clear error naming the file (images with some non-finite pixels are kept, and counted).
    pub fn require_a_finite_pixel(self) -> Result<Self, AssetError> {
        if !self.data.is_empty() && self.nonfinite == self.data.len() {
            return Err(AssetError::new(&self.path, ErrorKind::Decode, "every pixel is NaN or infinite".to_string()));
        }
        Ok(self)
    }

    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        self.data[y * self.width + x]
    }

    /// One channel (0 = R, 1 = G, 2 = B) as a plane, e.g. a height map's R channel.
    /// Panics if `c > 2`.
    pub fn channel(&self, c: usize) -> Vec<f32> {
        assert!(c < 3, "channel {c} of an RGB image");
        self.data.iter().map(|p| p[c]).collect()
    }

    /// Luminance of a pixel, 0.2126 R + 0.7152 G + 0.0722 B in f32 (the project's convention).
    pub fn luminance(p: [f32; 3]) -> f32 {
        0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
    }

    /// Largest finite luminance and where it is (x, y); `None` if no pixel is finite.
    pub fn peak_luminance(&self) -> Option<(f32, usize, usize)> {
        let mut best: Option<(f32, usize)> = None;
        for (i, &p) in self.data.iter().enumerate() {
            let l = Self::luminance(p);
            if l.is_finite() && best.is_none_or(|(b, _)| l > b) {
                best = Some((l, i));
            }
        }
        best.map(|(l, i)| (l, i % self.width, i / self.width))
    }
}

fn decode_error(path: &Path, e: exr::error::Error) -> AssetError {
    match e {
        exr::error::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            AssetError::new(
                path,
                ErrorKind::Truncated,
                "truncated: the file ends inside the image data (cannot decode)",
            )
        }
        // The chunk offset table points past the end of the file.
        exr::error::Error::Invalid(m) if m.contains("missing bytes") => AssetError::new(
            path,
            ErrorKind::Truncated,
            format!("truncated: the image data ends early (cannot decode: {m})"),
        ),
        other => AssetError::new(path, ErrorKind::Decode, format!("cannot decode: {other}")),
    }
}

/// The pre-check a scene file runs on an EXR it names: the magic, the headers, RGB channels
/// and a size this loader takes, without decoding pixels or reading them: only the headers
/// are read (the load reads the whole file once, later).
pub fn check_exr(path: &Path) -> Result<(), AssetError> {
    use std::io::{Read, Seek};
    let open = |e: std::io::Error| AssetError::open(path, &e);
    let mut file = std::fs::File::open(path).map_err(open)?;
    let mut head = Vec::with_capacity(4);
    file.by_ref().take(4).read_to_end(&mut head).map_err(open)?;
    check_magic(path, &head)?;
    file.rewind().map_err(open)?;
    guard(path, "EXR decoder", || metadata(path, std::io::BufReader::new(file)).map(|_| ()))
}

/// Loads the first RGB(A) layer of the EXR at `path` as f32 RGB.
pub fn load_exr_rgb(path: &Path) -> Result<RgbImage, AssetError> {
    let bytes = read_exr_bytes(path)?;
    guard(path, "EXR decoder", || decode(path, &bytes))
}

/// The file's bytes, once its magic says it is an EXR.
fn read_exr_bytes(path: &Path) -> Result<Vec<u8>, AssetError> {
    let bytes = std::fs::read(path).map_err(|e| AssetError::open(path, &e))?;
    check_magic(path, &bytes)?;
    Ok(bytes)
}

/// An error unless `bytes` (the file's start) begin with the EXR magic.
fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), AssetError> {
    if bytes.len() < 4 || bytes[..4] != EXR_MAGIC {
        let head: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        return Err(AssetError::new(
            path,
            ErrorKind::NotFormat,
            format!(
                "not an OpenEXR file: expected magic 76 2f 31 01 (found {})",
                if head.is_empty() {
                    "an empty file".to_string()
                } else {
                    head.join(" ")
                }
            ),
        ));
    }
    Ok(())
}

/// The headers, checked for an RGB layer and a size this loader takes.
fn metadata(path: &Path, source: impl std::io::Read) -> Result<exr::meta::MetaData, AssetError> {
    let meta = exr::meta::MetaData::read_from_buffered(source, false)
        .map_err(|e| decode_error(path, e))?;
    let has = |h: &exr::meta::header::Header, n: &str| h.channels.list.iter().any(|c| c.name.eq(n));
    if !meta
        .headers
        .iter()
        .any(|h| !h.deep && has(h, "R") && has(h, "G") && has(h, "B"))
    {
        let found: Vec<String> = meta
            .headers
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let names: Vec<String> =
                    h.channels.list.iter().map(|c| c.name.to_string()).collect();
                format!(
                    "layer {i}{}: {}",
                    if h.deep { " (deep)" } else { "" },
                    names.join(", ")
                )
            })
            .collect();
        return Err(AssetError::new(
            path,
            ErrorKind::Unsupported,
            format!(
                "no RGB channels (expected a layer with R, G and B; found {})",
                found.join("; ")
            ),
        ));
    }
    for h in &meta.headers {
        let (w, hgt) = (h.layer_size.width(), h.layer_size.height());
        if w > MAX_SIDE || hgt > MAX_SIDE || w.saturating_mul(hgt) > MAX_PIXELS {
            return Err(AssetError::new(path, ErrorKind::Unsupported, format!("{w}x{hgt} pixels: larger than this loader takes (at most {MAX_SIDE} per side and {MAX_PIXELS} pixels)")));
        }
    }
    Ok(meta)
}

fn decode(path: &Path, bytes: &[u8]) -> Result<RgbImage, AssetError> {
    metadata(path, Cursor::new(bytes))?;
    let image = exr::image::read::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| {
                (
                    size.width(),
                    vec![[0.0f32; 3]; size.width() * size.height()],
                )
            },
            |(w, px): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| decode_error(path, e))?;
    let size = image.layer_data.size;
    let (_, data) = image.layer_data.channel_data.pixels;
    let nonfinite = data
        .iter()
        .filter(|p| !p.iter().all(|v| v.is_finite()))
        .count();
    Ok(RgbImage {
        path: path.to_path_buf(),
        width: size.width(),
        height: size.height(),
        data,
        nonfinite,
    })
}
