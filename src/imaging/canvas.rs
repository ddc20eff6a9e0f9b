//! An RGB canvas to compose contact sheets and overlays: tiles, rectangles and text.

use super::font;

/// A row-major RGB8 image being composed.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with one colour.
    pub fn new(width: u32, height: u32, fill: [u8; 3]) -> Canvas {
        let rgb = fill
            .iter()
            .copied()
            .cycle()
            .take(3 * width as usize * height as usize)
            .collect();
        Canvas { width, height, rgb }
    }

    /// Sets pixel (x, y) if it is on the canvas.
    pub fn put(&mut self, x: u32, y: u32, colour: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&colour);
        }
    }

    /// Copies an RGB image of `w`×`h` with its top-left corner at (x, y), clipped to the canvas.
    pub fn blit(&mut self, x: u32, y: u32, w: u32, h: u32, rgb: &[u8]) {
        for row in 0..h {
            for col in 0..w {
                let s = 3 * (row as usize * w as usize + col as usize);
                self.put(x + col, y + row, [rgb[s], rgb[s + 1], rgb[s + 2]]);
            }
        }
    }

    /// The outline of a rectangle, `thickness` pixels wide, from corner (x0, y0) to (x1, y1).
    pub fn outline(
        &mut self,
        (x0, y0): (f64, f64),
        (x1, y1): (f64, f64),
        thickness: u32,
        colour: [u8; 3],
    ) {
        for (a, b) in [
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ] {
            self.line(a, b, thickness, colour);
        }
    }

    /// This canvas at half the width and height, each pixel the mean of a 2×2 block.
    pub fn half(&self) -> Canvas {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut out = Canvas::new(w, h, [0, 0, 0]);
        for y in 0..h as usize {
            for x in 0..w as usize {
                for c in 0..3 {
                    let at = |dx: usize, dy: usize| {
                        self.rgb[3 * ((2 * y + dy) * self.width as usize + 2 * x + dx) + c] as u32
                    };
                    out.rgb[3 * (y * w as usize + x) + c] =
                        ((at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1) + 2) / 4) as u8;
                }
            }
        }
        out
    }

    /// Fills a rectangle.
    pub fn fill_rect(&mut self, x: u32, y: u32, w: u32, h: u32, colour: [u8; 3]) {
        for row in y..y + h {
            for col in x..x + w {
                self.put(col, row, colour);
            }
        }
    }

    /// Draws a line `thickness` pixels wide from (x0, y0) to (x1, y1) (clipped to the canvas).
    pub fn line(&mut self, from: (f64, f64), to: (f64, f64), thickness: u32, colour: [u8; 3]) {
        let steps = (to.0 - from.0)
            .abs()
            .max((to.1 - from.1).abs())
            .ceil()
            .max(1.0) as usize;
        let r = thickness as i64 / 2;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1));
            for dy in -r..=r {
                for dx in -r..=r {
                    let (px, py) = (x.round() as i64 + dx, y.round() as i64 + dy);
                    if px >= 0 && py >= 0 {
                        self.put(px as u32, py as u32, colour);
                    }
                }
            }
        }
    }

    /// Draws `text` with its top-left corner at (x, y).
    pub fn text(&mut self, x: u32, y: u32, scale: u32, text: &str, colour: [u8; 3]) {
        font::rasterize(text, x, y, scale, |px, py| self.put(px, py, colour));
    }

    /// Width in pixels of `text` at `scale`.
    pub fn text_width(text: &str, scale: u32) -> u32 {
        text.chars().count() as u32 * font::CELL_WIDTH * scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_lights_pixels_inside_its_cell_only() {
        let mut c = Canvas::new(20, 10, [0, 0, 0]);
        c.text(1, 1, 1, "A", [255, 255, 255]);
        let lit: Vec<(u32, u32)> = (0..10)
            .flat_map(|y| (0..20).map(move |x| (x, y)))
            .filter(|&(x, y)| c.rgb[3 * (y * 20 + x) as usize] == 255)
            .collect();
        assert!(!lit.is_empty());
        assert!(
            lit.iter()
                .all(|&(x, y)| (1..6).contains(&x) && (1..8).contains(&y))
        );
    }
}
