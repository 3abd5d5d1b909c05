//! The host half of `cargo xtask perf`: the release binaries timed on this machine.
//!
//! - the rescue episode in-process, robot steps per second (`host-sim throughput`, 200
//!   episodes on one thread: physics, sensors and the brain);
//! - a batch of 1000 rescue seeds on all cores (`host-sim batch`), episodes per second;
//! - the MB and BSN networks alone, 10,000 network steps each, flybrain `f64` and `Fixed`
//!   against Brian2 in C++ standalone mode (`bench/compare.py`, when Brian2 is installed;
//!   otherwise flybrain's side alone, `brain-core`'s `network_bench` example).
//!
//! xtask itself is a debug build, so everything timed here runs as its own release process.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use serde_json::Value;

/// Seeds of the batch.
const BATCH_SEEDS: u32 = 1000;
/// Episodes of the in-process throughput: 200 (about 2 s), where 20 took 0.2 s and read
/// anywhere from 25,000 to 46,000 robot steps per second on a shared 2-core machine.
const EPISODES: u32 = 200;

fn run(what: &str, cmd: &mut Command) -> Result<String, String> {
    println!("xtask: {what}");
    let out = cmd
        .output()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{what}: failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn num(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Measures and returns the host section of the report (Markdown).
pub fn report(root: &Path, cargo: &mut dyn FnMut() -> Command) -> Result<String, String> {
    let out = root.join("runs/perf");
    // Built into the workspace's own target directory whatever CARGO_TARGET_DIR says, so
    // that the binaries timed are the ones just built.
    let target = root.join("target");
    let release = target.join("release");
    run(
        "cargo build --release -p host-sim -p brain-core --examples --bins",
        cargo().env("CARGO_TARGET_DIR", &target).args([
            "build",
            "--release",
            "-p",
            "host-sim",
            "-p",
            "brain-core",
            "--bins",
            "--examples",
        ]),
    )?;
    let host_sim = release.join("host-sim");
    let rescue = root.join("scenarios/rescue.toml");

    let tp_dir = out.join("host-throughput");
    run(
        &format!("host-sim throughput: {EPISODES} rescue episodes in-process"),
        Command::new(&host_sim)
            .arg("throughput")
            .arg(&rescue)
            .args([
                "--episodes",
                &EPISODES.to_string(),
                "--link",
                "inproc",
                "--out",
            ])
            .arg(&tp_dir),
    )?;
    let tp = read_json(&tp_dir.join("throughput.json"))?;
    let steps_per_s = tp.get(0).map_or(f64::NAN, |r| num(r, "steps_per_s"));

    let batch_dir = out.join("host-batch");
    let t = Instant::now();
    run(
        &format!("host-sim batch: {BATCH_SEEDS} rescue seeds on all cores"),
        Command::new(&host_sim)
            .arg("batch")
            .arg(&rescue)
            .args(["--seeds", &format!("1..{BATCH_SEEDS}"), "--out"])
            .arg(&batch_dir),
    )?;
    let batch_s = t.elapsed().as_secs_f64();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());

    let mut md = String::from("## Host\n\n| what | measured |\n|---|---:|\n");
    md.push_str(&format!(
        "| rescue episode in-process, one thread ({EPISODES} episodes) | {steps_per_s:.0} robot steps/s ({:.1} µs per robot step, physics and sensors included) |\n",
        1e6 / steps_per_s
    ));
    md.push_str(&format!(
        "| batch of {BATCH_SEEDS} rescue seeds, {cores} cores | {batch_s:.1} s, {:.1} episodes/s |\n",
        f64::from(BATCH_SEEDS) / batch_s
    ));

    let brian2 = Command::new("python3")
        .args(["-c", "import brian2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if brian2 {
        let json = out.join("brian2.json");
        run(
            "bench/compare.py --modes standalone (Brian2 C++ standalone, same machine)",
            Command::new("python3")
                .arg(root.join("bench/compare.py"))
                .args(["--modes", "standalone", "--out"])
                .arg(&json)
                .current_dir(root),
        )?;
        let v = read_json(&json)?;
        md.push_str("\nThe networks alone, 10,000 network steps, CPU time (`bench/compare.py`):\n\n| network | flybrain f64 | flybrain fixed | Brian2 standalone | f64 faster | fixed faster |\n|---|---:|---:|---:|---:|---:|\n");
        let results = v
            .get("results")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let secs = |tool: &str, mode: &str, net: &str| {
            results
                .iter()
                .find(|r| {
                    r.get("tool").and_then(Value::as_str) == Some(tool)
                        && r.get("network").and_then(Value::as_str) == Some(net)
                        && r.get("mode")
                            .and_then(Value::as_str)
                            .is_some_and(|m| m.contains(mode))
                })
                .map_or(f64::NAN, |r| num(r, "seconds"))
        };
        for net in ["mb", "bsn"] {
            let (f, x, b) = (
                secs("flybrain", "f64", net),
                secs("flybrain", "fixed", net),
                secs("brian2", "standalone", net),
            );
            md.push_str(&format!(
                "| {net} | {:.3} ms | {:.3} ms | {:.3} ms | {:.1}× | {:.1}× |\n",
                f * 1e3,
                x * 1e3,
                b * 1e3,
                b / f,
                b / x
            ));
        }
    } else {
        let lines = run(
            "network_bench (flybrain's side; Brian2 is not installed: pip install -r bench/requirements.txt)",
            &mut Command::new(release.join("examples/network_bench")),
        )?;
        md.push_str("\nThe networks alone, 10,000 network steps, CPU time (`network_bench`; Brian2 not installed):\n\n| network | mode | time |\n|---|---|---:|\n");
        for line in lines.lines() {
            if let Ok(v) = serde_json::from_str::<Value>(line) {
                md.push_str(&format!(
                    "| {} | {} | {:.3} ms |\n",
                    v.get("network").and_then(Value::as_str).unwrap_or("?"),
                    v.get("mode").and_then(Value::as_str).unwrap_or("?"),
                    num(&v, "seconds") * 1e3
                ));
            }
        }
    }
    Ok(md)
}
