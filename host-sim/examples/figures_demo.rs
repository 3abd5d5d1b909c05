//! Draws every figure from a synthetic episode: a 10 m × 10 m arena with the paper's Table I
//! objects A–D, a wandering 60-step trajectory that heads home at the end, toy neuron traces,
//! weights and punishment values.
//!
//! `cargo run -p host-sim --example figures_demo -- OUT_DIR`

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;

use host_sim::figures::write_figures;
use host_sim::record::{ArenaSketch, NeuronSample, ObjectSketch, Recording, StepRecord};

/// A small deterministic generator (xorshift64*), so that the demo draws the same figures.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-12), self.next());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// An Izhikevich neuron (regular spiking), 1 ms Euler steps.
#[derive(Clone, Copy)]
struct Izh {
    v: f64,
    u: f64,
}

impl Izh {
    fn new() -> Self {
        Izh { v: -70.0, u: -14.0 }
    }

    /// One network step with input current `i`: the potential (mV) and whether it spiked.
    fn step(&mut self, i: f64) -> (f64, bool) {
        for _ in 0..2 {
            self.v += 0.5 * (0.04 * self.v * self.v + 5.0 * self.v + 140.0 - self.u + i);
        }
        self.u += 0.02 * (0.2 * self.v - self.u);
        if self.v >= 30.0 {
            self.v = -65.0;
            self.u += 8.0;
            (30.0, true)
        } else {
            (self.v, false)
        }
    }
}

fn object(
    name: &str,
    (x_mm, y_mm): (f64, f64),
    green: bool,
    shape: &str,
    odor: u8,
    effect: &str,
) -> ObjectSketch {
    ObjectSketch {
        name: name.to_string(),
        x_mm,
        y_mm,
        rgb: if green { [40, 170, 60] } else { [40, 80, 220] },
        shape: shape.to_string(),
        odor: Some(odor),
        odor_range_mm: Some(3000.0),
        effect: effect.to_string(),
        effect_radius_mm: if effect == "neutral" { 0.0 } else { 1000.0 },
        visible: true,
        target: effect == "reward",
    }
}

fn wrap_deg(a: f64) -> f64 {
    let a = a.rem_euclid(360.0);
    if a > 180.0 { a - 360.0 } else { a }
}

fn synthetic_recording() -> Recording {
    let arena = ArenaSketch {
        scenario: "MB odor learning (synthetic demo)".to_string(),
        width_mm: 10_000.0,
        height_mm: 10_000.0,
        boxes: vec![[4300.0, 8200.0, 5700.0, 8800.0]],
        objects: vec![
            object("A", (2500.0, 7500.0), true, "T", 1, "punishment"),
            object("B", (7500.0, 7500.0), false, "inverted-T", 2, "reward"),
            object("C", (7500.0, 2500.0), false, "T", 2, "punishment"),
            object("D", (2500.0, 2500.0), true, "inverted-T", 2, "neutral"),
        ],
        home_mm: [5000.0, 5000.0],
        home_radius_mm: 500.0,
        vision_range_mm: 4000.0,
    };
    let mut rng = Rng(0x5eed_f1b7_a1b2_c3d4);
    let (mut x, mut y, mut heading) = (5000.0f64, 5000.0f64, 30.0f64);
    let heading0 = heading;
    // The EB's estimate, in the odometry frame (origin at home, x axis along heading0).
    let (mut ox, mut oy, mut oh) = (0.0f64, 0.0f64, 0.0f64);
    let mut weights = [[0.05f64; 2]; 2];
    let (mut pv_green, mut pv_blue, mut pv_wide) = (0.0f64, 0.0f64, 0.0f64);
    let mut mb = [Izh::new(); 6];
    let mut wta = [Izh::new(); 2];
    let mut input = [Izh::new(); 2];
    let mut steps = Vec::new();
    let mut neurons = Vec::new();
    let mut network_step = 0u32;
    let mut punished_last = false;
    for step in 1..=60u32 {
        let dist = |o: &ObjectSketch| ((o.x_mm - x).powi(2) + (o.y_mm - y).powi(2)).sqrt();
        let mut odor = [0.0f64; 2];
        let (mut punishment, mut reward) = (0.0f64, 0.0f64);
        let mut detections = 0u8;
        for o in &arena.objects {
            let d = dist(o);
            if let (Some(ch), Some(range)) = (o.odor, o.odor_range_mm) {
                let level = (1.0 - d / range).max(0.0);
                let slot = &mut odor[usize::from(ch) - 1];
                *slot = slot.max(level);
            }
            if d < o.effect_radius_mm {
                match o.effect.as_str() {
                    "punishment" => punishment = punishment.max(1.0 - 0.5 * d / o.effect_radius_mm),
                    "reward" => reward = reward.max(1.0 - 0.5 * d / o.effect_radius_mm),
                    _ => {}
                }
            }
            if d < arena.vision_range_mm {
                detections += 1;
            }
        }
        // FB punishment values (scripted): up when punished near a green object (and raised
        // to 7 past the threshold 2), down while a green object is seen without punishment;
        // the wideness, the same for all objects, goes down again at the neutral ones.
        match step {
            12 | 15 | 21 | 52 => {
                pv_green += 1.0;
                pv_wide += 1.0;
                if pv_green > 2.0 {
                    pv_green = pv_green.max(7.0);
                }
            }
            24..=34 => pv_green = (pv_green - 0.2).max(0.0),
            13 | 18 | 36 | 40 | 45 => {
                pv_wide = (pv_wide - 1.0).max(0.0);
                pv_blue = (pv_blue - 0.2).max(0.0);
            }
            _ => {}
        }
        // STDP-like learning and 1 % decay.
        weights[0][0] += 0.35 * odor[0] * punishment;
        weights[1][0] += 0.25 * odor[1] * punishment;
        weights[1][1] += 0.3 * odor[1] * reward;
        weights[0][1] += 0.02 * odor[0] * reward;
        for w in weights.iter_mut().flatten() {
            *w *= 0.99;
        }
        let homing = step > 53;
        let escaping = punishment > 0.0 || punished_last;
        // The BSN winner, 0-based as brain-core reports it: 0 = Explore, 1 = Homing.
        let selected = u8::from(homing);
        let behavior = if escaping && !homing {
            "Escape"
        } else if homing {
            "Homing"
        } else {
            "Explore"
        };

        // Network steps of this robot step.
        let mut mb_spikes = [0u16; 6];
        let mut bsn_spikes = vec![0u16; 2];
        let drives = if homing { [0.0, 11.0] } else { [11.0, 0.0] };
        for _ in 0..100 {
            network_step += 1;
            let currents = [
                14.0 * odor[0],
                14.0 * odor[1],
                18.0 * punishment,
                18.0 * reward,
                12.0 * punishment + 40.0 * weights[0][0] * odor[0],
                12.0 * reward + 30.0 * weights[1][1] * odor[1],
            ];
            let mut mb_v = [0.0; 6];
            let mut mb_spiked = [false; 6];
            for k in 0..6 {
                let (v, s) = mb[k].step(currents[k] + 1.5 * rng.gauss());
                mb_v[k] = v;
                mb_spiked[k] = s;
                mb_spikes[k] += u16::from(s);
            }
            let mut bsn_input_v = vec![0.0; 2];
            let mut bsn_wta_v = vec![0.0; 2];
            let mut bsn_wta_spiked = vec![false; 2];
            // A transient at the start in which both WTA neurons fire.
            let transient = if network_step < 300 { 8.0 } else { 0.0 };
            for k in 0..2 {
                bsn_input_v[k] = input[k].step(drives[k] + 2.0 * rng.gauss()).0;
                let (v, s) = wta[k].step(drives[k] + transient + 2.0 * rng.gauss());
                bsn_wta_v[k] = v;
                bsn_wta_spiked[k] = s;
                bsn_spikes[k] += u16::from(s);
            }
            neurons.push(NeuronSample {
                robot_step: step,
                network_step,
                mb_v,
                mb_spiked,
                bsn_input_v,
                bsn_wta_v,
                bsn_wta_spiked,
            });
        }

        // Pose relative to home: true and EB estimate.
        let (dx, dy) = (x - arena.home_mm[0], y - arena.home_mm[1]);
        let true_r = (dx * dx + dy * dy).sqrt();
        let true_nu = wrap_deg(dy.atan2(dx).to_degrees() - heading0);
        let eb_r = (ox * ox + oy * oy).sqrt();
        let eb_nu = wrap_deg(oy.atan2(ox).to_degrees());
        let (c, s) = (heading0.to_radians().cos(), heading0.to_radians().sin());
        let eb_world = (
            arena.home_mm[0] + c * ox - s * oy,
            arena.home_mm[1] + s * ox + c * oy,
        );

        // The command of this step.
        let mut turn = if homing {
            wrap_deg(
                (arena.home_mm[1] - y)
                    .atan2(arena.home_mm[0] - x)
                    .to_degrees()
                    - heading,
            )
        } else if escaping {
            180.0 + rng.uniform(-30.0, 30.0)
        } else {
            rng.uniform(-50.0, 50.0)
        };
        let mut forward = if homing {
            true_r.min(900.0)
        } else {
            rng.uniform(550.0, 1000.0)
        };
        // Keep off the walls: turn back towards the middle.
        let probe = (heading + turn).to_radians();
        let (nx, ny) = (x + forward * probe.cos(), y + forward * probe.sin());
        if !(400.0..=9600.0).contains(&nx) || !(400.0..=9600.0).contains(&ny) {
            turn = wrap_deg((5000.0 - y).atan2(5000.0 - x).to_degrees() - heading)
                + rng.uniform(-40.0, 40.0);
            forward = forward.min(800.0);
        }
        steps.push(StepRecord {
            step,
            true_x_mm: x,
            true_y_mm: y,
            true_heading_deg: heading,
            odom_x_mm: ox.round() as i32,
            odom_y_mm: oy.round() as i32,
            odom_heading_deg: oh,
            true_r_mm: true_r,
            true_nu_deg: true_nu,
            eb_r_mm: eb_r,
            eb_nu_deg: eb_nu,
            eb_world_x_mm: eb_world.0,
            eb_world_y_mm: eb_world.1,
            odor,
            punishment,
            reward,
            battery: 1.0 - f64::from(step) / 60.0,
            detections,
            behavior: behavior.to_string(),
            mb_reaction: if escaping { "Escape" } else { "None" }.to_string(),
            reason: if behavior == "Escape" { "Mb" } else { "Bsn" }.to_string(),
            turn_deg: turn,
            forward_mm: forward.round() as i32,
            collided: false,
            mb_spikes,
            weights,
            fb_values: vec![
                vec![(120, pv_green), (240, pv_blue)],
                vec![(0, 0.0), (180, 0.0)],
                vec![(300, 0.0)],
                vec![(60, 0.0), (160, 0.0)],
                vec![(200, pv_wide)],
                vec![(220, 0.0)],
            ],
            drives: drives.iter().map(|d| d / 11.0).collect(),
            selected: Some(selected),
            bsn_spikes,
            digest: u64::from(step).wrapping_mul(0x9e37_79b9_7f4a_7c15),
        });
        punished_last = punishment > 0.0;

        // Move; the odometry drifts (heading 1.5 % too large, distance 3 % too long).
        heading = wrap_deg(heading + turn);
        x = (x + forward * heading.to_radians().cos()).clamp(200.0, 9800.0);
        y = (y + forward * heading.to_radians().sin()).clamp(200.0, 9800.0);
        oh = wrap_deg(oh + 1.015 * turn + 0.4);
        ox += 1.03 * forward * oh.to_radians().cos();
        oy += 1.03 * forward * oh.to_radians().sin();
    }
    Recording {
        arena,
        steps,
        neurons,
        reported_targets: vec![("B".to_string(), 7720.0, 7280.0)],
        watched_pvs: vec![
            ("hue green (120°)".to_string(), 0, 120),
            ("wideness (200 mm)".to_string(), 4, 200),
        ],
    }
}

fn main() -> ExitCode {
    let Some(out) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: figures_demo OUT_DIR");
        return ExitCode::from(2);
    };
    let rec = synthetic_recording();
    match write_figures(&rec, &out) {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
