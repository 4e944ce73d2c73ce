//! The pictures and ParaView files of the impact benchmark: force plot (PNG + SVG), log-log
//! plot, particle and rod `.vtp` files, `.pvd` collection, slice rendering; their errors.

use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

use granula::internals::plot::{self, Mark, Series, AVERAGED_RGB, PER_STEP_RGB, PLOT_SIZE, SERIES_RGB};
use granula::internals::render::{self, colour_map, RodOutline, SliceOptions, SlicePlane, ROD_FILL};
use granula::internals::vtk::{self, Encoding, ParticleColumns};

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pictures").join(name);
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).expect("create the test directory");
    d
}

/// A decoded picture: (width, height, RGB bytes).
type Image = (u32, u32, Vec<u8>);

/// Decodes a PNG after checking its signature.
fn read_png(path: &Path) -> Image {
    let bytes = fs::read(path).expect("read the PNG");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}: PNG signature", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixel(img: &Image, x: u32, y: u32) -> [u8; 3] {
    let k = 3 * (y as usize * img.0 as usize + x as usize);
    [img.2[k], img.2[k + 1], img.2[k + 2]]
}

/// Pixels of exactly `colour`.
fn pixels_of(img: &Image, colour: (u8, u8, u8)) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..img.1 {
        for x in 0..img.0 {
            if pixel(img, x, y) == [colour.0, colour.1, colour.2] {
                out.push((x, y));
            }
        }
    }
    out
}

/// Points of a curve.
type Curve = Vec<(f64, f64)>;

/// A noisy force pulse: (t in µs, F in N) every 0.01 µs over 200 µs, peak `peak_kn` at `t_peak`,
/// and its averages over 100 steps.
fn pulse(t_peak: f64, peak_kn: f64) -> (Curve, Curve) {
    let per_step: Vec<(f64, f64)> = (0..20_000)
        .map(|k| {
            let t = 0.01 * k as f64;
            let f = 1e3 * peak_kn * (-((t - t_peak) / 15.0).powi(2)).exp();
            (t, f * (1.0 + 0.3 * (7.3 * t).sin() * (0.37 * k as f64).cos()))
        })
        .collect();
    let averaged = per_step
        .chunks(100)
        .map(|c| {
            let n = c.len() as f64;
            (c.iter().map(|p| p.0).sum::<f64>() / n, c.iter().map(|p| p.1).sum::<f64>() / n)
        })
        .collect();
    (per_step, averaged)
}

#[test]
fn force_curves_png_and_svg() {
    let d = dir("force");
    for (t_peak, x_range) in [(45.0, 0.18..0.40), (100.0, 0.44..0.62)] {
        let (per_step, averaged) = pulse(t_peak, 250.0);
        let (png, svg) = (d.join(format!("f{t_peak}.png")), d.join(format!("f{t_peak}.svg")));
        plot::force_curves(&png, &svg, &per_step, &averaged, "Axial force on the head").expect("plot");
        let img = read_png(&png);
        assert_eq!((img.0, img.1), PLOT_SIZE);
        let thick = pixels_of(&img, AVERAGED_RGB);
        let thin = pixels_of(&img, PER_STEP_RGB);
        assert!(thick.len() > 1000, "{} pixels of the averaged curve", thick.len());
        assert!(thin.len() > 1000, "{} pixels of the per-step curve", thin.len());
        // The highest point of the averaged curve is at the peak: in the upper part of the
        // picture, at the peak's fraction of the time axis (the plot area fills most of the
        // width; the legend's sample lines, upper right, are left out).
        let left_part = |p: &&(u32, u32)| f64::from(p.0) < 0.65 * f64::from(img.0);
        let top = thick.iter().filter(left_part).min_by_key(|p| p.1).expect("curve pixels");
        let fx = f64::from(top.0) / f64::from(img.0);
        assert!(x_range.contains(&fx), "peak of the averaged curve at x = {fx:.3} of the width, expected {x_range:?}");
        assert!(f64::from(top.1) < 0.4 * f64::from(img.1), "peak at y = {} px is not near the top", top.1);
        // The per-step curve reaches higher than its average (the noise) at the same place.
        let top_thin = thin.iter().filter(left_part).min_by_key(|p| p.1).expect("curve pixels");
        assert!(top_thin.1 <= top.1 && (f64::from(top_thin.0) - f64::from(top.0)).abs() < 0.08 * f64::from(img.0));
        let text = fs::read_to_string(&svg).expect("read the SVG");
        assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "SVG header");
        for label in ["µs", "kN", "Axial force on the head", "every step", "average over 100 steps"] {
            assert!(text.contains(label), "the SVG lacks {label:?}");
        }
        assert!(text.trim_end().ends_with("</svg>"));
        assert!(!d.join(format!("f{t_peak}.png.tmp")).exists() && !d.join(format!("f{t_peak}.svg.tmp")).exists());
    }
}

#[test]
fn force_curves_report_bad_data_and_unwritable_directory() {
    let d = dir("force_errors");
    let (png, svg) = (d.join("f.png"), d.join("f.svg"));
    let (per_step, averaged) = pulse(45.0, 100.0);
    let err = plot::force_curves(&png, &svg, &[], &averaged, "t").expect_err("empty data");
    assert!(err.to_string().contains("f.png") && err.to_string().contains("empty"), "{err}");
    let mut bad = per_step.clone();
    bad[3].1 = f64::NAN;
    let err = plot::force_curves(&png, &svg, &bad, &averaged, "t").expect_err("NaN");
    assert!(err.to_string().contains("per_step[3]") && err.to_string().contains("NaN"), "{err}");
    let mut bad = averaged.clone();
    bad[7].0 = f64::INFINITY;
    let err = plot::force_curves(&png, &svg, &per_step, &bad, "t").expect_err("inf");
    assert!(err.to_string().contains("averaged[7]"), "{err}");
    assert!(!png.exists() && !svg.exists(), "nothing is written for bad data");
    let missing = d.join("no_such_dir").join("f.png");
    let err = plot::force_curves(&missing, &d.join("no_such_dir/f.svg"), &per_step, &averaged, "t")
        .expect_err("no directory");
    assert!(err.to_string().contains("no_such_dir/f.png"), "{err}");
    // A short run has no averages yet: curve 1 alone.
    plot::force_curves(&png, &svg, &per_step[..50], &[], "short").expect("no averages");
    assert_eq!(pixels_of(&read_png(&png), AVERAGED_RGB).len(), 0);
}

#[test]
fn loglog_convergence_plot() {
    let d = dir("loglog");
    let (png, svg) = (d.join("convergence.png"), d.join("convergence.svg"));
    let a: Vec<(f64, f64)> =
        (0..6).map(|k| (10f64.powf(k as f64 * 0.5), 0.3 * 10f64.powf(-(k as f64) * 0.8))).collect();
    let b: Vec<(f64, f64)> =
        (0..5).map(|k| (3.0 * 10f64.powf(k as f64 * 0.5), 0.1 * 10f64.powf(-(k as f64) * 0.4))).collect();
    let series = [Series { label: "exact damping", points: &a }, Series { label: "paper damping", points: &b }];
    let marks = [Mark { label: "chosen Δt", x: a[3].0, y: a[3].1 }];
    plot::convergence(&png, &svg, "Peak force convergence", &series, &marks).expect("plot");
    let img = read_png(&png);
    assert_eq!((img.0, img.1), PLOT_SIZE);
    for c in &SERIES_RGB[..2] {
        assert!(pixels_of(&img, *c).len() > 300, "series colour {c:?} drawn");
    }
    // The first series falls: its leftmost pixels are higher (smaller y) than its rightmost.
    // (The legend, upper right, is left out.)
    let px: Vec<(u32, u32)> =
        pixels_of(&img, SERIES_RGB[0]).into_iter().filter(|p| f64::from(p.0) < 0.8 * f64::from(img.0)).collect();
    let left = px.iter().min_by_key(|p| p.0).expect("pixels");
    let right = px.iter().max_by_key(|p| p.0).expect("pixels");
    assert!(left.1 + 200 < right.1, "falling curve: {left:?} -> {right:?}");
    let text = fs::read_to_string(&svg).expect("svg");
    for label in
        ["run time, s", "relative error", "exact damping", "paper damping", "chosen Δt", "Peak force convergence"]
    {
        assert!(text.contains(label), "the SVG lacks {label:?}");
    }
    let zero = [(1.0, 0.0)];
    let err = plot::convergence(&png, &svg, "t", &[Series { label: "bad", points: &zero }], &[])
        .expect_err("zero on a log axis");
    assert!(err.to_string().contains("\"bad\" point 0"), "{err}");
    let err = plot::convergence(&png, &svg, "t", &[], &[]).expect_err("no series");
    assert!(err.to_string().contains("convergence.png"), "{err}");
}

/// Deterministic particles in a shuffled storage order (ids not in slot order).
struct Cloud {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    radius: Vec<f64>,
    id: Vec<u32>,
}

impl Cloud {
    fn new(n: usize) -> Cloud {
        let mut c =
            Cloud { x: vec![], y: vec![], z: vec![], vx: vec![], vy: vec![], vz: vec![], radius: vec![], id: vec![] };
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..n {
            c.x.push(0.05 * (rnd() - 0.5));
            c.y.push(0.05 * (rnd() - 0.5));
            c.z.push(0.035 * rnd());
            c.vx.push(10.0 * (rnd() - 0.5));
            c.vy.push(-3.0e-7 * rnd());
            c.vz.push(160.0 + rnd() / 3.0);
            c.radius.push(1e-3 * (1.0 + 0.1 * rnd()));
            c.id.push(((k * 7919) % n) as u32);
        }
        if n > 2 {
            // Values whose text form is unusual: negative zero, the smallest subnormal.
            c.x[0] = -0.0;
            c.vy[1] = 5e-324;
        }
        c
    }

    fn columns(&self) -> ParticleColumns<'_> {
        ParticleColumns {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            vx: &self.vx,
            vy: &self.vy,
            vz: &self.vz,
            radius: &self.radius,
            id: &self.id,
        }
    }
}

/// The `<DataArray ...>` elements of a VTK XML file: (attributes, text).
fn data_arrays(xml: &str) -> Vec<(HashMap<String, String>, String)> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find("<DataArray") {
        let after = &rest[start + "<DataArray".len()..];
        let close = after.find('>').expect("tag end");
        let attrs = attributes(&after[..close]);
        let body_end = after.find("</DataArray>").expect("DataArray end");
        out.push((attrs, after[close + 1..body_end].trim().to_string()));
        rest = &after[body_end..];
    }
    out
}

fn attributes(tag: &str) -> HashMap<String, String> {
    let mut map = HashMap::new();
    let mut rest = tag;
    while let Some(eq) = rest.find("=\"") {
        let name = rest[..eq].split_whitespace().last().expect("attribute name").to_string();
        let value_end = rest[eq + 2..].find('"').expect("attribute end");
        map.insert(name, rest[eq + 2..eq + 2 + value_end].to_string());
        rest = &rest[eq + 2 + value_end + 1..];
    }
    map
}

/// The first element `<name ...>` and its attributes.
fn element(xml: &str, name: &str) -> HashMap<String, String> {
    let start = xml.find(&format!("<{name} ")).unwrap_or_else(|| panic!("no <{name}>"));
    let end = xml[start..].find('>').expect("tag end");
    attributes(&xml[start + name.len() + 1..start + end])
}

fn base64_decode(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let clean: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    assert_eq!(clean.len() % 4, 0);
    let mut out = Vec::new();
    for q in clean.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let v = q.iter().take(4 - pad).enumerate().fold(0u32, |v, (k, &c)| v | (u32::from(value(c)) << (18 - 6 * k)));
        out.extend_from_slice(&v.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// Values of a DataArray as f64 (ASCII or inline base64 with a UInt64 header).
fn values(attrs: &HashMap<String, String>, text: &str) -> Vec<f64> {
    match attrs["format"].as_str() {
        "ascii" => text.split_whitespace().map(|v| v.parse::<f64>().expect("a number")).collect(),
        "binary" => {
            let bytes = base64_decode(text);
            let len = u64::from_le_bytes(bytes[..8].try_into().expect("header")) as usize;
            assert_eq!(len, bytes.len() - 8, "the header gives the byte count");
            let data = &bytes[8..];
            match attrs["type"].as_str() {
                "Float64" => data.chunks(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect(),
                "Int64" => data.chunks(8).map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")) as f64).collect(),
                "UInt32" => {
                    data.chunks(4).map(|c| f64::from(u32::from_le_bytes(c.try_into().expect("4 bytes")))).collect()
                }
                t => panic!("unexpected type {t}"),
            }
        }
        f => panic!("unexpected format {f}"),
    }
}

fn check_particles_roundtrip(encoding: Encoding, name: &str) {
    let d = dir(name);
    let cloud = Cloud::new(1000);
    let path = d.join("particles.vtp");
    vtk::write_particles(&path, &cloud.columns(), encoding).expect("write");
    let xml = fs::read_to_string(&path).expect("read");
    assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\""));
    let root = element(&xml, "VTKFile");
    assert_eq!(root["byte_order"], "LittleEndian");
    assert_eq!(root["header_type"], "UInt64");
    let piece = element(&xml, "Piece");
    assert_eq!(piece["NumberOfPoints"], "1000");
    assert_eq!(piece["NumberOfVerts"], "1000");
    assert_eq!(piece["NumberOfPolys"], "0");
    assert!(xml.trim_end().ends_with("</VTKFile>"));
    let arrays: HashMap<String, (HashMap<String, String>, Vec<f64>)> = data_arrays(&xml)
        .into_iter()
        .map(|(attrs, text)| {
            let v = values(&attrs, &text);
            (attrs["Name"].clone(), (attrs, v))
        })
        .collect();
    // Slots in stable-id order, as the file lists them.
    let mut order: Vec<usize> = (0..1000).collect();
    order.sort_by_key(|&k| cloud.id[k]);
    let expect = |name: &str, comps: usize, ty: &str, v: Vec<f64>| {
        let (attrs, got) = &arrays[name];
        assert_eq!(attrs["type"], ty, "{name} type");
        assert_eq!(
            attrs.get("NumberOfComponents").map_or(1, |c| c.parse().expect("count")),
            comps,
            "{name} components"
        );
        assert_eq!(got.len(), v.len(), "{name} length");
        for (k, (a, b)) in got.iter().zip(&v).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "{name}[{k}]: read {a:e}, wrote {b:e}");
        }
    };
    let c = &cloud;
    expect("Points", 3, "Float64", order.iter().flat_map(|&k| [c.x[k], c.y[k], c.z[k]]).collect());
    expect("velocity", 3, "Float64", order.iter().flat_map(|&k| [c.vx[k], c.vy[k], c.vz[k]]).collect());
    expect("speed", 1, "Float64", order.iter().map(|&k| vtk::speed(c.vx[k], c.vy[k], c.vz[k])).collect());
    expect("radius", 1, "Float64", order.iter().map(|&k| c.radius[k]).collect());
    expect("id", 1, "UInt32", (0..1000).map(f64::from).collect());
    expect("connectivity", 1, "Int64", (0..1000).map(f64::from).collect());
    expect("offsets", 1, "Int64", (1..=1000).map(f64::from).collect());
    // The speed is |v|.
    let k = order[0];
    let v = (c.vx[k].powi(2) + c.vy[k].powi(2) + c.vz[k].powi(2)).sqrt();
    assert!((arrays["speed"].1[0] - v).abs() <= 1e-15 * v);
    assert!(!d.join("particles.vtp.tmp").exists());
}

#[test]
fn particles_vtp_round_trip_ascii() {
    check_particles_roundtrip(Encoding::Ascii, "vtp_ascii");
}

#[test]
fn particles_vtp_round_trip_base64() {
    check_particles_roundtrip(Encoding::Base64, "vtp_base64");
}

#[test]
fn particles_vtp_reports_bad_input_and_keeps_the_old_file() {
    let d = dir("vtp_errors");
    let path = d.join("p.vtp");
    let cloud = Cloud::new(50);
    vtk::write_particles(&path, &cloud.columns(), Encoding::Ascii).expect("write");
    let before = fs::read(&path).expect("read");
    let mut bad = Cloud::new(50);
    bad.vy[17] = f64::NAN;
    let err = vtk::write_particles(&path, &bad.columns(), Encoding::Ascii).expect_err("NaN");
    let msg = err.to_string();
    assert!(
        msg.contains("p.vtp")
            && msg.contains("vy")
            && msg.contains(&format!("id {}", bad.id[17]))
            && msg.contains("NaN"),
        "{msg}"
    );
    let mut bad = Cloud::new(50);
    bad.id[3] = bad.id[4];
    let err = vtk::write_particles(&path, &bad.columns(), Encoding::Base64).expect_err("duplicate id");
    assert!(err.to_string().contains("appears twice"), "{err}");
    let mut bad = Cloud::new(50);
    bad.radius.pop();
    let err = vtk::write_particles(&path, &bad.columns(), Encoding::Ascii).expect_err("short column");
    assert!(err.to_string().contains("radius has 49 entries"), "{err}");
    let empty = Cloud::new(0);
    let err = vtk::write_particles(&path, &empty.columns(), Encoding::Ascii).expect_err("empty");
    assert!(err.to_string().contains("no particles"), "{err}");
    assert_eq!(fs::read(&path).expect("read"), before, "a failed write leaves the old file");
    let err =
        vtk::write_particles(&d.join("missing/p.vtp"), &cloud.columns(), Encoding::Ascii).expect_err("no directory");
    assert!(err.to_string().contains("missing/p.vtp") && err.to_string().contains("temporary"), "{err}");
    let err = vtk::write_rod(&d.join("rod.vtp"), [0.0; 3], [0.0; 3], 0.01, 0.05, 32).expect_err("no axis");
    assert!(err.to_string().contains("rod.vtp") && err.to_string().contains("axis"), "{err}");
    let err = vtk::write_rod(&d.join("rod.vtp"), [0.0; 3], [0.0, 0.0, 1.0], 0.01, 0.005, 32).expect_err("too short");
    assert!(err.to_string().contains("length"), "{err}");
    let err = vtk::write_collection(&d.join("c.pvd"), &[]).expect_err("empty collection");
    assert!(err.to_string().contains("c.pvd"), "{err}");
    let err = vtk::write_collection(&d.join("c.pvd"), &[(f64::NAN, "a.vtp")]).expect_err("NaN time");
    assert!(err.to_string().contains("a.vtp"), "{err}");
}

/// Checks that a mesh is a closed, consistently oriented surface on the analytic rod; returns
/// its enclosed volume.
fn check_rod_mesh(
    points: &[[f64; 3]],
    triangles: &[[u32; 3]],
    tip: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    length: f64,
) -> f64 {
    // Closed and oriented: every directed edge once, and its reverse once.
    let mut directed = HashSet::new();
    for t in triangles {
        assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "degenerate triangle {t:?}");
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            assert!(directed.insert((a, b)), "edge {a}->{b} used twice in the same direction");
        }
    }
    for &(a, b) in &directed {
        assert!(directed.contains(&(b, a)), "edge {a}-{b} belongs to one triangle only");
    }
    let used: HashSet<u32> = triangles.iter().flatten().copied().collect();
    assert_eq!(used.len(), points.len(), "every vertex is used");
    // Every vertex on the analytic surface: the hemisphere, the cylinder or the end disc.
    let na = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let a = [axis[0] / na, axis[1] / na, axis[2] / na];
    let c = [tip[0] + radius * a[0], tip[1] + radius * a[1], tip[2] + radius * a[2]];
    let tol = 1e-12 * radius;
    for p in points {
        let q = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let s = q[0] * a[0] + q[1] * a[1] + q[2] * a[2];
        let r = [q[0] - s * a[0], q[1] - s * a[1], q[2] - s * a[2]];
        let radial = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let on_sphere = s <= tol && ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - radius).abs() <= tol;
        let on_cylinder = s >= -tol && s <= length - radius + tol && (radial - radius).abs() <= tol;
        let on_end = (s - (length - radius)).abs() <= tol && radial <= radius + tol;
        assert!(
            on_sphere || on_cylinder || on_end,
            "vertex {p:?} is off the rod surface (s = {s:e}, radial = {radial:e})"
        );
    }
    // Enclosed volume by the divergence theorem; positive when the normals point out.
    triangles
        .iter()
        .map(|t| {
            let [p, q, r] = [points[t[0] as usize], points[t[1] as usize], points[t[2] as usize]];
            (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                + p[2] * (q[0] * r[1] - q[1] * r[0]))
                / 6.0
        })
        .sum()
}

#[test]
fn rod_surface_is_closed_and_on_the_analytic_rod() {
    let d = dir("rod");
    let cases = [
        ([0.0, 0.0, 0.036], [0.0, 0.0, 1.0], 0.01, 0.05),
        ([1.0, -2.0, 0.5], [0.3, -1.2, 2.0], 0.01, 0.05),
        ([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.002, 0.002), // the head alone
    ];
    for (tip, axis, radius, length) in cases {
        let exact = std::f64::consts::PI * radius * radius * (length - radius)
            + 2.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let mut last_error = f64::INFINITY;
        for facets in [3, 4, 7, 16, 64, 256] {
            let mesh = vtk::rod_surface(tip, axis, radius, length, facets).expect("mesh");
            let volume = check_rod_mesh(&mesh.points, &mesh.triangles, tip, axis, radius, length);
            let error = (volume - exact).abs() / exact;
            assert!(volume > 0.0 && volume < exact, "inscribed, outward: volume {volume:e} vs {exact:e}");
            assert!(error < last_error, "the volume converges with facets ({facets}: {error:e})");
            last_error = error;
        }
        assert!(last_error < 1e-3, "256 facets: volume error {last_error:e}");
        // The written file holds the same surface.
        let path = d.join("rod.vtp");
        vtk::write_rod(&path, tip, axis, radius, length, 48).expect("write rod");
        let xml = fs::read_to_string(&path).expect("read");
        let piece = element(&xml, "Piece");
        let arrays: HashMap<String, Vec<f64>> =
            data_arrays(&xml).into_iter().map(|(a, t)| (a["Name"].clone(), values(&a, &t))).collect();
        let points: Vec<[f64; 3]> = arrays["Points"].chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let triangles: Vec<[u32; 3]> =
            arrays["connectivity"].chunks(3).map(|c| [c[0] as u32, c[1] as u32, c[2] as u32]).collect();
        assert_eq!(piece["NumberOfPoints"], points.len().to_string());
        assert_eq!(piece["NumberOfPolys"], triangles.len().to_string());
        assert_eq!(arrays["offsets"], (1..=triangles.len()).map(|k| 3.0 * k as f64).collect::<Vec<_>>());
        let mesh = vtk::rod_surface(tip, axis, radius, length, 48).expect("mesh");
        assert_eq!(points, mesh.points, "points round-trip exactly");
        check_rod_mesh(&points, &triangles, tip, axis, radius, length);
    }
}

#[test]
fn collection_lists_snapshots_with_times() {
    let d = dir("pvd");
    let entries = [(0.0, "particles_0000.vtp"), (2.5e-5, "particles_0001.vtp"), (5.0e-5, "a&b \"q\".vtp")];
    let path = d.join("impact.pvd");
    vtk::write_collection(&path, &entries).expect("write");
    let xml = fs::read_to_string(&path).expect("read");
    assert!(xml.contains("<VTKFile type=\"Collection\""));
    let sets: Vec<HashMap<String, String>> = xml
        .match_indices("<DataSet ")
        .map(|(k, _)| {
            let end = xml[k..].find("/>").expect("end");
            attributes(&xml[k + 9..k + end])
        })
        .collect();
    assert_eq!(sets.len(), 3);
    for (set, (t, f)) in sets.iter().zip(entries) {
        assert_eq!(set["timestep"].parse::<f64>().expect("time"), t);
        let unescaped = set["file"].replace("&quot;", "\"").replace("&amp;", "&");
        assert_eq!(unescaped, f);
    }
    assert!(xml.contains("a&amp;b &quot;q&quot;.vtp"));
}

/// A slab of balls cut by the plane y = 0 (centres at y = −0.3 R) below a rod pointing down
/// onto them, with a hole at which a faster ball sits off the plane (|y| > R: not drawn).
fn slab() -> (Cloud, RodOutline, usize, usize, usize) {
    let mut c =
        Cloud { x: vec![], y: vec![], z: vec![], vx: vec![], vy: vec![], vz: vec![], radius: vec![], id: vec![] };
    let r = 1e-3;
    let mut push = |x: f64, y: f64, z: f64, vz: f64| {
        c.id.push(c.x.len() as u32);
        c.x.push(x);
        c.y.push(y);
        c.z.push(z);
        c.vx.push(0.0);
        c.vy.push(0.0);
        c.vz.push(vz);
        c.radius.push(r);
    };
    for i in -12..=12 {
        for k in 0..10 {
            let (x, z) = (2.05 * r * f64::from(i), 2.05 * r * f64::from(k));
            if (i, k) == (0, 5) {
                push(x, 1.5 * r, z, 400.0);
            } else {
                push(x, -0.3 * r, z, 100.0 + 2.0 * f64::from(k));
            }
        }
    }
    let off_plane = c.id.iter().position(|&i| i == 12 * 10 + 5).expect("ball");
    // The fastest ball of the slice and one at rest.
    let fast = c.id.iter().position(|&i| i == 5 * 10 + 3).expect("ball");
    c.vz[fast] = 150.0;
    c.vx[fast] = 80.0;
    let slow = c.id.iter().position(|&i| i == 20 * 10 + 1).expect("ball");
    c.vz[slow] = 0.0;
    let rod = RodOutline { tip: [0.0, 0.0, 0.0215], axis: [0.0, 0.0, 1.0], radius: 0.01, length: 0.05 };
    (c, rod, fast, slow, off_plane)
}

#[test]
fn slice_render_colours_the_fastest_ball_with_the_top_of_the_bar() {
    let d = dir("slice");
    let (cloud, rod, fast, slow, off_plane) = slab();
    let path = d.join("slice.png");
    let plane = SlicePlane { point: [0.0; 3], normal: [0.0, -1.0, 0.0], up: rod.axis };
    let options = SliceOptions { width: 1000, height: 800, ..SliceOptions::default() };
    let layout = render::slice_png(&path, &cloud.columns(), &plane, Some(&rod), 42.5, &options).expect("render");
    assert_eq!(layout.balls_drawn, 249, "only the balls whose sphere cuts the plane");
    assert_eq!(layout.e_u, [1.0, 0.0, 0.0]);
    assert_eq!(layout.e_v, [0.0, 0.0, 1.0]);
    let v_fast = (80.0f64.powi(2) + 150.0f64.powi(2)).sqrt();
    assert_eq!(layout.speed_max, v_fast, "the bar ends at the fastest ball drawn");
    let img = read_png(&path);
    assert_eq!((img.0, img.1), (1000, 800));
    let at = |k: usize| {
        let (px, py) = layout.pixel_of([cloud.x[k], cloud.y[k], cloud.z[k]]);
        pixel(&img, px as u32, py as u32)
    };
    let top = colour_map(1.0);
    assert_eq!(at(fast), top, "the fastest ball has the top colour of the bar");
    assert_eq!(at(slow), colour_map(0.0), "a ball at rest has the bottom colour");
    assert_ne!(colour_map(0.0), top);
    // The ball off the plane is not drawn: its place shows the background.
    assert_eq!(at(off_plane), [255, 255, 255]);
    // The colour bar: top row is the top colour, bottom row the bottom colour.
    let [bx0, bx1, by0, by1] = layout.colour_bar_px;
    let mid = ((bx0 + bx1) / 2) as u32;
    assert_eq!(pixel(&img, mid, by0 as u32), top);
    assert_eq!(pixel(&img, mid, (by1 - 1) as u32), colour_map(0.0));
    // The rod's section is filled, with a dark outline on its axis at the tip.
    let (px, py) = layout.pixel_of([0.0, 0.0, rod.tip[2] + 0.5 * rod.radius]);
    assert_eq!(pixel(&img, px as u32, py as u32), ROD_FILL);
    let (px, py) = layout.pixel_of(rod.tip);
    let dark = (py as u32 - 2..py as u32 + 3).any(|y| pixel(&img, px as u32, y).iter().all(|&c| c < 100));
    assert!(dark, "outline at the tip");
    // Squares are squares: 1 mm spans the same pixels in both directions.
    let (x0, y0) = layout.pixel_of([0.0, 0.0, 0.0]);
    let (x1, y1) = layout.pixel_of([0.001, 0.0, 0.001]);
    assert!(((x1 - x0) + (y1 - y0)).abs() < 0.01 * (x1 - x0), "aspect: {} vs {}", x1 - x0, y0 - y1);
    // A fixed speed range: the ball at 150 m/s of a 300 m/s bar is in the middle of the map.
    let options = SliceOptions { speed_max: Some(2.0 * v_fast), ..options };
    let layout = render::slice_png(&path, &cloud.columns(), &plane, None, 42.5, &options).expect("render");
    let img = read_png(&path);
    let (px, py) = layout.pixel_of([cloud.x[fast], cloud.y[fast], cloud.z[fast]]);
    assert_eq!(pixel(&img, px as u32, py as u32), colour_map(0.5));
}

#[test]
fn slice_render_reports_bad_input() {
    let d = dir("slice_errors");
    let (mut cloud, rod, ..) = slab();
    let path = d.join("s.png");
    let plane = SlicePlane { point: [0.0; 3], normal: [0.0, -1.0, 0.0], up: [0.0, 0.0, 1.0] };
    let opts = SliceOptions::default();
    let parallel = SlicePlane { up: [0.0, 2.0, 0.0], ..plane };
    let err = render::slice_png(&path, &cloud.columns(), &parallel, Some(&rod), 1.0, &opts).expect_err("up ∥ normal");
    assert!(err.to_string().contains("s.png") && err.to_string().contains("parallel"), "{err}");
    let err = render::slice_png(&path, &cloud.columns(), &plane, Some(&rod), f64::NAN, &opts).expect_err("NaN time");
    assert!(err.to_string().contains("time"), "{err}");
    let small = SliceOptions { width: 10, ..opts };
    assert!(render::slice_png(&path, &cloud.columns(), &plane, Some(&rod), 1.0, &small).is_err());
    let bad_rod = RodOutline { radius: -1.0, ..rod };
    assert!(render::slice_png(&path, &cloud.columns(), &plane, Some(&bad_rod), 1.0, &opts).is_err());
    let err =
        render::slice_png(&d.join("none/s.png"), &cloud.columns(), &plane, Some(&rod), 1.0, &opts).expect_err("no dir");
    assert!(err.to_string().contains("none/s.png"), "{err}");
    let far = SlicePlane { point: [0.0, 1.0, 0.0], ..plane };
    let err = render::slice_png(&path, &cloud.columns(), &far, None, 1.0, &opts).expect_err("nothing to draw");
    assert!(err.to_string().contains("nothing to draw"), "{err}");
    cloud.z[5] = f64::INFINITY;
    let err = render::slice_png(&path, &cloud.columns(), &plane, Some(&rod), 1.0, &opts).expect_err("inf");
    assert!(err.to_string().contains("z of particle"), "{err}");
    assert!(!path.exists(), "nothing written");
}
