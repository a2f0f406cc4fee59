//! `ftql eval --gif` and `--strip`: a greedy episode's frames ([`super::draw`]) as an animated GIF
//! (the gif crate) and as a PNG strip of a few of them side by side (the png crate).

use super::draw;
use ftql::env::EnvKind;
use std::collections::HashMap;

/// Frames shown in a strip: the first, the last and evenly spaced ones between.
pub const STRIP_FRAMES: usize = 6;

/// An episode's frames, drawn once and written as a GIF or a strip.
pub struct Film {
    pub w: u32,
    pub h: u32,
    pub frames: Vec<Vec<u8>>,
    /// Gymnasium's `render_fps` for the task, as the GIF's pace.
    pub fps: u32,
}

impl Film {
    /// The frames of `states` (one state vector each) of task `kind`.
    pub fn draw(kind: EnvKind, states: &[Vec<f64>]) -> Film {
        let (w, h) = draw::size(kind);
        let frames = states
            .iter()
            .map(|s| {
                let mut rgb = vec![0u8; (w * h * 3) as usize];
                draw::frame(kind, s, &mut rgb);
                rgb
            })
            .collect();
        Film {
            w,
            h,
            frames,
            fps: draw::fps(kind),
        }
    }

    /// The animated GIF, looping, with a second's pause on the last frame.
    pub fn gif(&self) -> Result<Vec<u8>, gif::EncodingError> {
        let palette: Vec<u8> = draw::COLOURS.iter().flat_map(|c| [c.0, c.1, c.2]).collect();
        let mut out = Vec::new();
        {
            let (w, h) = (self.w as u16, self.h as u16);
            let mut enc = gif::Encoder::new(&mut out, w, h, &palette)?;
            enc.set_repeat(gif::Repeat::Infinite)?;
            let delay = (100 / self.fps.max(1)).max(2) as u16;
            let mut nearest = Nearest::default();
            for (i, rgb) in self.frames.iter().enumerate() {
                let indices: Vec<u8> = rgb.chunks_exact(3).map(|p| nearest.index(p)).collect();
                let mut frame = gif::Frame::from_indexed_pixels(w, h, indices, None);
                frame.delay = if i + 1 == self.frames.len() {
                    100
                } else {
                    delay
                };
                enc.write_frame(&frame)?;
            }
        }
        Ok(out)
    }

    /// [`STRIP_FRAMES`] frames (fewer if the episode has fewer) side by side, 4 pixels apart.
    pub fn strip(&self) -> Result<Vec<u8>, png::EncodingError> {
        let n = self.frames.len();
        let picks: Vec<usize> = (0..STRIP_FRAMES.min(n))
            .map(|k| k * (n - 1) / (STRIP_FRAMES.min(n) - 1).max(1))
            .collect();
        let gap = 4u32;
        let width = picks.len() as u32 * (self.w + gap) - gap;
        let mut rgb = vec![255u8; (width * self.h * 3) as usize];
        for (k, &f) in picks.iter().enumerate() {
            let x0 = k as u32 * (self.w + gap);
            for y in 0..self.h {
                let src =
                    &self.frames[f][(y * self.w * 3) as usize..((y + 1) * self.w * 3) as usize];
                let at = ((y * width + x0) * 3) as usize;
                rgb[at..at + src.len()].copy_from_slice(src);
            }
        }
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, width, self.h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.write_header()?.write_image_data(&rgb)?;
        }
        Ok(out)
    }
}

/// The palette colour nearest each RGB pixel (plotters' thick lines and circles blend edges),
/// remembered per colour seen.
#[derive(Default)]
struct Nearest(HashMap<[u8; 3], u8>);

impl Nearest {
    fn index(&mut self, p: &[u8]) -> u8 {
        let key = [p[0], p[1], p[2]];
        *self.0.entry(key).or_insert_with(|| {
            let d = |c: &plotters::style::RGBColor| {
                [(c.0, key[0]), (c.1, key[1]), (c.2, key[2])]
                    .iter()
                    .map(|&(a, b)| (a as i32 - b as i32).pow(2))
                    .sum::<i32>()
            };
            (0..draw::COLOURS.len())
                .min_by_key(|&i| d(&draw::COLOURS[i]))
                .expect("a palette") as u8
        })
    }
}
