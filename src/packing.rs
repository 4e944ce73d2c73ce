//! Packing files: CSV with one ball per line, `x,y,z,radius[,vx,vy,vz]` in SI units.
//!
//! A first line that does not parse as numbers is taken as a header; `#` starts a comment
//! line. Every error names the file, the line and the column.

use std::path::Path;

use crate::scene::{ParticleSpec, SceneError};

/// Reads a packing file and appends its balls (material `material`, `velocity` added to
/// every ball's own velocity) to `out`.
pub fn read_csv(path: &Path, material: usize, velocity: [f64; 3], out: &mut Vec<ParticleSpec>) -> Result<(), SceneError> {
    let err = |line: Option<usize>, message: String| SceneError {
        file: Some(path.to_path_buf()),
        line,
        field: "particles.file".into(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(None, format!("cannot read the packing file: {e}")))?;
    parse_csv(&text, material, velocity, out).map_err(|(line, message)| err(Some(line), message))
}

/// Parses packing CSV text; on error returns the 1-based line and the message.
pub fn parse_csv(
    text: &str,
    material: usize,
    velocity: [f64; 3],
    out: &mut Vec<ParticleSpec>,
) -> Result<(), (usize, String)> {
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
    }
    Ok(())
}

/// Index of the first line that is neither blank nor a comment.
fn first_content_line(text: &str) -> usize {
    text.lines().position(|l| {
        let l = l.trim();
        !l.is_empty() && !l.starts_with('#')
    })
    .unwrap_or(0)
}
