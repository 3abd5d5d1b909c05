//! Behavior evaluation (MODEL.md §7): excites the ongoing behavior while it succeeds and
//! inhibits it while it fails.
//!
//! After each robot step the selected behavior is judged by the drive it serves: if that drive
//! went down, the behavior succeeded. The selected behavior's WTA neuron then gets a bias
//! current of `+k_eval` (success) or `−k_eval` (failure) for the next robot step; every other
//! WTA neuron gets none. The bias is *set*, not accumulated, so a long success cannot lock the
//! network [R: decision in docs/decisions/0003].

use crate::scalar::Scalar;

/// Parameters of the behavior evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalConfig<const N: usize> {
    /// Magnitude of the bias current [R: 5].
    pub k_eval: f64,
    /// `serves[j]`: the drive behavior `j` serves [R: behavior `j` serves drive `j`].
    pub serves: [usize; N],
}

impl<const N: usize> Default for EvalConfig<N> {
    fn default() -> Self {
        EvalConfig {
            k_eval: 5.0,
            serves: core::array::from_fn(|j| j),
        }
    }
}

/// The evaluation's verdict on the last robot step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The served drive went down.
    Success,
    /// The served drive stayed or went up.
    Failure,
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

    /// Judges `selected` from the drive levels before and after the robot step and returns
    /// the WTA bias currents for the next robot step (all zero when nothing is selected or the
    /// served drive does not exist).
    pub fn evaluate(
        &self,
        selected: Option<usize>,
        drives_before: &[S; N],
        drives_after: &[S; N],
    ) -> ([S; N], Option<Verdict>) {
        let mut bias = [S::ZERO; N];
        let Some(j) = selected.filter(|&j| j < N) else {
            return (bias, None);
        };
        let Some(&d) = self.serves.get(j).filter(|&&d| d < N) else {
            return (bias, None);
        };
        let verdict = if drives_after[d] < drives_before[d] {
            Verdict::Success
        } else {
            Verdict::Failure
        };
        bias[j] = match verdict {
            Verdict::Success => self.k_eval,
            Verdict::Failure => -self.k_eval,
        };
        (bias, Some(verdict))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_excites_failure_inhibits_only_the_selected() {
        let e = BehaviorEvaluation::<f64, 2>::new(&EvalConfig::default());
        let (b, v) = e.evaluate(Some(1), &[0.5, 0.5], &[0.6, 0.4]);
        assert_eq!((b, v), ([0.0, 5.0], Some(Verdict::Success)));
        let (b, v) = e.evaluate(Some(0), &[0.5, 0.5], &[0.6, 0.4]);
        assert_eq!((b, v), ([-5.0, 0.0], Some(Verdict::Failure)));
        assert_eq!(e.evaluate(None, &[0.5; 2], &[0.0; 2]), ([0.0; 2], None));
        assert_eq!(e.evaluate(Some(7), &[0.5; 2], &[0.0; 2]), ([0.0; 2], None));
    }
}
