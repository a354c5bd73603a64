//! Animated GIFs of evaluation episodes (`hra eval --gif`): frames from
//! [`hra_envs::Env::render_rgb`], streamed into a GIF through the `gif` crate, written to a
//! temporary file that is renamed over the target when the recording is complete.
//!
//! Frames smaller than 256 pixels a side are scaled up by pixel repetition (Crafter's 64 × 64
//! view becomes 256 × 256); a frame whose size differs from the first is drawn on a black canvas
//! of the first frame's size. Each frame shows for [`FRAME_DELAY_CS`]; the last frame of an
//! episode is held longer, so episode boundaries are visible.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hra_envs::RgbImage;

/// Display time of one frame, in hundredths of a second (10 frames/s).
pub const FRAME_DELAY_CS: u16 = 10;
/// Display time of an episode's last frame.
const EPISODE_END_DELAY_CS: u16 = 100;
/// Frames smaller than this (pixels, the longer side) are scaled up by an integer factor.
const MIN_SIDE: usize = 256;
/// NeuQuant's speed for frames with more than 256 colours (1 = best, 30 = fastest).
const QUANTISE_SPEED: i32 = 10;

/// `path` names a GIF file (extension `.gif`, any case): the recorder writes GIF bytes whatever
/// the name, so a `.png` name would hold a GIF that image viewers misread.
pub fn is_gif_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"))
}

/// A GIF being recorded; nothing appears at the target path until [`GifRecorder::finish`].
pub struct GifRecorder {
    target: PathBuf,
    temp: PathBuf,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    size: (usize, usize),
    scale: usize,
    /// The newest frame, held back until the next one shows whether it ended an episode.
    pending: Option<Vec<u8>>,
    frames: usize,
}

impl GifRecorder {
    /// Starts a recording to `target` (created when the first frame comes).
    pub fn new(target: &Path) -> Self {
        let mut temp = target.as_os_str().to_owned();
        temp.push(".tmp");
        Self {
            target: target.to_path_buf(),
            temp: PathBuf::from(temp),
            encoder: None,
            size: (0, 0),
            scale: 1,
            pending: None,
            frames: 0,
        }
    }

    /// Frames recorded so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds a frame; `ends_episode` holds the previous frame longer (the episode ended there).
    ///
    /// # Errors
    /// The temporary file cannot be created or written.
    pub fn push(&mut self, frame: &RgbImage, previous_ended_episode: bool) -> Result<()> {
        if self.encoder.is_none() {
            self.scale = MIN_SIDE
                .div_ceil(frame.width.max(frame.height).max(1))
                .max(1);
            self.size = (frame.width * self.scale, frame.height * self.scale);
            let (w, h) = self.gif_size()?;
            let file = File::create(&self.temp)
                .with_context(|| format!("creating {}", self.temp.display()))?;
            let mut encoder = gif::Encoder::new(BufWriter::new(file), w, h, &[])
                .with_context(|| format!("writing {}", self.temp.display()))?;
            encoder
                .set_repeat(gif::Repeat::Infinite)
                .with_context(|| format!("writing {}", self.temp.display()))?;
            self.encoder = Some(encoder);
        }
        let pixels = self.fit(&frame.upscaled(self.scale));
        let delay = if previous_ended_episode {
            EPISODE_END_DELAY_CS
        } else {
            FRAME_DELAY_CS
        };
        self.write_pending(delay)?;
        self.pending = Some(pixels);
        self.frames += 1;
        Ok(())
    }

    /// Writes the last frame and renames the file into place; returns the number of frames.
    ///
    /// # Errors
    /// No frame was recorded, or writing or renaming failed (the temporary file is removed).
    pub fn finish(mut self) -> Result<usize> {
        let result = self.write_pending(EPISODE_END_DELAY_CS).and_then(|()| {
            let encoder = self
                .encoder
                .take()
                .context("no frame was recorded, so no GIF was written")?;
            let file = encoder
                .into_inner()
                .with_context(|| format!("writing {}", self.temp.display()))?;
            file.into_inner()
                .map_err(|e| e.into_error())
                .and_then(|f| f.sync_all())
                .with_context(|| format!("writing {}", self.temp.display()))?;
            fs::rename(&self.temp, &self.target).with_context(|| {
                format!(
                    "renaming {} to {}",
                    self.temp.display(),
                    self.target.display()
                )
            })
        });
        if result.is_err() {
            let _ = fs::remove_file(&self.temp);
        }
        result.map(|()| self.frames)
    }

    fn gif_size(&self) -> Result<(u16, u16)> {
        let side = |v: usize| {
            u16::try_from(v).with_context(|| format!("a {v}-pixel frame is too large for a GIF"))
        };
        Ok((side(self.size.0)?, side(self.size.1)?))
    }

    /// The frame on a canvas of the recording's size (cropped or padded with black).
    fn fit(&self, frame: &RgbImage) -> Vec<u8> {
        let (w, h) = self.size;
        if (frame.width, frame.height) == (w, h) {
            return frame.pixels.clone();
        }
        let mut canvas = vec![0u8; w * h * 3];
        let (cw, ch) = (frame.width.min(w), frame.height.min(h));
        for y in 0..ch {
            let src = &frame.pixels[y * frame.width * 3..][..cw * 3];
            canvas[y * w * 3..][..cw * 3].copy_from_slice(src);
        }
        canvas
    }

    fn write_pending(&mut self, delay: u16) -> Result<()> {
        let (Some(pixels), Some(encoder)) = (self.pending.take(), self.encoder.as_mut()) else {
            return Ok(());
        };
        let (w, h) = (self.size.0 as u16, self.size.1 as u16);
        let mut frame = gif::Frame::from_rgb_speed(w, h, &pixels, QUANTISE_SPEED);
        frame.delay = delay;
        encoder
            .write_frame(&frame)
            .with_context(|| format!("writing {}", self.temp.display()))
    }
}

impl Drop for GifRecorder {
    fn drop(&mut self) {
        // An unfinished recording leaves nothing behind.
        if self.encoder.is_some() {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(width: usize, height: usize, rgb: [u8; 3]) -> RgbImage {
        RgbImage {
            width,
            height,
            pixels: rgb.repeat(width * height),
        }
    }

    #[test]
    fn records_scaled_frames_with_episode_pauses() {
        let dir = std::env::temp_dir().join(format!("hra-gif-test-{}", std::process::id()));
        fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("a.gif");
        let mut rec = GifRecorder::new(&path);
        rec.push(&solid(64, 64, [255, 0, 0]), false).expect("frame");
        rec.push(&solid(64, 64, [0, 255, 0]), false).expect("frame");
        rec.push(&solid(32, 64, [0, 0, 255]), true).expect("frame");
        assert!(!path.exists(), "nothing at the target before finish");
        assert_eq!(rec.finish().expect("finish"), 3);

        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options
            .read_info(File::open(&path).expect("gif"))
            .expect("a GIF");
        assert_eq!((decoder.width(), decoder.height()), (256, 256));
        let mut seen = Vec::new();
        while let Some(frame) = decoder.read_next_frame().expect("frame") {
            seen.push((frame.delay, frame.buffer[..3].to_vec()));
        }
        assert_eq!(
            seen,
            [
                (FRAME_DELAY_CS, vec![255, 0, 0]),
                (EPISODE_END_DELAY_CS, vec![0, 255, 0]),
                (EPISODE_END_DELAY_CS, vec![0, 0, 255]),
            ]
        );
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_empty_recording_writes_nothing() {
        let path = std::env::temp_dir().join(format!("hra-gif-empty-{}.gif", std::process::id()));
        let e = GifRecorder::new(&path).finish().expect_err("no frames");
        assert!(e.to_string().contains("no frame"), "{e}");
        assert!(!path.exists());
    }
}
