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
use host_sim::arcos_client::{ArcosOptions, ArcosRobot, RobotSpec};
use host_sim::batch::{MAX_SEEDS, run_batch, write_batch};
use host_sim::link::{LinkError, LinkSpec};
use host_sim::neuron_trace::{MAX_H, MAX_STEPS};
use host_sim::output::{OutputError, create_output_dir, stale_outputs, write_run};
use host_sim::scenario::{Scenario, Setting};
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
        #[command(flatten)]
        set: Settings,
        /// Output directory (created).
        #[arg(long)]
        out: PathBuf,
        /// Seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        /// The brain's arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// Do not record every network step (no neurons.csv, no potential figures). Implied by
        /// any `--link` but `inproc`.
        #[arg(long)]
        no_neurons: bool,
        /// Where the brain runs: `inproc` (this process); `qemu[:ELF]` (the firmware under
        /// QEMU, default image firmware/target/thumbv7m-none-eabi/release/flybrain-firmware);
        /// `qemu-stm32f405[:ELF]` (the STM32F405 image under QEMU's netduinoplus2, default
        /// firmware/target/thumbv7em-none-eabihf/release/flybrain-firmware);
        /// `tcp:HOST:PORT` (a core on a TCP port, e.g. QEMU started with
        /// `-serial tcp::4444,server=on,nodelay=on`); `serial:PATH[@BAUD]` (a board on a
        /// serial port, 115200 baud by default). With a link, an in-process twin checks every
        /// robot step's state digest. With qemu the firmware's log goes to OUT/firmware.defmt
        /// (raw) and OUT/firmware.log (decoded). With any link but `inproc` the brain is not in
        /// this process, so its network steps are not recorded: no neurons.csv and no neuron
        /// figures (mb_potentials, bsn).
        #[arg(long, default_value = "inproc", value_parser = parse_link)]
        link: LinkSpec,
        /// The robot: `sim` (the internal P3-AT model); `arcos:tcp:HOST:PORT` (an ARCOS server:
        /// MobileSim or AMRISim on port 8101, `host-sim serve`); `arcos:serial:PATH[@BAUD]` (a
        /// P3-AT on a serial port, 9600 baud by default). An ARCOS robot must start at the
        /// scenario's home; odor, punishment, reward and vision are computed here from the
        /// pose it reports.
        #[arg(long, default_value = "sim", value_parser = parse_robot)]
        robot: RobotSpec,
        /// Robot seconds per wall-clock second of a time-scaled ARCOS server (its own
        /// `--time-scale`); 1 for MobileSim and real robots.
        #[arg(long, default_value_t = 1.0, value_parser = parse_time_scale)]
        time_scale: f64,
    },
    /// Serve the scenario's P3-AT over ARCOS, the Pioneer's own protocol, as MobileSim does:
    /// any ARIA program (or `run --robot arcos:tcp:…`) can connect and drive it. One client at
    /// a time, a fresh robot for each.
    Serve {
        /// The scenario file: arena, objects, robot.
        scenario: PathBuf,
        #[command(flatten)]
        set: Settings,
        /// Address to listen on (port 0: any free port, printed).
        #[arg(long, default_value = "127.0.0.1:8101")]
        arcos: String,
        /// Simulated seconds per wall-clock second (SIPs every 100 ms / X, physics in step).
        #[arg(long, default_value_t = 1.0, value_parser = parse_time_scale)]
        time_scale: f64,
        /// Seed of each session's world (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        /// Exit after this many sessions (default: serve until killed).
        #[arg(long)]
        sessions: Option<usize>,
    },
    /// Run many seeds in parallel and write success rates and means.
    Batch {
        /// The scenario file.
        scenario: PathBuf,
        #[command(flatten)]
        set: Settings,
        /// Seeds, inclusive: A..B (at most 1000000).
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
        /// Where the brain runs: `inproc`, `qemu[:ELF]`, `qemu-stm32f405[:ELF]`, `tcp:HOST:PORT` or
        /// `serial:PATH[@BAUD]` (see `run --help`). QEMU runs one emulator per worker; a TCP
        /// or serial core runs the seeds one after the other.
        #[arg(long, default_value = "inproc", value_parser = parse_link)]
        link: LinkSpec,
    },
    /// Run every scenario of a directory over many seeds and print the success rates as a
    /// Markdown table (the README's table).
    Table {
        /// Seeds, inclusive: A..B (at most 1000000).
        #[arg(long, value_parser = parse_seeds, default_value = "1..100")]
        seeds: (u64, u64),
        /// The scenarios directory.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
        #[command(flatten)]
        set: Settings,
        /// The brain's arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
    },
    /// Compare fixed point with f64 on every scenario: spikes within ±1 network step, plastic
    /// weights, EB estimate, behavior (lockstep on the same sensor frames) and outcomes
    /// (each arithmetic's own episode); beside it f32 vs f64, and f64 at h/16 (the
    /// equations) vs f64 and vs fixed point at h.
    Accuracy {
        /// Seeds, inclusive: A..B (at most 1000000).
        #[arg(long, value_parser = parse_seeds, default_value = "1..20")]
        seeds: (u64, u64),
        /// The scenarios directory.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
        #[command(flatten)]
        set: Settings,
        /// Run every scenario for this many robot steps instead of its own count (the episode
        /// still ends when the robot is home and has reported); at least 1.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        robot_steps: Option<u32>,
        /// Output directory (created): accuracy.csv, accuracy.json, accuracy.md.
        #[arg(long)]
        out: PathBuf,
    },
    /// Trace one Izhikevich neuron under a current protocol (v, u and spikes per network
    /// step), to compare the core with an independent simulator.
    Neuron {
        /// `constant:I`, `ramp[:SLOPE[:START]]` (Izhikevich's class-1 ramp: 0.075 per time
        /// unit from t = 30) or `steps:I1@S1,I2@S2,...` (current I1 from network step S1 on).
        /// With `--arith fixed` the current must stay within ±32767 (16.16 fixed point).
        #[arg(long)]
        current: host_sim::neuron_trace::Protocol,
        /// Network steps, 1 to 1000000.
        #[arg(long, default_value_t = 2000,
              value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_STEPS)))]
        steps: u32,
        /// Integration step, in Izhikevich's time units (default: the model's 0.5); more than
        /// 0 and at most 10, where forward Euler is far past giving meaningful spike times.
        #[arg(long, value_parser = parse_h)]
        h: Option<f64>,
        /// Euler sub-steps per network step, at least 1.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
        substeps: u16,
        /// The neuron: `class1` (MODEL.md §2: 0.04v² + 5v + 140) or `variant`
        /// (Izhikevich's 2004 class-1 code: 0.04v² + 4.1v + 108).
        #[arg(long, value_enum, default_value = "class1")]
        form: NeuronForm,
        /// The arithmetic.
        #[arg(long, value_enum, default_value = "fixed")]
        arith: Arith,
        /// The CSV file to write (step,t,i,v,u,spiked).
        #[arg(long)]
        out: PathBuf,
    },
    /// Time episodes through each link (robot steps per second) and draw the comparison.
    Throughput {
        /// The scenario file.
        scenario: PathBuf,
        #[command(flatten)]
        set: Settings,
        /// Links to compare (repeat the option), as for `run --link`.
        #[arg(long = "link", value_parser = parse_link, default_values = ["inproc", "qemu"])]
        links: Vec<LinkSpec>,
        /// Episodes per link (seeds 1..=N), run one after the other; 1 to 1000000.
        #[arg(long, default_value_t = 10,
              value_parser = clap::value_parser!(u64).range(1..=MAX_SEEDS))]
        episodes: u64,
        /// Output directory (created): throughput.csv, throughput.json, throughput.{svg,png}.
        #[arg(long)]
        out: PathBuf,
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

/// `--set FIELD=VALUE`, on every command that reads scenario files.
#[derive(clap::Args)]
struct Settings {
    /// Replace a field of the scenario file: FIELD=VALUE, FIELD its dotted path in the file
    /// (`brain.mb.stdp.a_plus=1.0`, `robot.battery_per_step=0.001`, `objects.0.x_m=12`),
    /// VALUE a TOML value; repeat for more. With a directory of scenarios, every one gets it;
    /// a run's or a batch's config.toml lists the values used.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    set: Vec<Setting>,
}

/// The neuron forms of `host-sim neuron`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum NeuronForm {
    /// MODEL.md §2.
    Class1,
    /// Izhikevich's own class-1 code.
    Variant,
}

fn parse_link(s: &str) -> Result<LinkSpec, String> {
    s.parse()
}

fn parse_robot(s: &str) -> Result<RobotSpec, String> {
    s.parse()
}

fn parse_time_scale(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

/// `--seeds A..B`: inclusive, at most [`MAX_SEEDS`] of them.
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
    host_sim::batch::seed_count(a, b).map_err(|e| e.to_string())?;
    Ok((a, b))
}

/// `neuron --h`: a step in (0, [`MAX_H`]].
fn parse_h(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(h) if h.is_finite() && h > 0.0 && h <= MAX_H => Ok(h),
        _ => Err(format!(
            "{s:?} is not an integration step: more than 0 and at most {MAX_H} time units (the model's is 0.5)"
        )),
    }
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
            set,
            out,
            seed,
            arith,
            no_neurons,
            link,
            robot,
            time_scale,
        } => {
            let s = Scenario::load_with(&scenario, &set.set)?;
            let opts = RunOptions {
                seed: seed.unwrap_or(s.seed),
                arith,
                neurons: !no_neurons && s.figures.neurons,
            };
            if link != LinkSpec::InProcess && arith != Arith::Fixed {
                return Err("the firmware computes in fixed point: --arith fixed".into());
            }
            // Everything that can be checked before the episode, before the directory exists.
            check_link(&link, &s)?;
            if link != LinkSpec::InProcess && opts.neurons {
                eprintln!(
                    "host-sim: note: with --link {} the brain is not in this process: no neurons.csv and no neuron figures (mb_potentials, bsn)",
                    host_sim::throughput::link_name(&link)
                );
            }
            let dir = OutDir::create(&out)?;
            let (files, written) = run_episode(&s, opts, &link, &robot, time_scale, &out)
                .inspect_err(|_| dir.discard())?;
            dir.warn_stale(&written);
            say!("wrote {} files to {}", files.len(), out.display());
            Ok(())
        }
        Command::Batch {
            scenario,
            set,
            seeds,
            out,
            jobs,
            arith,
            link,
        } => {
            let s = Scenario::load_with(&scenario, &set.set)?;
            check_link(&link, &s)?;
            let dir = OutDir::create(&out)?;
            let batch = || -> Result<_, Box<dyn std::error::Error>> {
                let (runs, report) = run_batch(&s, seeds.0, seeds.1, arith, jobs, true, &link)?;
                let files = write_batch(&out, &s, &runs, &report)?;
                Ok((report, files))
            };
            let (report, files) = batch().inspect_err(|_| dir.discard())?;
            dir.warn_stale(&files);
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
            say!(
                "wrote batch.csv, batch.json and config.toml to {}",
                out.display()
            );
            Ok(())
        }
        Command::Accuracy {
            seeds,
            dir,
            set,
            robot_steps,
            out,
        } => {
            use host_sim::accuracy::{self, Comparison};
            // Every scenario read and the output directory made before the long work.
            let scenarios = scenario_files(&dir)?
                .iter()
                .map(|path| Scenario::load_with(path, &set.set))
                .collect::<Result<Vec<_>, _>>()?;
            let out_dir = OutDir::create(&out)?;
            let mut all = Vec::new();
            let mut sections: Vec<(Comparison, Vec<accuracy::ScenarioAccuracy>)> =
                Comparison::ALL.iter().map(|&c| (c, Vec::new())).collect();
            for mut s in scenarios {
                if let Some(n) = robot_steps {
                    s.robot_steps = n;
                }
                for (c, rows) in &mut sections {
                    let seeds = accuracy::compare_seeds(&s, seeds.0, seeds.1, *c)
                        .inspect_err(|_| out_dir.discard())?;
                    rows.push(accuracy::aggregate(&seeds));
                    if *c == Comparison::FixedVsF64 {
                        all.extend(seeds);
                    }
                }
            }
            for (c, rows) in &sections {
                say!("{}:\n{}", c.title(), accuracy::table(rows));
                if *c == Comparison::FixedVsF64 {
                    say!(
                        "{}:\n{}",
                        accuracy::GOALS_TITLE,
                        accuracy::goals(rows, &all)
                    );
                }
            }
            let files = accuracy::write_accuracy(&out, &all, &sections)?;
            out_dir.warn_stale(&files);
            say!("wrote {} files to {}", files.len(), out.display());
            Ok(())
        }
        Command::Neuron {
            current,
            steps,
            h,
            substeps,
            form,
            arith,
            out,
        } => {
            let mut cfg = match form {
                NeuronForm::Class1 => brain_core::NeuronConfig::CLASS_1,
                NeuronForm::Variant => brain_core::NeuronConfig::CLASS_1_VARIANT,
            };
            if let Some(h) = h {
                cfg.h = h;
            }
            cfg.substeps = substeps;
            host_sim::neuron_trace::check_currents(&current, steps, cfg.h, arith)
                .map_err(|e| format!("--current: {e}"))?;
            let trace = host_sim::neuron_trace::trace(&cfg, &current, steps, arith);
            host_sim::neuron_trace::write_trace(&out, &trace)?;
            let spikes = trace.iter().filter(|s| s.spiked).count();
            say!(
                "{steps} network steps (h = {}, {} sub-steps, rheobase {:.2}), {}: {spikes} spikes; wrote {}",
                cfg.h,
                cfg.substeps,
                cfg.rheobase(),
                arith.name(),
                out.display()
            );
            Ok(())
        }
        Command::Throughput {
            scenario,
            set,
            links,
            episodes,
            out,
        } => {
            let s = Scenario::load_with(&scenario, &set.set)?;
            for spec in &links {
                check_link(spec, &s)?;
            }
            let dir = OutDir::create(&out)?;
            let mut rows = Vec::new();
            for spec in &links {
                let r = host_sim::throughput::measure(&s, spec, 1, episodes)
                    .inspect_err(|_| dir.discard())?;
                say!(
                    "  {:<28} {:>5} robot steps in {:7.3} s = {:>9.0} steps/s (open {:.3} s)",
                    r.link,
                    r.robot_steps,
                    r.seconds,
                    r.steps_per_s,
                    r.open_s
                );
                rows.push(r);
            }
            let files = host_sim::throughput::write_throughput(&out, s.experiment.name(), &rows)?;
            dir.warn_stale(&files);
            say!("wrote {} files to {}", files.len(), out.display());
            Ok(())
        }
        Command::Table {
            seeds,
            dir,
            set,
            arith,
            jobs,
        } => {
            // The whole table first: nothing is printed unless every scenario ran.
            let mut table = String::from(
                "| scenario | outcome | successes | rate | 95 % CI |\n|---|---|---|---|---|",
            );
            for path in scenario_files(&dir)? {
                let s = Scenario::load_with(&path, &set.set)?;
                let (_, report) = run_batch(
                    &s,
                    seeds.0,
                    seeds.1,
                    arith,
                    jobs,
                    false,
                    &LinkSpec::InProcess,
                )?;
                for (name, r) in &report.outcomes {
                    table += &format!(
                        "\n| {} | `{}` | {}/{} | {:.0} % | {:.0}–{:.0} % |",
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
            say!("{table}");
            if !set.set.is_empty() {
                // The table is not that of the scenario files: say what was changed.
                let given: Vec<String> = set.set.iter().map(|s| format!("`--set {s}`")).collect();
                say!("\nEvery scenario with {}.", given.join(", "));
            }
            Ok(())
        }
        Command::List { dir } => list(&dir),
        Command::FirmwareLog { raw, elf } => {
            let elf = firmware_elf(elf, host_sim::link::default_image())?;
            let log = host_sim::firmware_log::decode_files(&elf, &raw)?;
            for line in &log.lines {
                say!("{line}");
            }
            if log.malformed > 0 {
                eprintln!("host-sim: {} malformed frames skipped", log.malformed);
            }
            Ok(())
        }
        Command::Serve {
            scenario,
            set,
            arcos,
            time_scale,
            seed,
            sessions,
        } => serve(&scenario, &set.set, &arcos, time_scale, seed, sessions),
    }
}

/// The image `firmware-log` decodes with: `--elf`, or else `default` (the `cargo xtask
/// firmware` image), which must exist.
fn firmware_elf(elf: Option<PathBuf>, default: PathBuf) -> Result<PathBuf, String> {
    match elf {
        Some(elf) => Ok(elf),
        None if default.is_file() => Ok(default),
        None => Err(format!(
            "no firmware image at {} (build it: cargo xtask firmware, or pass --elf)",
            default.display()
        )),
    }
}

/// `host-sim run` after its checks: the episode on `robot` with the brain behind `link`,
/// written into `out` (made already). Returns the files it counts and every file it wrote
/// (with a firmware log that did not decode, its raw log).
fn run_episode(
    s: &Scenario,
    mut opts: RunOptions,
    link: &LinkSpec,
    robot: &RobotSpec,
    time_scale: f64,
    out: &Path,
) -> Result<(Vec<PathBuf>, Vec<PathBuf>), Box<dyn std::error::Error>> {
    // With the firmware: its raw defmt log, decoded with the image after the run.
    let mut firmware_log = None;
    let ep = match link {
        _ if *robot != RobotSpec::Sim => {
            if *link != LinkSpec::InProcess {
                opts.neurons = false;
            }
            run_on_arcos(s, opts, link, robot, time_scale)?
        }
        LinkSpec::InProcess => run(s, opts),
        remote => {
            opts.neurons = false;
            let raw = link_image(remote, s).map(|image| {
                let raw = out.join("firmware.defmt");
                firmware_log = Some((image, raw.clone()));
                raw
            });
            host_sim::sim::run_on_link_logged(s, opts.seed, remote, raw.as_deref())?
        }
    };
    let mut files = write_run(out, s, &opts, &ep)?;
    let mut written = files.clone();
    if let Some((image, raw)) = firmware_log {
        written.push(raw.clone());
        // The episode is written; a log that does not decode is only reported.
        let path = out.join("firmware.log");
        match host_sim::firmware_log::decode_files(&image, &raw) {
            Ok(log) => {
                std::fs::write(&path, log.text())?;
                files.push(raw);
                files.push(path.clone());
                written.push(path);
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
    Ok((files, written))
}

/// The firmware image a QEMU `link` runs for scenario `s`; `None` for the other links.
fn link_image(link: &LinkSpec, s: &Scenario) -> Option<PathBuf> {
    link.qemu(host_sim::sim::preset(s)).map(|(_, image)| image)
}

/// What can be checked of `link` for scenario `s` before any work or output: that the
/// firmware runs the scenario's brain (a preset), and that a QEMU link's image is one
/// ([`host_sim::link::check_image`], as the link checks it when it opens).
fn check_link(link: &LinkSpec, s: &Scenario) -> Result<(), LinkError> {
    if *link != LinkSpec::InProcess {
        host_sim::sim::checked_preset(s)?;
    }
    link_image(link, s).map_or(Ok(()), |image| host_sim::link::check_image(&image))
}

/// The output directory of a command, made before its work so that a bad `--out` fails at
/// once rather than after the work.
struct OutDir {
    /// The directory.
    path: PathBuf,
    /// Whether this command made it (it did not exist).
    created: bool,
}

impl OutDir {
    /// Makes `path` unless it is a directory already.
    fn create(path: &Path) -> Result<OutDir, OutputError> {
        let created = !path.exists();
        create_output_dir(path)?;
        Ok(OutDir {
            path: path.to_path_buf(),
            created,
        })
    }

    /// After the command failed: removes the directory again if this command made it and
    /// left nothing in it (but an empty firmware log, which QEMU opens before it boots).
    fn discard(&self) {
        if !self.created {
            return;
        }
        let raw = self.path.join("firmware.defmt");
        if std::fs::metadata(&raw).is_ok_and(|m| m.is_file() && m.len() == 0) {
            let _ = std::fs::remove_file(&raw);
        }
        // Only an empty directory is removed.
        let _ = std::fs::remove_dir(&self.path);
    }

    /// After the command wrote `written` into it: warns on stderr about host-sim output files
    /// of an earlier run that this one did not overwrite (the user's own files are left
    /// alone, and so are those).
    fn warn_stale(&self, written: &[PathBuf]) {
        let stale = stale_outputs(&self.path, written);
        if !stale.is_empty() {
            eprintln!(
                "host-sim: warning: {} also holds output files of an earlier run, not written by this one (the directory mixes runs): {}",
                self.path.display(),
                stale.join(", ")
            );
        }
    }
}

/// An episode on a robot over ARCOS; Ctrl-C stops the robot and closes the connection.
fn run_on_arcos(
    s: &Scenario,
    opts: RunOptions,
    link: &LinkSpec,
    spec: &RobotSpec,
    time_scale: f64,
) -> Result<host_sim::sim::Episode, Box<dyn std::error::Error>> {
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = std::sync::Arc::clone(&interrupt);
    ctrlc::set_handler(move || {
        if flag.swap(true, std::sync::atomic::Ordering::Relaxed) {
            // A second Ctrl-C: the client did not get to it, leave now.
            std::process::exit(130);
        }
    })?;
    let mut robot = ArcosRobot::connect(
        spec,
        s,
        opts.seed,
        ArcosOptions {
            time_scale,
            interrupt: Some(interrupt),
        },
    )?;
    let ep = host_sim::sim::run_on_robot(s, opts, link, &mut robot);
    robot.close();
    Ok(ep?)
}

/// `host-sim serve`: the scenario's world over ARCOS until killed (or `--sessions` done).
fn serve(
    scenario: &Path,
    settings: &[Setting],
    addr: &str,
    time_scale: f64,
    seed: Option<u64>,
    sessions: Option<usize>,
) -> Result<(), Box<dyn std::error::Error>> {
    use host_sim::arcos_server::{ArcosServer, ServerOptions};
    let s = Scenario::load_with(scenario, settings)?;
    let opts = ServerOptions {
        time_scale,
        seed: seed.unwrap_or(s.seed),
        max_sessions: sessions,
    };
    let server =
        ArcosServer::bind(addr, s, opts).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    say!(
        "host-sim serve: {} over ARCOS on {} (time scale {time_scale}, seed {})",
        scenario.display(),
        server.local_addr()?,
        opts.seed
    );
    let reports = server.serve()?;
    let n = reports.len();
    say!("served {n} session{}", if n == 1 { "" } else { "s" });
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn firmware_log_without_an_image_says_how_to_get_one() {
        let missing = PathBuf::from("/nonexistent/flybrain-firmware");
        let e = firmware_elf(None, missing.clone()).unwrap_err();
        assert!(
            e.contains("/nonexistent/flybrain-firmware")
                && e.contains("cargo xtask firmware")
                && e.contains("--elf"),
            "{e}"
        );
        // An image given is used as it is (its own read error names it).
        assert_eq!(
            firmware_elf(Some(missing.clone()), PathBuf::new()),
            Ok(missing)
        );
        let here = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert_eq!(firmware_elf(None, here.clone()), Ok(here));
    }
}
