//! Speed of the brain and of whole episodes on the host (criterion):
//! - one robot step of the rescue brain (100 network steps of the MB and the BSN, FB, EB,
//!   behaviors), fixed point and f64, over runs of an episode's length from the initial state;
//! - one rescue episode in-process (physics, sensors, brain), fixed point, one core;
//! - a batch of 1000 rescue seeds on all cores (`host_sim::batch::run_batch`, as
//!   `host-sim batch` runs it): its throughput in episodes per second.

use brain_core::{Brain, BrainConfig, Fixed, Level, Scalar, SensorFrame};
use criterion::{Criterion, criterion_group, criterion_main};
use host_sim::batch::run_batch;
use host_sim::scenario::Scenario;
use host_sim::sim::{Arith, RunOptions, run};
use std::hint::black_box;
use std::path::Path;

fn frame() -> SensorFrame {
    SensorFrame {
        odor: [Level::from_fraction(0.8), Level::ZERO],
        punishment: Level::from_fraction(0.3),
        battery: Level::from_fraction(0.9),
        sonar_mm: [3000; 16],
        ..SensorFrame::default()
    }
}

/// Robot steps a brain is stepped from its initial state before it starts again: about a
/// rescue episode's length. Stepped on for ever under the one frame, the brain would leave
/// every state an episode has: in `f64` the unreinforced plastic weights, decaying by 1 % a
/// robot step, become subnormal numbers after some 70,000 robot steps, and on x86 every
/// product with them then takes a slow microcode path (the f64 robot step measured 13.3 µs
/// that way, against 5.0 µs over episode-length runs).
const EPISODE_STEPS: u32 = 333;

/// One robot step of `brain` under `frame`, timed over runs of [`EPISODE_STEPS`] robot steps
/// from the brain's initial state (the restart, one copy of the brain every
/// [`EPISODE_STEPS`] robot steps, is timed with them).
fn bench_brain<S: Scalar>(c: &mut Criterion, name: &str, brain: Brain<S, 2>, frame: &SensorFrame) {
    let mut current = brain.clone();
    let mut steps = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            if steps == EPISODE_STEPS {
                current = brain.clone();
                steps = 0;
            }
            steps += 1;
            black_box(current.step(black_box(frame)))
        })
    });
}

fn brain_step(c: &mut Criterion) {
    let f = frame();
    let cfg = BrainConfig::rescue();
    bench_brain(
        c,
        "brain step (rescue, fixed)",
        Brain::<Fixed, 2>::new(&cfg, 1),
        &f,
    );
    bench_brain(
        c,
        "brain step (rescue, f64)",
        Brain::<f64, 2>::new(&cfg, 1),
        &f,
    );
}

fn rescue_episode(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/rescue.toml");
    let s = Scenario::load(&path).expect("scenarios/rescue.toml");
    let mut seed = 0;
    c.bench_function("rescue episode (fixed, in-process)", |b| {
        b.iter(|| {
            seed += 1;
            black_box(run(
                &s,
                RunOptions {
                    seed,
                    arith: Arith::Fixed,
                    neurons: false,
                },
            ))
        })
    });
}

fn rescue_batch(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/rescue.toml");
    let s = Scenario::load(&path).expect("scenarios/rescue.toml");
    const SEEDS: u64 = 1000;
    let mut group = c.benchmark_group("batch");
    group.throughput(criterion::Throughput::Elements(SEEDS));
    group.sample_size(10);
    group.bench_function("rescue, 1000 seeds, all cores", |b| {
        b.iter(|| {
            black_box(
                run_batch(
                    &s,
                    1,
                    SEEDS,
                    Arith::Fixed,
                    0,
                    false,
                    &host_sim::link::LinkSpec::InProcess,
                )
                .expect("in-process batches cannot fail"),
            )
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = brain_step, rescue_episode
}
criterion_group! {
    name = batch;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(60));
    targets = rescue_batch
}
criterion_main!(benches, batch);
