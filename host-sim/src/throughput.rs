//! Robot steps per second through each link: the same scenario and seeds, episode after
//! episode on one thread, timed on the wall clock. The time to open a link (start QEMU, the
//! handshake) is measured apart from the episodes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::figures::{Bars, write_bars};
use crate::link::{LinkError, LinkSpec};
use crate::output::OutputError;
use crate::scenario::Scenario;
use crate::sim::{Arith, RunOptions, checked_preset, run, run_linked};

/// What one link achieved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Throughput {
    /// The `--link` it was.
    pub link: String,
    /// Episodes run.
    pub episodes: u64,
    /// Robot steps in all.
    pub robot_steps: u64,
    /// Wall time of the episodes, in seconds (opening the links excluded).
    pub seconds: f64,
    /// Robot steps per second.
    pub steps_per_s: f64,
    /// Mean time to open the link (QEMU start and handshake), in seconds; 0 in-process.
    pub open_s: f64,
}

/// The spelling of `spec` on the command line.
pub fn link_name(spec: &LinkSpec) -> String {
    match spec {
        LinkSpec::InProcess => "inproc".into(),
        LinkSpec::Qemu(_) => "qemu".into(),
        LinkSpec::QemuStm32f405(_) => "qemu-stm32f405".into(),
        LinkSpec::Tcp(a) => format!("tcp:{a}"),
        LinkSpec::Serial { path, baud } => format!("serial:{path}@{baud}"),
    }
}

/// Runs seeds `first..first + episodes` of `s` through `spec`, one after the other (an error
/// when the last seed would pass `u64::MAX`).
pub fn measure(
    s: &Scenario,
    spec: &LinkSpec,
    first: u64,
    episodes: u64,
) -> Result<Throughput, LinkError> {
    let mut steps = 0u64;
    let mut seconds = 0.0;
    let mut open = 0.0;
    let end = first.checked_add(episodes).ok_or_else(|| {
        LinkError::Spec(format!(
            "{episodes} episodes from seed {first} run past the last seed {}",
            u64::MAX
        ))
    })?;
    for seed in first..end {
        let ep = if *spec == LinkSpec::InProcess {
            let t = Instant::now();
            let opts = RunOptions {
                seed,
                arith: Arith::Fixed,
                neurons: false,
            };
            let ep = run(s, opts);
            seconds += t.elapsed().as_secs_f64();
            ep
        } else {
            let t = Instant::now();
            let mut link = spec
                .open(checked_preset(s)?, seed)?
                .ok_or_else(|| LinkError::Spec("no link to open".into()))?;
            open += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let ep = run_linked(s, seed, link.as_mut())?;
            seconds += t.elapsed().as_secs_f64();
            ep
        };
        steps += u64::from(ep.summary.robot_steps);
    }
    Ok(Throughput {
        link: link_name(spec),
        episodes,
        robot_steps: steps,
        seconds,
        steps_per_s: if seconds > 0.0 {
            steps as f64 / seconds
        } else {
            0.0
        },
        open_s: if episodes > 0 {
            open / episodes as f64
        } else {
            0.0
        },
    })
}

/// Writes `throughput.csv`, `throughput.json` and the figure `throughput.{svg,png}` into
/// `dir`; returns the files.
pub fn write_throughput(
    dir: &Path,
    scenario: &str,
    rows: &[Throughput],
) -> Result<Vec<PathBuf>, OutputError> {
    let fail = |p: &Path, e: &dyn std::fmt::Display| OutputError {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    crate::output::create_output_dir(dir)?;
    let csv_path = dir.join("throughput.csv");
    let write_csv = || -> Result<(), Box<dyn std::error::Error>> {
        let mut w = csv::Writer::from_path(&csv_path)?;
        for r in rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    };
    write_csv().map_err(|e| fail(&csv_path, &e))?;
    let json_path = dir.join("throughput.json");
    let json = serde_json::to_string_pretty(rows).map_err(|e| fail(&json_path, &e))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| fail(&json_path, &e))?;
    let episodes = rows.first().map_or(0, |r| r.episodes);
    let bars = Bars {
        title: format!("Robot steps per second, {scenario} scenario"),
        subtitle: format!(
            "{episodes} episodes per link, one after the other on one thread (opening a link not counted)"
        ),
        x_label: "robot steps per second (log scale)".into(),
        rows: rows
            .iter()
            .map(|r| {
                (
                    r.link.clone(),
                    r.steps_per_s,
                    format!(
                        "{:.0} steps/s ({:.2} ms per step)",
                        r.steps_per_s,
                        1000.0 / r.steps_per_s.max(f64::MIN_POSITIVE)
                    ),
                )
            })
            .collect(),
        log: true,
        limit: None,
    };
    let figures = write_bars(&bars, dir, "throughput").map_err(|e| OutputError {
        path: dir.join("throughput.png"),
        message: e.to_string(),
    })?;
    let mut files = vec![csv_path, json_path];
    files.extend(figures);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_process_throughput_counts_every_step_and_draws_the_figure() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/bsn.toml");
        let s = Scenario::load(&path).unwrap();
        let r = measure(&s, &LinkSpec::InProcess, 1, 2).unwrap();
        let steps: u64 = (1..=2)
            .map(|seed| {
                let opts = RunOptions {
                    seed,
                    arith: Arith::Fixed,
                    neurons: false,
                };
                u64::from(run(&s, opts).summary.robot_steps)
            })
            .sum();
        assert_eq!(r.robot_steps, steps);
        assert!(r.seconds > 0.0 && r.steps_per_s > 0.0);
        let dir = std::env::temp_dir().join(format!("flybrain-tp-{}", std::process::id()));
        let files = write_throughput(&dir, "bsn", &[r]).unwrap();
        assert_eq!(files.len(), 4);
        let svg = std::fs::read_to_string(dir.join("throughput.svg")).unwrap();
        assert!(svg.contains("inproc") && svg.contains("steps/s"));
        let csv = std::fs::read_to_string(dir.join("throughput.csv")).unwrap();
        assert!(csv.starts_with("link,episodes,robot_steps,seconds,steps_per_s,open_s"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
