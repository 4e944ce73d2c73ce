//! A PNG picture of a plane slice through the packing: every ball whose sphere cuts the plane
//! is drawn as the disc where it cuts it (radius `sqrt(R² − d²)` at distance `d` from the plane),
//! coloured by its speed with a colour bar in m/s; the section of the rod is filled grey with a
//! dark outline; axes in mm; the title gives the time in µs.
//!
//! Axes, labels and title are drawn by plotters' bitmap backend with the bundled font (see
//! [`crate::plot`]); the discs, the rod and the colour bar are rasterised here, with exact
//! colours away from the edges and one pixel of anti-aliasing at them. No system libraries.
//! The file is written atomically (see [`crate::vtk::write_atomic`]).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::plot::{encode_png, ensure_font, linear_tick, FONT_FAMILY};
use crate::vtk::{write_atomic, FileWriteError, ParticleColumns};

/// Errors of the slice picture; each names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] FileWriteError),
    /// The input cannot be drawn (no or non-finite particles, a degenerate plane or rod, a bad size).
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the input.
        problem: String,
    },
    /// Drawing or encoding failed (plotters, the font or the PNG encoder).
    #[error("{}: {problem}", path.display())]
    Draw {
        /// The file that was being drawn.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

/// The cutting plane: a point on it and its normal (m; need not be unit), and the direction
/// shown upwards in the picture (projected into the plane; must not be parallel to `normal`).
///
/// The picture's axes are `u = p·e_u` and `v = p·e_v` (shown in mm), with `e_v` the unit
/// projection of `up` and `e_u = e_v × n̂`, so `(e_u, e_v, n̂)` is right-handed. For the plane
/// `y = 0` seen with `x` to the right and `z` up, use `normal = [0, −1, 0]`, `up = [0, 0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlicePlane {
    /// A point of the plane, m.
    pub point: [f64; 3],
    /// Normal of the plane.
    pub normal: [f64; 3],
    /// Direction drawn upwards.
    pub up: [f64; 3],
}

/// The rod whose section is drawn: hemisphere pole `tip` (m), `axis` from the tip into the
/// rod, `radius` (m) and total `length` from the tip (m, ≥ radius), as in the scene's `rod` wall.
///
/// The outline is the zero set of the rod's signed distance in the plane: exact when the plane
/// contains the axis (two lines and a semicircle), approximately 2 px wide otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RodOutline {
    /// Pole of the hemispherical head, m.
    pub tip: [f64; 3],
    /// Direction from the tip into the rod (need not be unit).
    pub axis: [f64; 3],
    /// Radius of the shaft and the head, m.
    pub radius: f64,
    /// Total length from the tip, m.
    pub length: f64,
}

/// Size and ranges of the picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceOptions {
    /// Image width, pixels (400 to 8000).
    pub width: u32,
    /// Image height, pixels (300 to 8000).
    pub height: u32,
    /// Speed at the top of the colour bar, m/s (faster balls get the top colour); `None`: the
    /// largest speed among the balls drawn. Fix it to compare snapshots.
    pub speed_max: Option<f64>,
    /// Region shown, `[u_min, u_max, v_min, v_max]` in m (in-plane coordinates, see
    /// [`SlicePlane`]); enlarged in one direction so that mm are square. `None`: the discs and the
    /// rod's head (tip to two radii up the axis) with a 5 % margin.
    pub view: Option<[f64; 4]>,
}

impl Default for SliceOptions {
    fn default() -> Self {
        SliceOptions { width: 1200, height: 1000, speed_max: None, view: None }
    }
}

/// Where things ended up in the picture, for callers and tests.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceLayout {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// In-plane unit vector drawn to the right.
    pub e_u: [f64; 3],
    /// In-plane unit vector drawn upwards.
    pub e_v: [f64; 3],
    /// Plot area `[x_start, x_end, y_start, y_end]`, pixels, ends exclusive.
    pub plot_px: [i32; 4],
    /// Colour-bar area `[x_start, x_end, y_start, y_end]`, pixels, ends exclusive.
    pub colour_bar_px: [i32; 4],
    /// Region shown `[u_min, u_max, v_min, v_max]`, mm.
    pub view_mm: [f64; 4],
    /// Speed at the top of the colour bar, m/s.
    pub speed_max: f64,
    /// Number of balls drawn (whose sphere cuts the plane).
    pub balls_drawn: usize,
    /// Pixel x of `u_min` and `u_max`, pixel y of `v_min` and `v_max` (plotters' mapping).
    corners: [f64; 4],
}

impl SliceLayout {
    /// Pixel position (x right, y down; pixel `k` covers `[k, k+1)`, its centre is `k + 0.5`) of
    /// the point `p` (m) projected onto the plane.
    pub fn pixel_of(&self, p: [f64; 3]) -> (f64, f64) {
        let u = 1e3 * dot(p, self.e_u);
        let v = 1e3 * dot(p, self.e_v);
        let [u0, u1, v0, v1] = self.view_mm;
        let [x0, x1, y0, y1] = self.corners;
        (x0 + (u - u0) / (u1 - u0) * (x1 - x0) + 0.5, y0 + (v - v0) / (v1 - v0) * (y1 - y0) + 0.5)
    }
}

/// Anchors of the colour map (a perceptually ordered dark-violet → teal → yellow ramp in the
/// spirit of viridis), at equal steps of `t`.
const MAP: [[f64; 3]; 9] = [
    [68.0, 1.0, 84.0],
    [72.0, 40.0, 120.0],
    [59.0, 82.0, 139.0],
    [44.0, 114.0, 142.0],
    [33.0, 145.0, 140.0],
    [39.0, 173.0, 129.0],
    [94.0, 201.0, 98.0],
    [170.0, 220.0, 50.0],
    [253.0, 231.0, 37.0],
];

/// Colour of the fraction `t` of the colour bar (clamped to `[0, 1]`; NaN gives the bottom
/// colour): `colour_map(1.0)` is the top colour, given to every ball at or above `speed_max`.
pub fn colour_map(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (MAP.len() - 1) as f64;
    let k = (x.floor() as usize).min(MAP.len() - 2);
    let f = x - k as f64;
    let c = |i: usize| (MAP[k][i] + f * (MAP[k + 1][i] - MAP[k][i])).round().clamp(0.0, 255.0) as u8;
    [c(0), c(1), c(2)]
}

/// Fill colour of the rod's section.
pub const ROD_FILL: [u8; 3] = [205, 205, 205];
/// Colour of the rod's outline.
pub const ROD_LINE: [u8; 3] = [30, 30, 30];

/// Draws the slice of `balls` by `plane` with the section of `rod` (if any) at `time_us` (µs,
/// for the title) and writes it as PNG to `path`; see the module documentation.
///
/// Errors: invalid particle columns (see [`ParticleColumns::validate`]), a plane whose normal is
/// zero or parallel to `up`, a degenerate rod, a non-finite time, a size out of range, an empty
/// region (no ball cuts the plane, no rod and no `view`), or a drawing or I/O failure. Each
/// error names `path`.
pub fn slice_png(
    path: &Path,
    balls: &ParticleColumns<'_>,
    plane: &SlicePlane,
    rod: Option<&RodOutline>,
    time_us: f64,
    options: &SliceOptions,
) -> Result<SliceLayout, RenderError> {
    let invalid = |problem: String| RenderError::Invalid { path: path.to_path_buf(), problem };
    let draw_err = |problem: String| RenderError::Draw { path: path.to_path_buf(), problem };
    let order = balls.validate().map_err(invalid)?;
    if !time_us.is_finite() {
        return Err(invalid(format!("the time {time_us} µs is not finite")));
    }
    let (w, h) = (options.width, options.height);
    if !(400..=8000).contains(&w) || !(300..=8000).contains(&h) {
        return Err(invalid(format!("image size {w}×{h} is outside 400..=8000 × 300..=8000 pixels")));
    }
    if let Some(s) = options.speed_max {
        if !(s.is_finite() && s > 0.0) {
            return Err(invalid(format!("speed_max = {s} m/s is not a positive number")));
        }
    }
    let finite3 = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
    if !(finite3(&plane.point) && finite3(&plane.normal) && finite3(&plane.up)) {
        return Err(invalid(format!("the plane {plane:?} is not finite")));
    }
    let n =
        unit(plane.normal).ok_or_else(|| invalid(format!("the plane normal {:?} has no direction", plane.normal)))?;
    let up = sub(plane.up, scale(n, dot(plane.up, n)));
    let e_v = unit(up).filter(|_| norm(up) > 1e-9 * norm(plane.up)).ok_or_else(|| {
        invalid(format!("the up direction {:?} is parallel to the normal {:?}", plane.up, plane.normal))
    })?;
    let e_u = cross(e_v, n);
    let offset = dot(plane.point, n);
    let rod = match rod {
        Some(r) => Some(Capsule::new(r).map_err(invalid)?),
        None => None,
    };

    // The discs, in mm, in stable-id order.
    struct Disc {
        u: f64,
        v: f64,
        r: f64,
        speed: f64,
    }
    let discs: Vec<Disc> = order
        .iter()
        .filter_map(|&k| {
            let p = [balls.x[k], balls.y[k], balls.z[k]];
            let d = dot(p, n) - offset;
            let radius = balls.radius[k];
            (d.abs() < radius).then(|| Disc {
                u: 1e3 * dot(p, e_u),
                v: 1e3 * dot(p, e_v),
                r: 1e3 * (radius * radius - d * d).sqrt(),
                speed: crate::vtk::speed(balls.vx[k], balls.vy[k], balls.vz[k]),
            })
        })
        .collect();
    let speed_max = match options.speed_max {
        Some(s) => s,
        None => {
            let fastest = discs.iter().map(|d| d.speed).fold(0.0, f64::max);
            if fastest > 0.0 {
                fastest
            } else {
                1.0
            }
        }
    };

    // The region shown, mm.
    let view = match options.view {
        Some(v) => {
            if !(v.iter().all(|c| c.is_finite()) && v[1] > v[0] && v[3] > v[2]) {
                return Err(invalid(format!("view {v:?} is not a finite, non-empty region")));
            }
            [1e3 * v[0], 1e3 * v[1], 1e3 * v[2], 1e3 * v[3]]
        }
        None => {
            let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
            let mut grow = |u: f64, v: f64, r: f64| {
                b = [b[0].min(u - r), b[1].max(u + r), b[2].min(v - r), b[3].max(v + r)];
            };
            for d in &discs {
                grow(d.u, d.v, d.r);
            }
            if let Some(c) = &rod {
                for s in [0.0, 2.0 * c.radius] {
                    let p = add(c.tip, scale(c.axis, s));
                    grow(1e3 * dot(p, e_u), 1e3 * dot(p, e_v), 1e3 * c.radius);
                }
            }
            if !b[0].is_finite() {
                return Err(invalid("nothing to draw: no ball cuts the plane and there is no rod or view".into()));
            }
            let m = 0.05 * (b[1] - b[0]).max(b[3] - b[2]).max(1e-9);
            [b[0] - m, b[1] + m, b[2] - m, b[3] + m]
        }
    };

    ensure_font().map_err(draw_err)?;
    let mut buffer = vec![255u8; w as usize * h as usize * 3];
    let title = format!("Speed in the slice through the rod axis, t = {time_us:.2} µs");
    let x_desc = format!("{}, mm", axis_name(e_u, 'u'));
    let y_desc = format!("{}, mm", axis_name(e_v, 'v'));
    let (plot_px, bar_px, view_mm, corners, bar_rows) = {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| draw_err(e.to_string());
        root.fill(&WHITE).map_err(e)?;
        let body = root.margin(12, 0, 0, 0).titled(&title, (FONT_FAMILY, 28)).map_err(e)?;
        let bar_width = 190;
        let (left, right) = body.split_horizontally(w as i32 - bar_width);
        // Square mm: the plot area's aspect decides which direction of the region grows.
        let measured = chart_on(&left, (0.0, 1.0), (0.0, 1.0)).map_err(e)?;
        let (xr, yr) = measured.plotting_area().get_pixel_range();
        drop(measured);
        let (pw, ph) = (f64::from((xr.end - xr.start).max(1)), f64::from((yr.end - yr.start).max(1)));
        let mm_per_px = ((view[1] - view[0]) / pw).max((view[3] - view[2]) / ph);
        let (uc, vc) = (0.5 * (view[0] + view[1]), 0.5 * (view[2] + view[3]));
        let view_mm = [
            uc - 0.5 * pw * mm_per_px,
            uc + 0.5 * pw * mm_per_px,
            vc - 0.5 * ph * mm_per_px,
            vc + 0.5 * ph * mm_per_px,
        ];
        let mut chart = chart_on(&left, (view_mm[0], view_mm[1]), (view_mm[2], view_mm[3])).map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_desc.as_str())
            .y_desc(y_desc.as_str())
            .x_label_formatter(&linear_tick)
            .y_label_formatter(&linear_tick)
            .axis_desc_style((FONT_FAMILY, 22))
            .label_style((FONT_FAMILY, 18))
            .draw()
            .map_err(e)?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let lo = chart.backend_coord(&(view_mm[0], view_mm[2]));
        let hi = chart.backend_coord(&(view_mm[1], view_mm[3]));
        let corners = [f64::from(lo.0), f64::from(hi.0), f64::from(lo.1), f64::from(hi.1)];
        // The colour bar: a chart 0..1 × 0..speed_max with labels on the right.
        let mut bar = ChartBuilder::on(&right)
            .margin_top(15)
            .margin_bottom(15)
            .margin_left(25)
            .margin_right(10)
            .x_label_area_size(55)
            .set_label_area_size(LabelAreaPosition::Right, 110)
            .build_cartesian_2d(0.0..1.0, 0.0..speed_max)
            .map_err(e)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("speed, m/s")
            .y_label_formatter(&linear_tick)
            .set_tick_mark_size(LabelAreaPosition::Right, 8)
            .axis_desc_style((FONT_FAMILY, 22))
            .label_style((FONT_FAMILY, 18))
            .draw()
            .map_err(e)?;
        let (bx, by) = bar.plotting_area().get_pixel_range();
        let bar_rows = (f64::from(bar.backend_coord(&(0.0, 0.0)).1), f64::from(bar.backend_coord(&(0.0, speed_max)).1));
        root.present().map_err(e)?;
        ([xr.start, xr.end, yr.start, yr.end], [bx.start, bx.end, by.start, by.end], view_mm, corners, bar_rows)
    };

    // Rasterise the content of the plot area.
    let layout = SliceLayout {
        width: w,
        height: h,
        e_u,
        e_v,
        plot_px,
        colour_bar_px: bar_px,
        view_mm,
        speed_max,
        balls_drawn: discs.len(),
        corners,
    };
    let mut canvas = Canvas { rgb: &mut buffer, width: w as i32, clip: plot_px };
    let [x0, x1, y0, y1] = plot_px;
    let px_per_mm = (corners[1] - corners[0]) / (view_mm[1] - view_mm[0]);
    let py_per_mm = (corners[3] - corners[2]) / (view_mm[3] - view_mm[2]);
    let to_px = |u: f64, v: f64| layout.pixel_of(add(scale(e_u, 1e-3 * u), scale(e_v, 1e-3 * v)));
    let mut rod_sdf = Vec::new();
    if let Some(c) = &rod {
        // Signed distance to the rod surface of each pixel centre's point of the plane, in pixels.
        let (cx0, cy0) = to_px(view_mm[0], view_mm[2]);
        rod_sdf.reserve(((x1 - x0) * (y1 - y0)).max(0) as usize);
        for j in y0..y1 {
            for i in x0..x1 {
                let u = view_mm[0] + (f64::from(i) + 0.5 - cx0) / px_per_mm;
                let v = view_mm[2] + (f64::from(j) + 0.5 - cy0) / py_per_mm;
                let p = add(scale(n, offset), add(scale(e_u, 1e-3 * u), scale(e_v, 1e-3 * v)));
                let d = 1e3 * c.signed_distance(p) * px_per_mm;
                rod_sdf.push(d);
                canvas.blend(i, j, ROD_FILL, (0.5 - d).clamp(0.0, 1.0));
            }
        }
    }
    for d in &discs {
        let (ci, cj) = to_px(d.u, d.v);
        let r = d.r * px_per_mm;
        let colour = colour_map(d.speed / speed_max);
        let (i0, i1) = ((ci - r - 1.0).floor() as i32, (ci + r + 1.0).ceil() as i32);
        let (j0, j1) = ((cj - r - 1.0).floor() as i32, (cj + r + 1.0).ceil() as i32);
        for j in j0.max(y0)..j1.min(y1) {
            for i in i0.max(x0)..i1.min(x1) {
                let dist = (f64::from(i) + 0.5 - ci).hypot(f64::from(j) + 0.5 - cj);
                canvas.blend(i, j, colour, (r + 0.5 - dist).clamp(0.0, 1.0));
            }
        }
    }
    if !rod_sdf.is_empty() {
        let mut k = 0;
        for j in y0..y1 {
            for i in x0..x1 {
                canvas.blend(i, j, ROD_LINE, (1.5 - rod_sdf[k].abs()).clamp(0.0, 1.0));
                k += 1;
            }
        }
    }
    // The colour bar: row by row from speed 0 (bottom) to speed_max (top row).
    canvas.clip = bar_px;
    let [bx0, bx1, by0, by1] = bar_px;
    let (row0, row_top) = bar_rows;
    for j in by0..by1 {
        let t = if row0 == row_top { 1.0 } else { (row0 - f64::from(j)) / (row0 - row_top) };
        let colour = colour_map(t);
        for i in bx0..bx1 {
            canvas.blend(i, j, colour, 1.0);
        }
    }

    let png = encode_png(&buffer, w, h).map_err(draw_err)?;
    write_atomic(path, |out| std::io::Write::write_all(out, &png))?;
    Ok(layout)
}

type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// The slice chart on `area` with the ranges `u` × `v` (mm) and fixed label areas.
fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    u: (f64, f64),
    v: (f64, f64),
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area).margin(15).x_label_area_size(55).y_label_area_size(80).build_cartesian_2d(u.0..u.1, v.0..v.1)
}

/// An RGB buffer with a clipping rectangle `[x_start, x_end, y_start, y_end]`.
struct Canvas<'a> {
    rgb: &'a mut [u8],
    width: i32,
    clip: [i32; 4],
}

impl Canvas<'_> {
    /// Mixes `colour` into pixel `(i, j)` with weight `alpha` (1: replaces it exactly).
    fn blend(&mut self, i: i32, j: i32, colour: [u8; 3], alpha: f64) {
        let [x0, x1, y0, y1] = self.clip;
        if alpha <= 0.0 || i < x0 || i >= x1 || j < y0 || j >= y1 {
            return;
        }
        let k = 3 * (j as usize * self.width as usize + i as usize);
        let Some(px) = self.rgb.get_mut(k..k + 3) else { return };
        if alpha >= 1.0 {
            px.copy_from_slice(&colour);
        } else {
            for (p, c) in px.iter_mut().zip(colour) {
                *p = (f64::from(*p) * (1.0 - alpha) + f64::from(c) * alpha).round() as u8;
            }
        }
    }
}

/// The rod as a solid: hemisphere around `centre`, cylinder to `shaft` along `axis`, closed end.
struct Capsule {
    tip: [f64; 3],
    axis: [f64; 3],
    centre: [f64; 3],
    radius: f64,
    shaft: f64,
}

impl Capsule {
    fn new(r: &RodOutline) -> Result<Capsule, String> {
        let finite = r.tip.iter().chain(&r.axis).all(|c| c.is_finite());
        let axis = unit(r.axis)
            .filter(|_| finite)
            .ok_or_else(|| format!("the rod axis {:?} or tip {:?} is unusable", r.axis, r.tip))?;
        if !(r.radius.is_finite() && r.radius > 0.0 && r.length.is_finite() && r.length >= r.radius) {
            return Err(format!("the rod radius {} and length {} are not 0 < radius ≤ length", r.radius, r.length));
        }
        Ok(Capsule {
            tip: r.tip,
            axis,
            centre: add(r.tip, scale(axis, r.radius)),
            radius: r.radius,
            shaft: r.length - r.radius,
        })
    }

    /// Signed distance (m) from `p` to the surface: negative inside.
    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let q = sub(p, self.centre);
        let s = dot(q, self.axis);
        if s < 0.0 {
            return norm(q) - self.radius;
        }
        let radial = norm(sub(q, scale(self.axis, s))) - self.radius;
        let end = s - self.shaft;
        if radial > 0.0 && end > 0.0 {
            radial.hypot(end)
        } else {
            radial.max(end)
        }
    }
}

/// `x`, `−z`, ... when `e` is a coordinate direction, else `fallback`.
fn axis_name(e: [f64; 3], fallback: char) -> String {
    for (k, name) in ['x', 'y', 'z'].into_iter().enumerate() {
        if (e[k].abs() - 1.0).abs() < 1e-9 {
            return if e[k] > 0.0 { name.to_string() } else { format!("−{name}") };
        }
    }
    fallback.to_string()
}

fn dot(p: [f64; 3], q: [f64; 3]) -> f64 {
    p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
}

fn norm(p: [f64; 3]) -> f64 {
    dot(p, p).sqrt()
}

fn unit(p: [f64; 3]) -> Option<[f64; 3]> {
    let l = norm(p);
    (l > 0.0 && l.is_finite()).then(|| scale(p, 1.0 / l))
}

fn add(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[0] + q[0], p[1] + q[1], p[2] + q[2]]
}

fn sub(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
}

fn scale(p: [f64; 3], s: f64) -> [f64; 3] {
    [p[0] * s, p[1] * s, p[2] * s]
}

fn cross(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]
}
