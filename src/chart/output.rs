//! Chart output: the SVG text (with each panel's frame) and the PNG bytes of a [`Chart`].
//!
//! Kept apart from the entry points in `mod.rs` because the raster path has its own concerns:
//! the per-thread pixel buffer, and the PNG encoder settings chosen for speed (see
//! [`Chart::png`]).

use super::{Chart, ChartError, PanelFrame, SIZE, register_font};
use plotters::prelude::*;

impl Chart {
    /// The chart as SVG text.
    pub fn svg(&self) -> Result<String, ChartError> {
        Ok(self.svg_framed()?.0)
    }

    /// The chart as SVG text, with where each panel's plot area lies in it (for pages that mark
    /// points on the drawn chart, see [`PanelFrame`]).
    pub fn svg_framed(&self) -> Result<(String, Vec<PanelFrame>), ChartError> {
        register_font()?;
        let mut out = String::new();
        let geoms = {
            let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
            root.fill(&WHITE)?;
            let g = self.figure.draw(&root)?;
            root.present()?;
            g
        };
        let frames = geoms
            .into_iter()
            .zip(&self.figure.panels)
            .map(|(g, p)| PanelFrame {
                plot_px: [g.plot.x0, g.plot.y0, g.plot.x1, g.plot.y1],
                x: [g.x.start, g.x.end],
                y: [g.y.start, g.y.end],
                x_reversed: p.x_reversed,
                x_desc: p.x_desc.clone(),
                y_desc: p
                    .y_desc
                    .clone()
                    .or_else(|| self.figure.panels.first().and_then(|f| f.y_desc.clone())),
            })
            .collect();
        Ok((out, frames))
    }

    /// The chart as an RGB pixel buffer (`SIZE.0 × SIZE.1 × 3` bytes, row-major).
    pub fn rgb(&self) -> Result<Vec<u8>, ChartError> {
        let mut buf = Vec::new();
        self.draw_rgb(&mut buf)?;
        Ok(buf)
    }

    /// [`Chart::rgb`] into `buf` (resized to `SIZE.0 × SIZE.1 × 3` bytes, set white first).
    fn draw_rgb(&self, buf: &mut Vec<u8>) -> Result<(), ChartError> {
        register_font()?;
        // Starts white (255 in every channel), which is what filling the area with white gives.
        buf.clear();
        buf.resize((SIZE.0 * SIZE.1 * 3) as usize, 255);
        let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
        self.draw(&root)?;
        root.present()?;
        Ok(())
    }

    /// The chart as PNG bytes: the pixels of [`Chart::rgb`], encoded in memory with the fixed
    /// `Sub` row filter and fast deflate. (plotters' own encoder, reached only through a file,
    /// deflates at the default level: the same pixels in about five times the time, in files about
    /// 2.3 times smaller. The adaptive filter tries all five filters on every row: on the four
    /// charts of `benches/specs/full-stroke-6.6m.toml` it took about 6 ms more of the whole run's
    /// 0.1 s for files 1.3 times smaller, 1.3 MB against 1.7 MB.)
    ///
    /// The 4.8 MB pixel buffer is kept per thread and reused by the next chart (a design run draws
    /// four, and each fresh buffer costs some 1200 page faults). (The encoder's stream writer,
    /// which would filter one row at a time, deflates with another compressor: files half the
    /// size in 10 % more time for the whole run.)
    pub fn png(&self) -> Result<Vec<u8>, ChartError> {
        thread_local! {
            static PIXELS: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        PIXELS.with_borrow_mut(|rgb| {
            self.draw_rgb(rgb)?;
            let mut out = Vec::with_capacity(rgb.len() / 8);
            let png_error = |e: png::EncodingError| ChartError::Png(e.to_string());
            {
                let mut enc = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Fast);
                enc.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
                enc.set_filter(png::FilterType::Sub);
                let mut w = enc.write_header().map_err(png_error)?;
                w.write_image_data(rgb).map_err(png_error)?;
                w.finish().map_err(png_error)?;
            }
            Ok(out)
        })
    }
}
