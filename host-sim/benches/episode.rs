//! Speed of the brain and of whole episodes on the host (criterion):
//! - one robot step of the rescue brain (100 network steps of the MB and the BSN, FB, EB,
//!   behaviors), fixed point and f64;
//! - one rescue episode in-process (physics, sensors, brain), fixed point, one core;
//! - a batch of 1000 rescue seeds on all cores (`host_sim::batch::run_batch`, as
//!   `host-sim batch` runs it): its throughput in episodes per second.

use brain_core::{Brain, BrainConfig, Fixed, Level, SensorFrame};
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

fn brain_step(c: &mut Criterion) {
    let f = frame();
    let mut fixed = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 1);
    c.bench_function("brain step (rescue, fixed)", |b| {
        b.iter(|| black_box(fixed.step(black_box(&f))))
    });
    let mut reference = Brain::<f64, 2>::new(&BrainConfig::rescue(), 1);
    c.bench_function("brain step (rescue, f64)", |b| {
        b.iter(|| black_box(reference.step(black_box(&f))))
    });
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
