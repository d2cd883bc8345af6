//! Which of a wing set's two results `glidelab run` recommends, by a stated rule:
//! [`Recommendation`], made by [`recommend`].
//!
//! The rule: the trajectory method, unless the steady glides contradict it. The trajectory method
//! uses every frame and its intervals are several times narrower, but they rest on the model
//! carrying everything that moves the glider (a current that wanders within a trial, a tracker's
//! persistent errors are not in it), and a bias common to all trials is not in its jackknife. The
//! steady method reads only the steady glides; its intervals have been checked by coverage over
//! seeded campaigns (tests/steady.rs), so it is the campaign's own check on the other. Both are
//! recommended on their own where the other did not identify the wing set. Where both did, each
//! coefficient fitted by both is compared: its difference over the root of the two variances
//! (taken as independent, although the methods share trials: the true spread of the difference
//! is smaller, so the check errs towards agreement). When any exceeds the normal quantile that
//! holds the family of compared coefficients at 5 % (Bonferroni: 2.64 for six), the steady
//! method is recommended and the disagreement named.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal};

use super::Method;
use crate::artifact::Identification;

/// The family-wise level of the methods' comparison: at most 5 % of campaigns where both methods
/// are right should see them called in disagreement.
const FAMILY_LEVEL: f64 = 0.05;

/// A wing set's recommended result and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recommendation {
    /// The method whose result is recommended.
    pub method: Method,
    /// The coefficient on which the two methods differ most, in combined standard errors (None
    /// where only one method identified the wing set).
    pub largest_difference: Option<(String, f64)>,
    /// The limit of agreement, in combined standard errors (None where nothing was compared).
    pub limit: Option<f64>,
    /// The rule's reason, as the report and the printout state it.
    pub reason: String,
}

/// The recommended result of a wing set identified by the steady method (`steady`) and the
/// trajectory method (`trajectory`), by the module's rule; None where neither identified it.
pub fn recommend(steady: Option<&Identification>, trajectory: Option<&Identification>) -> Option<Recommendation> {
    match (steady, trajectory) {
        (None, None) => None,
        (Some(_), None) => Some(alone(
            Method::Steady,
            "the trajectory method did not identify this wing set",
        )),
        (None, Some(_)) => Some(alone(
            Method::Trajectory,
            "the steady method did not identify this wing set, so nothing checks the trajectory method's \
             intervals here",
        )),
        (Some(s), Some(t)) => Some(compared(s, t)),
    }
}

/// The one method that identified the wing set.
fn alone(method: Method, why: &str) -> Recommendation {
    Recommendation {
        method,
        largest_difference: None,
        limit: None,
        reason: format!("the only result: {why}"),
    }
}

/// Both methods' results compared coefficient by coefficient.
fn compared(steady: &Identification, trajectory: &Identification) -> Recommendation {
    let differences = differences(steady, trajectory);
    if differences.is_empty() {
        return Recommendation {
            method: Method::Trajectory,
            largest_difference: None,
            limit: None,
            reason: "no coefficient is fitted by both methods, so nothing checks the trajectory method's intervals"
                .into(),
        };
    }
    let limit = agreement_limit(differences.len());
    let (name, z) = differences
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("not empty");
    let method = if z <= limit { Method::Trajectory } else { Method::Steady };
    let reason = match method {
        Method::Trajectory => format!(
            "the steady glides bear it out: the methods differ by at most {z:.2} combined standard errors ({name}), \
             within {limit:.2}; it uses every frame and its intervals are the narrower"
        ),
        Method::Steady => format!(
            "the steady glides contradict the trajectory method: {name} differs by {z:.2} combined standard errors, \
             beyond {limit:.2}, so its intervals are not borne out on this campaign"
        ),
    };
    Recommendation {
        method,
        largest_difference: Some((name, z)),
        limit: Some(limit),
        reason,
    }
}

/// Each coefficient fitted by both methods: its name and the methods' difference over the root of
/// the sum of their variances.
fn differences(steady: &Identification, trajectory: &Identification) -> Vec<(String, f64)> {
    steady
        .coefficients
        .iter()
        .filter(|a| a.fitted)
        .filter_map(|a| {
            let b = trajectory.coefficients.iter().find(|b| b.name == a.name && b.fitted)?;
            let spread = a.se.hypot(b.se);
            (spread > 0.0).then(|| (a.name.clone(), (a.value - b.value).abs() / spread))
        })
        .collect()
}

/// The two-sided normal quantile that holds `count` comparisons at [`FAMILY_LEVEL`] together
/// (Bonferroni).
fn agreement_limit(count: usize) -> f64 {
    let normal = Normal::new(0.0, 1.0).expect("the standard normal");
    normal.inverse_cdf(1.0 - FAMILY_LEVEL / (2.0 * count as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::artifact::Coefficient;

    /// An identification with the six coefficients at `values` and standard errors `se`.
    fn identified(values: [f64; 6], se: [f64; 6]) -> Identification {
        let coefficients = crate::model::COEFFICIENT_NAMES
            .iter()
            .zip(values.iter().zip(se))
            .map(|(name, (v, s))| Coefficient::new(name, Some((*v, s)), 2.0, *v, *v))
            .collect();
        Identification {
            coefficients,
            ..Default::default()
        }
    }

    const TRUTH: [f64; 6] = [0.15, 4.0, 0.0, 5.0, 0.0, -0.8];

    #[test]
    fn the_limit_holds_six_comparisons_at_five_percent() {
        // Bonferroni for six: the 1 - 0.05/12 quantile of the normal (2.638 in tables).
        assert!((agreement_limit(6) - 2.638).abs() < 1e-3, "{}", agreement_limit(6));
        assert!((agreement_limit(1) - 1.960).abs() < 1e-3);
    }

    #[test]
    fn agreeing_methods_recommend_the_trajectory() {
        let steady = identified(TRUTH, [0.001, 0.2, 0.02, 0.4, 0.003, 0.05]);
        let mut near = TRUTH;
        near[2] += 0.04; // two of the steady method's standard errors
        let trajectory = identified(near, [0.0003, 0.03, 0.002, 0.04, 0.0002, 0.005]);
        let r = recommend(Some(&steady), Some(&trajectory)).unwrap();
        assert_eq!(r.method, Method::Trajectory, "{}", r.reason);
        let (name, z) = r.largest_difference.unwrap();
        assert_eq!(name, "cl0");
        assert!((z - 0.04 / 0.02f64.hypot(0.002)).abs() < 1e-9);
    }

    #[test]
    fn a_contradiction_recommends_the_steady_method_and_names_the_coefficient() {
        let steady = identified(TRUTH, [0.001, 0.2, 0.02, 0.4, 0.003, 0.05]);
        let mut off = TRUTH;
        off[4] += 0.01; // cm0 three of the steady method's standard errors away
        let trajectory = identified(off, [0.0003, 0.03, 0.002, 0.04, 0.0002, 0.005]);
        let r = recommend(Some(&steady), Some(&trajectory)).unwrap();
        assert_eq!(r.method, Method::Steady);
        assert_eq!(r.largest_difference.as_ref().unwrap().0, "cm0");
        assert!(r.reason.contains("cm0"), "{}", r.reason);
    }

    #[test]
    fn a_coefficient_held_by_one_method_is_not_compared() {
        let mut steady = identified(TRUTH, [0.001, 0.2, 0.02, 0.4, 0.003, 0.05]);
        steady.coefficients[4] = Coefficient::new("cm0", None, 2.0, 0.0, 0.5);
        let mut off = TRUTH;
        off[4] += 0.01;
        let trajectory = identified(off, [0.0003, 0.03, 0.002, 0.04, 0.0002, 0.005]);
        let r = recommend(Some(&steady), Some(&trajectory)).unwrap();
        assert_eq!(r.method, Method::Trajectory);
        assert!((r.limit.unwrap() - agreement_limit(5)).abs() < 1e-12);
    }

    #[test]
    fn one_result_is_recommended_alone_and_none_without_either() {
        let one = identified(TRUTH, [0.001; 6]);
        assert_eq!(recommend(Some(&one), None).unwrap().method, Method::Steady);
        let t = recommend(None, Some(&one)).unwrap();
        assert_eq!(t.method, Method::Trajectory);
        assert!(t.largest_difference.is_none() && t.reason.contains("nothing checks"));
        assert!(recommend(None, None).is_none());
    }
}
