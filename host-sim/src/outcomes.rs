//! The paper's expected results, judged on a finished episode (MODEL.md §15).
//!
//! Each outcome is a yes/no statement of what the paper reports; the metrics are the numbers
//! behind them. Definitions:
//!
//! | experiment | outcome | true when |
//! |---|---|---|
//! | mb | `odor1_escape_learned` | at least once, Odor1 alone (no punishment spike) made the MB propose escape: the robot escaped before the shock |
//! | mb | `odor2_no_escape` | Odor2 alone never made it propose escape with the Approach neuron silent (the clean escape Odor1 gives) |
//! | fb-color | `green_avoided` | the FB flags both green T's as dangerous and neither blue one |
//! | fb-color | `wideness_pv_low` | the shared wideness PV never exceeded the threshold 2 |
//! | fb-shape | `upright_avoided` | both upright T's dangerous, neither inverted one |
//! | fb-shape | `colour_pv_low` | no hue PV ever exceeded 2 |
//! | eb-random | `eb_tracks_truth` | final EB error ≤ 2 % of the path driven + 0.1 m |
//! | eb-homing | `homing_started` | the BSN chose homing on the low battery |
//! | eb-homing | `home_reached` | homing was chosen, and the robot stopped at home (EB) within 1 m of the true home; a robot that an empty battery leaves standing on the way does not (the episode ends there) |
//! | bsn | `single_winner` | from robot step 5 on, one behavior is selected throughout |
//! | bsn | `winner_correct` | it is the behavior of the largest drive |
//! | rescue | `targets_found` | every target is in the EB's long-term memory |
//! | rescue | `targets_reported_within_1m` | every reported position is within 1 m of the target |
//! | rescue | `odor1_escape_learned` | as for mb |
//! | rescue | `home_reached` | as for eb-homing |
//!
//! Among the metrics: `final_battery` is the charge at the end, `battery_at_homing` what the
//! battery sensor read when homing was chosen (it reads the charge above the scenario's
//! `battery_reserve`), `stranded_at_step` (only if it happened) the robot step at which an
//! empty battery left the robot standing away from home.

use std::collections::BTreeMap;

use brain_core::objects::GREEN;
use brain_core::{Brain, Scalar};

use crate::record::Recording;
use crate::scenario::{Experiment, Scenario, Shape};
use crate::sim::{escapes_on, weights};
use crate::world::World;

/// Robot steps in which one odor alone (the other silent, the punishment neuron silent)
/// reached the MB: "in a testing phase, the robot will be able to escape when detecting that
/// odor, before the shock occurs".
fn alone(
    steps: &[crate::record::StepRecord],
    odor: usize,
) -> impl Iterator<Item = &crate::record::StepRecord> {
    steps
        .iter()
        .filter(move |r| r.mb_spikes[odor] > 0 && r.mb_spikes[1 - odor] == 0 && r.mb_spikes[2] == 0)
}

/// Of those, the robot steps in which the MB proposed escape.
fn odor_alone_escapes(steps: &[crate::record::StepRecord], odor: usize) -> usize {
    alone(steps, odor)
        .filter(|r| r.mb_reaction == "Escape")
        .count()
}

/// Outcomes and metrics of an episode.
pub fn judge<S: Scalar, const N: usize>(
    s: &Scenario,
    rec: &Recording,
    brain: &Brain<S, N>,
    world: &World,
    home_radius_mm: f64,
) -> (BTreeMap<String, bool>, BTreeMap<String, f64>) {
    let mut o = BTreeMap::new();
    let mut m = BTreeMap::new();
    let steps = &rec.steps;
    let punished = steps.iter().filter(|r| r.punishment > 0.0).count();
    m.insert("punished_steps".into(), punished as f64);
    m.insert("final_battery".into(), world.battery());
    let collisions = steps.iter().filter(|r| r.collided).count();
    m.insert("collisions".into(), collisions as f64);
    let w = weights(brain.mb());
    m.insert("w_odor1_escape".into(), w[0][0]);
    m.insert("w_odor1_approach".into(), w[0][1]);
    m.insert("w_odor2_escape".into(), w[1][0]);
    m.insert("w_odor2_approach".into(), w[1][1]);
    let max_pv = |k: usize, value: i32, tol: i32| {
        steps
            .iter()
            .flat_map(|r| r.fb_values.get(k).into_iter().flatten())
            .filter(|(v, _)| (v - value).abs() <= tol)
            .map(|&(_, pv)| pv)
            .fold(0.0f64, f64::max)
    };
    let dangerous = |sh: Shape| brain.fb().is_dangerous(&sh.features());
    let home_distance = {
        let p = world.pose();
        let h = world.home();
        (p.x - h.x).hypot(p.y - h.y)
    };
    let rested_at_home = steps.last().is_some_and(|r| r.rested_at_home());
    // Homing chosen: a homing command, or the rest homing gives at home, if the battery runs
    // low there.
    let homing_from = steps
        .iter()
        .position(|r| r.behavior == "Homing" || r.rested_at_home());
    // Homing was chosen, and the robot stopped at home (EB) within 1 m of the true home.
    let home_reached =
        homing_from.is_some() && rested_at_home && home_distance <= home_radius_mm + 500.0;
    if let Some(h) = homing_from {
        m.insert("steps_before_homing".into(), h as f64);
        m.insert("battery_at_homing".into(), steps[h].battery);
    }
    match s.experiment {
        Experiment::Mb => {
            // "In a testing phase, the robot will be able to escape when detecting that odor,
            // before the shock occurs": robot steps in which one odor alone (the punishment
            // neuron silent) made the MB propose escape.
            let clean = alone(steps, 1)
                .filter(|r| r.mb_reaction == "Escape" && r.mb_spikes[5] == 0)
                .count();
            o.insert(
                "odor1_escape_learned".into(),
                odor_alone_escapes(steps, 0) > 0,
            );
            o.insert("odor2_no_escape".into(), clean == 0);
            m.insert("odor1_alone_steps".into(), alone(steps, 0).count() as f64);
            m.insert(
                "odor1_alone_escapes".into(),
                odor_alone_escapes(steps, 0) as f64,
            );
            m.insert("odor2_alone_steps".into(), alone(steps, 1).count() as f64);
            m.insert(
                "odor2_alone_escapes".into(),
                odor_alone_escapes(steps, 1) as f64,
            );
            m.insert("odor2_alone_clean_escapes".into(), clean as f64);
            m.insert(
                "odor1_probe_escape_at_end".into(),
                f64::from(u8::from(escapes_on(brain.mb(), 0))),
            );
            m.insert(
                "odor2_probe_escape_at_end".into(),
                f64::from(u8::from(escapes_on(brain.mb(), 1))),
            );
        }
        Experiment::FbColor => {
            let green_pv = max_pv(0, GREEN as i32, 20);
            let wide = max_pv(4, 500, 60);
            o.insert(
                "green_avoided".into(),
                dangerous(Shape::GreenT)
                    && dangerous(Shape::GreenInvertedT)
                    && !dangerous(Shape::BlueT)
                    && !dangerous(Shape::BlueInvertedT),
            );
            o.insert("wideness_pv_low".into(), wide <= 2.0);
            m.insert("pv_green_max".into(), green_pv);
            m.insert("pv_wideness_max".into(), wide);
            let fb_escapes = steps.iter().filter(|r| r.reason == "Fb").count();
            m.insert("fb_escape_steps".into(), fb_escapes as f64);
        }
        Experiment::FbShape => {
            o.insert(
                "upright_avoided".into(),
                dangerous(Shape::GreenT)
                    && dangerous(Shape::BlueT)
                    && !dangerous(Shape::GreenInvertedT)
                    && !dangerous(Shape::BlueInvertedT),
            );
            let hue =
                max_pv(0, GREEN as i32, 20).max(max_pv(0, brain_core::objects::BLUE as i32, 20));
            o.insert("colour_pv_low".into(), hue <= 2.0);
            m.insert("pv_hue_max".into(), hue);
            m.insert(
                "pv_upright_cog_max".into(),
                max_pv(3, brain_core::objects::UPRIGHT_COG_MM as i32, 60),
            );
        }
        Experiment::EbRandom => {
            let path: f64 = steps
                .windows(2)
                .map(|p| (p[1].true_x_mm - p[0].true_x_mm).hypot(p[1].true_y_mm - p[0].true_y_mm))
                .sum();
            let err = |r: &crate::record::StepRecord| {
                (r.eb_world_x_mm - r.true_x_mm).hypot(r.eb_world_y_mm - r.true_y_mm)
            };
            let last = steps.last().map_or(0.0, err);
            let worst = steps.iter().map(err).fold(0.0, f64::max);
            o.insert("eb_tracks_truth".into(), last <= 0.02 * path + 100.0);
            m.insert("path_mm".into(), path);
            m.insert("eb_error_final_mm".into(), last);
            m.insert("eb_error_max_mm".into(), worst);
            if let Some(r) = steps.last() {
                m.insert("eb_r_mm".into(), r.eb_r_mm);
                m.insert("eb_nu_deg".into(), r.eb_nu_deg);
            }
        }
        Experiment::EbHoming => {
            o.insert("homing_started".into(), homing_from.is_some());
            o.insert("home_reached".into(), home_reached);
            m.insert("home_distance_mm".into(), home_distance);
        }
        Experiment::Bsn => {
            let sel: Vec<_> = steps.iter().skip(4).map(|r| r.selected).collect();
            let single = !sel.is_empty() && sel.iter().all(|&x| x == sel[0] && x.is_some());
            o.insert("single_winner".into(), single);
            let largest = brain_core::BrainConfig::bsn_test()
                .drives
                .iter()
                .enumerate()
                .map(|(i, d)| match d {
                    brain_core::DriveSource::Constant(x) => (i, *x),
                    brain_core::DriveSource::Sleep => (i, 0.0),
                })
                .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
                .0;
            o.insert(
                "winner_correct".into(),
                single && sel[0] == Some(largest as u8),
            );
            // The transient: the last network step at which a losing WTA neuron fired.
            let winner = sel.last().copied().flatten().unwrap_or(0) as usize;
            let transient = rec
                .neurons
                .iter()
                .rposition(|n| {
                    n.bsn_wta_spiked
                        .iter()
                        .enumerate()
                        .any(|(j, &x)| x && j != winner)
                })
                .map_or(0, |t| t + 1);
            m.insert("transient_network_steps".into(), transient as f64);
        }
        Experiment::Rescue => {
            let wanted = s.brain.targets.len();
            o.insert(
                "targets_found".into(),
                wanted > 0 && rec.reported_targets.len() == wanted,
            );
            let mut worst = 0.0f64;
            for (name, x, y) in &rec.reported_targets {
                let obj = s.objects.iter().find(|ob| &ob.name == name);
                let e = obj.map_or(f64::INFINITY, |ob| {
                    (ob.x_m * 1000.0 - x).hypot(ob.y_m * 1000.0 - y)
                });
                m.insert(format!("target_error_mm_{name}"), e);
                worst = worst.max(e);
            }
            o.insert(
                "targets_reported_within_1m".into(),
                wanted > 0 && rec.reported_targets.len() == wanted && worst <= 1000.0,
            );
            o.insert(
                "odor1_escape_learned".into(),
                odor_alone_escapes(steps, 0) > 0,
            );
            o.insert("home_reached".into(), home_reached);
            m.insert("home_distance_mm".into(), home_distance);
        }
    }
    (o, m)
}
