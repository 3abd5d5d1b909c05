//! The model's parameters in scenario files: `[brain.mb]`, `[brain.bsn]`, `[brain.eval]`,
//! `[brain.pb]`, `[brain.fb]` and `[brain.motion]` set any field of the brain preset's
//! `MbConfig`, `BsnConfig`, `EvalConfig`, `PbConfig`, `FbConfig` and `MotionConfig`
//! (brain-core's config structs, with their names and units; angles in degrees, as
//! `…_deg`). A field left out keeps the preset's value, so a scenario names only what it
//! changes (on the command line: `--set brain.mb.stdp.a_plus=1.0`):
//!
//! ```toml
//! [brain.mb.stdp]
//! a_plus = 1.0          # potentiation amplitude (docs/decisions/0003)
//!
//! [brain.motion.explore]
//! turn_max_deg = 90.0   # largest turn between two exploration runs
//! ```
//!
//! A run's config.toml lists every field of the six sections with the value the brain used,
//! so it documents the whole model and runs again as a scenario. Unknown fields, values of
//! the wrong kind and values the model cannot use are errors that name the field. The
//! firmware builds only its presets: a scenario that changes the model runs in-process
//! (`--link` refuses it).

use brain_core::BrainConfig;
use serde::Serialize;
use serde::de::DeserializeOwned;
use toml::{Table, Value};

use crate::scenario::BrainOverrides;

/// The largest magnitude of a parameter: 16.16 fixed point holds up to ±32768.
pub const MAX_MAGNITUDE: f64 = 32767.0;

/// The most network steps per robot step a scenario may ask of a network (the paper's 100,
/// times 100).
pub const MAX_STEPS_PER_ROBOT_STEP: u32 = 10_000;

/// The most Euler sub-steps per network step.
pub const MAX_SUBSTEPS: u16 = 1_000;

/// `cfg` with the scenario's tables laid over it.
///
/// Without tables there is nothing to do: the presets pass the checks (tested), and every
/// episode of a batch builds its brain configuration through here.
pub fn apply<const N: usize>(cfg: &mut BrainConfig<N>, b: &BrainOverrides) -> Result<(), String> {
    let tables = [&b.mb, &b.bsn, &b.eval, &b.pb, &b.fb, &b.motion];
    if tables.iter().all(|t| t.is_none()) {
        return Ok(());
    }
    cfg.mb = overlay(&cfg.mb, b.mb.as_ref(), "brain.mb")?;
    cfg.bsn = overlay(&cfg.bsn, b.bsn.as_ref(), "brain.bsn")?;
    cfg.eval = overlay(&cfg.eval, b.eval.as_ref(), "brain.eval")?;
    cfg.pb = overlay(&cfg.pb, b.pb.as_ref(), "brain.pb")?;
    cfg.fb = overlay(&cfg.fb, b.fb.as_ref(), "brain.fb")?;
    cfg.motion = overlay(&cfg.motion, b.motion.as_ref(), "brain.motion")?;
    check(cfg)
}

/// `b` with its six model tables listing every field of `cfg`: the `[brain]` of a resolved
/// config.toml.
pub fn listed<const N: usize>(b: &BrainOverrides, cfg: &BrainConfig<N>) -> BrainOverrides {
    BrainOverrides {
        mb: Some(table_of(&cfg.mb)),
        bsn: Some(table_of(&cfg.bsn)),
        eval: Some(table_of(&cfg.eval)),
        pb: Some(table_of(&cfg.pb)),
        fb: Some(table_of(&cfg.fb)),
        motion: Some(table_of(&cfg.motion)),
        ..b.clone()
    }
}

/// The six sections of `cfg` as tables, by name (for the checks of every number).
fn tables<const N: usize>(cfg: &BrainConfig<N>) -> [(&'static str, Table); 6] {
    [
        ("mb", table_of(&cfg.mb)),
        ("bsn", table_of(&cfg.bsn)),
        ("eval", table_of(&cfg.eval)),
        ("pb", table_of(&cfg.pb)),
        ("fb", table_of(&cfg.fb)),
        ("motion", table_of(&cfg.motion)),
    ]
}

/// A config struct as a TOML table (every config struct serializes to one).
fn table_of<T: Serialize>(x: &T) -> Table {
    match Value::try_from(x) {
        Ok(Value::Table(t)) => t,
        // A struct always serializes to a table; nothing else reaches here.
        _ => Table::new(),
    }
}

/// `base` with the fields of `user` replaced; `section` names the table in errors.
fn overlay<T: Serialize + DeserializeOwned + Clone>(
    base: &T,
    user: Option<&Table>,
    section: &str,
) -> Result<T, String> {
    let Some(user) = user else {
        return Ok(base.clone());
    };
    let read = |user: &Table| -> Result<T, String> {
        let mut merged = table_of(base);
        merge(&mut merged, user, section)?;
        Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| e.message().trim_end().to_string())
    };
    read(user).map_err(|e| {
        // The preset reads back, so one of the values the scenario set is wrong: name the
        // first one that fails alone.
        let culprit = leaves(user, "")
            .into_iter()
            .find_map(|(path, alone)| read(&alone).err().map(|e| (path, e)));
        match culprit {
            Some((_, e)) if e.starts_with("field `") => e,
            Some((path, e)) => format!("field `{section}{path}`: {e}"),
            None => format!("field `{section}`: {e}"),
        }
    })
}

/// Each value in `t` that is not itself a table, with its path below `t` (`.a.b`) and a
/// table that sets it alone.
fn leaves(t: &Table, path: &str) -> Vec<(String, Table)> {
    let mut out = Vec::new();
    for (key, value) in t {
        let here = format!("{path}.{key}");
        let nested: Vec<(String, Value)> = match value {
            Value::Table(inner) if !inner.is_empty() => leaves(inner, &here)
                .into_iter()
                .map(|(p, alone)| (p, Value::Table(alone)))
                .collect(),
            _ => vec![(here.clone(), value.clone())],
        };
        for (p, v) in nested {
            let mut alone = Table::new();
            alone.insert(key.clone(), v);
            out.push((p, alone));
        }
    }
    out
}

/// Lays `user` over `base`, field by field; `path` is `base`'s place in the scenario.
///
/// Tables merge; any other value replaces the preset's (a list is replaced whole). A field
/// the preset does not have is unknown. A whole number where the preset has a fraction is
/// taken as that number; a fraction where it has a whole number is an error. An enum with
/// data is a table of one field named after its variant (`ltp_gate = { reinforcement = {
/// threshold = 0.1 } }`): a table of one field that names another variant replaces it, as
/// does a plain variant (`ltp_gate = "always"`).
fn merge(base: &mut Table, user: &Table, path: &str) -> Result<(), String> {
    for (key, value) in user {
        let field = format!("{path}.{key}");
        let Some(preset) = base.get_mut(key) else {
            let known: Vec<String> = base.keys().map(|k| format!("`{k}`")).collect();
            return Err(format!(
                "field `{field}`: unknown; `{path}` has {}",
                known.join(", ")
            ));
        };
        match (&mut *preset, value) {
            (Value::Table(p), Value::Table(u)) => {
                let other_variant = p.len() == 1 && u.len() == 1 && p.keys().ne(u.keys());
                if other_variant {
                    *preset = value.clone();
                } else {
                    merge(p, u, &field)?;
                }
            }
            (Value::Float(_), Value::Integer(i)) => *preset = Value::Float(*i as f64),
            (Value::Integer(_), Value::Float(x)) => {
                return Err(format!(
                    "field `{field}`: must be a whole number, not {x:?}"
                ));
            }
            (Value::Table(_) | Value::Array(_), Value::Float(_) | Value::Integer(_))
            | (Value::Float(_) | Value::Integer(_), Value::Table(_) | Value::Array(_)) => {
                return Err(format!(
                    "field `{field}`: expected {}, not {}",
                    kind(preset),
                    kind(value)
                ));
            }
            _ => *preset = value.clone(),
        }
    }
    Ok(())
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "a whole number",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "a list",
        Value::Table(_) => "a table",
    }
}

/// Values the model cannot use: every number finite and within ±[`MAX_MAGNITUDE`], time
/// constants and steps positive, fractions in `[0, 1]`, counts at least 1.
fn check<const N: usize>(cfg: &BrainConfig<N>) -> Result<(), String> {
    for (name, t) in tables(cfg) {
        numbers_in_range(&Value::Table(t), &format!("brain.{name}"))?;
    }
    let positive = |field: &str, v: f64| {
        if v > 0.0 {
            Ok(())
        } else {
            Err(format!("field `{field}`: must be above 0, not {v}"))
        }
    };
    let non_negative = |field: &str, v: f64| {
        if v >= 0.0 {
            Ok(())
        } else {
            Err(format!("field `{field}`: must not be negative, not {v}"))
        }
    };
    let fraction = |field: &str, v: f64| {
        if (0.0..=1.0).contains(&v) {
            Ok(())
        } else {
            Err(format!("field `{field}`: must lie in [0, 1], not {v}"))
        }
    };
    let count = |field: &str, v: u64, max: u64| {
        if (1..=max).contains(&v) {
            Ok(())
        } else {
            Err(format!("field `{field}`: must be 1 to {max}, not {v}"))
        }
    };
    for (path, n) in [
        ("brain.mb.neuron", &cfg.mb.neuron),
        ("brain.bsn.neuron", &cfg.bsn.neuron),
    ] {
        positive(&format!("{path}.h"), n.h)?;
        count(
            &format!("{path}.substeps"),
            n.substeps.into(),
            MAX_SUBSTEPS.into(),
        )?;
        if !(n.v_min < n.c && n.c < n.v_peak) {
            return Err(format!(
                "field `{path}.c`: the reset {} must lie between `v_min` ({}) and `v_peak` ({})",
                n.c, n.v_min, n.v_peak
            ));
        }
        if !(n.v_min <= n.v0 && n.v0 < n.v_peak) {
            return Err(format!(
                "field `{path}.v0`: {} must lie from `v_min` ({}) to below `v_peak` ({})",
                n.v0, n.v_min, n.v_peak
            ));
        }
    }
    positive("brain.mb.synapse.tau", cfg.mb.synapse.tau)?;
    positive("brain.bsn.synapse.tau", cfg.bsn.synapse.tau)?;
    let st = &cfg.mb.stdp;
    non_negative("brain.mb.stdp.a_plus", st.a_plus)?;
    non_negative("brain.mb.stdp.a_minus", st.a_minus)?;
    positive("brain.mb.stdp.tau_plus", st.tau_plus)?;
    positive("brain.mb.stdp.tau_minus", st.tau_minus)?;
    non_negative("brain.mb.stdp.w_init", st.w_init)?;
    if st.w_max < st.w_init {
        return Err(format!(
            "field `brain.mb.stdp.w_max`: {} is below `w_init` ({})",
            st.w_max, st.w_init
        ));
    }
    fraction("brain.mb.stdp.decay", st.decay)?;
    count(
        "brain.mb.stdp.decay_period",
        st.decay_period.into(),
        u32::MAX.into(),
    )?;
    count(
        "brain.mb.steps_per_robot_step",
        cfg.mb.steps_per_robot_step.into(),
        MAX_STEPS_PER_ROBOT_STEP.into(),
    )?;
    count(
        "brain.mb.min_spikes",
        cfg.mb.min_spikes.into(),
        u16::MAX.into(),
    )?;
    if let brain_core::mb::LtpGate::Reinforcement { threshold } = cfg.mb.ltp_gate {
        non_negative("brain.mb.ltp_gate.reinforcement.threshold", threshold)?;
    }
    non_negative("brain.bsn.noise_sigma", cfg.bsn.noise_sigma)?;
    count(
        "brain.bsn.window",
        cfg.bsn.window.into(),
        MAX_STEPS_PER_ROBOT_STEP.into(),
    )?;
    count(
        "brain.bsn.steps_per_robot_step",
        cfg.bsn.steps_per_robot_step.into(),
        MAX_STEPS_PER_ROBOT_STEP.into(),
    )?;
    // One recording row per network step holds both networks (neurons.csv): they step
    // together, as in the paper (100 each per robot step).
    if cfg.bsn.steps_per_robot_step != cfg.mb.steps_per_robot_step {
        return Err(format!(
            "field `brain.bsn.steps_per_robot_step`: {} differs from \
             `brain.mb.steps_per_robot_step` ({}); both networks run the same network steps",
            cfg.bsn.steps_per_robot_step, cfg.mb.steps_per_robot_step
        ));
    }
    non_negative("brain.eval.k_eval", cfg.eval.k_eval)?;
    if let Some((j, &d)) = cfg.eval.serves.iter().enumerate().find(|(_, d)| **d >= N) {
        return Err(format!(
            "field `brain.eval.serves[{j}]`: drive {d} does not exist (this brain has {N}, from 0)"
        ));
    }
    let fb = &cfg.fb;
    non_negative("brain.fb.increment", fb.increment)?;
    non_negative("brain.fb.decrement", fb.decrement)?;
    non_negative("brain.fb.plateau_decrement", fb.plateau_decrement)?;
    non_negative("brain.fb.escape_threshold", fb.escape_threshold)?;
    fraction("brain.fb.decay", fb.decay)?;
    if fb.punished_from > 10_000 {
        return Err(format!(
            "field `brain.fb.punished_from`: a level in ten-thousandths, at most 10000, not {}",
            fb.punished_from
        ));
    }
    count("brain.pb.range_mm", cfg.pb.range_mm.into(), u16::MAX.into())?;
    let m = &cfg.motion;
    for (field, v) in [
        ("step_max_mm", m.step_max_mm),
        ("speed_mm_s", m.speed_mm_s),
        ("escape_speed_mm_s", m.escape_speed_mm_s),
        ("home_radius_mm", m.home_radius_mm),
        ("corridor_half_width_mm", m.corridor_half_width_mm),
        ("explore.first_run_mm", m.explore.first_run_mm),
    ] {
        count(&format!("brain.motion.{field}"), v.into(), u16::MAX.into())?;
    }
    if m.explore.run_max_mm < m.explore.first_run_mm {
        return Err(format!(
            "field `brain.motion.explore.run_max_mm`: {} is below `first_run_mm` ({})",
            m.explore.run_max_mm, m.explore.first_run_mm
        ));
    }
    Ok(())
}

/// Every number in `v` finite and within ±[`MAX_MAGNITUDE`] (whole numbers are bounded by
/// their types already).
fn numbers_in_range(v: &Value, path: &str) -> Result<(), String> {
    match v {
        Value::Float(x) if !(-MAX_MAGNITUDE..=MAX_MAGNITUDE).contains(x) => Err(format!(
            "field `{path}`: {x} is out of range: a parameter lies within ±{MAX_MAGNITUDE} \
             (16.16 fixed point)"
        )),
        Value::Table(t) => t
            .iter()
            .try_for_each(|(k, v)| numbers_in_range(v, &format!("{path}.{k}"))),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, v)| numbers_in_range(v, &format!("{path}[{i}]"))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn overrides(text: &str) -> BrainOverrides {
        toml::from_str(text).expect("a [brain] table")
    }

    fn applied(text: &str) -> Result<BrainConfig<2>, String> {
        let mut cfg = BrainConfig::rescue();
        apply(&mut cfg, &overrides(text)).map(|()| cfg)
    }

    #[test]
    fn no_tables_leave_the_preset_as_it_is() {
        assert_eq!(applied(""), Ok(BrainConfig::rescue()));
    }

    #[test]
    fn every_preset_passes_the_checks() {
        for cfg in [
            BrainConfig::rescue(),
            BrainConfig::olfactory(),
            BrainConfig::visual(),
            BrainConfig::ellipsoid(),
        ] {
            assert_eq!(check(&cfg), Ok(()));
        }
        assert_eq!(check(&BrainConfig::<4>::bsn_test()), Ok(()));
    }

    #[test]
    fn a_field_set_changes_that_field_only() {
        let cfg = applied("[mb.stdp]\na_plus = 1\n[motion.explore]\nturn_max_deg = 90.0\n")
            .expect("valid");
        let mut want = BrainConfig::rescue();
        want.mb.stdp.a_plus = 1.0;
        want.motion.explore.turn_max = 16384;
        assert_eq!(cfg, want);
    }

    #[test]
    fn an_enum_switches_variant() {
        let cfg = applied("[mb]\nltp_gate = \"always\"\n").expect("valid");
        assert_eq!(cfg.mb.ltp_gate, brain_core::mb::LtpGate::Always);
        let cfg = applied("[mb.ltp_gate.reinforcement]\nthreshold = 0.3\n").expect("valid");
        assert_eq!(
            cfg.mb.ltp_gate,
            brain_core::mb::LtpGate::Reinforcement { threshold: 0.3 }
        );
        let cfg = applied("[pb]\nfront_half_angle_deg = 60.0\n").expect("valid");
        assert_eq!(cfg.pb.front_half_angle, 10923);
        let cfg = applied("[fb]\ncredit = \"uniform\"\n").expect("valid");
        assert_eq!(cfg.fb.credit, brain_core::fb::FbCredit::Uniform);
    }

    #[test]
    fn a_matrix_is_replaced_whole_and_must_be_square() {
        let cfg = applied("[bsn]\nw = [[10, 2], [2, 10]]\n").expect("valid");
        assert_eq!(cfg.bsn.w, [[10.0, 2.0], [2.0, 10.0]]);
        let e = applied("[bsn]\nw = [[10, 2], [2, 10], [1, 1]]\n").unwrap_err();
        assert!(
            e.contains("`brain.bsn.w`") && e.contains("2 rows of 2"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_field() {
        for (text, words) in [
            ("[mb]\ng_inn = 3\n", ["`brain.mb.g_inn`", "unknown"]),
            (
                "[mb.neuron]\nh = -0.5\n",
                ["`brain.mb.neuron.h`", "above 0"],
            ),
            (
                "[mb.neuron]\nsubsteps = 1.5\n",
                ["`brain.mb.neuron.substeps`", "whole"],
            ),
            (
                "[mb.stdp]\nw_max = 0.01\n",
                ["`brain.mb.stdp.w_max`", "w_init"],
            ),
            (
                "[mb.stdp]\ndecay = 2\n",
                ["`brain.mb.stdp.decay`", "[0, 1]"],
            ),
            ("[mb]\ng_in = 1e9\n", ["`brain.mb.g_in`", "out of range"]),
            ("[mb]\ng_in = nan\n", ["`brain.mb.g_in`", "out of range"]),
            ("[mb]\nsynapse = 3\n", ["`brain.mb.synapse`", "a table"]),
            ("[bsn]\nwindow = 0\n", ["`brain.bsn.window`", "1 to"]),
            (
                "[mb]\nsteps_per_robot_step = 50\n",
                ["`brain.bsn.steps_per_robot_step`", "differs"],
            ),
            (
                "[eval]\nserves = [0, 2]\n",
                ["`brain.eval.serves[1]`", "does not exist"],
            ),
            (
                "[eval]\nserves = [0]\n",
                ["`brain.eval.serves`", "2 values"],
            ),
            (
                "[motion]\nstep_max_mm = 70000\n",
                ["`brain.motion.step_max_mm`", "u16"],
            ),
            (
                "[motion.explore]\nturn_max_deg = 400\n",
                ["`brain.motion.explore.turn_max_deg`", "0 to 359.99 degrees"],
            ),
            (
                "[motion.explore]\nrun_max_mm = 500\n",
                ["`brain.motion.explore.run_max_mm`", "first_run_mm"],
            ),
            ("[mb.neuron]\nc = 40\n", ["`brain.mb.neuron.c`", "v_peak"]),
        ] {
            let e = applied(text).unwrap_err();
            for w in words {
                assert!(e.contains(w), "{text}: {e}");
            }
        }
    }

    #[test]
    fn the_listed_tables_read_back_as_the_same_model() {
        let given = overrides("[motion]\navoid_turn_deg = 45.0\n");
        let mut cfg = BrainConfig::rescue();
        apply(&mut cfg, &given).expect("valid");
        let text = toml::to_string(&listed(&given, &cfg)).expect("writable");
        let mut again = BrainConfig::rescue();
        apply(&mut again, &overrides(&text)).expect("its own listing is valid");
        assert_eq!(again, cfg);
    }
}
