//! One neuron under a current protocol, in either arithmetic: the trace that anyone can
//! compare with an independent simulator (Brian2, NEST, Izhikevich's own MATLAB code).
//!
//! Time is in Izhikevich's units (ms-like): network step `k` (from 1) ends at `t = k · h`,
//! and the current of step `k` is the protocol's value at the step's start, `t = (k − 1) · h`.

use std::path::Path;
use std::str::FromStr;

use brain_core::{Fixed, Izhikevich, NeuronConfig, NeuronParams, Scalar};

use crate::output::OutputError;
use crate::sim::Arith;

/// An input current over time.
#[derive(Clone, Debug, PartialEq)]
pub enum Protocol {
    /// `constant:I`: `I` throughout.
    Constant(f64),
    /// `ramp[:SLOPE[:START]]`: 0 until `START`, then `SLOPE · (t − START)` (Izhikevich's
    /// class-1 test, Fig. 1 of his 2004 paper: slope 0.075 per time unit from t = 30).
    Ramp {
        /// Current per time unit.
        slope: f64,
        /// When the ramp starts (time units).
        start: f64,
    },
    /// `steps:I1@S1,I2@S2,...`: 0, then `I1` from network step `S1` on, `I2` from `S2` on...
    Steps(Vec<(u32, f64)>),
}

/// Izhikevich's class-1 ramp.
pub const RAMP_SLOPE: f64 = 0.075;
/// When Izhikevich's class-1 ramp starts.
pub const RAMP_START: f64 = 30.0;

/// The largest integration step `h` a trace takes, in Izhikevich's time units. The neuron is
/// integrated by forward Euler, whose spike times mean something only for steps of the
/// order of the model's 0.5 (Izhikevich's own code uses 0.25 to 1). At 10, twenty times
/// that, one step from rest under a current of 30 (just above the class-1 rheobase of
/// 22.56) already moves `v` by 90 mV, from rest to the spike peak: a larger step is a typo,
/// not an experiment.
pub const MAX_H: f64 = 10.0;

/// The most network steps a trace takes: it is held in memory (some 50 bytes a step) before
/// it is written. A million steps are half a million time units at the model's `h`, far
/// longer than any comparison with another simulator needs.
pub const MAX_STEPS: u32 = 1_000_000;

/// The largest current, in magnitude, that a fixed-point trace takes: 16.16 fixed point
/// holds −32768 to 32768 − 2⁻¹⁶, and beyond it the neuron would see a saturated current, not
/// the one the trace records. (`f64` takes any finite current.)
pub const MAX_FIXED_CURRENT: f64 = 32767.0;

/// Currents up to this magnitude are shown in messages as plain numbers, larger ones in
/// scientific notation (`1e300`, not three hundred digits).
const PLAIN_CURRENT: f64 = 1e6;

/// `i` for a message.
fn show_current(i: f64) -> String {
    if i.abs() < PLAIN_CURRENT {
        format!("{i}")
    } else {
        format!("{i:e}")
    }
}

/// What a ramp protocol is written as.
const RAMP_FORM: &str = "ramp[:SLOPE[:START]]";

impl FromStr for Protocol {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let num = |v: &str, what: &str| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{what} {v:?} is not a number (in {s:?})"))
        };
        let (kind, rest) = s.split_once(':').unwrap_or((s, ""));
        match kind {
            "constant" => Ok(Protocol::Constant(num(rest, "the current")?)),
            "ramp" => {
                let mut parts = rest.split(':').filter(|p| !p.is_empty());
                let slope = parts
                    .next()
                    .map_or(Ok(RAMP_SLOPE), |p| num(p, "the slope"))?;
                let start = parts
                    .next()
                    .map_or(Ok(RAMP_START), |p| num(p, "the start"))?;
                if let Some(extra) = parts.next() {
                    return Err(format!(
                        "a ramp is {RAMP_FORM} (at most a slope and a start), not {s:?}: {extra:?} is one field too many"
                    ));
                }
                Ok(Protocol::Ramp { slope, start })
            }
            "steps" => {
                let mut steps = Vec::new();
                for part in rest.split(',').filter(|p| !p.is_empty()) {
                    let (i, at) = part
                        .split_once('@')
                        .ok_or_else(|| format!("a step is I@STEP, not {part:?} (in {s:?})"))?;
                    let at: u32 = at
                        .trim()
                        .parse()
                        .map_err(|_| format!("{at:?} is not a network step (in {s:?})"))?;
                    steps.push((at, num(i, "the current")?));
                }
                if steps.is_empty() {
                    return Err(format!(
                        "steps:I1@S1,I2@S2,... needs at least one step, not {s:?}"
                    ));
                }
                steps.sort_by_key(|&(at, _)| at);
                Ok(Protocol::Steps(steps))
            }
            _ => Err(format!(
                "a protocol is constant:I, {RAMP_FORM} or steps:I1@S1,I2@S2,..., not {s:?}"
            )),
        }
    }
}

impl Protocol {
    /// The current of network step `k` (from 1) at step size `h`.
    pub fn current(&self, k: u32, h: f64) -> f64 {
        let t = f64::from(k.saturating_sub(1)) * h;
        match self {
            Protocol::Constant(i) => *i,
            Protocol::Ramp { slope, start } => {
                if t > *start {
                    slope * (t - start)
                } else {
                    0.0
                }
            }
            Protocol::Steps(steps) => steps
                .iter()
                .take_while(|&&(at, _)| at <= k)
                .last()
                .map_or(0.0, |&(_, i)| i),
        }
    }

    /// The network step of `1..=steps` with the largest current in magnitude (the first of
    /// equal ones), and that current; `None` without steps. The current is piecewise constant
    /// (`constant`, `steps`) or zero then linear in time (`ramp`), so the largest is at the
    /// first step, the last, or where a step protocol changes.
    pub fn peak(&self, steps: u32, h: f64) -> Option<(u32, f64)> {
        if steps == 0 {
            return None;
        }
        let mut candidates = vec![1, steps];
        if let Protocol::Steps(list) = self {
            candidates.extend(list.iter().map(|&(at, _)| at.clamp(1, steps)));
        }
        // In time order: of equal currents, the first step is the one named.
        candidates.sort_unstable();
        candidates
            .into_iter()
            .map(|k| (k, self.current(k, h)))
            .fold(None, |best: Option<(u32, f64)>, (k, i)| match best {
                Some((_, b)) if b.abs() >= i.abs() => best,
                _ => Some((k, i)),
            })
    }
}

/// Checks that `protocol` over `steps` network steps of size `h` gives currents that `arith`
/// computes with as they are recorded: finite, and within ±[`MAX_FIXED_CURRENT`] in fixed
/// point.
pub fn check_currents(protocol: &Protocol, steps: u32, h: f64, arith: Arith) -> Result<(), String> {
    let Some((k, i)) = protocol.peak(steps, h) else {
        return Ok(());
    };
    if !i.is_finite() {
        return Err(format!(
            "the current reaches {i} at network step {k}: not a number to compute with"
        ));
    }
    if arith == Arith::Fixed && i.abs() > MAX_FIXED_CURRENT {
        return Err(format!(
            "the current reaches {} at network step {k}, beyond the ±{MAX_FIXED_CURRENT} that 16.16 fixed point holds: use a smaller current or --arith f64",
            show_current(i)
        ));
    }
    Ok(())
}

/// One network step of the trace.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Sample {
    /// Network step (from 1).
    pub step: u32,
    /// Time at its end, in Izhikevich's units.
    pub t: f64,
    /// The input current.
    pub i: f64,
    /// Membrane potential after the step (after a reset, if it spiked).
    pub v: f64,
    /// Recovery variable after the step.
    pub u: f64,
    /// Whether it spiked in this step.
    pub spiked: bool,
}

fn trace_in<S: Scalar>(cfg: &NeuronConfig, protocol: &Protocol, steps: u32) -> Vec<Sample> {
    let p = NeuronParams::<S>::new(cfg);
    let mut n = Izhikevich::new(&p);
    (1..=steps)
        .map(|k| {
            let i = protocol.current(k, cfg.h);
            let spiked = n.step(&p, S::from_f64(i));
            Sample {
                step: k,
                t: f64::from(k) * cfg.h,
                i,
                v: n.v.to_f64(),
                u: n.u.to_f64(),
                spiked,
            }
        })
        .collect()
}

/// The neuron `cfg` under `protocol` for `steps` network steps, in `arith`.
pub fn trace(cfg: &NeuronConfig, protocol: &Protocol, steps: u32, arith: Arith) -> Vec<Sample> {
    match arith {
        Arith::Fixed => trace_in::<Fixed>(cfg, protocol, steps),
        Arith::F64 => trace_in::<f64>(cfg, protocol, steps),
    }
}

/// Writes the trace as CSV (`step,t,i,v,u,spiked`).
pub fn write_trace(path: &Path, samples: &[Sample]) -> Result<(), OutputError> {
    let fail = |e: &dyn std::fmt::Display| OutputError {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::output::create_output_dir(dir)?;
    }
    let mut w = csv::Writer::from_path(path).map_err(|e| fail(&e))?;
    for s in samples {
        w.serialize(s).map_err(|e| fail(&e))?;
    }
    w.flush().map_err(|e| fail(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocols_parse_and_give_their_currents() {
        let c: Protocol = "constant:30".parse().unwrap();
        assert_eq!(c.current(1, 0.5), 30.0);
        let r: Protocol = "ramp".parse().unwrap();
        assert_eq!(
            r,
            Protocol::Ramp {
                slope: RAMP_SLOPE,
                start: RAMP_START
            }
        );
        // Step 61 starts at t = 30: still 0; step 81 starts at t = 40: 0.75.
        assert_eq!(r.current(61, 0.5), 0.0);
        assert!((r.current(81, 0.5) - 0.75).abs() < 1e-12);
        let s: Protocol = "steps:10@100,0@300".parse().unwrap();
        assert_eq!(s.current(99, 0.5), 0.0);
        assert_eq!(s.current(100, 0.5), 10.0);
        assert_eq!(s.current(300, 0.5), 0.0);
        for bad in [
            "",
            "constant:x",
            "ramp:a",
            "ramp:1:2:3",
            "steps:",
            "steps:5",
            "pulse:3",
        ] {
            assert!(bad.parse::<Protocol>().is_err(), "{bad}");
        }
        let e = "ramp:1:2:3".parse::<Protocol>().unwrap_err();
        assert!(
            e.contains("ramp[:SLOPE[:START]]") && e.contains("\"3\""),
            "{e}"
        );
    }

    #[test]
    fn the_peak_current_is_found_and_checked_against_the_arithmetic() {
        let c = Protocol::Constant(-5.0);
        assert_eq!(c.peak(10, 0.5), Some((1, -5.0)));
        assert_eq!(c.peak(0, 0.5), None);
        // The ramp peaks at the last step: t = 999 · 0.5 = 499.5, 0.075 · (499.5 − 30).
        let r: Protocol = "ramp".parse().unwrap();
        let (k, i) = r.peak(1000, 0.5).unwrap();
        assert_eq!(k, 1000);
        assert!((i - RAMP_SLOPE * (499.5 - RAMP_START)).abs() < 1e-9, "{i}");
        // A step protocol peaks where it changes, and a step after the last one never comes.
        let s: Protocol = "steps:10@100,-40@300,99999@5000".parse().unwrap();
        assert_eq!(s.peak(1000, 0.5), Some((300, -40.0)));
        assert!(check_currents(&s, 1000, 0.5, Arith::Fixed).is_ok());
        let e = check_currents(&s, 6000, 0.5, Arith::Fixed).unwrap_err();
        assert!(e.contains("99999") && e.contains("5000"), "{e}");
        assert!(check_currents(&s, 6000, 0.5, Arith::F64).is_ok());
        let big = Protocol::Constant(1e300);
        let e = check_currents(&big, 1, 0.5, Arith::Fixed).unwrap_err();
        assert!(e.contains("1e300") && e.contains("32767"), "{e}");
        assert!(check_currents(&big, 1, 0.5, Arith::F64).is_ok());
        assert!(
            check_currents(&Protocol::Constant(MAX_FIXED_CURRENT), 1, 0.5, Arith::Fixed).is_ok()
        );
        // A ramp steep enough to overflow f64 is refused in both.
        let steep = Protocol::Ramp {
            slope: 1e308,
            start: 0.0,
        };
        assert!(check_currents(&steep, 100, 10.0, Arith::F64).is_err());
    }

    #[test]
    fn above_rheobase_the_neuron_fires_and_below_it_rests_in_both_arithmetics() {
        let cfg = NeuronConfig::CLASS_1;
        let rh = cfg.rheobase();
        for arith in [Arith::Fixed, Arith::F64] {
            let spikes = |i: f64| {
                trace(&cfg, &Protocol::Constant(i), 2000, arith)
                    .iter()
                    .filter(|s| s.spiked)
                    .count()
            };
            assert_eq!(spikes(rh - 1.0), 0, "{arith:?}");
            assert!(spikes(rh + 10.0) > 5, "{arith:?}");
        }
        // Under the class-1 ramp the firing rate grows from zero: the first spikes come
        // once the current has passed the rheobase.
        let t = trace(&cfg, &"ramp".parse().unwrap(), 2000, Arith::Fixed);
        let first = t.iter().find(|s| s.spiked).expect("it fires on the ramp");
        assert!(first.i > rh, "{first:?}");
        let (early, late) = t.split_at(t.len() / 2);
        let count = |x: &[Sample]| x.iter().filter(|s| s.spiked).count();
        assert!(count(late) > count(early), "the rate rises along the ramp");
    }
}
