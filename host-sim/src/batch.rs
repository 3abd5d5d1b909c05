//! Many seeds of one scenario, in parallel: per-seed rows (batch.csv) and the success rate of
//! every outcome with its 95 % Wilson confidence interval, and the mean of every metric
//! (batch.json).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use crate::output::OutputError;
use crate::scenario::Scenario;

use crate::link::{LinkError, LinkSpec};
use crate::sim::{Arith, RunOptions, Summary, run, run_on_link};

/// The most seeds one command runs (`batch`, `table`, `accuracy`): a million episodes is
/// hours of work on every core, and more is almost surely a typo; the per-seed results are
/// held in memory until they are written.
pub const MAX_SEEDS: u64 = 1_000_000;

/// Why a seed range `first..=last` is not one to run.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SeedRangeError {
    /// The last seed comes before the first.
    #[error("the last seed {last} comes before the first {first}")]
    Reversed {
        /// First seed.
        first: u64,
        /// Last seed.
        last: u64,
    },
    /// More than [`MAX_SEEDS`] seeds.
    #[error(
        "{first}..{last} is {count} seeds, more than the {max} a command runs at once (split the range)",
        max = MAX_SEEDS
    )]
    TooMany {
        /// First seed.
        first: u64,
        /// Last seed.
        last: u64,
        /// Seeds in the range (it can exceed `u64`: `0..u64::MAX`).
        count: u128,
    },
}

/// The number of seeds in `first..=last`, at most [`MAX_SEEDS`].
pub fn seed_count(first: u64, last: u64) -> Result<u64, SeedRangeError> {
    if last < first {
        return Err(SeedRangeError::Reversed { first, last });
    }
    let count = u128::from(last - first) + 1;
    if count > u128::from(MAX_SEEDS) {
        return Err(SeedRangeError::TooMany { first, last, count });
    }
    // At most MAX_SEEDS: fits.
    Ok(count as u64)
}

/// The success rate of one outcome.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Rate {
    /// Episodes in which it held.
    pub successes: usize,
    /// Episodes.
    pub runs: usize,
    /// successes / runs.
    pub rate: f64,
    /// Lower end of the 95 % Wilson interval.
    pub ci95_low: f64,
    /// Upper end of the 95 % Wilson interval.
    pub ci95_high: f64,
}

/// The 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * ((p * (1.0 - p) + z * z / (4.0 * n)) / n).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// What batch.json holds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BatchReport {
    /// Scenario name.
    pub scenario: String,
    /// Arithmetic.
    pub arith: String,
    /// First seed.
    pub seed_first: u64,
    /// Last seed.
    pub seed_last: u64,
    /// Success rate of every outcome.
    pub outcomes: BTreeMap<String, Rate>,
    /// Mean of every metric over the episodes that report it.
    pub metric_means: BTreeMap<String, f64>,
}

/// Runs seeds `first..=last` on `jobs` threads (0 = all cores), with a progress bar on
/// stderr when `progress`. With a `link` other than in-process, every episode runs its brain
/// behind it, checked by an in-process twin (fixed point only): one QEMU per worker at a
/// time, or, for a single device (`tcp:`, `serial:`), one episode after the other. At most
/// [`MAX_SEEDS`] seeds.
pub fn run_batch(
    s: &Scenario,
    first: u64,
    last: u64,
    arith: Arith,
    jobs: usize,
    progress: bool,
    link: &LinkSpec,
) -> Result<(Vec<Summary>, BatchReport), LinkError> {
    if *link != LinkSpec::InProcess && arith != Arith::Fixed {
        return Err(LinkError::Spec(
            "the firmware computes in fixed point: use --arith fixed with --link".into(),
        ));
    }
    seed_count(first, last).map_err(|e| LinkError::Spec(e.to_string()))?;
    let jobs = if link.parallel() { jobs } else { 1 };
    let seeds: Vec<u64> = (first..=last).collect();
    let bar = if progress {
        let b = ProgressBar::new(seeds.len() as u64);
        b.set_style(
            ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} seeds, {eta} left")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b.set_prefix(s.experiment.name());
        b
    } else {
        ProgressBar::hidden()
    };
    let work = || {
        seeds
            .par_iter()
            .map(|&seed| {
                let ep = match link {
                    LinkSpec::InProcess => run(
                        s,
                        RunOptions {
                            seed,
                            arith,
                            neurons: false,
                        },
                    ),
                    remote => run_on_link(s, seed, remote)?,
                };
                bar.inc(1);
                Ok(ep.summary)
            })
            .collect::<Result<Vec<_>, LinkError>>()
    };
    let summaries = if jobs == 0 {
        work()
    } else {
        match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
            Ok(pool) => pool.install(work),
            Err(_) => work(),
        }
    };
    bar.finish_and_clear();
    let summaries = summaries?;
    let report = report(s, first, last, arith, &summaries);
    Ok((summaries, report))
}

fn report(s: &Scenario, first: u64, last: u64, arith: Arith, runs: &[Summary]) -> BatchReport {
    let mut outcomes = BTreeMap::new();
    let mut sums: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for r in runs {
        for (name, &ok) in &r.outcomes {
            let e = outcomes.entry(name.clone()).or_insert((0usize, 0usize));
            e.0 += usize::from(ok);
            e.1 += 1;
        }
        for (name, &v) in &r.metrics {
            if v.is_finite() {
                let e = sums.entry(name.clone()).or_insert((0.0, 0));
                e.0 += v;
                e.1 += 1;
            }
        }
    }
    BatchReport {
        scenario: s.experiment.name().into(),
        arith: arith.name().into(),
        seed_first: first,
        seed_last: last,
        outcomes: outcomes
            .into_iter()
            .map(|(k, (succ, n))| {
                let (lo, hi) = wilson(succ, n);
                (
                    k,
                    Rate {
                        successes: succ,
                        runs: n,
                        rate: succ as f64 / n.max(1) as f64,
                        ci95_low: lo,
                        ci95_high: hi,
                    },
                )
            })
            .collect(),
        metric_means: sums
            .into_iter()
            .map(|(k, (sum, n))| (k, sum / n as f64))
            .collect(),
    }
}

/// Writes batch.csv and batch.json into `dir`.
pub fn write_batch(
    dir: &Path,
    scenario: &Scenario,
    runs: &[Summary],
    report: &BatchReport,
) -> Result<Vec<PathBuf>, OutputError> {
    let fail = |p: &Path, e: &dyn std::fmt::Display| OutputError {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    crate::output::create_output_dir(dir)?;
    let csv_path = dir.join("batch.csv");
    let outcome_names: Vec<String> = report.outcomes.keys().cloned().collect();
    let metric_names: Vec<String> = report.metric_means.keys().cloned().collect();
    let write_csv = || -> Result<(), Box<dyn std::error::Error>> {
        let mut w = csv::Writer::from_path(&csv_path)?;
        let mut header = vec!["seed".to_string(), "robot_steps".to_string()];
        header.extend(outcome_names.iter().cloned());
        header.extend(metric_names.iter().cloned());
        w.write_record(&header)?;
        for r in runs {
            let mut row = vec![r.seed.to_string(), r.robot_steps.to_string()];
            row.extend(
                outcome_names
                    .iter()
                    .map(|n| r.outcomes.get(n).map_or(String::new(), |b| b.to_string())),
            );
            row.extend(
                metric_names
                    .iter()
                    .map(|n| r.metrics.get(n).map_or(String::new(), |v| format!("{v}"))),
            );
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    };
    write_csv().map_err(|e| fail(&csv_path, &e))?;
    let json_path = dir.join("batch.json");
    let json = serde_json::to_string_pretty(report).map_err(|e| fail(&json_path, &e))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| fail(&json_path, &e))?;
    // What was run, so that the directory says it (with `--set`, not the scenario file).
    let config_path = dir.join("config.toml");
    let about = format!(
        "this batch: arithmetic = \"{}\", seeds {}..{} (`seed` is the first)",
        report.arith, report.seed_first, report.seed_last
    );
    let text = crate::output::resolved_config(scenario, report.seed_first, &about)
        .map_err(|e| fail(&config_path, &e))?;
    std::fs::write(&config_path, text).map_err(|e| fail(&config_path, &e))?;
    Ok(vec![csv_path, json_path, config_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_known_values() {
        // 95 of 100: [0.888, 0.978] (standard tables).
        let (lo, hi) = wilson(95, 100);
        assert!(
            (lo - 0.8882).abs() < 5e-4 && (hi - 0.9785).abs() < 5e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(100, 100);
        assert!((lo - 0.9630).abs() < 5e-4 && hi == 1.0);
        assert_eq!(wilson(0, 0), (0.0, 1.0));
    }

    #[test]
    fn seed_ranges_are_counted_and_bounded() {
        assert_eq!(seed_count(1, 100), Ok(100));
        assert_eq!(seed_count(5, 5), Ok(1));
        assert_eq!(seed_count(1, MAX_SEEDS), Ok(MAX_SEEDS));
        assert_eq!(
            seed_count(3, 2),
            Err(SeedRangeError::Reversed { first: 3, last: 2 })
        );
        let e = seed_count(0, u64::MAX).unwrap_err();
        assert_eq!(
            e,
            SeedRangeError::TooMany {
                first: 0,
                last: u64::MAX,
                count: u128::from(u64::MAX) + 1
            }
        );
        assert!(e.to_string().contains("1000000"), "{e}");
        assert!(seed_count(1, MAX_SEEDS + 1).is_err());
    }

    #[test]
    fn a_batch_over_too_many_seeds_fails_before_running() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/bsn.toml");
        let s = Scenario::load(&path).unwrap();
        let e = run_batch(
            &s,
            1,
            u64::MAX,
            Arith::Fixed,
            1,
            false,
            &LinkSpec::InProcess,
        )
        .unwrap_err();
        assert!(e.to_string().contains("more than the"), "{e}");
    }
}
