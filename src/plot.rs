//! Line plots as PNG and SVG: the head force against time (the paper's Figure 3) and a log-log
//! plot for convergence studies.
//!
//! Drawn with `plotters` without system libraries: the PNG is rasterised by plotters' bitmap
//! backend into memory and encoded with the `png` crate; text is laid out and drawn with
//! `ab_glyph` from a bundled font, `assets/fonts/Go-Regular.ttf` (the Go fonts by Bigelow &
//! Holmes for the Go project, BSD-3-Clause, taken unmodified from Debian's `fonts-go` package
//! 0~20170330-1; the licence is `assets/fonts/LICENSE-Go-fonts.txt`). The SVG refers to the
//! family `sans-serif` and needs no font file.
//!
//! Both files are written atomically (see [`crate::vtk::write_atomic`]).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::vtk::{write_atomic, FileWriteError};

/// The bundled font (Go Regular, BSD-3-Clause, see the module documentation).
static FONT: &[u8] = include_bytes!("../assets/fonts/Go-Regular.ttf");

/// The font family name under which the bundled font is registered with plotters.
pub const FONT_FAMILY: &str = "sans-serif";

/// Size of the force and log-log plots, pixels (PNG) or user units (SVG).
pub const PLOT_SIZE: (u32, u32) = (1200, 800);

/// Colour of curve 1 (the force every step): light blue, drawn 1 px wide.
pub const PER_STEP_RGB: (u8, u8, u8) = (140, 175, 230);

/// Colour of curve 2 (the force averaged over 100 steps): dark red, drawn 3 px wide.
pub const AVERAGED_RGB: (u8, u8, u8) = (190, 20, 20);

/// Colours of the log-log series, in order (repeated when there are more series).
pub const SERIES_RGB: [(u8, u8, u8); 8] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
];

/// Errors of the plots; each names the file(s) and the problem.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] FileWriteError),
    /// The data cannot be plotted (empty, NaN or infinite values, non-positive values on a log axis).
    #[error("{files}: {problem}")]
    Data {
        /// The file or files that were to be written.
        files: String,
        /// What is wrong with the data.
        problem: String,
    },
    /// Drawing or encoding failed (an error of plotters, the font or the PNG encoder).
    #[error("{}: {problem}", path.display())]
    Draw {
        /// The file that was being drawn.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

/// Registers the bundled font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font assets/fonts/Go-Regular.ttf could not be loaded".to_string())
    }
}

/// Encodes an 8-bit RGB buffer (`width × height × 3` bytes, rows top to bottom) as PNG.
pub(crate) fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("PNG encoder: {e}"))?;
    writer.write_image_data(rgb).map_err(|e| format!("PNG encoder: {e}"))?;
    writer.finish().map_err(|e| format!("PNG encoder: {e}"))?;
    Ok(bytes)
}

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn files(png: &Path, svg: &Path) -> String {
    format!("{} and {}", png.display(), svg.display())
}

/// Checks that every value is finite; the error names the series and the index.
fn check_finite(name: &str, points: &[(f64, f64)]) -> Result<(), String> {
    match points.iter().position(|(x, y)| !x.is_finite() || !y.is_finite()) {
        Some(k) => Err(format!("{name}[{k}] = ({}, {}) is not finite", points[k].0, points[k].1)),
        None => Ok(()),
    }
}

/// Renders with `paint` on a bitmap and on an SVG string, then writes both files atomically.
macro_rules! render_both {
    ($png:expr, $svg:expr, $size:expr, $root:ident => $paint:expr) => {{
        let (png_path, svg_path, size): (&Path, &Path, (u32, u32)) = ($png, $svg, $size);
        ensure_font().map_err(|problem| PlotError::Draw { path: png_path.to_path_buf(), problem })?;
        let mut buffer = vec![255u8; size.0 as usize * size.1 as usize * 3];
        {
            let $root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
            $paint.map_err(|problem| PlotError::Draw { path: png_path.to_path_buf(), problem })?;
            $root.present().map_err(|e| PlotError::Draw { path: png_path.to_path_buf(), problem: e.to_string() })?;
        }
        let png_bytes = encode_png(&buffer, size.0, size.1)
            .map_err(|problem| PlotError::Draw { path: png_path.to_path_buf(), problem })?;
        let mut svg_text = String::new();
        {
            let $root = SVGBackend::with_string(&mut svg_text, size).into_drawing_area();
            $paint.map_err(|problem| PlotError::Draw { path: svg_path.to_path_buf(), problem })?;
            $root.present().map_err(|e| PlotError::Draw { path: svg_path.to_path_buf(), problem: e.to_string() })?;
        }
        write_atomic(png_path, |out| std::io::Write::write_all(out, &png_bytes))?;
        write_atomic(svg_path, |out| std::io::Write::write_all(out, svg_text.as_bytes()))?;
        Ok(())
    }};
}

/// Keeps, per bucket of `buckets` equal x intervals, the first, lowest, highest and last point
/// (in their original order), so a curve with far more points than pixels keeps its envelope.
fn decimate(points: &[(f64, f64)], x_min: f64, x_max: f64, buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * buckets || x_max <= x_min {
        return points.to_vec();
    }
    let width = (x_max - x_min) / buckets as f64;
    let bucket_of = |x: f64| (((x - x_min) / width) as usize).min(buckets - 1);
    let mut out = Vec::with_capacity(4 * buckets);
    let mut start = 0;
    while start < points.len() {
        let b = bucket_of(points[start].0);
        let mut end = start + 1;
        while end < points.len() && bucket_of(points[end].0) == b {
            end += 1;
        }
        let chunk = &points[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = k;
            }
            if p.1 > chunk[hi].1 {
                hi = k;
            }
        }
        let mut keep = [0, lo.min(hi), lo.max(hi), chunk.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(chunk[k]);
                last = k;
            }
        }
        start = end;
    }
    out
}

/// Range of `values` with a margin, always containing `include`; never empty.
fn padded_range(values: impl Iterator<Item = f64>, include: Option<f64>, margin: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.chain(include) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-300_f64.max(1e-12 * hi.abs().max(lo.abs())) {
        let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
        return (lo - d, hi + d);
    }
    let pad = margin * (hi - lo);
    (if include == Some(lo) { lo } else { lo - pad }, hi + pad)
}

/// Writes the head force against time as `png` and `svg` ([`PLOT_SIZE`]): curve 1 `per_step`
/// (the force every step; thin, light, [`PER_STEP_RGB`]) and curve 2 `averaged` (its average over
/// every 100 steps; thick, [`AVERAGED_RGB`]), with a legend, the x axis in µs and the y axis in kN.
///
/// Points are `(time in µs, force in N)`; forces are shown in kN. `per_step` must not be empty;
/// `averaged` may be (a run shorter than 100 steps), then only curve 1 is drawn. Curve 1 is
/// thinned to the first, lowest, highest and last point per half pixel column, which does not
/// change the picture. Errors: empty or non-finite data (naming the series and index), a drawing
/// or I/O failure (naming the file).
pub fn force_curves(
    png: &Path,
    svg: &Path,
    per_step: &[(f64, f64)],
    averaged: &[(f64, f64)],
    title: &str,
) -> Result<(), PlotError> {
    let data_err = |problem: String| PlotError::Data { files: files(png, svg), problem };
    if per_step.is_empty() {
        return Err(data_err("no force samples (per_step is empty)".into()));
    }
    check_finite("per_step", per_step).map_err(data_err)?;
    check_finite("averaged", averaged).map_err(data_err)?;
    let all = || per_step.iter().chain(averaged);
    let (t0, t1) = padded_range(all().map(|p| p.0), None, 0.0);
    let (f0, f1) = padded_range(all().map(|p| p.1 / 1e3), Some(0.0), 0.05);
    let thin: Vec<(f64, f64)> =
        decimate(per_step, t0, t1, 2 * PLOT_SIZE.0 as usize).into_iter().map(|(t, f)| (t, f / 1e3)).collect();
    let thick: Vec<(f64, f64)> = averaged.iter().map(|&(t, f)| (t, f / 1e3)).collect();
    render_both!(png, svg, PLOT_SIZE, root => paint_force(&root, &thin, &thick, title, (t0, t1), (f0, f1)))
}

fn paint_force<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    thin: &[(f64, f64)],
    thick: &[(f64, f64)],
    title: &str,
    t: (f64, f64),
    f: (f64, f64),
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT_FAMILY, 30))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(t.0..t.1, f.0..f.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("t, µs")
        .y_desc("F, kN")
        .x_label_formatter(&linear_tick)
        .y_label_formatter(&linear_tick)
        .axis_desc_style((FONT_FAMILY, 24))
        .label_style((FONT_FAMILY, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(e)?;
    let thin_style = rgb(PER_STEP_RGB).stroke_width(1);
    chart
        .draw_series(LineSeries::new(thin.iter().copied(), thin_style))
        .map_err(e)?
        .label("force on the head, every step")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 32, y)], rgb(PER_STEP_RGB).stroke_width(2)));
    if !thick.is_empty() {
        let thick_style = rgb(AVERAGED_RGB).stroke_width(3);
        chart
            .draw_series(LineSeries::new(thick.iter().copied(), thick_style))
            .map_err(e)?
            .label("average over 100 steps")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 32, y)], thick_style));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 20))
        .legend_area_size(45)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    Ok(())
}

/// One curve of a log-log plot: a label for the legend and `(x, y)` points, all positive.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Points, drawn joined in the given order, each with a marker.
    pub points: &'a [(f64, f64)],
}

/// A highlighted point of a log-log plot (e.g. the chosen time step): a ring and a label.
#[derive(Clone, Copy, Debug)]
pub struct Mark<'a> {
    /// Text written next to the point.
    pub label: &'a str,
    /// x, in the units of the x axis (> 0).
    pub x: f64,
    /// y, in the units of the y axis (> 0).
    pub y: f64,
}

/// Title and axis labels of a log-log plot.
#[derive(Clone, Copy, Debug)]
pub struct LogLogLabels<'a> {
    /// Caption above the plot.
    pub title: &'a str,
    /// x axis label, with its unit.
    pub x: &'a str,
    /// y axis label, with its unit.
    pub y: &'a str,
}

/// Writes a log-log plot as `png` and `svg` ([`PLOT_SIZE`]): every series as a line with
/// markers in the colours [`SERIES_RGB`], a legend, and `marks` as black rings with labels.
/// Both axes span whole decades around the data.
///
/// Errors: no series or a series without points, a value that is not finite and positive
/// (naming the series or mark and the index), a drawing or I/O failure (naming the file).
pub fn loglog(
    png: &Path,
    svg: &Path,
    labels: &LogLogLabels<'_>,
    series: &[Series<'_>],
    marks: &[Mark<'_>],
) -> Result<(), PlotError> {
    let data_err = |problem: String| PlotError::Data { files: files(png, svg), problem };
    if series.is_empty() {
        return Err(data_err("no series".into()));
    }
    for s in series {
        if s.points.is_empty() {
            return Err(data_err(format!("series \"{}\" has no points", s.label)));
        }
        if let Some(k) = s.points.iter().position(|&(x, y)| !(x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0)) {
            return Err(data_err(format!(
                "series \"{}\" point {k} = ({}, {}) is not finite and positive (log axes)",
                s.label, s.points[k].0, s.points[k].1
            )));
        }
    }
    if let Some(m) = marks.iter().find(|m| !(m.x.is_finite() && m.y.is_finite() && m.x > 0.0 && m.y > 0.0)) {
        return Err(data_err(format!(
            "mark \"{}\" at ({}, {}) is not finite and positive (log axes)",
            m.label, m.x, m.y
        )));
    }
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).chain(marks.iter().map(|m| m.x));
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).chain(marks.iter().map(|m| m.y));
    let xr = decades(xs);
    let yr = decades(ys);
    render_both!(png, svg, PLOT_SIZE, root => paint_loglog(&root, labels, series, marks, xr, yr))
}

/// [`loglog`] for a convergence study: x is the run time in s, y the relative error.
pub fn convergence(
    png: &Path,
    svg: &Path,
    title: &str,
    series: &[Series<'_>],
    marks: &[Mark<'_>],
) -> Result<(), PlotError> {
    loglog(png, svg, &LogLogLabels { title, x: "run time, s", y: "relative error" }, series, marks)
}

/// The smallest whole-decade range `[10^a, 10^b]`, `a < b`, holding all (positive) values.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    let a = (lo * (1.0 + 1e-12)).floor();
    let mut b = (hi * (1.0 - 1e-12 * hi.signum())).ceil();
    if b <= a {
        b = a + 1.0;
    }
    // Slightly wider than the decades, so that plotters (which takes ceil(log10(start)) as the
    // first labelled power) labels both ends despite rounding in log10.
    (10f64.powf(a) * (1.0 - 1e-9), 10f64.powf(b) * (1.0 + 1e-9))
}

/// Tick label for a linear axis: at most 6 decimals, trailing zeros dropped (`300`, `42.5`).
pub(crate) fn linear_tick(v: &f64) -> String {
    let v = *v;
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e7) {
        return format!("{v:e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Tick label for a log axis: `1e-3`, `2e-3`, ... (or plain for 0.1 to 1000).
fn log_tick(v: f64) -> String {
    if (0.1..=1000.0).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

fn paint_loglog<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    labels: &LogLogLabels<'_>,
    series: &[Series<'_>],
    marks: &[Mark<'_>],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(root)
        .caption(labels.title, (FONT_FAMILY, 30))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(labels.x)
        .y_desc(labels.y)
        .axis_desc_style((FONT_FAMILY, 24))
        .label_style((FONT_FAMILY, 20))
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| log_tick(*v))
        .y_label_formatter(&|v| log_tick(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(e)?;
    for (k, s) in series.iter().enumerate() {
        let colour = rgb(SERIES_RGB[k % SERIES_RGB.len()]);
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), colour.stroke_width(2)))
            .map_err(e)?
            .label(s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 32, y)], colour.stroke_width(2)));
        chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 5, colour.filled()))).map_err(e)?;
    }
    for m in marks {
        chart.draw_series(std::iter::once(Circle::new((m.x, m.y), 11, BLACK.stroke_width(2)))).map_err(e)?;
        let label =
            EmptyElement::at((m.x, m.y)) + Text::new(m.label.to_string(), (14, -24), (FONT_FAMILY, 20).into_font());
        chart.draw_series(std::iter::once(label)).map_err(e)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 20))
        .legend_area_size(45)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    Ok(())
}
