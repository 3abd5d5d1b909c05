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
use host_sim::batch::{run_batch, write_batch};
use host_sim::link::LinkSpec;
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
        /// Where the brain runs: `inproc` (this process); `qemu[:ELF]` (the firmware under
        /// QEMU, default image firmware/target/thumbv7m-none-eabi/release/flybrain-firmware);
        /// `qemu-stm32f405[:ELF]` (the STM32F405 image under QEMU's netduinoplus2, default
        /// firmware/target/thumbv7em-none-eabihf/release/flybrain-firmware);
        /// `tcp:HOST:PORT` (a core on a TCP port, e.g. QEMU started with
        /// `-serial tcp::4444,server=on,nodelay=on`); `serial:PATH[@BAUD]` (a board on a
        /// serial port, 115200 baud by default). With a link, an in-process twin checks every
        /// robot step's state digest. With qemu the firmware's log goes to OUT/firmware.defmt
        /// (raw) and OUT/firmware.log (decoded).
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
        /// Where the brain runs: `inproc`, `qemu[:ELF]`, `qemu-stm32f405[:ELF]`, `tcp:HOST:PORT` or
        /// `serial:PATH[@BAUD]` (see `run --help`). QEMU runs one emulator per worker; a TCP
        /// or serial core runs the seeds one after the other.
        #[arg(long, default_value = "inproc", value_parser = parse_link)]
        link: LinkSpec,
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
    /// Compare fixed point with f64 on every scenario: spikes within ±1 network step, plastic
    /// weights, EB estimate, behavior (lockstep on the same sensor frames) and outcomes
    /// (each arithmetic's own episode).
    Accuracy {
        /// Seeds, inclusive: A..B.
        #[arg(long, value_parser = parse_seeds, default_value = "1..20")]
        seeds: (u64, u64),
        /// The scenarios directory.
        #[arg(long, default_value = "scenarios")]
        dir: PathBuf,
        /// Run every scenario for this many robot steps instead of its own count (the episode
        /// still ends when the robot is home and has reported).
        #[arg(long)]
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
        #[arg(long)]
        current: host_sim::neuron_trace::Protocol,
        /// Network steps.
        #[arg(long, default_value_t = 2000)]
        steps: u32,
        /// Integration step, in Izhikevich's time units (default: the model's 0.5).
        #[arg(long)]
        h: Option<f64>,
        /// Euler sub-steps per network step.
        #[arg(long, default_value_t = 1)]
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
        /// Links to compare (repeat the option), as for `run --link`.
        #[arg(long = "link", value_parser = parse_link, default_values = ["inproc", "qemu"])]
        links: Vec<LinkSpec>,
        /// Episodes per link (seeds 1..=N), run one after the other.
        #[arg(long, default_value_t = 10)]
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
            robot,
            time_scale,
        } => {
            let s = Scenario::load(&scenario)?;
            let mut opts = RunOptions {
                seed: seed.unwrap_or(s.seed),
                arith,
                neurons: !no_neurons && s.figures.neurons,
            };
            // With the firmware: its raw defmt log, decoded with the image after the run.
            let mut firmware_log = None;
            if robot != RobotSpec::Sim && link != LinkSpec::InProcess && arith != Arith::Fixed {
                return Err("the firmware computes in fixed point: --arith fixed".into());
            }
            let ep = match link {
                _ if robot != RobotSpec::Sim => {
                    if link != LinkSpec::InProcess {
                        opts.neurons = false;
                    }
                    run_on_arcos(&s, opts, &link, &robot, time_scale)?
                }
                LinkSpec::InProcess => run(&s, opts),
                remote => {
                    if arith != Arith::Fixed {
                        return Err("the firmware computes in fixed point: --arith fixed".into());
                    }
                    opts.neurons = false;
                    let raw = match &remote {
                        LinkSpec::Qemu(image) | LinkSpec::QemuStm32f405(image) => {
                            std::fs::create_dir_all(&out)?;
                            let raw = out.join("firmware.defmt");
                            let image = host_sim::link::image_for(image, host_sim::sim::preset(&s));
                            firmware_log = Some((image, raw.clone()));
                            Some(raw)
                        }
                        _ => None,
                    };
                    host_sim::sim::run_on_link_logged(&s, opts.seed, &remote, raw.as_deref())?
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
            let (runs, report) = run_batch(&s, seeds.0, seeds.1, arith, jobs, true, &link)?;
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
        Command::Accuracy {
            seeds,
            dir,
            robot_steps,
            out,
        } => {
            use host_sim::accuracy::{self, Comparison};
            let mut all = Vec::new();
            let mut sections: Vec<(Comparison, Vec<accuracy::ScenarioAccuracy>)> =
                Comparison::ALL.iter().map(|&c| (c, Vec::new())).collect();
            for path in scenario_files(&dir)? {
                let mut s = Scenario::load(&path)?;
                if let Some(n) = robot_steps {
                    s.robot_steps = n;
                }
                for (c, rows) in &mut sections {
                    let seeds = accuracy::compare_seeds(&s, seeds.0, seeds.1, *c);
                    rows.push(accuracy::aggregate(&seeds));
                    if *c == Comparison::FixedVsF64 {
                        all.extend(seeds);
                    }
                }
            }
            for (c, rows) in &sections {
                say!("{}:\n{}", c.title(), accuracy::table(rows));
            }
            let files = accuracy::write_accuracy(&out, &all, &sections)?;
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
                if !(h.is_finite() && h > 0.0) {
                    return Err(format!("--h must be a positive step, not {h}").into());
                }
                cfg.h = h;
            }
            cfg.substeps = substeps.max(1);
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
            links,
            episodes,
            out,
        } => {
            let s = Scenario::load(&scenario)?;
            let mut rows = Vec::new();
            for spec in &links {
                let r = host_sim::throughput::measure(&s, spec, 1, episodes)?;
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
            say!("wrote {} files to {}", files.len(), out.display());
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
        Command::Serve {
            scenario,
            arcos,
            time_scale,
            seed,
            sessions,
        } => serve(&scenario, &arcos, time_scale, seed, sessions),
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
    addr: &str,
    time_scale: f64,
    seed: Option<u64>,
    sessions: Option<usize>,
) -> Result<(), Box<dyn std::error::Error>> {
    use host_sim::arcos_server::{ArcosServer, ServerOptions};
    let s = Scenario::load(scenario)?;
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
    say!("served {} sessions", reports.len());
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
