//! `host-sim`: run the paper's experiments on a simulated P3-AT with the brain in-process.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` that stops quietly when stdout is closed (`host-sim list | head`) instead of
/// panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
use host_sim::batch::{run_batch, write_batch};
use host_sim::output::write_run;
use host_sim::scenario::Scenario;
use host_sim::sim::{Arith, RunOptions, run};

/// Software-in-the-loop simulator of the Pioneer P3-AT driven by the flybrain insect brain.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one episode and write its traces, summary and figures.
    Run {
        /// The scenario file (see `host-sim list`).
        scenario: PathBuf,
        /// Output directory (created).
        #[arg(long)]
        out: PathBuf,
        /// Seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        /// The brain's arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// Do not record every network step (no neurons.csv, no potential figures).
        #[arg(long)]
        no_neurons: bool,
        /// Where the brain runs: `inproc` (this process), or `qemu[:ELF]` (the firmware under
        /// QEMU, default image firmware/target/thumbv7m-none-eabi/release/flybrain-firmware;
        /// an in-process twin checks every robot step's state digest). With qemu the
        /// firmware's log goes to OUT/firmware.defmt (raw) and OUT/firmware.log (decoded).
        #[arg(long, default_value = "inproc", value_parser = parse_link)]
        link: LinkChoice,
    },
    /// Run many seeds in parallel and write success rates and means.
    Batch {
        /// The scenario file.
        scenario: PathBuf,
        /// Seeds, inclusive: A..B.
        #[arg(long, value_parser = parse_seeds)]
        seeds: (u64, u64),
        /// Output directory (created).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// The brain's arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// Where the brain runs: `inproc`, or `qemu[:ELF]` (the firmware under QEMU).
        #[arg(long, default_value = "inproc", value_parser = parse_link)]
        link: LinkChoice,
    },
    /// Run every scenario of a directory over many seeds and print the success rates as a
    /// Markdown table (the README's table).
    Table {
        /// Seeds, inclusive: A..B.
        #[arg(long, value_parser = parse_seeds, default_value = "1..100")]
        seeds: (u64, u64),
        /// The scenarios directory.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
        /// The brain's arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
    },
    /// List the scenarios and what each reproduces.
    List {
        /// The scenarios directory.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
    },
    /// Decode a raw firmware log (QEMU's stdout: defmt over semihosting) with the image that
    /// wrote it, and print it.
    FirmwareLog {
        /// The raw log (e.g. OUT/firmware.defmt of a `run --link qemu`).
        raw: PathBuf,
        /// The firmware image that wrote it (default: the `cargo xtask firmware` image).
        #[arg(long)]
        elf: Option<PathBuf>,
    },
}

#[derive(Clone, Debug)]
enum LinkChoice {
    InProcess,
    Qemu(PathBuf),
}

fn parse_link(s: &str) -> Result<LinkChoice, String> {
    match s {
        "inproc" => Ok(LinkChoice::InProcess),
        "qemu" => Ok(LinkChoice::Qemu(host_sim::link::default_image())),
        _ => match s.strip_prefix("qemu:") {
            Some(p) if !p.is_empty() => Ok(LinkChoice::Qemu(PathBuf::from(p))),
            _ => Err(format!("a link is inproc, qemu or qemu:ELF, not {s:?}")),
        },
    }
}

fn parse_seeds(s: &str) -> Result<(u64, u64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("seeds are written A..B (inclusive), not {s:?}"))?;
    let a: u64 = a
        .trim()
        .parse()
        .map_err(|_| format!("{a:?} is not a seed"))?;
    let b: u64 = b
        .trim()
        .parse()
        .map_err(|_| format!("{b:?} is not a seed"))?;
    if b < a {
        return Err(format!("the last seed {b} comes before the first {a}"));
    }
    Ok((a, b))
}

fn main() -> ExitCode {
    match dispatch(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-sim: {e}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
        Command::Run {
            scenario,
            out,
            seed,
            arith,
            no_neurons,
            link,
        } => {
            let s = Scenario::load(&scenario)?;
            let mut opts = RunOptions {
                seed: seed.unwrap_or(s.seed),
                arith,
                neurons: !no_neurons && s.figures.neurons,
            };
            // With the firmware: its raw defmt log, decoded with the image after the run.
            let mut firmware_log = None;
            let ep = match link {
                LinkChoice::InProcess => run(&s, opts),
                LinkChoice::Qemu(image) => {
                    if arith != Arith::Fixed {
                        return Err("the firmware computes in fixed point: --arith fixed".into());
                    }
                    opts.neurons = false;
                    std::fs::create_dir_all(&out)?;
                    let raw = out.join("firmware.defmt");
                    let ep =
                        host_sim::sim::run_on_firmware_logged(&s, opts.seed, &image, Some(&raw))?;
                    firmware_log = Some((image, raw));
                    ep
                }
            };
            let mut files = write_run(&out, &s, &opts, &ep)?;
            if let Some((image, raw)) = firmware_log {
                // The episode is written; a log that does not decode is only reported.
                let path = out.join("firmware.log");
                match host_sim::firmware_log::decode_files(&image, &raw) {
                    Ok(log) => {
                        std::fs::write(&path, log.text())?;
                        files.push(raw);
                        files.push(path);
                        if log.malformed > 0 {
                            say!("firmware log: {} malformed frames skipped", log.malformed);
                        }
                    }
                    Err(e) => eprintln!("host-sim: firmware log not decoded: {e}"),
                }
            }
            say!(
                "{} (seed {}, {}): {} robot steps",
                ep.summary.scenario,
                opts.seed,
                ep.summary.arith,
                ep.summary.robot_steps
            );
            for (name, ok) in &ep.summary.outcomes {
                say!("  {:<28} {}", name, if *ok { "yes" } else { "NO" });
            }
            for (name, v) in &ep.summary.metrics {
                say!("  {name:<28} {v:.3}");
            }
            say!("wrote {} files to {}", files.len(), out.display());
            Ok(())
        }
        Command::Batch {
            scenario,
            seeds,
            out,
            jobs,
            arith,
            link,
        } => {
            let s = Scenario::load(&scenario)?;
            let image = match &link {
                LinkChoice::InProcess => None,
                LinkChoice::Qemu(image) if arith == Arith::Fixed => Some(image.as_path()),
                LinkChoice::Qemu(_) => {
                    return Err("the firmware computes in fixed point: --arith fixed".into());
                }
            };
            let (runs, report) = run_batch(&s, seeds.0, seeds.1, arith, jobs, true, image)?;
            write_batch(&out, &runs, &report)?;
            say!(
                "{} ({}), seeds {}..{}:",
                report.scenario,
                report.arith,
                seeds.0,
                seeds.1
            );
            for (name, r) in &report.outcomes {
                say!(
                    "  {:<28} {:>3}/{:<3} = {:5.1} %  (95 % CI {:.1}–{:.1} %)",
                    name,
                    r.successes,
                    r.runs,
                    100.0 * r.rate,
                    100.0 * r.ci95_low,
                    100.0 * r.ci95_high
                );
            }
            say!("wrote batch.csv and batch.json to {}", out.display());
            Ok(())
        }
        Command::Table {
            seeds,
            dir,
            arith,
            jobs,
        } => {
            say!("| scenario | outcome | successes | rate | 95 % CI |\n|---|---|---|---|---|");
            for path in scenario_files(&dir)? {
                let s = Scenario::load(&path)?;
                let (_, report) = run_batch(&s, seeds.0, seeds.1, arith, jobs, false, None)?;
                for (name, r) in &report.outcomes {
                    say!(
                        "| {} | `{}` | {}/{} | {:.0} % | {:.0}–{:.0} % |",
                        report.scenario,
                        name,
                        r.successes,
                        r.runs,
                        100.0 * r.rate,
                        100.0 * r.ci95_low,
                        100.0 * r.ci95_high
                    );
                }
            }
            Ok(())
        }
        Command::List { dir } => list(&dir),
        Command::FirmwareLog { raw, elf } => {
            let elf = elf.unwrap_or_else(host_sim::link::default_image);
            let log = host_sim::firmware_log::decode_files(&elf, &raw)?;
            for line in &log.lines {
                say!("{line}");
            }
            if log.malformed > 0 {
                eprintln!("host-sim: {} malformed frames skipped", log.malformed);
            }
            Ok(())
        }
    }
}

fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    entries.sort();
    if entries.is_empty() {
        return Err(format!("{}: no scenario files (*.toml)", dir.display()).into());
    }
    Ok(entries)
}

fn list(dir: &Path) -> Result<(), Box<dyn std::error::Error>> {
    for p in scenario_files(dir)? {
        match Scenario::load(&p) {
            Ok(s) => say!("{:<32} {}", p.display(), s.reproduces),
            Err(e) => say!("{:<32} (invalid: {e})", p.display()),
        }
    }
    Ok(())
}
