//! Running LIGGGHTS, and the wall-clock and CPU seconds of the processes of both codes.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use granula::internals::stl;

use super::files;
use crate::error::{io_err, PeerError};

/// CPU seconds (user + system) of this process's waited-for children, from fields 16 and 17
/// of `/proc/self/stat` in clock ticks of 1/100 s (Linux's `USER_HZ`); `None` off Linux.
pub fn children_cpu_seconds() -> Option<f64> {
    stat_children_cpu_seconds(&std::fs::read_to_string("/proc/self/stat").ok()?)
}

/// The children's CPU seconds (`cutime + cstime`) in the text of a `/proc/PID/stat` file.
pub fn stat_children_cpu_seconds(stat: &str) -> Option<f64> {
    // Fields after the command name, which is in parentheses and may contain spaces.
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // `rest` starts at field 3 (state); cutime is field 16, cstime 17.
    let cutime: f64 = f.get(16 - 3)?.parse().ok()?;
    let cstime: f64 = f.get(17 - 3)?.parse().ok()?;
    Some((cutime + cstime) / 100.0)
}

/// Wall-clock and CPU seconds of a LIGGGHTS process.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ProcessTime {
    /// Wall clock, s.
    pub wall: f64,
    /// User + system CPU, s (NaN if unknown).
    pub cpu: f64,
}

/// Runs `liggghts -in in.impact -log log.liggghts` in the case directory as one process
/// (serial, one core; `OMP_NUM_THREADS=1`), its screen output into `screen.txt`; returns
/// the wall-clock and CPU seconds of the process (also written to `process_seconds.txt`).
pub fn run(binary: &Path, dir: &Path) -> Result<ProcessTime, PeerError> {
    let screen_path = dir.join(files::SCREEN);
    let screen = std::fs::File::create(&screen_path).map_err(io_err(&screen_path))?;
    let screen_err = screen.try_clone().map_err(io_err(&screen_path))?;
    let _ = std::fs::remove_file(dir.join(files::LOG));
    let _ = std::fs::remove_file(dir.join(files::FORCES));
    let cpu_before = children_cpu_seconds();
    let start = Instant::now();
    let status = Command::new(binary)
        .args(["-in", files::DECK, "-log", files::LOG])
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .stdin(std::process::Stdio::null())
        .stdout(screen)
        .stderr(screen_err)
        .status()
        .map_err(|e| PeerError::Run(format!("cannot start {}: {e} (install it with `apt-get install -y liggghts`)", binary.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    let cpu = match (cpu_before, children_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    if !status.success() {
        let tail = std::fs::read_to_string(&screen_path).unwrap_or_default();
        let tail: Vec<&str> = tail.lines().rev().take(15).collect::<Vec<_>>().into_iter().rev().collect();
        return Err(PeerError::Run(format!(
            "{} exited with {status} in {}; last lines of {}:\n{}",
            binary.display(),
            dir.display(),
            screen_path.display(),
            tail.join("\n")
        )));
    }
    let p = dir.join(files::PROCESS_TIME);
    stl::write_atomic(&p, |w| writeln!(w, "{seconds} {cpu}"))?;
    Ok(ProcessTime { wall: seconds, cpu })
}

/// Parses `process_stat.txt` as `run.sh` writes it next to granula's outputs: a line
/// `start end` (epoch seconds around the `granula impact` process), then `/proc/PID/stat` of
/// the shell that waited for it (its children's CPU time is granula's). A file without the
/// first line gives a NaN wall time.
pub fn parse_process_stat(text: &str) -> Option<ProcessTime> {
    let mut lines = text.lines();
    let first = lines.next()?;
    let times: Vec<f64> = first.split_whitespace().map(|x| x.parse::<f64>()).collect::<Result<_, _>>().unwrap_or_default();
    if times.len() == 2 {
        let cpu = stat_children_cpu_seconds(lines.next()?)?;
        Some(ProcessTime { wall: times[1] - times[0], cpu })
    } else {
        Some(ProcessTime { wall: f64::NAN, cpu: stat_children_cpu_seconds(first)? })
    }
}
