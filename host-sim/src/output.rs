//! The files a run writes: config.toml (the resolved scenario), steps.csv, neurons.csv,
//! summary.json and the figures.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::scenario::{FEATURE_NAMES, Scenario};
use crate::sim::{Episode, RunOptions};

/// A file that could not be written, named.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

fn fail(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Creates the output directory `dir` (and its parents) unless it is one already. The error
/// names the directory and says why it could not be created: that it (or a parent) exists
/// and is not a directory, or what the system said.
pub fn create_output_dir(dir: &Path) -> Result<(), OutputError> {
    let fail = |why: String| OutputError {
        path: dir.to_path_buf(),
        message: format!("cannot create the output directory: {why}"),
    };
    match fs::metadata(dir) {
        Ok(m) if m.is_dir() => return Ok(()),
        Ok(_) => return Err(fail("it exists and is not a directory".into())),
        Err(_) => {}
    }
    fs::create_dir_all(dir).map_err(|e| {
        // A parent that is a file: name it rather than "Not a directory".
        let file = dir
            .ancestors()
            .skip(1)
            .filter(|a| !a.as_os_str().is_empty())
            .find(|a| a.exists())
            .filter(|a| !a.is_dir());
        match file {
            Some(a) => fail(format!("{} exists and is not a directory", a.display())),
            None => fail(e.to_string()),
        }
    })
}

/// The files a run writes besides its figures ([`crate::figures::FIGURE_NAMES`]):
/// [`write_run`]'s, and with the firmware under QEMU its raw and decoded log.
pub const RUN_FILES: [&str; 6] = [
    "config.toml",
    "steps.csv",
    "neurons.csv",
    "summary.json",
    "firmware.defmt",
    "firmware.log",
];

/// The files `host-sim batch` writes.
pub const BATCH_FILES: [&str; 2] = ["batch.csv", "batch.json"];

/// The files `host-sim accuracy` writes.
pub const ACCURACY_FILES: [&str; 3] = ["accuracy.csv", "accuracy.json", "accuracy.md"];

/// The files `host-sim throughput` writes.
pub const THROUGHPUT_FILES: [&str; 4] = [
    "throughput.csv",
    "throughput.json",
    "throughput.svg",
    "throughput.png",
];

/// Every file name a host-sim command can write into its output directory.
pub fn known_outputs() -> Vec<String> {
    let figures = crate::figures::FIGURE_NAMES
        .iter()
        .flat_map(|f| [format!("{f}.svg"), format!("{f}.png")]);
    RUN_FILES
        .iter()
        .map(|f| f.to_string())
        .chain(figures)
        .chain(
            BATCH_FILES
                .iter()
                .chain(&ACCURACY_FILES)
                .chain(&THROUGHPUT_FILES)
                .map(|f| f.to_string()),
        )
        .collect()
}

/// The host-sim output files in `dir` that are not among `written` (the files this run
/// wrote there): left by an earlier run, so that `dir` mixes runs. Names, in the order of
/// [`known_outputs`]; other files are the user's and not listed.
pub fn stale_outputs(dir: &Path, written: &[PathBuf]) -> Vec<String> {
    known_outputs()
        .into_iter()
        .filter(|name| {
            let ours = written
                .iter()
                .any(|w| w.file_name().is_some_and(|n| n == name.as_str()));
            !ours && dir.join(name).exists()
        })
        .collect()
}

/// The text of a config.toml: `scenario` resolved (every field, every model parameter with
/// the value the brain uses, `seed` as given), under a comment that says it is that of
/// `about`. It runs again as a scenario.
pub fn resolved_config(scenario: &Scenario, seed: u64, about: &str) -> Result<String, String> {
    let mut resolved = scenario.clone();
    resolved.seed = seed;
    // Every model parameter with the value the brain used (crate::model).
    resolved.brain = crate::sim::listed_brain(scenario)?;
    let mut text = format!(
        "# Resolved scenario of {about}.\n\
         # The [brain.*] tables list every model parameter with the value the brain used.\n"
    );
    text += &toml::to_string(&resolved).map_err(|e| e.to_string())?;
    Ok(text)
}

/// Writes everything of an episode into `dir` (created if needed); returns the files.
pub fn write_run(
    dir: &Path,
    scenario: &Scenario,
    opts: &RunOptions,
    ep: &Episode,
) -> Result<Vec<PathBuf>, OutputError> {
    create_output_dir(dir)?;
    let mut files = Vec::new();

    // The resolved scenario, with the seed and arithmetic actually used.
    let path = dir.join("config.toml");
    let about = format!(
        "this run: arithmetic = \"{}\", seed = {}",
        opts.arith.name(),
        opts.seed
    );
    let text = resolved_config(scenario, opts.seed, &about).map_err(|e| fail(&path, e))?;
    fs::write(&path, text).map_err(|e| fail(&path, e))?;
    files.push(path);

    let path = dir.join("steps.csv");
    write_steps(&path, ep).map_err(|e| fail(&path, e))?;
    files.push(path);

    if !ep.recording.neurons.is_empty() {
        let path = dir.join("neurons.csv");
        write_neurons(&path, ep).map_err(|e| fail(&path, e))?;
        files.push(path);
    }

    let path = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&ep.summary).map_err(|e| fail(&path, e))?;
    fs::write(&path, json + "\n").map_err(|e| fail(&path, e))?;
    files.push(path);

    let figures = crate::figures::write_figures(&ep.recording, dir).map_err(|e| OutputError {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    files.extend(figures);
    Ok(files)
}

fn write_steps(path: &Path, ep: &Episode) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = csv::Writer::from_path(path)?;
    let mut header: Vec<String> = [
        "step",
        "true_x_mm",
        "true_y_mm",
        "true_heading_deg",
        "odom_x_mm",
        "odom_y_mm",
        "odom_heading_deg",
        "true_r_mm",
        "true_nu_deg",
        "eb_r_mm",
        "eb_nu_deg",
        "eb_world_x_mm",
        "eb_world_y_mm",
        "odor1",
        "odor2",
        "punishment",
        "reward",
        "battery",
        "detections",
        "behavior",
        "reason",
        "turn_deg",
        "forward_mm",
        "collided",
        "spikes_odor1",
        "spikes_odor2",
        "spikes_punishment",
        "spikes_reward",
        "spikes_escape",
        "spikes_approach",
        "w_odor1_escape",
        "w_odor1_approach",
        "w_odor2_escape",
        "w_odor2_approach",
        "selected",
    ]
    .map(String::from)
    .to_vec();
    let n = ep.recording.steps.first().map_or(0, |r| r.drives.len());
    for j in 0..n {
        header.push(format!("drive{}", j + 1));
        header.push(format!("wta_spikes{}", j + 1));
    }
    for name in FEATURE_NAMES {
        header.push(format!("pv_{name}"));
    }
    header.push("digest".into());
    w.write_record(&header)?;
    for r in &ep.recording.steps {
        let mut row: Vec<String> = vec![
            r.step.to_string(),
            format!("{:.1}", r.true_x_mm),
            format!("{:.1}", r.true_y_mm),
            format!("{:.2}", r.true_heading_deg),
            r.odom_x_mm.to_string(),
            r.odom_y_mm.to_string(),
            format!("{:.2}", r.odom_heading_deg),
            format!("{:.1}", r.true_r_mm),
            format!("{:.2}", r.true_nu_deg),
            format!("{:.0}", r.eb_r_mm),
            format!("{:.2}", r.eb_nu_deg),
            format!("{:.1}", r.eb_world_x_mm),
            format!("{:.1}", r.eb_world_y_mm),
            format!("{:.4}", r.odor[0]),
            format!("{:.4}", r.odor[1]),
            format!("{:.4}", r.punishment),
            format!("{:.4}", r.reward),
            format!("{:.4}", r.battery),
            r.detections.to_string(),
            r.behavior.clone(),
            r.reason.clone(),
            format!("{:.2}", r.turn_deg),
            r.forward_mm.to_string(),
            r.collided.to_string(),
        ];
        row.extend(r.mb_spikes.iter().map(|s| s.to_string()));
        row.extend(r.weights.iter().flatten().map(|w| format!("{w:.5}")));
        row.push(r.selected.map_or(String::new(), |s| (s + 1).to_string()));
        for j in 0..n {
            row.push(format!("{:.4}", r.drives.get(j).copied().unwrap_or(0.0)));
            row.push(r.bsn_spikes.get(j).copied().unwrap_or(0).to_string());
        }
        // Per feature: every remembered value and its PV, "value:pv" joined by spaces.
        for k in 0..FEATURE_NAMES.len() {
            let cell = r.fb_values.get(k).map_or(String::new(), |vals| {
                vals.iter()
                    .map(|(v, pv)| format!("{v}:{pv:.2}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            });
            row.push(cell);
        }
        row.push(format!("{:016x}", r.digest));
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

fn write_neurons(path: &Path, ep: &Episode) -> Result<(), Box<dyn std::error::Error>> {
    let file = fs::File::create(path)?;
    let mut out = std::io::BufWriter::new(file);
    let n = ep
        .recording
        .neurons
        .first()
        .map_or(0, |s| s.bsn_wta_v.len());
    let mut header = String::from(
        "robot_step,network_step,v_odor1,v_odor2,v_punishment,v_reward,v_escape,v_approach,\
         s_odor1,s_odor2,s_punishment,s_reward,s_escape,s_approach",
    );
    for j in 0..n {
        header += &format!(",v_input{0},v_wta{0},s_wta{0}", j + 1);
    }
    writeln!(out, "{header}")?;
    for s in &ep.recording.neurons {
        write!(out, "{},{}", s.robot_step, s.network_step)?;
        for v in s.mb_v {
            write!(out, ",{v:.3}")?;
        }
        for sp in s.mb_spiked {
            write!(out, ",{}", u8::from(sp))?;
        }
        for j in 0..n {
            write!(
                out,
                ",{:.3},{:.3},{}",
                s.bsn_input_v.get(j).copied().unwrap_or(0.0),
                s.bsn_wta_v.get(j).copied().unwrap_or(0.0),
                u8::from(s.bsn_wta_spiked.get(j).copied().unwrap_or(false))
            )?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Arith, run};

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("flybrain-output-{name}-{}", std::process::id()))
    }

    #[test]
    fn the_output_directory_is_made_or_refused_by_name() {
        let base = temp("dir");
        let _ = fs::remove_dir_all(&base);
        let nested = base.join("a/b");
        create_output_dir(&nested).unwrap();
        assert!(nested.is_dir());
        // A directory already there is fine.
        create_output_dir(&nested).unwrap();
        let file = base.join("file");
        fs::write(&file, "mine").unwrap();
        let e = create_output_dir(&file).unwrap_err().to_string();
        assert!(
            e.starts_with(&file.display().to_string())
                && e.contains("cannot create the output directory")
                && e.contains("it exists and is not a directory"),
            "{e}"
        );
        let e = create_output_dir(&file.join("sub"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("{} exists and is not a directory", file.display())),
            "{e}"
        );
        assert_eq!(fs::read_to_string(&file).unwrap(), "mine");
        let _ = fs::remove_dir_all(&base);
    }

    #[test]
    fn every_file_a_run_writes_is_known_and_earlier_ones_are_found_stale() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/fb-color.toml");
        let s = Scenario::load(&path).unwrap();
        let dir = temp("stale");
        let _ = fs::remove_dir_all(&dir);
        let opts = |neurons| RunOptions {
            seed: s.seed,
            arith: Arith::Fixed,
            neurons,
        };
        // With neurons the scenario draws every figure.
        let files = write_run(&dir, &s, &opts(true), &run(&s, opts(true))).unwrap();
        let known = known_outputs();
        for f in &files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            assert!(known.contains(&name), "{name} is not in known_outputs()");
        }
        assert_eq!(
            files.len(),
            RUN_FILES.len() - 2 + 2 * crate::figures::FIGURE_NAMES.len()
        );
        assert!(stale_outputs(&dir, &files).is_empty());
        // Without neurons, into the same directory: the earlier neuron files are left over;
        // the user's own files are not listed.
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        let files = write_run(&dir, &s, &opts(false), &run(&s, opts(false))).unwrap();
        assert_eq!(
            stale_outputs(&dir, &files),
            [
                "neurons.csv",
                "mb_potentials.svg",
                "mb_potentials.png",
                "bsn.svg",
                "bsn.png"
            ]
        );
        let _ = fs::remove_dir_all(&dir);
    }
}
