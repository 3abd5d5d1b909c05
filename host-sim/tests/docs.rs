//! docs/scenarios.md, the scenario file reference, names every field a scenario file has and
//! every value of its enumerations, so that a field added to the code is not left out of it.

use std::collections::BTreeSet;
use std::path::Path;

use host_sim::scenario::{Effect, Experiment, OdometryMode, Scenario, Shape};
use toml::Value;

/// Every key in `v`, at any depth, except the model's tables under `brain` (brain-core's
/// config structs document those).
fn keys(v: &Value, path: &str, out: &mut BTreeSet<String>) {
    const MODEL: [&str; 6] = ["mb", "bsn", "eval", "pb", "fb", "motion"];
    match v {
        Value::Table(t) => {
            for (k, v) in t {
                if path == "brain" && MODEL.contains(&k.as_str()) {
                    continue;
                }
                out.insert(k.clone());
                keys(v, k, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|v| keys(v, path, out)),
        _ => {}
    }
}

#[test]
fn the_scenario_reference_names_every_field_and_value() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let doc = std::fs::read_to_string(root.join("docs/scenarios.md")).expect("the reference");
    // The rescue scenario with every optional field given.
    let mut s = Scenario::load(&root.join("scenarios/rescue.toml")).expect("rescue");
    s.brain.curiosity = Some(0.8);
    s.brain.home_radius_m = Some(0.5);
    s.arena.boxes.truncate(1);
    let value = Value::try_from(&s).expect("a scenario serializes");
    let mut all = BTreeSet::new();
    keys(&value, "", &mut all);
    assert!(all.len() > 40, "{all:?}");
    for k in &all {
        // A field as `name`, a section as `[name]` or `[[name]]`.
        let named = [format!("`{k}`"), format!("`[{k}]`"), format!("`[[{k}]]`")]
            .iter()
            .any(|n| doc.contains(n.as_str()));
        assert!(named, "docs/scenarios.md lacks `{k}`");
    }
    let names = [
        Value::try_from(Experiment::Mb),
        Value::try_from(Experiment::FbColor),
        Value::try_from(Experiment::FbShape),
        Value::try_from(Experiment::EbRandom),
        Value::try_from(Experiment::EbHoming),
        Value::try_from(Experiment::Bsn),
        Value::try_from(Experiment::Rescue),
        Value::try_from(OdometryMode::None),
        Value::try_from(OdometryMode::RandomEachUpdate),
        Value::try_from(OdometryMode::RandomInit),
        Value::try_from(OdometryMode::Constant),
        Value::try_from(Effect::Punishment),
        Value::try_from(Effect::Reward),
        Value::try_from(Effect::Neutral),
        Value::try_from(Shape::BlueT),
        Value::try_from(Shape::BlueInvertedT),
        Value::try_from(Shape::GreenT),
        Value::try_from(Shape::GreenInvertedT),
    ];
    for n in names {
        let n = n.expect("a name");
        let n = n.as_str().expect("a string");
        assert!(
            doc.contains(&format!("`{n}`")),
            "docs/scenarios.md lacks `{n}`"
        );
    }
}
