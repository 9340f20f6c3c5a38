//! A small RGB canvas: translucent fills, thick lines, arrows, dots and
//! boxed text, clipped to the image.

use super::font;
use crate::sensor::observation::RgbImage;

pub type Color = [u8; 3];

/// Drawing on an owned RGB image.
pub struct Canvas {
    pub img: RgbImage,
}

impl Canvas {
    pub fn new(img: RgbImage) -> Self {
        Canvas { img }
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x < self.img.width as i64 && y < self.img.height as i64)
            .then(|| (y as usize * self.img.width as usize + x as usize) * 3)
    }

    /// Blends `color` over pixel (x, y) with opacity `alpha` ∈ [0, 1].
    pub fn blend(&mut self, x: i64, y: i64, color: Color, alpha: f64) {
        if let Some(i) = self.index(x, y) {
            for k in 0..3 {
                let old = self.img.data[i + k] as f64;
                self.img.data[i + k] = (old * (1.0 - alpha) + color[k] as f64 * alpha)
                    .round()
                    .clamp(0.0, 255.0) as u8;
            }
        }
    }

    pub fn set(&mut self, x: i64, y: i64, color: Color) {
        self.blend(x, y, color, 1.0);
    }

    pub fn fill_rect(&mut self, x0: i64, y0: i64, w: i64, h: i64, color: Color) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.set(x, y, color);
            }
        }
    }

    /// A filled disc.
    pub fn dot(&mut self, cx: f64, cy: f64, r: f64, color: Color) {
        let ri = r.ceil() as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if (dx * dx + dy * dy) as f64 <= r * r {
                    self.set(cx.round() as i64 + dx, cy.round() as i64 + dy, color);
                }
            }
        }
    }

    /// A line `width` pixels thick.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, color: Color) {
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let steps = (len.ceil() as usize).clamp(1, 20_000);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            self.dot(
                a.0 + (b.0 - a.0) * t,
                a.1 + (b.1 - a.1) * t,
                width / 2.0,
                color,
            );
        }
    }

    /// A line with an arrow head at `b`.
    pub fn arrow(&mut self, a: (f64, f64), b: (f64, f64), width: f64, color: Color) {
        self.line(a, b, width, color);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            return;
        }
        let head = (len * 0.3).clamp(6.0, 16.0);
        let (ux, uy) = (dx / len, dy / len);
        for side in [-1.0, 1.0] {
            let (c, s) = (0.5f64.cos(), side * 0.5f64.sin());
            let (rx, ry) = (ux * c - uy * s, ux * s + uy * c);
            self.line(b, (b.0 - rx * head, b.1 - ry * head), width, color);
        }
    }

    /// Text in a filled box centred at (cx, cy).
    pub fn boxed_text(&mut self, cx: f64, cy: f64, text: &str, scale: u32, fg: Color, bg: Color) {
        let (w, h) = font::text_size(text, scale);
        let pad = scale as i64 + 1;
        let x0 = (cx - w as f64 / 2.0).round() as i64;
        let y0 = (cy - h as f64 / 2.0).round() as i64;
        self.fill_rect(
            x0 - pad,
            y0 - pad,
            w as i64 + 2 * pad,
            h as i64 + 2 * pad,
            bg,
        );
        let mut lit = Vec::new();
        font::rasterize(text, scale, |x, y| lit.push((x, y)));
        for (x, y) in lit {
            self.set(x0 + x as i64, y0 + y as i64, fg);
        }
    }
}

/// A distinct colour per index (golden-angle hues).
pub fn palette(i: usize) -> Color {
    let h = (i as f64 * 137.508) % 360.0;
    let (s, v) = (0.75, 0.95);
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    ]
}

/// Perceived brightness in [0, 255].
pub fn luma(c: Color) -> f64 {
    0.299 * c[0] as f64 + 0.587 * c[1] as f64 + 0.114 * c[2] as f64
}
