//! `cargo xtask perf profile`: where the firmware's instructions go, per function and per
//! source line.
//!
//! QEMU logs every translation block it translates (`-d in_asm`: the guest address of each of
//! its instructions) and every block it executes (`-d exec,nochain`: block chaining off, so
//! each execution is logged). Executions times instructions per block is the count of every
//! executed instruction address; each address belongs to the function symbol below it in the
//! image (code folded by the linker under several names is shown under all of them), and to
//! the source line that the image's DWARF inlining records give it (`addr2line`; see
//! [`attributed_line`] for which of its inlined frames).
//!
//! The rescue episode runs twice on the same image, for `short` and `long` robot steps, and
//! the table is the difference divided by `long - short`: the instructions of one robot step,
//! without the boot, the handshake and the configuration, which both runs share. No `-icount`:
//! QEMU counts each guest instruction once either way.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader};
use std::path::Path;

use brain_core::Fixed;
use host_sim::link::QemuMachine;
use host_sim::scenario::Scenario;

use crate::elf::Elf;
use crate::size::{Qemu, bytes, episode, rescue_scenario};

/// Executed instructions per guest address, from one QEMU `-d exec,nochain,in_asm` log.
fn executed(log: &Path) -> Result<HashMap<u32, u64>, String> {
    let f = std::fs::File::open(log).map_err(|e| format!("{}: {e}", log.display()))?;
    // Block start → the addresses of its instructions (the latest translation wins), and
    // block start → executions.
    let mut blocks: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut runs: HashMap<u32, u64> = HashMap::new();
    let mut translating: Option<Vec<u32>> = None;
    for line in BufReader::new(f).lines() {
        let line = line.map_err(|e| format!("{}: {e}", log.display()))?;
        if line.starts_with("IN:") {
            translating = Some(Vec::new());
        } else if let Some(addr) = line.strip_prefix("0x").and_then(|r| r.split(':').next()) {
            if let (Some(list), Ok(a)) = (translating.as_mut(), u32::from_str_radix(addr, 16)) {
                list.push(a);
            }
        } else if line.starts_with("Trace ") {
            // `Trace 0: 0x7f.. [00800400/000000f0/00000110/ff020200] name`: the second field
            // in brackets is the block's guest address.
            let pc = line
                .split('[')
                .nth(1)
                .and_then(|r| r.split('/').nth(1))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("{}: cannot read {line:?}", log.display()))?;
            if let Some(list) = translating.take().filter(|l| !l.is_empty()) {
                blocks.insert(pc, list);
            }
            *runs.entry(pc).or_default() += 1;
        }
    }
    let mut per_addr: HashMap<u32, u64> = HashMap::new();
    for (pc, n) in runs {
        for &a in blocks.get(&pc).map(Vec::as_slice).unwrap_or_default() {
            *per_addr.entry(a).or_default() += n;
        }
    }
    Ok(per_addr)
}

/// The image's functions as (start address, names), sorted by address.
fn functions(image: &Path) -> Result<Vec<(u32, String)>, String> {
    let bytes = std::fs::read(image).map_err(|e| format!("{}: {e}", image.display()))?;
    let elf = Elf::parse(&bytes)?;
    let text = elf
        .sections
        .iter()
        .find(|s| s.name == ".text")
        .ok_or("no .text section")?;
    let mut by_addr: HashMap<u32, Vec<String>> = HashMap::new();
    for s in &elf.symbols {
        // Thumb code addresses have bit 0 set; `$t`/`$d` are mapping symbols, not names.
        let addr = s.value & !1;
        if addr < text.addr || addr >= text.addr + text.size || s.name.starts_with('$') {
            continue;
        }
        let name = format!("{:#}", rustc_demangle::demangle(&s.name));
        let names = by_addr.entry(addr).or_default();
        if !names.contains(&name) {
            names.push(name);
        }
    }
    let mut out: Vec<(u32, String)> = by_addr
        .into_iter()
        .map(|(a, mut n)| {
            n.sort();
            (a, n.join(" = "))
        })
        .collect();
    out.sort();
    Ok(out)
}

/// Executed instructions per function.
fn per_function<N: Copy + Default + std::ops::AddAssign>(
    per_addr: &HashMap<u32, N>,
    funcs: &[(u32, String)],
) -> HashMap<String, N> {
    let mut out: HashMap<String, N> = HashMap::new();
    for (&a, &n) in per_addr {
        let at = funcs.partition_point(|(start, _)| *start <= a);
        let name = match at {
            0 => "(before the first symbol)".to_string(),
            k => funcs[k - 1].1.clone(),
        };
        *out.entry(name).or_default() += n;
    }
    out
}

/// Where an instruction counts in the table by source line: among its inlined frames
/// (innermost first, as `(file, line)`), the innermost one in the project's own sources
/// (under `root`) that is not in the arithmetic (`brain-core/src/scalar.rs`), so that
/// `Coef * S` inlined into a model equation counts on the equation's line; failing that,
/// the innermost frame in the project; failing that, the innermost frame.
fn attributed_line(frames: &[(String, u32)], root: &str) -> Option<(String, u32)> {
    let own = |(f, _): &&(String, u32)| f.starts_with(root);
    frames
        .iter()
        .filter(own)
        .find(|(f, _)| !f.ends_with("brain-core/src/scalar.rs"))
        .or_else(|| frames.iter().find(own))
        .or_else(|| frames.first())
        .map(|(f, l)| (f.strip_prefix(root).unwrap_or(f).to_string(), *l))
}

/// Instructions per source line (see [`attributed_line`]), from the image's DWARF line
/// tables and inlining records.
fn per_line(
    per_addr: &HashMap<u32, i64>,
    image: &Path,
    root: &str,
) -> Result<HashMap<(String, u32), i64>, String> {
    let loader = addr2line::Loader::new(image).map_err(|e| format!("{}: {e}", image.display()))?;
    let mut out: HashMap<(String, u32), i64> = HashMap::new();
    for (&a, &n) in per_addr {
        let mut frames = Vec::new();
        let mut iter = loader
            .find_frames(u64::from(a))
            .map_err(|e| format!("{}: address {a:#x}: {e}", image.display()))?;
        while let Some(frame) = iter
            .next()
            .map_err(|e| format!("{}: address {a:#x}: {e}", image.display()))?
        {
            if let Some(loc) = frame.location
                && let (Some(file), Some(line)) = (loc.file, loc.line)
                && line > 0
            {
                frames.push((file.to_string(), line));
            }
        }
        let key = attributed_line(&frames, root).unwrap_or_else(|| ("(no line)".into(), 0));
        *out.entry(key).or_default() += n;
    }
    Ok(out)
}

/// Runs the rescue episode for `steps` robot steps with QEMU's execution log, and counts.
fn run(image: &Path, scenario: &Scenario, steps: u32) -> Result<HashMap<u32, u64>, String> {
    let dir = std::env::temp_dir().join(format!("flybrain-profile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let log = dir.join(format!("exec-{steps}.log"));
    let log_arg = log.display().to_string();
    let extra = ["-d", "exec,nochain,in_asm", "-D", log_arg.as_str()];
    let mut s = scenario.clone();
    s.robot_steps = steps;
    println!("xtask: rescue episode, {steps} robot steps, under QEMU with its execution log");
    let mut q = Qemu::start_with(image, QemuMachine::Lm3s6965evb, &extra, None, true)?;
    let ep = episode::<Fixed>(&mut q, &s)?;
    q.quit()?;
    drop(q);
    ep.agrees()?;
    if ep.robot_steps != steps {
        return Err(format!(
            "the episode ended after {} robot steps, not {steps}",
            ep.robot_steps
        ));
    }
    let counts = executed(&log);
    let _ = std::fs::remove_dir_all(&dir);
    counts
}

/// The instructions the long run executed at each address beyond the short one.
fn difference(short: &HashMap<u32, u64>, long: &HashMap<u32, u64>) -> HashMap<u32, i64> {
    long.iter()
        .map(|(&a, &n)| (a, n as i64 - short.get(&a).copied().unwrap_or(0) as i64))
        .filter(|&(_, d)| d != 0)
        .collect()
}

/// `counts` divided by `span` robot steps, largest first (ties in key order).
fn ranked<K: Ord>(counts: HashMap<K, i64>, span: f64) -> Vec<(K, f64)> {
    let mut rows: Vec<(K, f64)> = counts
        .into_iter()
        .map(|(k, n)| (k, n as f64 / span))
        .collect();
    rows.sort_by(|x, y| y.1.total_cmp(&x.1).then_with(|| x.0.cmp(&y.0)));
    rows
}

/// Writes a row for each of `rows` (largest first) with at least `min_share` of `total`,
/// `cells(key)` giving its cells after the count and the share, then one row for the rest.
fn write_rows<K>(
    t: &mut String,
    rows: &[(K, f64)],
    total: f64,
    min_share: f64,
    mut cells: impl FnMut(&K) -> String,
    rest: &str,
) {
    let mut shown = 0.0;
    for (key, n) in rows.iter().take_while(|(_, n)| n / total >= min_share) {
        shown += n;
        let _ = writeln!(
            t,
            "| {} | {:.1} % | {} |",
            bytes(n.round() as u32),
            100.0 * n / total,
            cells(key)
        );
    }
    let _ = writeln!(
        t,
        "| {} | {:.1} % | {rest} |",
        bytes((total - shown).max(0.0).round() as u32),
        100.0 * (total - shown) / total
    );
}

/// Functions that take at least this share of the robot step get a row of their own.
const FUNCTION_SHARE_SHOWN: f64 = 0.002;

/// Profiles `image` on the rescue scenario and writes the table to `out`.
pub fn report(image: &Path, scenario: &Path, out: &Path) -> Result<(), String> {
    let s = rescue_scenario(scenario)?;
    let (short, long) = (4u32, 104u32);
    let funcs = functions(image)?;
    let diff = difference(&run(image, &s, short)?, &run(image, &s, long)?);
    let span = (long - short) as f64;
    let rows: Vec<(String, f64)> = ranked(per_function(&diff, &funcs), span)
        .into_iter()
        .filter(|(_, per_step)| *per_step >= 0.5)
        .collect();
    let total: f64 = rows.iter().map(|r| r.1).sum();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Instructions per robot step by function: rescue scenario, robot steps {} to {} \
         (the difference of a {long}- and a {short}-step run), `{}` under `qemu-system-arm \
         -machine lm3s6965evb -d exec,nochain,in_asm`. Inlined code counts in the function \
         it is inlined into.\n",
        short + 1,
        long,
        image
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default(),
    );
    let _ = writeln!(t, "| instructions per robot step | share | function |");
    let _ = writeln!(t, "|---:|---:|---|");
    let function = |name: &String| format!("`{}`", name.replace('|', "\\|"));
    write_rows(
        &mut t,
        &rows,
        total,
        FUNCTION_SHARE_SHOWN,
        function,
        "the rest",
    );
    let _ = writeln!(
        t,
        "| **{}** | 100 % | **total** |",
        bytes(total.round() as u32)
    );
    lines_table(&mut t, image, &diff, span, total)?;
    crate::perf::write_table(&t, out)
}

/// Lines that take at least this share of the robot step get a row of their own.
const LINE_SHARE_SHOWN: f64 = 0.005;

/// Appends the table by source line to `t`: `diff`, the instructions per address of `span`
/// robot steps, attributed to lines as [`attributed_line`] says.
fn lines_table(
    t: &mut String,
    image: &Path,
    diff: &HashMap<u32, i64>,
    span: f64,
    total: f64,
) -> Result<(), String> {
    let root = format!("{}/", crate::root().display());
    let rows = ranked(per_line(diff, image, &root)?, span);
    let _ = writeln!(
        t,
        "\nBy source line: each instruction counts on the innermost inlined frame in the \
         project's sources outside the arithmetic (`brain-core/src/scalar.rs`), so a \
         parameter product inlined into an equation counts on the equation's line. Lines \
         with at least {:.1} % of the step:\n",
        100.0 * LINE_SHARE_SHOWN
    );
    let _ = writeln!(t, "| instructions per robot step | share | line | source |");
    let _ = writeln!(t, "|---:|---:|---|---|");
    // Each source file read once.
    let mut sources: HashMap<String, Option<String>> = HashMap::new();
    let line = |(file, line): &(String, u32)| {
        let text = sources
            .entry(file.clone())
            .or_insert_with(|| std::fs::read_to_string(Path::new(&root).join(file)).ok());
        let code = text
            .as_deref()
            .and_then(|text| text.lines().nth(line.checked_sub(1)? as usize))
            .unwrap_or_default()
            .trim();
        format!(
            "`{file}:{line}` | `{}`",
            code.replace('|', "\\|").replace('`', "'")
        )
    };
    write_rows(t, &rows, total, LINE_SHARE_SHOWN, line, "the rest |");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log as QEMU writes it: a block translated once and run three times, another run once.
    const LOG: &str = "\
----------------
IN: f
0x00000100:  b580       push     {r7, lr}
0x00000102:  466f       mov      r7, sp

Trace 0: 0x7f0000000100 [00800400/00000100/00000110/ff020200] f
Trace 0: 0x7f0000000100 [00800400/00000100/00000110/ff020200] f
----------------
IN: g
0x00000200:  bd80       pop      {r7, pc}

Trace 0: 0x7f0000000240 [00800400/00000200/00000110/ff020200] g
Trace 0: 0x7f0000000100 [00800400/00000100/00000110/ff020200] f
";

    #[test]
    fn executions_times_block_instructions_per_address() {
        let path =
            std::env::temp_dir().join(format!("flybrain-profile-test-{}", std::process::id()));
        std::fs::write(&path, LOG).unwrap();
        let per_addr = executed(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(per_addr.get(&0x100), Some(&3));
        assert_eq!(per_addr.get(&0x102), Some(&3));
        assert_eq!(per_addr.get(&0x200), Some(&1));
        let funcs = vec![(0x100, "f".to_string()), (0x1f0, "g".to_string())];
        let by_fn = per_function(&per_addr, &funcs);
        assert_eq!(by_fn.get("f"), Some(&6));
        assert_eq!(by_fn.get("g"), Some(&1));
    }

    #[test]
    fn an_inlined_product_counts_on_the_equation_that_uses_it() {
        let root = "/src/flybrain/";
        /// A file and a line.
        type At = (&'static str, u32);
        // Frames innermost first, and the line each instruction counts on.
        let cases: [(&[At], Option<At>); 5] = [
            // The product's arithmetic, inlined into the Euler step, inlined into the server.
            (
                &[
                    ("/src/flybrain/brain-core/src/scalar.rs", 330),
                    ("/src/flybrain/brain-core/src/neuron.rs", 189),
                    ("/src/flybrain/firmware/src/server.rs", 40),
                ],
                Some(("brain-core/src/neuron.rs", 189)),
            ),
            // An out-of-line product: its own line.
            (
                &[("/src/flybrain/brain-core/src/scalar.rs", 161)],
                Some(("brain-core/src/scalar.rs", 161)),
            ),
            // A library inlined into project code counts on the project's line.
            (
                &[
                    ("/cargo/registry/src/postcard-1.1.3/src/de/mod.rs", 12),
                    ("/src/flybrain/firmware/src/server.rs", 77),
                ],
                Some(("firmware/src/server.rs", 77)),
            ),
            // Nothing of the project: the innermost frame, as it is.
            (
                &[("/rustc/library/core/src/num/mod.rs", 3)],
                Some(("/rustc/library/core/src/num/mod.rs", 3)),
            ),
            (&[], None),
        ];
        for (frames, expected) in cases {
            let frames: Vec<(String, u32)> =
                frames.iter().map(|&(f, l)| (f.to_string(), l)).collect();
            assert_eq!(
                attributed_line(&frames, root),
                expected.map(|(f, l)| (f.to_string(), l)),
                "{frames:?}"
            );
        }
    }
}
