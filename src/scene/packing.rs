//! Packing files: CSV with one ball per line, `x,y,z,radius[,vx,vy,vz]` in SI units.
//!
//! A first line that does not parse as numbers is taken as a header; `#` starts a comment
//! line. Every error names the file, the line and the column.

use std::path::Path;

use crate::scene::{ParticleSpec, SceneError};

/// Reads the packing file of the scene's `[[particles]]` entry `set` and appends its balls
/// (material `material`, `velocity` added to every ball's own velocity) to `out`; returns
/// the file line of each appended ball.
pub fn read_csv(
    path: &Path,
    set: usize,
    material: usize,
    velocity: [f64; 3],
    out: &mut Vec<ParticleSpec>,
) -> Result<Vec<usize>, SceneError> {
    let err = |line: Option<usize>, message: String| SceneError {
        file: Some(path.to_path_buf()),
        line,
        field: format!("particles[{set}].file"),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(None, format!("cannot read the packing file: {e}")))?;
    parse_csv(&text, material, velocity, out).map_err(|(line, message)| err(Some(line), message))
}

/// Parses packing CSV text, returning the 1-based line of each ball; on error returns the
/// line and the message.
pub fn parse_csv(
    text: &str,
    material: usize,
    velocity: [f64; 3],
    out: &mut Vec<ParticleSpec>,
) -> Result<Vec<usize>, (usize, String)> {
    let mut ball_lines = Vec::new();
    const COLUMNS: [&str; 7] = ["x", "y", "z", "radius", "vx", "vy", "vz"];
    let header_line = first_content_line(text);
    for (k, line) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        let numbers = match numbers {
            Ok(n) => n,
            // Only the first line may be a header.
            Err(_) if k == header_line => continue,
            Err(_) => {
                let (col, bad) = fields.iter().enumerate().find(|(_, f)| f.parse::<f64>().is_err()).unwrap_or((0, &""));
                return Err((
                    line_no,
                    format!("column {} ({}): \"{bad}\" is not a number", col + 1, COLUMNS.get(col).unwrap_or(&"extra")),
                ));
            }
        };
        if numbers.len() != 4 && numbers.len() != 7 {
            return Err((line_no, format!("{} columns; expected 4 (x,y,z,radius) or 7 (x,y,z,radius,vx,vy,vz)", numbers.len())));
        }
        if let Some((col, v)) = numbers.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err((line_no, format!("column {} ({}): {v} is not finite", col + 1, COLUMNS[col])));
        }
        if numbers[3] <= 0.0 {
            return Err((line_no, format!("column 4 (radius): {} must be > 0 m", numbers[3])));
        }
        let own = if numbers.len() == 7 { [numbers[4], numbers[5], numbers[6]] } else { [0.0; 3] };
        out.push(ParticleSpec {
            material,
            radius: numbers[3],
            position: [numbers[0], numbers[1], numbers[2]],
            velocity: [own[0] + velocity[0], own[1] + velocity[1], own[2] + velocity[2]],
            angular_velocity: [0.0; 3],
        });
        ball_lines.push(line_no);
    }
    Ok(ball_lines)
}

/// Index of the first line that is neither blank nor a comment.
fn first_content_line(text: &str) -> usize {
    text.lines().position(|l| {
        let l = l.trim();
        !l.is_empty() && !l.starts_with('#')
    })
    .unwrap_or(0)
}

/// A deterministic generator for packings built in code (tests, benches, examples).
pub type Rng = rand_xoshiro::Xoshiro256PlusPlus;

/// A generator seeded with `seed`.
pub fn rng(seed: u64) -> Rng {
    use rand_core::SeedableRng;
    Rng::seed_from_u64(seed)
}

/// Uniform `f64` in `[0, 1)` from the top 53 bits of the next output.
pub fn uniform(rng: &mut Rng) -> f64 {
    use rand_core::Rng as _;
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Centres of `count` spheres of radius `radius` on a face-centred cubic lattice filling a
/// roughly cubic block from the origin, neighbours `2R(1 + gap)` apart, each centre moved
/// by a uniform random offset of at most `jitter·R` per axis, in random order.
///
/// The spheres do not overlap when `√3·jitter ≤ gap`: two neighbours approach each other
/// by at most `2√3·jitter·R`, and the gap between them is `2·gap·R`.
pub fn fcc_block(count: usize, radius: f64, gap: f64, jitter: f64, seed: u64) -> Vec<[f64; 3]> {
    let a = 2.0 * radius * (1.0 + gap) * std::f64::consts::SQRT_2; // cubic cell edge
    let cells = ((count as f64 / 4.0).cbrt().ceil() as usize).max(1);
    let basis = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let mut out = Vec::with_capacity(count);
    'fill: for k in 0..cells {
        for j in 0..cells {
            for i in 0..cells {
                for b in &basis {
                    if out.len() == count {
                        break 'fill;
                    }
                    out.push([(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a]);
                }
            }
        }
    }
    let mut g = rng(seed);
    for c in &mut out {
        for x in c.iter_mut() {
            *x += (2.0 * uniform(&mut g) - 1.0) * jitter * radius;
        }
    }
    // Fisher–Yates shuffle: storage order unrelated to position.
    for k in (1..out.len()).rev() {
        let j = (uniform(&mut g) * (k + 1) as f64) as usize;
        out.swap(k, j.min(k));
    }
    out
}
