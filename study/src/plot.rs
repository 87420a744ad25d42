//! A small PNG line-chart helper on top of `plotters`, shared by the tools that draw the
//! paper's figures: several series per panel, axis labels, a title, a legend, and one or
//! more panels side by side or stacked.
//!
//! ```no_run
//! use study::plot::{Figure, Panel, Series};
//! let fig = Figure::new("Damper force")
//!     .panel(
//!         Panel::new("time [s]", "force [N]")
//!             .series(Series::line("measured", vec![(0.0, 1.0), (1.0, 2.0)]))
//!             .series(Series::line("model", vec![(0.0, 1.1), (1.0, 1.9)]).dashed()),
//!     );
//! fig.save_png(std::path::Path::new("target/force.png")).unwrap();
//! ```
//!
//! Text needs a TrueType font: [`sweep::font::ensure_font`] registers one (`HARNESS_FONT`,
//! else a common system font), the same for the sweep's figures.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt;
use std::path::Path;
use sweep::font::ensure_font;

/// Colours given to series without one, in order (colour-blind friendly: Okabe-Ito).
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 0, 0),
    (230, 159, 0),
    (0, 114, 178),
    (0, 158, 115),
    (213, 94, 0),
    (204, 121, 167),
    (86, 180, 233),
    (240, 228, 66),
];

/// One line on a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// RGB; `None` takes the next colour of [`PALETTE`].
    pub color: Option<(u8, u8, u8)>,
    pub dashed: bool,
    /// Line width in pixels.
    pub width: u32,
    /// `Some(radius)`: a filled circle of that radius (px) at each point, no line.
    pub marker: Option<u32>,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            color: None,
            dashed: false,
            width: 2,
            marker: None,
        }
    }
    /// Points, not a line: a filled circle of `radius` px at each.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>, radius: u32) -> Self {
        Series {
            marker: Some(radius.max(1)),
            ..Series::line(label, points)
        }
    }
    pub fn color(mut self, rgb: (u8, u8, u8)) -> Self {
        self.color = Some(rgb);
        self
    }
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    pub fn width(mut self, px: u32) -> Self {
        self.width = px.max(1);
        self
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    #[default]
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
    /// No legend.
    Hidden,
}

/// One chart: axes, labels and its series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the panel (may be empty).
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Axis ranges; `None`: from the data with 5 % margin.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: LegendPosition,
}

impl Panel {
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Panel {
            title: String::new(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            legend: LegendPosition::default(),
        }
    }
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = t.into();
        self
    }
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
    pub fn legend(mut self, at: LegendPosition) -> Self {
        self.legend = at;
        self
    }
}

/// How panels are arranged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Side by side.
    #[default]
    Columns,
    /// Stacked, first on top.
    Rows,
}

/// A PNG figure of one or more panels under a common title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub layout: Layout,
    /// Pixels; `None`: 900 x 600 per panel along the layout axis.
    pub size: Option<(u32, u32)>,
}

impl Figure {
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            layout: Layout::default(),
            size: None,
        }
    }
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }
    pub fn layout(mut self, l: Layout) -> Self {
        self.layout = l;
        self
    }
    pub fn size(mut self, w: u32, h: u32) -> Self {
        self.size = Some((w, h));
        self
    }

    /// Draws the figure into a PNG file (the parent directory must exist).
    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        let err = |problem: String| PlotError {
            path: path.display().to_string(),
            problem,
        };
        if self.panels.is_empty() {
            return Err(err("the figure has no panels".into()));
        }
        ensure_font().map_err(err)?;
        let size = self.pixel_size();
        let root = BitMapBackend::new(path, size).into_drawing_area();
        self.draw(&root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))?;
        Ok(())
    }

    /// Draws the figure into memory: `(RGB bytes row by row, (width, height))`, the
    /// pixels [`Figure::save_png`] writes.
    pub fn render_rgb(&self) -> Result<(Vec<u8>, (u32, u32)), PlotError> {
        let err = |problem: String| PlotError {
            path: "<memory>".into(),
            problem,
        };
        if self.panels.is_empty() {
            return Err(err("the figure has no panels".into()));
        }
        ensure_font().map_err(err)?;
        let size = self.pixel_size();
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            self.draw(&root).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
        Ok((rgb, size))
    }

    /// The image size in pixels.
    pub fn pixel_size(&self) -> (u32, u32) {
        let n = self.panels.len() as u32;
        self.size.unwrap_or(match self.layout {
            Layout::Columns => (900 * n, 640),
            Layout::Rows => (1000, 520 * n),
        })
    }

    /// How the figure's title is set in an image `width` pixels wide.
    pub fn title_layout(&self, width: u32) -> Result<TitleLayout, String> {
        ensure_font()?;
        fit_title(&self.title, width, FIGURE_TITLE)
    }

    fn draw(&self, root: &Area<'_>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let body = draw_title(root, &self.title, FIGURE_TITLE)?;
        let areas = match self.layout {
            Layout::Columns => body.split_evenly((1, self.panels.len())),
            Layout::Rows => body.split_evenly((self.panels.len(), 1)),
        };
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(panel, area)?;
        }
        Ok(())
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// How a title is set: its font size and the largest, the smallest size it may shrink to,
/// how many lines it may wrap onto before shrinking, and the free space left and right.
#[derive(Debug, Clone, Copy)]
struct TitleStyle {
    size: u32,
    min_size: u32,
    max_lines: usize,
    side_margin: u32,
}

const FIGURE_TITLE: TitleStyle = TitleStyle {
    size: 28,
    min_size: 14,
    max_lines: 2,
    side_margin: 12,
};

const PANEL_TITLE: TitleStyle = TitleStyle {
    size: 22,
    min_size: 12,
    max_lines: 2,
    side_margin: 16,
};

/// A title fitted to a width: its lines (at most the style's line count unless even the
/// smallest size needs more) at one font size, each measured narrower than `width`.
#[derive(Debug, Clone, PartialEq)]
pub struct TitleLayout {
    pub lines: Vec<String>,
    pub font_size: u32,
    /// The measured `(width, height)` of each line in pixels.
    pub line_sizes: Vec<(u32, u32)>,
    /// The width the lines had to fit: the image width less the side margins.
    pub available: u32,
}

/// Measured size of `text` in the registered sans-serif font at `size`.
fn text_size(text: &str, size: u32) -> Result<(u32, u32), String> {
    ("sans-serif", size as f64)
        .into_font()
        .box_size(text)
        .map_err(|e| format!("cannot measure the text '{text}': {e:?}"))
}

/// Word wrap of `text` into lines narrower than `width` at `size`: each line as long as
/// fits, but ending after a comma, colon or semicolon where one falls in its second half
/// (so a break never separates "5 s"); a word wider than a line on its own is broken
/// between characters.
fn wrap(text: &str, width: u32, size: u32) -> Result<Vec<String>, String> {
    let fits = |words: &[String]| -> Result<bool, String> {
        Ok(text_size(&words.join(" "), size)?.0 <= width)
    };
    let mut words: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        let mut piece = String::new();
        for c in word.chars() {
            let mut longer = piece.clone();
            longer.push(c);
            if !piece.is_empty() && text_size(&longer, size)?.0 > width {
                words.push(std::mem::replace(&mut piece, c.to_string()));
            } else {
                piece = longer;
            }
        }
        words.push(piece);
    }
    let mut lines = Vec::new();
    let mut start = 0;
    while start < words.len() {
        let mut end = start + 1;
        while end < words.len() && fits(&words[start..=end])? {
            end += 1;
        }
        if end < words.len() {
            for k in (start + 1..end).rev() {
                if !words[k - 1].ends_with([',', ':', ';']) {
                    continue;
                }
                if 2 * text_size(&words[start..k].join(" "), size)?.0 >= width {
                    end = k;
                }
                break;
            }
        }
        lines.push(words[start..end].join(" "));
        start = end;
    }
    Ok(lines)
}

/// The largest font size (from the style's size down to its minimum) at which `text`
/// wraps onto at most `max_lines` lines within `width` less the margins; at the minimum
/// size, as many lines as it takes.
fn fit_title(text: &str, width: u32, style: TitleStyle) -> Result<TitleLayout, String> {
    let available = width.saturating_sub(2 * style.side_margin).max(1);
    let mut size = style.size;
    loop {
        let lines = wrap(text, available, size)?;
        if lines.len() <= style.max_lines || size <= style.min_size {
            let line_sizes = lines
                .iter()
                .map(|l| text_size(l, size))
                .collect::<Result<Vec<_>, _>>()?;
            return Ok(TitleLayout {
                lines,
                font_size: size,
                line_sizes,
                available,
            });
        }
        size -= 1;
    }
}

/// Draws `text` centred at the top of `area`, fitted to its width, and returns the area
/// below it (the whole area for an empty title).
fn draw_title<'a>(area: &Area<'a>, text: &str, style: TitleStyle) -> Result<Area<'a>, String> {
    if text.trim().is_empty() {
        return Ok(area.clone());
    }
    let (width, _) = area.dim_in_pixel();
    let layout = fit_title(text, width, style)?;
    let font = ("sans-serif", layout.font_size as f64)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    let pad = (layout.font_size / 4).max(3) as i32;
    let line_height = (layout.font_size as f64 * 1.2).round() as i32;
    let mut y = pad;
    for line in &layout.lines {
        area.draw_text(line, &font, (width as i32 / 2, y))
            .map_err(|e| e.to_string())?;
        y += line_height;
    }
    Ok(area.split_vertically(y + pad).1)
}

/// A figure that could not be drawn: the file and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError {
    pub path: String,
    pub problem: String,
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: cannot draw the figure: {}", self.path, self.problem)
    }
}

impl std::error::Error for PlotError {}

/// Data range with a 5 % margin; a flat or empty range gets a unit span.
fn auto_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = sweep::figures::finite_extent(values) else {
        return (0.0, 1.0);
    };
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw_panel(panel: &Panel, area: &Area<'_>) -> Result<(), String> {
    let e = |x: &dyn fmt::Display| x.to_string();
    // The data range of one coordinate of every point.
    let data_range = |coordinate: fn(&(f64, f64)) -> f64| {
        auto_range(
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(coordinate)),
        )
    };
    let x_range = panel.x_range.unwrap_or_else(|| data_range(|p| p.0));
    let y_range = panel.y_range.unwrap_or_else(|| data_range(|p| p.1));
    let area = draw_title(area, &panel.title, PANEL_TITLE)?;
    let mut chart = ChartBuilder::on(&area)
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    for (k, s) in panel.series.iter().enumerate() {
        let (r, g, b) = s.color.unwrap_or(PALETTE[k % PALETTE.len()]);
        let style = RGBColor(r, g, b).stroke_width(s.width);
        if let Some(radius) = s.marker {
            let dot = RGBColor(r, g, b).filled();
            let at = s
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|&p| Circle::new(p, radius, dot));
            let anno = chart.draw_series(at).map_err(|x| e(&x))?;
            if !s.label.is_empty() {
                anno.label(s.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 12, y), radius.min(6), dot));
            }
            continue;
        }
        // A non-finite point breaks the line there rather than poisoning the range.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                runs.last_mut().expect("non-empty").push((x, y));
            } else if !runs.last().expect("non-empty").is_empty() {
                runs.push(Vec::new());
            }
        }
        let mut first = true;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            let anno = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(run, 8, 5, style))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_series(LineSeries::new(run, style))
                    .map_err(|x| e(&x))?
            };
            if first && !s.label.is_empty() {
                anno.label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
            first = false;
        }
    }
    let position = match panel.legend {
        LegendPosition::Hidden => return Ok(()),
        LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
        LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
        LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
        LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
    };
    if panel.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(position)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_range_pads_and_handles_flat_and_empty_data() {
        assert_eq!(auto_range([0.0, 10.0].into_iter()), (-0.5, 10.5));
        assert_eq!(auto_range(std::iter::empty()), (0.0, 1.0));
        assert_eq!(auto_range([2.0, 2.0].into_iter()), (1.9, 2.1));
        assert_eq!(auto_range([f64::NAN, 1.0, 3.0].into_iter()), (0.9, 3.1));
    }
}
