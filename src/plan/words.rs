//! What a plan fixes, in words: [`plain_words`] turns the predicted standard errors
//! ([`SePrediction`]) and the correlations before and after into the notes `plan` prints and the
//! report lists (what the existing trials cannot determine, which pairs the plan separates or
//! leaves entangled, how much each error shrinks, and against a random plan).

use nalgebra::DMatrix;

use super::RANDOM_PLANS;
use crate::artifact::SePrediction;
use crate::model::COEFFICIENT_NAMES;

/// Correlations beyond this make two coefficients inseparable in practice.
const INSEPARABLE: f64 = 0.95;

/// What the plan fixes, in words: coefficients the existing trials cannot determine, pairs it
/// separates or leaves entangled, and each standard error's change.
pub fn plain_words(
    c: &[SePrediction],
    fit: &[usize],
    before: Option<&DMatrix<f64>>,
    after: &DMatrix<f64>,
) -> Vec<String> {
    let mut notes = Vec::new();
    if before.is_none() {
        notes.push(
            "the existing trials cannot determine every coefficient on their own; after these trials they can"
                .to_string(),
        );
    }
    let name = |j: usize| COEFFICIENT_NAMES[fit[j]];
    let (mut separated, mut entangled) = (Vec::new(), Vec::new());
    for a in 0..fit.len() {
        for b in a + 1..fit.len() {
            let r1 = after[(a, b)];
            match before.map(|m| m[(a, b)]) {
                Some(r0) if r0.abs() > INSEPARABLE && r1.abs() <= INSEPARABLE => {
                    separated.push(format!("{} and {} ({r0:+.3} before, {r1:+.3} after)", name(a), name(b)))
                }
                _ if r1.abs() > INSEPARABLE => entangled.push(format!("{} and {} ({r1:+.3})", name(a), name(b))),
                _ => {}
            }
        }
    }
    if !separated.is_empty() {
        notes.push(format!(
            "separable after these trials (correlation at most {INSEPARABLE}): {}",
            separated.join(", ")
        ));
    }
    if !entangled.is_empty() {
        notes.push(format!(
            "still strongly correlated after these trials (beyond {INSEPARABLE}): {}; the data will determine each \
                pair's combination better than either",
            entangled.join(", ")
        ));
    }
    let changes: Vec<String> = c
        .iter()
        .map(|p| match p.se_before {
            Some(b) => format!("{} {:.1}x", p.name, b / p.se_after),
            None => format!("{} from undetermined", p.name),
        })
        .collect();
    notes.push(format!("standard errors smaller by: {}", changes.join(", ")));
    let random: Vec<String> = c
        .iter()
        .map(|p| {
            format!(
                "{} {:.1}x",
                p.name,
                p.se_random_median / p.se_after_as_random.unwrap_or(p.se_after)
            )
        })
        .collect();
    notes.push(format!(
        "against a random plan of as many usable trials (median of {RANDOM_PLANS}, both at the coefficients planned \
            with), smaller by: {}",
        random.join(", ")
    ));
    notes
}
