//! The paper's neural experiments, without a robot: the mushroom-body olfactory learning of
//! §IV.A (the Table I objects met in turn) and the Behavior Selection Network test of §IV.D
//! (four drives, 10,000 network steps).
//!
//! ```text
//! cargo run --release -p brain-core --example paper [-- --arith fixed|f64] [--seed N]
//! ```

use brain_core::mb::{APPROACH, ESCAPE};
use brain_core::{
    Bsn, BsnConfig, Fixed, MbConfig, MbInput, MbOutput, MushroomBody, Observer, Reaction, Scalar,
};
use std::process::ExitCode;

/// Odor level near an object, as the simulator's virtual sensors give it.
const ODOR: f64 = 0.8;
/// Punishment or reward level inside an object's effect radius.
const EFFECT: f64 = 0.85;

/// One encounter with a Table I object: the odor alone, the odor with the object's effect,
/// then three robot steps away from it.
fn encounter<S: Scalar>(mb: &mut MushroomBody<S>, odor: usize, punish: bool, reward: bool) {
    let mut near = MbInput::<S>::default();
    near.odor[odor] = S::from_f64(ODOR);
    mb.robot_step(&near, &mut ());
    let mut contact = near;
    let effect = S::from_f64(EFFECT);
    contact.punishment = if punish { effect } else { S::ZERO };
    contact.reward = if reward { effect } else { S::ZERO };
    mb.robot_step(&contact, &mut ());
    for _ in 0..3 {
        mb.robot_step(&MbInput::default(), &mut ());
    }
}

/// What the odor alone does now, asked of a rested copy of the network.
fn probe<S: Scalar>(mb: &MushroomBody<S>, odor: usize) -> MbOutput {
    let mut copy = mb.clone();
    for _ in 0..3 {
        copy.robot_step(&MbInput::default(), &mut ());
    }
    let mut input = MbInput::<S>::default();
    input.odor[odor] = S::from_f64(ODOR);
    copy.robot_step(&input, &mut ())
}

fn reaction(r: Reaction) -> &'static str {
    match r {
        Reaction::Escape => "escape",
        Reaction::Approach => "approach",
        Reaction::None => "-",
    }
}

fn mushroom_bodies<S: Scalar>() {
    println!(
        "Mushroom bodies (paper §IV.A, Table I), {} arithmetic",
        S::NAME
    );
    println!("Objects: A Odor1+punishment, B Odor2+reward, C Odor2+punishment, D Odor2 neutral.");
    println!("Levels near an object: odor {ODOR}, punishment or reward {EFFECT}.");
    println!(
        "{:>5} {:>3} | {:>9} {:>9} {:>9} {:>9} | {:>14} {:>14}",
        "round", "obj", "O1→Esc", "O1→App", "O2→Esc", "O2→App", "Odor1 alone", "Odor2 alone"
    );
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    let objects = [
        ("A", 0, true, false),
        ("B", 1, false, true),
        ("C", 1, true, false),
        ("D", 1, false, false),
    ];
    for round in 1..=3 {
        for &(name, odor, punish, reward) in &objects {
            encounter(&mut mb, odor, punish, reward);
            let (p1, p2) = (probe(&mb, 0), probe(&mb, 1));
            println!(
                "{round:>5} {name:>3} | {:>9.3} {:>9.3} {:>9.3} {:>9.3} | {:>8} {:>2}/{:<2} {:>8} {:>2}/{:<2}",
                mb.weight(0, ESCAPE).to_f64(),
                mb.weight(0, APPROACH).to_f64(),
                mb.weight(1, ESCAPE).to_f64(),
                mb.weight(1, APPROACH).to_f64(),
                reaction(p1.reaction),
                p1.escape_spikes,
                p1.approach_spikes,
                reaction(p2.reaction),
                p2.escape_spikes,
                p2.approach_spikes,
            );
        }
    }
    println!(
        "(\"Odor1 alone\": reaction and Escape/Approach spikes of a rested copy smelling only that odor)"
    );
    let mut forgetting = 0;
    while probe(&mb, 0).reaction == Reaction::Escape && forgetting < 1000 {
        mb.robot_step(&MbInput::default(), &mut ());
        forgetting += 1;
    }
    println!(
        "Unreinforced, the Odor1 → escape association wears off after {forgetting} robot steps.\n"
    );
}

/// Counts WTA spikes per network step to find the end of the transient.
#[derive(Default)]
struct Raster(Vec<[bool; 4]>);

impl<S: Scalar> Observer<S> for Raster {
    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        let mut row = [false; 4];
        for (r, &s) in row.iter_mut().zip(bsn.wta_spiked()) {
            *r = s;
        }
        self.0.push(row);
    }
}

fn behavior_selection<S: Scalar>(seed: u64) {
    println!(
        "Behavior Selection Network (paper §IV.D), {} arithmetic, seed {seed}",
        S::NAME
    );
    println!("W11..W44 = 10, W12 = W21 = W31 = W32 = W43 = 1.5, Y_jj = 3, Y_jk = -3, σ = 2.");
    for big in 0..4 {
        let mut drives = [0.8; 4];
        drives[big] = 1.0;
        let mut bsn = Bsn::<S, 4>::new(&BsnConfig::paper(), seed);
        let mut raster = Raster::default();
        let mut winners = String::new();
        let mut totals = [0u32; 4];
        for _ in 0..100 {
            let out = bsn.robot_step(&drives.map(S::from_f64), &mut raster);
            winners.push(out.winner.map_or('.', |w| (b'1' + w as u8) as char));
            for (t, &s) in totals.iter_mut().zip(&out.wta_spikes) {
                *t += u32::from(s);
            }
        }
        let winner = bsn.winner().unwrap_or(0);
        let transient = raster
            .0
            .iter()
            .rposition(|s| s.iter().enumerate().any(|(j, &x)| x && j != winner))
            .map_or(0, |t| t + 1);
        println!("drives {drives:?}: WTA spikes {totals:?}, last losing spike at step {transient}");
        println!("  winner per 100-step window: {winners}");
    }
}

fn main() -> ExitCode {
    let mut arith = "fixed".to_string();
    let mut seed = 1u64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("--arith", Some(v)) if v == "fixed" || v == "f64" => arith = v,
            ("--seed", Some(v)) => match v.parse() {
                Ok(s) => seed = s,
                Err(_) => {
                    eprintln!("--seed takes a non-negative integer, not {v:?}");
                    return ExitCode::from(2);
                }
            },
            _ => {
                eprintln!("usage: paper [--arith fixed|f64] [--seed N] (got {a:?})");
                return ExitCode::from(2);
            }
        }
    }
    if arith == "fixed" {
        mushroom_bodies::<Fixed>();
        behavior_selection::<Fixed>(seed);
    } else {
        mushroom_bodies::<f64>();
        behavior_selection::<f64>(seed);
    }
    ExitCode::SUCCESS
}
