//! Behavior evaluation (MODEL.md §7): excites the ongoing behavior while it succeeds and
//! inhibits it while it fails.
//!
//! After each robot step the selected behavior is judged: by default by the drive it serves
//! (it went down: success; up: failure; unchanged: no verdict), or by a criterion of the
//! behavior's own (the brain judges homing by the distance to home). The selected behavior's
//! WTA neuron then gets a bias current of `+k_eval` (success) or `−k_eval` (failure) for the
//! next robot step; every other WTA neuron gets none. The bias is *set*, not accumulated, so a
//! long success cannot lock the network [R: decision in docs/decisions/0003].

use crate::scalar::Scalar;

/// Parameters of the behavior evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct EvalConfig<const N: usize> {
    /// Magnitude of the bias current [R: 5].
    pub k_eval: f64,
    /// `serves[j]`: the drive behavior `j` serves [R: behavior `j` serves drive `j`].
    #[cfg_attr(feature = "serde", serde(with = "crate::config_serde::array"))]
    pub serves: [usize; N],
}

impl<const N: usize> EvalConfig<N> {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: Self = {
        let mut serves = [0; N];
        let mut j = 0;
        while j < N {
            serves[j] = j;
            j += 1;
        }
        EvalConfig {
            k_eval: 5.0,
            serves,
        }
    };
}

impl<const N: usize> Default for EvalConfig<N> {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The evaluation's verdict on the last robot step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The behavior is achieving its end.
    Success,
    /// The behavior is not achieving its end.
    Failure,
    /// Nothing to judge this robot step.
    Neutral,
}

/// Behavior evaluation for `N` behaviors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BehaviorEvaluation<S, const N: usize> {
    k_eval: S,
    serves: [usize; N],
}

impl<S: Scalar, const N: usize> BehaviorEvaluation<S, N> {
    /// Converts the configuration.
    pub fn new(cfg: &EvalConfig<N>) -> Self {
        BehaviorEvaluation {
            k_eval: S::from_f64(cfg.k_eval),
            serves: cfg.serves,
        }
    }

    /// The verdict on `selected` from the levels of the drive it serves before and after the
    /// robot step.
    pub fn drive_verdict(
        &self,
        selected: Option<usize>,
        drives_before: &[S; N],
        drives_after: &[S; N],
    ) -> Verdict {
        let served = selected
            .filter(|&j| j < N)
            .and_then(|j| self.serves.get(j).copied())
            .filter(|&d| d < N);
        match served {
            Some(d) if drives_after[d] < drives_before[d] => Verdict::Success,
            Some(d) if drives_after[d] > drives_before[d] => Verdict::Failure,
            _ => Verdict::Neutral,
        }
    }

    /// The WTA bias currents for the next robot step.
    pub fn bias(&self, selected: Option<usize>, verdict: Verdict) -> [S; N] {
        let mut bias = [S::ZERO; N];
        if let Some(b) = selected.and_then(|j| bias.get_mut(j)) {
            *b = match verdict {
                Verdict::Success => self.k_eval,
                Verdict::Failure => -self.k_eval,
                Verdict::Neutral => S::ZERO,
            };
        }
        bias
    }

    /// [`BehaviorEvaluation::drive_verdict`] and the bias it gives.
    pub fn evaluate(
        &self,
        selected: Option<usize>,
        drives_before: &[S; N],
        drives_after: &[S; N],
    ) -> ([S; N], Verdict) {
        let verdict = self.drive_verdict(selected, drives_before, drives_after);
        (self.bias(selected, verdict), verdict)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_excites_failure_inhibits_only_the_selected() {
        let e = BehaviorEvaluation::<f64, 2>::new(&EvalConfig::default());
        let (b, v) = e.evaluate(Some(1), &[0.5, 0.5], &[0.6, 0.4]);
        assert_eq!((b, v), ([0.0, 5.0], Verdict::Success));
        let (b, v) = e.evaluate(Some(0), &[0.5, 0.5], &[0.6, 0.4]);
        assert_eq!((b, v), ([-5.0, 0.0], Verdict::Failure));
        assert_eq!(
            e.evaluate(Some(0), &[0.5; 2], &[0.5; 2]),
            ([0.0; 2], Verdict::Neutral)
        );
        assert_eq!(
            e.evaluate(None, &[0.5; 2], &[0.0; 2]),
            ([0.0; 2], Verdict::Neutral)
        );
        assert_eq!(
            e.evaluate(Some(7), &[0.5; 2], &[0.0; 2]),
            ([0.0; 2], Verdict::Neutral)
        );
        assert_eq!(e.bias(Some(1), Verdict::Failure), [0.0, -5.0]);
    }
}
