//! The `host-sim` command line on bad input: every mistake is an error that names the
//! option and what it takes, never a panic, and no command leaves output behind when it
//! fails before its work.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `host-sim` binary of this build.
const HOST_SIM: &str = env!("CARGO_BIN_EXE_host-sim");

/// A scenario file of the repository.
fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"))
}

/// A fresh path in the temporary directory (nothing there yet).
fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("flybrain-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

fn host_sim(args: &[&str]) -> Output {
    Command::new(HOST_SIM)
        .args(args)
        .output()
        .expect("host-sim runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts that the command failed cleanly, with an error that contains every one of
/// `words`; returns its stderr.
fn fails(args: &[&str], words: &[&str]) -> String {
    let out = host_sim(args);
    let err = stderr(&out);
    assert!(!out.status.success(), "{args:?} succeeded: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: {w:?} not in {err:?}");
    }
    err
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}

#[test]
fn a_seed_range_too_large_is_refused_before_any_work() {
    let rescue = scenario("rescue");
    let out = temp("seeds");
    let huge = "1..18446744073709551615";
    let batch = [
        "batch",
        path_str(&rescue),
        "--seeds",
        huge,
        "--out",
        path_str(&out),
    ];
    fails(&batch, &["--seeds", "1000000"]);
    fails(
        &["accuracy", "--seeds", huge, "--out", path_str(&out)],
        &["--seeds", "1000000"],
    );
    fails(
        &[
            "batch",
            path_str(&rescue),
            "--seeds",
            "5..3",
            "--out",
            path_str(&out),
        ],
        &["--seeds", "comes before"],
    );
    // `table` prints nothing, not even its header.
    let table = host_sim(&["table", "--seeds", huge]);
    assert!(!table.status.success() && table.stdout.is_empty());
    assert!(stderr(&table).contains("--seeds") && !stderr(&table).contains("panicked"));
    assert!(!out.exists());
}

#[test]
fn table_prints_nothing_unless_every_scenario_ran() {
    let empty = temp("table-empty");
    std::fs::create_dir_all(&empty).unwrap();
    for dir in ["/nonexistent/scenarios", path_str(&empty)] {
        let out = host_sim(&["table", "--dir", dir, "--seeds", "1..1"]);
        assert!(!out.status.success());
        assert!(
            out.stdout.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert!(stderr(&out).contains(dir), "{}", stderr(&out));
    }
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn an_output_path_that_cannot_be_a_directory_is_named() {
    let file = temp("out-file");
    std::fs::write(&file, "mine").unwrap();
    let mb = scenario("mb");
    let f = path_str(&file);
    let why = "cannot create the output directory";
    fails(
        &["run", path_str(&mb), "--out", f],
        &[f, why, "it exists and is not a directory"],
    );
    let sub = file.join("sub");
    fails(
        &["run", path_str(&mb), "--out", path_str(&sub)],
        &[why, &format!("{f} exists and is not a directory")],
    );
    fails(
        &["batch", path_str(&mb), "--seeds", "1..2", "--out", f],
        &[f, why],
    );
    // `accuracy` checks its directory before the comparisons: no table is printed.
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let dir = path_str(&scenarios);
    let out = host_sim(&["accuracy", "--dir", dir, "--seeds", "1..2", "--out", f]);
    assert!(!out.status.success() && out.stdout.is_empty());
    assert!(stderr(&out).contains(why), "{}", stderr(&out));
    fails(
        &[
            "throughput",
            path_str(&mb),
            "--link",
            "inproc",
            "--episodes",
            "1",
            "--out",
            f,
        ],
        &[f, why],
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    let _ = std::fs::remove_file(&file);
}

#[test]
fn a_missing_firmware_image_leaves_no_output_directory() {
    let mb = scenario("mb");
    for link in [
        "qemu:/nonexistent/flybrain.elf",
        "qemu-stm32f405:/nonexistent/flybrain.elf",
    ] {
        let out = temp("no-image");
        fails(
            &[
                "run",
                path_str(&mb),
                "--link",
                link,
                "--out",
                path_str(&out),
            ],
            &[
                "no firmware image at /nonexistent/flybrain.elf",
                "cargo xtask firmware",
            ],
        );
        assert!(!out.exists(), "{link}: {} was created", out.display());
        fails(
            &[
                "batch",
                path_str(&mb),
                "--seeds",
                "1..2",
                "--link",
                link,
                "--out",
                path_str(&out),
            ],
            &["no firmware image"],
        );
        assert!(!out.exists(), "{link}: {} was created", out.display());
    }
}

#[test]
fn a_link_run_says_that_it_records_no_neurons_and_cleans_up_when_it_fails() {
    let help = host_sim(&["run", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("not in this process") && text.contains("no neurons.csv"),
        "{text}"
    );
    // Nothing listens on port 1: the note, then the error, and no directory.
    let out = temp("tcp");
    let err = fails(
        &[
            "run",
            path_str(&scenario("mb")),
            "--link",
            "tcp:127.0.0.1:1",
            "--out",
            path_str(&out),
        ],
        &["tcp:127.0.0.1:1"],
    );
    assert!(
        err.contains("note: with --link tcp:127.0.0.1:1") && err.contains("no neurons.csv"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_reused_output_directory_is_reported_with_the_files_this_run_did_not_write() {
    let out = temp("stale");
    let mb = scenario("mb");
    let first = host_sim(&["run", path_str(&mb), "--out", path_str(&out)]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(!stderr(&first).contains("warning"), "{}", stderr(&first));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let second = host_sim(&[
        "run",
        path_str(&mb),
        "--out",
        path_str(&out),
        "--no-neurons",
    ]);
    assert!(second.status.success(), "{}", stderr(&second));
    let err = stderr(&second);
    assert!(
        err.contains("warning") && err.contains("mixes runs"),
        "{err}"
    );
    for stale in ["neurons.csv", "mb_potentials.png", "bsn.png"] {
        assert!(err.contains(stale), "{stale} not in {err}");
        // Reported, not deleted.
        assert!(out.join(stale).exists());
    }
    for ours in ["steps.csv", "summary.json", "notes.txt"] {
        assert!(!err.contains(ours), "{ours} in {err}");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn neuron_options_out_of_range_are_refused_by_name() {
    let csv = temp("neuron.csv");
    let c = path_str(&csv);
    let ok = ["neuron", "--current", "constant:30", "--out", c];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        let mut a = ok.to_vec();
        a.extend_from_slice(extra);
        a
    };
    fails(&with(&["--steps", "0"]), &["--steps", "1..="]);
    fails(&with(&["--substeps", "0"]), &["--substeps", "1..="]);
    fails(&with(&["--h", "1e9"]), &["--h", "at most 10"]);
    fails(&with(&["--h", "0"]), &["--h", "more than 0"]);
    fails(
        &["neuron", "--current", "ramp:1:2:3", "--out", c],
        &["--current", "ramp[:SLOPE[:START]]"],
    );
    fails(
        &[
            "neuron",
            "--current",
            "constant:1e300",
            "--arith",
            "fixed",
            "--out",
            c,
        ],
        &["--current", "1e300", "32767", "--arith f64"],
    );
    assert!(!csv.exists(), "a refused trace wrote {c}");
    // In range, the trace is written.
    let out = host_sim(&with(&["--steps", "10", "--substeps", "2", "--h", "10"]));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 10, "{text}");
    let _ = std::fs::remove_file(&csv);
}

#[test]
fn zero_robot_steps_or_episodes_are_refused_by_name() {
    let out = temp("zero");
    fails(
        &["accuracy", "--robot-steps", "0", "--out", path_str(&out)],
        &["--robot-steps", "1.."],
    );
    fails(
        &[
            "throughput",
            path_str(&scenario("mb")),
            "--episodes",
            "0",
            "--out",
            path_str(&out),
        ],
        &["--episodes", "1..="],
    );
    assert!(!out.exists());
}

#[test]
fn a_field_set_on_the_command_line_reaches_the_run_and_its_config_toml() {
    let rescue = scenario("rescue");
    let out = temp("set");
    let ok = host_sim(&[
        "run",
        path_str(&rescue),
        "--out",
        path_str(&out),
        "--no-neurons",
        "--set",
        "brain.motion.step_max_mm=400",
        "--set",
        "robot_steps=30",
        "--set",
        "brain.mb.ltp_gate=always",
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let config = std::fs::read_to_string(out.join("config.toml")).expect("config.toml");
    for line in [
        "step_max_mm = 400",
        "robot_steps = 30",
        "ltp_gate = \"always\"",
    ] {
        assert!(config.contains(line), "{line} not in config.toml");
    }
    // Every robot step of the episode kept to the shorter drive.
    let steps = std::fs::read_to_string(out.join("steps.csv")).expect("steps.csv");
    let mut rows = steps.lines();
    let header: Vec<&str> = rows.next().expect("a header").split(',').collect();
    let col = header
        .iter()
        .position(|&h| h == "forward_mm")
        .expect("forward_mm");
    let forward: Vec<i32> = rows
        .map(|r| {
            r.split(',')
                .nth(col)
                .expect("a column")
                .parse()
                .expect("mm")
        })
        .collect();
    assert_eq!(forward.len(), 30);
    assert!(forward.iter().all(|f| f.abs() <= 400), "{forward:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_field_set_wrongly_is_named_and_nothing_is_written() {
    let rescue = scenario("rescue");
    let out = temp("set-bad");
    for (set, words) in [
        (
            "brain.mb.g_inn=3",
            &["--set brain.mb.g_inn=3", "`brain.mb.g_inn`: unknown"][..],
        ),
        (
            "robot.wheels=4",
            &["--set robot.wheels=4", "unknown field `wheels`"],
        ),
        (
            "objects.9.x_m=1",
            &["`objects` has 7 entries, 0 to 6: not 9"],
        ),
        (
            "robot_steps.a=1",
            &["`robot_steps` is a value, not a table"],
        ),
        ("robot_steps=0", &["field `robot_steps`"]),
        ("brain", &["is not FIELD=VALUE"]),
    ] {
        fails(
            &[
                "run",
                path_str(&rescue),
                "--out",
                path_str(&out),
                "--set",
                set,
            ],
            words,
        );
        assert!(!out.exists(), "--set {set} left {}", out.display());
    }
}

#[test]
fn a_batch_records_what_it_ran_with_its_settings() {
    let mb = scenario("mb");
    let out = temp("batch-set");
    let ok = host_sim(&[
        "batch",
        path_str(&mb),
        "--seeds",
        "1..2",
        "--out",
        path_str(&out),
        "--set",
        "brain.mb.g_in=44",
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let config = std::fs::read_to_string(out.join("config.toml")).expect("config.toml");
    assert!(config.contains("seeds 1..2"), "{config}");
    assert!(config.contains("g_in = 44.0"), "{config}");
    // It is a scenario: it runs as one.
    host_sim::scenario::Scenario::load(&out.join("config.toml")).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&out);
}
