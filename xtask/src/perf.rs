//! `cargo xtask perf`: instructions per robot step of the rescue brain on the firmware under
//! QEMU, by part, for the `Fixed`, `f64` and `f32` brains on the Cortex-M3 (LM3S6965,
//! `lm3s6965evb`), and for the `Fixed` brain on the Cortex-M4F (STM32F405, `netduinoplus2`).
//!
//! Each image is built with the firmware's `cycles` feature (and `scalar-f64` / `scalar-f32`)
//! and runs the rescue episode (its default seed) under `qemu-system-arm -icount
//! shift=0,align=off,sleep=off`, where every guest instruction advances the virtual clock by
//! 1 ns. The firmware logs the SysTick ticks (core clock: 50 MHz on the LM3S6965 in that
//! feature, QEMU's fixed 168 MHz on the STM32F405) of every robot step's parts over defmt; this command decodes the log with the image and converts
//! ticks to instructions (`ticks * 1e9 / f_core`), checked against the firmware's boot
//! calibration loop of a known instruction count. See
//! docs/decisions/0010-instruction-counts.md.

use std::fmt::Write as _;
use std::path::Path;

use brain_core::{Fixed, Scalar};
use host_sim::link::QemuMachine;
use host_sim::scenario::Scenario;

use crate::size::{Episode, Qemu, bytes, episode, rescue_scenario, static_size};

/// QEMU's instruction counting: 2^0 ns of virtual time per instruction, no pacing to the
/// host's clock, no sleeping when idle.
const ICOUNT: [&str; 2] = ["-icount", "shift=0,align=off,sleep=off"];

/// The goal for the fixed-point brain: instructions per robot step (docs/decisions/0010).
const STEP_GOAL: f64 = 50_000.0;
/// The goal for the soft-float brains: at least this many times the fixed-point count.
const RATIO_GOAL: f64 = 15.0;

/// The columns of a firmware `cycles:` line after `ticks:`, in order, and their rows.
const FIELDS: [(&str, &str); 10] = [
    ("decode", "protocol decode (every byte of the frame)"),
    ("eb", "EB: path integration"),
    ("evaluation", "drives and behavior evaluation"),
    ("mb", "MB: mushroom bodies, 100 network steps"),
    ("bsn", "BSN: behavior selection, 100 network steps"),
    ("fb", "PB + FB: vision"),
    ("behavior", "behaviors: the motor command"),
    ("telemetry", "telemetry and state digest"),
    ("encode", "protocol encode (Command)"),
    ("handler", ""),
];

/// One scalar's measurement.
struct Measured {
    name: &'static str,
    machine: QemuMachine,
    /// Per robot step, the instructions of each row of `row_names`.
    steps: Vec<[f64; ROWS]>,
    /// Instructions per SysTick tick from the firmware's calibration loop.
    per_tick_measured: f64,
    /// Instructions per tick from the core clock: 1e9 / f_core.
    per_tick: f64,
    run: Episode,
    stops: u32,
    flash: u32,
    static_ram: u32,
}

/// decode, the eight brain/protocol parts, the server's own work, the total.
const ROWS: usize = 11;

fn row_names() -> [&'static str; ROWS] {
    let mut names = [""; ROWS];
    for (i, (_, n)) in FIELDS.iter().take(9).enumerate() {
        names[i] = n;
    }
    names[9] = "server: the rest of the Sensors handler";
    names[10] = "**total per robot step**";
    names
}

/// Parses `... cycles: step N ticks: decode A eb B ... handler K` into the ten tick counts.
fn parse_step(line: &str) -> Option<[u32; 10]> {
    let rest = line.split("ticks:").nth(1)?;
    let words: Vec<&str> = rest.split_whitespace().collect();
    let mut out = [0u32; 10];
    for (i, (key, _)) in FIELDS.iter().enumerate() {
        let at = words.iter().position(|w| w == key)?;
        out[i] = words.get(at + 1)?.parse().ok()?;
    }
    Some(out)
}

/// Parses `cycles: calibration N instructions in T ticks at F Hz`.
fn parse_calibration(line: &str) -> Option<(u64, u64, u64)> {
    let rest = line.split("cycles: calibration").nth(1)?;
    let w: Vec<&str> = rest.split_whitespace().collect();
    Some((
        w.first()?.parse().ok()?,
        w.get(3)?.parse().ok()?,
        w.get(6)?.parse().ok()?,
    ))
}

fn measure<S: Scalar>(
    name: &'static str,
    machine: QemuMachine,
    image: &Path,
    scenario: &Scenario,
) -> Result<Measured, String> {
    let log_dir = std::env::temp_dir().join(format!("flybrain-perf-{}", std::process::id()));
    std::fs::create_dir_all(&log_dir).map_err(|e| format!("{}: {e}", log_dir.display()))?;
    let raw = log_dir.join(format!("{}.defmt", name.replace(' ', "-")));
    println!(
        "xtask: {name}: rescue episode under QEMU ({}) with {}",
        machine.args().join(" "),
        ICOUNT.join(" ")
    );
    let started = std::time::Instant::now();
    let mut q = Qemu::start_with(image, machine, &ICOUNT, Some(&raw), true)?;
    let run = episode::<S>(&mut q, scenario)?;
    let stops = q.stops;
    q.quit()?;
    drop(q);
    let log = host_sim::firmware_log::decode_files(image, &raw).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_dir_all(&log_dir);
    let (instr, ticks, hz) = log
        .lines
        .iter()
        .find_map(|l| parse_calibration(l))
        .ok_or("no calibration line in the firmware log (built without `cycles`?)")?;
    let per_tick = 1e9 / hz as f64;
    let per_tick_measured = instr as f64 / ticks as f64;
    let mut steps = Vec::new();
    for line in log.lines.iter().filter(|l| l.contains("cycles: step")) {
        let t = parse_step(line).ok_or_else(|| format!("cannot parse {line:?}"))?;
        let i = |k: usize| t[k] as f64 * per_tick;
        let mut row = [0.0; ROWS];
        for (k, r) in row.iter_mut().enumerate().take(9) {
            *r = i(k);
        }
        let brain_and_encode: f64 = row[1..9].iter().sum();
        row[9] = i(9) - brain_and_encode;
        row[10] = i(0) + i(9);
        steps.push(row);
    }
    if steps.len() != run.robot_steps as usize {
        return Err(format!(
            "{name}: {} robot steps logged, {} run",
            steps.len(),
            run.robot_steps
        ));
    }
    let st = static_size(image)?;
    println!(
        "xtask: {name}: {} robot steps in {:.1} s, {} differing from the in-process twin; \
         {:.3} instructions per tick (clock {:.3})",
        run.robot_steps,
        started.elapsed().as_secs_f64(),
        run.mismatches,
        per_tick_measured,
        per_tick
    );
    Ok(Measured {
        name,
        machine,
        steps,
        per_tick_measured,
        per_tick,
        run,
        stops,
        flash: st.flash,
        static_ram: st.static_ram,
    })
}

fn mean(m: &Measured, row: usize) -> f64 {
    m.steps.iter().map(|s| s[row]).sum::<f64>() / m.steps.len().max(1) as f64
}

fn max(m: &Measured, row: usize) -> f64 {
    m.steps.iter().map(|s| s[row]).fold(0.0, f64::max)
}

/// `x` rounded, with thousands separators.
fn n(x: f64) -> String {
    if x < 0.0 {
        format!("−{}", bytes((-x).round() as u32))
    } else {
        bytes(x.round() as u32)
    }
}

/// The table of the Cortex-M4 (`m4`, fixed point) beside the Cortex-M3 (`m3`, fixed point),
/// with their ratio per part.
fn m4_table(m3: &Measured, m4: &Measured) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Fixed point on the Cortex-M4F (STM32F405 image, `qemu-system-arm {} {}`) beside \
         the Cortex-M3 (LM3S6965 image, `lm3s6965evb`), instructions per robot step:\n",
        m4.machine.args().join(" "),
        ICOUNT.join(" ")
    );
    let _ = writeln!(
        t,
        "| part | M3 fixed mean | M3 fixed max | M4 fixed mean | M4 fixed max | M4 / M3 |"
    );
    let _ = writeln!(t, "|---|---:|---:|---:|---:|---:|");
    for (row, name) in row_names().iter().enumerate() {
        let (a, b) = (mean(m3, row), mean(m4, row));
        let ratio = if a >= 1.0 {
            format!("{:.2}", b / a)
        } else {
            "–".into()
        };
        let _ = writeln!(
            t,
            "| {name} | {} | {} | {} | {} | {ratio} |",
            n(a),
            n(max(m3, row)),
            n(b),
            n(max(m4, row))
        );
    }
    t
}

fn table(all: &[Measured], m4: &Measured, machine: &str) -> String {
    let fixed = &all[0];
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Instructions per robot step, rescue episode (seed 1), firmware under \
         `qemu-system-arm -machine lm3s6965evb {}`:\n",
        ICOUNT.join(" ")
    );
    let mut head = String::from("| part |");
    let mut rule = String::from("|---|");
    for m in all {
        let _ = write!(head, " {} mean | {} max |", m.name, m.name);
        rule.push_str("---:|---:|");
    }
    for m in &all[1..] {
        let _ = write!(head, " {} / fixed |", m.name);
        rule.push_str("---:|");
    }
    let _ = writeln!(t, "{head}\n{rule}");
    for (row, name) in row_names().iter().enumerate() {
        let _ = write!(t, "| {name} |");
        for m in all {
            let _ = write!(t, " {} | {} |", n(mean(m, row)), n(max(m, row)));
        }
        for m in &all[1..] {
            let f = mean(fixed, row);
            if f >= 1.0 {
                let _ = write!(t, " {:.1}× |", mean(m, row) / f);
            } else {
                t.push_str(" – |");
            }
        }
        t.push('\n');
    }
    let _ = writeln!(t);
    let _ = writeln!(
        t,
        "| image | flash (B) | static RAM (B) | robot steps | differing from the in-process twin | fail-safe stops | instructions per tick: clock / calibration |"
    );
    let _ = writeln!(t, "|---|---:|---:|---:|---:|---:|---:|");
    for m in all.iter().chain([m4]) {
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {:.2} / {:.2} |",
            m.name,
            bytes(m.flash),
            bytes(m.static_ram),
            m.run.robot_steps,
            m.run.mismatches,
            m.stops,
            m.per_tick,
            m.per_tick_measured
        );
    }
    let total = ROWS - 1;
    let (fm, fx) = (mean(fixed, total), max(fixed, total));
    let _ = writeln!(t);
    let _ = writeln!(
        t,
        "Goal ≤ {} instructions per robot step (fixed): mean {} ({}), max {} ({}).",
        n(STEP_GOAL),
        n(fm),
        if fm <= STEP_GOAL { "met" } else { "not met" },
        n(fx),
        if fx <= STEP_GOAL { "met" } else { "not met" }
    );
    for m in &all[1..] {
        let r = mean(m, total) / fm;
        let _ = writeln!(
            t,
            "Goal soft-float ≥ {RATIO_GOAL}× fixed: {} / fixed = {r:.1}× ({}).",
            m.name,
            if r >= RATIO_GOAL { "met" } else { "not met" }
        );
    }
    let _ = writeln!(t, "\n{}", m4_table(fixed, m4));
    let _ = writeln!(
        t,
        "Resolution: one SysTick tick = {:.0} instructions on the Cortex-M3 (50 MHz core \
         clock), {:.2} on the Cortex-M4 (168 MHz); the parts include the counter reads at \
         their boundaries. Host: {machine}.",
        fixed.per_tick, m4.per_tick
    );
    t
}

/// The host CPU's model name (`lscpu`'s "Model name"), for the table.
fn machine() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The budget of `cargo xtask test`: mean instructions per robot step of the fixed-point
/// rescue brain on the Cortex-M3, about 5 % above what it measures now (185,178 on the
/// rescue episode since the exploration's longer runs, whose robot meets the odors more
/// often: the same image took 170,814 on the earlier episode), so a change that makes the
/// step slower fails CI as one that makes the image larger does (docs/decisions/0010). Not
/// the goal (`STEP_GOAL`), which it misses by 3.7×.
pub const STEP_BUDGET: f64 = 195_000.0;

/// Measures the Cortex-M3 fixed-point image alone and prints its per-part table; fails if
/// the firmware's state differs from the in-process brain's at any robot step, or, with
/// `budget`, if the mean robot step takes more than [`STEP_BUDGET`] instructions.
pub fn report_fixed(image: &Path, scenario: &Path, budget: bool) -> Result<(), String> {
    let s = rescue_scenario(scenario)?;
    let m = measure::<Fixed>("fixed", QemuMachine::Lm3s6965evb, image, &s)?;
    m.run.agrees()?;
    let mut t = String::from("| part | fixed mean | fixed max |\n|---|---:|---:|\n");
    for (row, name) in row_names().iter().enumerate() {
        let _ = writeln!(t, "| {name} | {} | {} |", n(mean(&m, row)), n(max(&m, row)));
    }
    let _ = writeln!(
        t,
        "\nflash {} B, static RAM {} B, {} robot steps, 0 differing from the in-process twin",
        bytes(m.flash),
        bytes(m.static_ram),
        m.run.robot_steps
    );
    println!("\n{t}");
    let total = mean(&m, ROWS - 1);
    if budget {
        if total > STEP_BUDGET {
            return Err(format!(
                "{} instructions per robot step (mean), over the budget of {}",
                n(total),
                n(STEP_BUDGET)
            ));
        }
        println!(
            "perf: {} instructions per robot step (mean), budget {}: ok",
            n(total),
            n(STEP_BUDGET)
        );
    }
    Ok(())
}

/// Measures the three Cortex-M3 images and the Cortex-M4 one (`m4`, fixed point) and prints
/// and writes the tables to `out`.
pub fn report(
    images: &[(&'static str, &Path); 3],
    m4: (&'static str, &Path),
    scenario: &Path,
    out: &Path,
) -> Result<(), String> {
    let s = rescue_scenario(scenario)?;
    let m3 = QemuMachine::Lm3s6965evb;
    let fixed = measure::<Fixed>(images[0].0, m3, images[0].1, &s)?;
    let m4 = measure::<Fixed>(m4.0, QemuMachine::Netduinoplus2, m4.1, &s)?;
    for m in [&fixed, &m4] {
        m.run.agrees().map_err(|e| format!("{}: {e}", m.name))?;
    }
    let all = [
        fixed,
        measure::<f64>(images[1].0, m3, images[1].1, &s)?,
        measure::<f32>(images[2].0, m3, images[2].1, &s)?,
    ];
    write_table(&table(&all, &m4, &machine()), out)
}

/// Prints a table and writes it to `out` (its directory created if need be).
pub(crate) fn write_table(t: &str, out: &Path) -> Result<(), String> {
    println!("\n{t}");
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(out, t).map_err(|e| format!("{}: {e}", out.display()))?;
    println!("xtask: written to {}", out.display());
    Ok(())
}
