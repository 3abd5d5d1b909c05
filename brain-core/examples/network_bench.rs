//! Wall time of the two spiking networks, for a side-by-side with other simulators
//! (`bench/compare.py` runs this and the same networks in Brian2).
//!
//! ```text
//! cargo run --release -p brain-core --example network_bench \
//!     [-- --mb-robot-steps R] [--seed N] [--min-seconds S] [--arith f64|fixed|all]
//!     [--dump-bsn-noise PATH] [--dump-spikes DIR]
//! ```
//!
//! - **mb**: the mushroom bodies (`MbConfig::default()`) for `R` robot steps (default 100) of
//!   100 network steps each, under a fixed input schedule: the Table I objects A (Odor1 +
//!   punishment), B (Odor2 + reward), C (Odor2 + punishment), D (Odor2, nothing) met in turn,
//!   each encounter five robot steps long — odor 0.8; odor 0.8 with the effect at 0.85; three
//!   robot steps of nothing (as in `tests/mb.rs`).
//! - **bsn**: the paper's BSN test (`BsnConfig::paper()`): drives 1.0, 0.8, 0.8, 0.8 held for
//!   10,000 network steps, noise σ = 2 from `seed`.
//!
//! Each measurement builds a fresh network and runs all its steps; it is repeated until
//! `min-seconds` (default 2) have passed, at least five times. `seconds` is the median CPU
//! time of a run (this thread's, `CLOCK_THREAD_CPUTIME_ID`: on a shared machine it leaves out
//! the time other processes had the core; Brian2's standalone figure is the median of its
//! runs' CPU times too), `seconds_mean` the mean of the same runs, `wall_seconds` the median
//! wall time of a run. One JSON object per line on stdout:
//! `{"tool":"flybrain","mode":"f64","network":"mb","network_steps":10000,"seconds":…,
//! "wall_seconds":…,"steps_per_s":…,"spikes":…,"spikes_by_neuron":{…},…}`.
//!
//! `--dump-bsn-noise PATH` writes the BSN's noise samples (the current added to each input
//! neuron, network step after network step, as little-endian `f64`, in the `f64`
//! arithmetic) so another simulator can be driven by identical noise for a check.
//! `--dump-spikes DIR` writes the spike trains of one `f64` run of each network to
//! `DIR/mb_spikes.txt` and `DIR/bsn_spikes.txt`, one `step neuron` line per spike (step
//! from 0, neurons numbered as in `spikes_by_neuron`, from 0).

use brain_core::mb::{APPROACH, ESCAPE};
use brain_core::noise::NoiseSource;
use brain_core::{
    Bsn, BsnConfig, Fixed, MbConfig, MbInput, MbNeuron, MushroomBody, Observer, Scalar,
};
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

/// Odor level near an object.
const ODOR: f64 = 0.8;
/// Punishment or reward level inside an object's effect radius.
const EFFECT: f64 = 0.85;
/// Robot steps of one encounter: odor, odor + effect, three away.
const ENCOUNTER: usize = 5;
/// The BSN test's drive levels.
const BSN_DRIVES: [f64; 4] = [1.0, 0.8, 0.8, 0.8];
/// Robot steps of the BSN test (× 100 network steps = the paper's 10,000 steps).
const BSN_ROBOT_STEPS: usize = 100;

/// Sensor levels `[odor1, odor2, punishment, reward]` of robot step `k` of the schedule.
fn mb_levels(k: usize) -> [f64; 4] {
    // A: Odor1 + punishment; B: Odor2 + reward; C: Odor2 + punishment; D: Odor2 alone.
    const OBJECTS: [(usize, Option<usize>); 4] =
        [(0, Some(2)), (1, Some(3)), (1, Some(2)), (1, None)];
    let (odor, effect) = OBJECTS[(k / ENCOUNTER) % OBJECTS.len()];
    let mut levels = [0.0; 4];
    match k % ENCOUNTER {
        0 => levels[odor] = ODOR,
        1 => {
            levels[odor] = ODOR;
            if let Some(e) = effect {
                levels[e] = EFFECT;
            }
        }
        _ => {}
    }
    levels
}

/// What one run of a network did: spike counts per neuron and any final state to report.
struct Work {
    spikes: Vec<(&'static str, u64)>,
    extra: String,
}

/// Records `(network step, neuron)` of every spike.
#[derive(Default)]
struct Raster {
    step: u64,
    spikes: Vec<(u64, usize)>,
}

impl<S: Scalar> Observer<S> for Raster {
    fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<S, O>) {
        let neurons = (0..O).map(MbNeuron::Odor).chain([
            MbNeuron::Punishment,
            MbNeuron::Reward,
            MbNeuron::Escape,
            MbNeuron::Approach,
        ]);
        for (k, n) in neurons.enumerate() {
            if mb.spiked(n) {
                self.spikes.push((self.step, k));
            }
        }
        self.step += 1;
    }

    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        let spiked = bsn.input_spiked().iter().chain(bsn.wta_spiked());
        for (k, &s) in spiked.enumerate() {
            if s {
                self.spikes.push((self.step, k));
            }
        }
        self.step += 1;
    }
}

fn run_mb<S: Scalar>(schedule: &[MbInput<S>], observer: &mut impl Observer<S>) -> Work {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    let mut counts = [0u64; 6];
    for input in schedule {
        let out = mb.robot_step(input, &mut *observer);
        let per = [
            out.odor_spikes[0],
            out.odor_spikes[1],
            out.punishment_spikes,
            out.reward_spikes,
            out.escape_spikes,
            out.approach_spikes,
        ];
        for (c, n) in counts.iter_mut().zip(per) {
            *c += u64::from(n);
        }
    }
    let names = [
        "odor1",
        "odor2",
        "punishment",
        "reward",
        "escape",
        "approach",
    ];
    let w = |o: usize, p: usize| mb.weight(o, p).to_f64();
    Work {
        spikes: names.into_iter().zip(counts).collect(),
        extra: format!(
            "\"weights\":{{\"odor1_escape\":{},\"odor1_approach\":{},\"odor2_escape\":{},\"odor2_approach\":{}}}",
            w(0, ESCAPE),
            w(0, APPROACH),
            w(1, ESCAPE),
            w(1, APPROACH)
        ),
    }
}

fn run_bsn<S: Scalar>(seed: u64, observer: &mut impl Observer<S>) -> Work {
    let mut bsn = Bsn::<S, 4>::new(&BsnConfig::paper(), seed);
    let drives = BSN_DRIVES.map(S::from_f64);
    let (mut input, mut wta) = ([0u64; 4], [0u64; 4]);
    for _ in 0..BSN_ROBOT_STEPS {
        let out = bsn.robot_step(&drives, &mut *observer);
        for (c, &n) in input.iter_mut().zip(&out.input_spikes) {
            *c += u64::from(n);
        }
        for (c, &n) in wta.iter_mut().zip(&out.wta_spikes) {
            *c += u64::from(n);
        }
    }
    let names = [
        "input1", "input2", "input3", "input4", "wta1", "wta2", "wta3", "wta4",
    ];
    Work {
        spikes: names
            .into_iter()
            .zip(input.into_iter().chain(wta))
            .collect(),
        extra: format!(
            "\"winner\":{}",
            bsn.winner()
                .map_or("null".to_string(), |w| (w + 1).to_string())
        ),
    }
}

/// CPU time this thread has run so far, in seconds (`CLOCK_THREAD_CPUTIME_ID`, nanosecond
/// resolution, through `rustix`'s safe call); `None` where there is no such clock.
#[cfg(unix)]
fn thread_cpu_seconds() -> Option<f64> {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn thread_cpu_seconds() -> Option<f64> {
    None
}

/// Timing of one network: seconds per run.
struct Timing {
    /// Median wall time of a run.
    wall_median: f64,
    /// Fastest run, wall time.
    wall_min: f64,
    /// Median CPU time of this thread per run (the wall-clock median where it cannot be
    /// read): Brian2's standalone figure is the median of its runs' CPU times too, so a run
    /// that the machine disturbed counts on neither side.
    cpu_median: f64,
    /// Mean CPU time of this thread per run, over all timed runs.
    cpu_mean: f64,
    /// Whether `cpu_median` and `cpu_mean` are CPU time.
    cpu_measured: bool,
    repeats: usize,
}

/// The median of `times` (sorts them; `times` is not empty).
fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Runs `f` until `min_seconds` have passed (at least five times, after one warm-up run);
/// returns the timing and the work of the last run.
fn time<F: FnMut() -> Work>(mut f: F, min_seconds: f64) -> (Timing, Work) {
    let mut work = black_box(f());
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while wall.len() < 5 || start.elapsed().as_secs_f64() < min_seconds {
        let (t0, c0) = (Instant::now(), thread_cpu_seconds());
        work = black_box(f());
        wall.push(t0.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (c0, thread_cpu_seconds()) {
            cpu.push(b - a);
        }
    }
    let repeats = wall.len();
    let cpu_measured = cpu.len() == repeats;
    if !cpu_measured {
        cpu = wall.clone();
    }
    let cpu_mean = cpu.iter().sum::<f64>() / repeats as f64;
    let wall_min = wall.iter().copied().fold(f64::INFINITY, f64::min);
    let timing = Timing {
        wall_median: median(&mut wall),
        wall_min,
        cpu_median: median(&mut cpu),
        cpu_mean,
        cpu_measured,
        repeats,
    };
    (timing, work)
}

fn report(mode: &str, network: &str, steps: u64, (t, work): (Timing, Work)) {
    let total: u64 = work.spikes.iter().map(|&(_, n)| n).sum();
    let by_neuron = work
        .spikes
        .iter()
        .map(|(name, n)| format!("\"{name}\":{n}"))
        .collect::<Vec<_>>()
        .join(",");
    let clock = if t.cpu_measured {
        "thread_cpu_median"
    } else {
        "wall_median"
    };
    println!(
        "{{\"tool\":\"flybrain\",\"mode\":\"{mode}\",\"network\":\"{network}\",\
         \"network_steps\":{steps},\"seconds\":{:.9},\"seconds_clock\":\"{clock}\",\
         \"seconds_mean\":{:.9},\"wall_seconds\":{:.9},\"wall_seconds_min\":{:.9},\
         \"repeats\":{},\"steps_per_s\":{:.1},\"spikes\":{total},\
         \"spikes_by_neuron\":{{{by_neuron}}},{}}}",
        t.cpu_median,
        t.cpu_mean,
        t.wall_median,
        t.wall_min,
        t.repeats,
        steps as f64 / t.cpu_median,
        work.extra
    );
}

/// The MB input schedule of `robot_steps` robot steps.
fn mb_schedule<S: Scalar>(robot_steps: usize) -> Vec<MbInput<S>> {
    (0..robot_steps)
        .map(|k| {
            let [o1, o2, p, r] = mb_levels(k).map(S::from_f64);
            MbInput {
                odor: [o1, o2],
                punishment: p,
                reward: r,
            }
        })
        .collect()
}

fn bench<S: Scalar>(mb_robot_steps: usize, seed: u64, min_seconds: f64) {
    let steps_per_robot_step = u64::from(MbConfig::default().steps_per_robot_step);
    let schedule = mb_schedule::<S>(mb_robot_steps);
    let mb = time(|| run_mb::<S>(black_box(&schedule), &mut ()), min_seconds);
    report(
        S::NAME,
        "mb",
        mb_robot_steps as u64 * steps_per_robot_step,
        mb,
    );
    let bsn_steps = BSN_ROBOT_STEPS as u64 * u64::from(BsnConfig::paper().steps_per_robot_step);
    let bsn = time(|| run_bsn::<S>(black_box(seed), &mut ()), min_seconds);
    report(S::NAME, "bsn", bsn_steps, bsn);
}

/// Writes the BSN's noise currents, in the order the network draws them: every network
/// step, input neuron 1 to 4.
fn dump_bsn_noise(path: &str, seed: u64) -> std::io::Result<()> {
    let cfg = BsnConfig::paper();
    let steps = BSN_ROBOT_STEPS * cfg.steps_per_robot_step as usize;
    let mut noise = NoiseSource::new(seed);
    let scale = NoiseSource::scale::<f64>(cfg.noise_sigma);
    let mut bytes = Vec::with_capacity(steps * 4 * 8);
    for _ in 0..steps * 4 {
        let x: f64 = noise.sample(scale);
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::write(path, bytes)
}

/// Writes the spike trains of one `f64` run of each network into `dir`.
fn dump_spikes(dir: &str, mb_robot_steps: usize, seed: u64) -> std::io::Result<()> {
    let write = |name: &str, raster: Raster| {
        let text: String = raster
            .spikes
            .iter()
            .map(|(step, n)| format!("{step} {n}\n"))
            .collect();
        std::fs::write(std::path::Path::new(dir).join(name), text)
    };
    let mut mb = Raster::default();
    run_mb::<f64>(&mb_schedule(mb_robot_steps), &mut mb);
    write("mb_spikes.txt", mb)?;
    let mut bsn = Raster::default();
    run_bsn::<f64>(seed, &mut bsn);
    write("bsn_spikes.txt", bsn)
}

fn main() -> ExitCode {
    let usage = "usage: network_bench [--mb-robot-steps R] [--seed N] [--min-seconds S] \
                 [--arith f64|fixed|all] [--dump-bsn-noise PATH] [--dump-spikes DIR]";
    let (mut mb_robot_steps, mut seed, mut min_seconds) = (100usize, 0u64, 2.0f64);
    let mut arith = "all".to_string();
    let (mut dump, mut spikes_dir) = (None, None);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next();
        let ok = match (a.as_str(), value) {
            ("--mb-robot-steps", Some(v)) => v.parse().map(|x| mb_robot_steps = x).is_ok(),
            ("--seed", Some(v)) => v.parse().map(|x| seed = x).is_ok(),
            ("--min-seconds", Some(v)) => v.parse().map(|x| min_seconds = x).is_ok(),
            ("--arith", Some(v)) if ["f64", "fixed", "all"].contains(&v.as_str()) => {
                arith = v;
                true
            }
            ("--dump-bsn-noise", Some(v)) => {
                dump = Some(v);
                true
            }
            ("--dump-spikes", Some(v)) => {
                spikes_dir = Some(v);
                true
            }
            _ => false,
        };
        if !ok {
            eprintln!("{usage} (at {a:?})");
            return ExitCode::from(2);
        }
    }
    if let Some(path) = dump {
        if let Err(e) = dump_bsn_noise(&path, seed) {
            eprintln!("cannot write {path}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if let Some(dir) = spikes_dir {
        if let Err(e) = dump_spikes(&dir, mb_robot_steps, seed) {
            eprintln!("cannot write the spike trains into {dir}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if arith != "fixed" {
        bench::<f64>(mb_robot_steps, seed, min_seconds);
    }
    if arith != "f64" {
        bench::<Fixed>(mb_robot_steps, seed, min_seconds);
    }
    ExitCode::SUCCESS
}
