//! A plan for the next trials of one wing set (`plan.json`, with `plan.csv` holding its trials),
//! written by `glidelab plan` and, per wing set, by `glidelab run` under `plan/`: the [`Plan`],
//! its [`PlannedTrial`]s, the predicted [`SePrediction`] of every coefficient, and the map of the
//! candidate settings ([`CandidateRow`], each with its [`Feasibility`]) that the figure draws.

use serde::{Deserialize, Serialize};

use crate::model::Controls;

/// What becomes of a trial at one candidate setting in the tank.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feasibility {
    /// The glide settles with room for a steady segment (steady method), or stays in the tank and
    /// the view long enough to be fitted (trajectory method).
    Usable,
    /// The glide is still closing in on its steady state when the turn comes: the tank is too shallow.
    RunsOutOfDepth,
    /// It meets the floor or a wall on the way down.
    LeavesTank,
    /// It would settle, but not where the camera sees it.
    LeavesView,
    /// The steady glide's angle of attack is beyond the range the model is trusted over.
    BeyondAlpha,
    /// The model has no stable steady glide at these controls.
    NoGlide,
}

impl Feasibility {
    pub(crate) const ALL: [Feasibility; 6] = [
        Feasibility::Usable,
        Feasibility::RunsOutOfDepth,
        Feasibility::LeavesTank,
        Feasibility::LeavesView,
        Feasibility::BeyondAlpha,
        Feasibility::NoGlide,
    ];

    /// In words, for figures and messages.
    pub fn describe(self) -> &'static str {
        match self {
            Feasibility::Usable => "usable",
            Feasibility::RunsOutOfDepth => "runs out of depth before it settles",
            Feasibility::LeavesTank => "meets the floor or a wall on the way down",
            Feasibility::LeavesView => "settles out of the camera's view",
            Feasibility::BeyondAlpha => "angle of attack beyond the model's range",
            Feasibility::NoGlide => "no stable glide",
        }
    }

    /// `n` settings of this kind, in words: "1 runs out of depth before it settles" (as
    /// [`Feasibility::describe`] says it), "473 run out of depth before they settle".
    pub fn counted(self, n: usize) -> String {
        let plural = match self {
            Feasibility::RunsOutOfDepth => Some("run out of depth before they settle"),
            Feasibility::LeavesTank => Some("meet the floor or a wall on the way down"),
            Feasibility::LeavesView => Some("settle out of the camera's view"),
            _ => None,
        };
        match (self, plural) {
            (_, Some(p)) if n != 1 => format!("{n} {p}"),
            (Feasibility::BeyondAlpha, _) => format!("{n} with the {}", self.describe()),
            (Feasibility::NoGlide, _) => format!("{n} with {}", self.describe()),
            _ => format!("{n} {}", self.describe()),
        }
    }

    /// The settings among `all` that are not usable, counted per kind in words ([`counted`](Feasibility::counted)),
    /// the kinds with none left out.
    pub fn not_usable(all: impl Iterator<Item = Feasibility> + Clone) -> Vec<String> {
        Feasibility::ALL[1..]
            .iter()
            .map(|&f| (f, all.clone().filter(|x| *x == f).count()))
            .filter(|(_, n)| *n > 0)
            .map(|(f, n)| f.counted(n))
            .collect()
    }
}

/// One candidate setting and what a trial there would give.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateRow {
    /// The candidate's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Its movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Whether a trial there is usable, or why not.
    pub feasibility: Feasibility,
    /// The fraction of the simulated trials there (draws of currents and noise) that settled in view.
    pub settle_fraction: f64,
}

/// One trial of the plan (a line of plan.csv): its setting, the steady glide the model predicts,
/// and how much of the criterion it adds where it stands in the plan.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannedTrial {
    /// 1, 2, ...: the order to run them in (the first gains most).
    pub trial: usize,
    /// The wing set.
    pub wing: String,
    /// Net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// The model's steady speed there (m/s).
    pub speed_m_s: f64,
    /// The model's steady glide angle (deg).
    pub glide_angle_deg: f64,
    /// The model's steady pitch (deg).
    pub pitch_deg: f64,
    /// Depth range of the descent's steady segment in the simulated trial (m).
    pub steady_from_m: Option<f64>,
    /// Depth where the simulated trial's steady segment ends (m).
    pub steady_to_m: Option<f64>,
    /// The predicted standard errors once this trial and those before it are run, over those
    /// after the whole plan (geometric mean over the coefficients); None while some coefficient
    /// is still undetermined.
    pub se_over_final: Option<f64>,
}

/// The predicted standard error of one coefficient before and after the plan, and for a random
/// plan of the same size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SePrediction {
    /// The coefficient's name.
    pub name: String,
    /// The value the plan was computed at (identified, or the glider file's).
    pub value: f64,
    /// The standard error the identification planned at reports (the existing trials' as they
    /// turned out); None where the plan is made at the glider file's coefficients.
    #[serde(default)]
    pub se_identified: Option<f64>,
    /// Predicted from the existing trials alone, as `se_after` is with the plan (beside
    /// `se_identified`, a check of the prediction); None where they cannot determine it.
    pub se_before: Option<f64>,
    /// The predicted standard error after the planned trials (the median over simulated campaigns).
    pub se_after: f64,
    /// Steady method: the range one campaign's reported error falls in, 80 % of simulated
    /// campaigns (the jackknife's own scatter); None for the trajectory method.
    #[serde(default)]
    pub se_after_low: Option<f64>,
    /// The upper end of the range 80 % of campaigns report within.
    #[serde(default)]
    pub se_after_high: Option<f64>,
    /// Steady method: the fraction of simulated campaigns whose reported error lies within a
    /// factor 1.5 of `se_after` (`plan::reported::AGREEMENT`); None for the trajectory method.
    #[serde(default)]
    pub within_1_5: Option<f64>,
    /// The median over 20 random plans of the same number of trials, drawn from the usable settings.
    pub se_random_median: f64,
    /// Steady method: the plan's error worked out as the random plans' are (at the coefficients
    /// planned with, from the candidates' screening draws), what `se_random_median` compares with;
    /// `se_after` also draws the coefficients from their uncertainty.
    #[serde(default)]
    pub se_after_as_random: Option<f64>,
}

/// The plan of the next trials (`plan/<wing>.json`): the settings in the order to run them, the standard errors
/// before and after, what they separate, and every candidate's feasibility.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The wing set planned for.
    pub wing: String,
    /// "steady" or "trajectory".
    pub method: String,
    /// "d", "a" or "e".
    pub criterion: String,
    /// Where the coefficients came from: "identified (FILE)" or "glider file".
    pub model: String,
    /// The tank's length (m).
    pub tank_length_m: f64,
    /// The tank's depth (m).
    pub tank_depth_m: f64,
    /// Where the glider is released (m from the near wall).
    pub release_x_m: f64,
    /// The depth at which it turns (m).
    pub programmed_depth_m: f64,
    /// The glide plane's rectangle the camera sees (x0, x1, z0, z1; m), where known.
    pub view: Option<[f64; 4]>,
    /// Existing measurements (steady glides, or trajectories) the plan builds on.
    pub existing: usize,
    /// The existing settings (m0, r_p1).
    pub existing_settings: Vec<(f64, f64)>,
    /// Standard errors per channel assumed for a new measurement: how they were obtained.
    pub noise: String,
    /// The scatter each new steady glide's standard errors are widened by (speed m/s, glide
    /// angle deg, pitch deg); zeros for the trajectory method.
    #[serde(default)]
    pub scatter: [f64; 3],
    /// The planned trials, in the order to run them.
    pub trials: Vec<PlannedTrial>,
    /// Every planned coefficient's standard errors now and after.
    pub coefficients: Vec<SePrediction>,
    /// Steady method: element n is the fraction of simulated campaigns in which exactly n of the
    /// coefficients' reported errors lie within a factor 1.5 of their `se_after` (the last: all of
    /// them, [`Plan::all_within_1_5`]); None for the trajectory method.
    #[serde(default)]
    pub agreeing_1_5: Option<Vec<f64>>,
    /// Steady method: element n is the fraction of simulated campaigns in which exactly n of the
    /// coefficients' reported errors lie inside their predicted 80 % ranges (`se_after_low` to
    /// `se_after_high`); None for the trajectory method.
    #[serde(default)]
    pub inside_80: Option<Vec<f64>>,
    /// Predicted correlations between the coefficients after the plan (order of `coefficients`).
    pub correlation_after: Vec<Vec<f64>>,
    /// What the plan fixes, in plain words.
    pub notes: Vec<String>,
    /// Every candidate setting and whether it is usable.
    pub candidates: Vec<CandidateRow>,
}

impl Plan {
    /// Steady method: the fraction of simulated campaigns in which every coefficient's reported
    /// error lies within a factor 1.5 of its `se_after`.
    pub fn all_within_1_5(&self) -> Option<f64> {
        self.agreeing_1_5.as_ref().and_then(|a| a.last().copied())
    }
    /// The plan's distinct settings in the order they first appear, each as its first trial and
    /// the number of trials at it.
    pub fn settings(&self) -> Vec<(&PlannedTrial, u32)> {
        let mut out: Vec<(&PlannedTrial, u32)> = Vec::new();
        for t in &self.trials {
            match out.iter_mut().find(|(s, _)| s.m0_kg == t.m0_kg && s.rp1_m == t.rp1_m) {
                Some(s) => s.1 += 1,
                None => out.push((t, 1)),
            }
        }
        out
    }

    /// The descent controls of its trials, in order.
    pub fn controls(&self) -> Vec<Controls> {
        self.trials
            .iter()
            .map(|t| Controls {
                m0_kg: t.m0_kg,
                rp1_m: t.rp1_m,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::Feasibility;

    #[test]
    fn counts_read_in_the_right_number() {
        assert_eq!(
            Feasibility::RunsOutOfDepth.counted(1),
            "1 runs out of depth before it settles"
        );
        assert_eq!(
            Feasibility::RunsOutOfDepth.counted(473),
            "473 run out of depth before they settle"
        );
        assert_eq!(
            Feasibility::LeavesTank.counted(40),
            "40 meet the floor or a wall on the way down"
        );
        assert_eq!(Feasibility::LeavesView.counted(1), "1 settles out of the camera's view");
        assert_eq!(
            Feasibility::BeyondAlpha.counted(2),
            "2 with the angle of attack beyond the model's range"
        );
        assert_eq!(Feasibility::NoGlide.counted(1), "1 with no stable glide");
        let kinds = [
            Feasibility::Usable,
            Feasibility::LeavesTank,
            Feasibility::NoGlide,
            Feasibility::LeavesTank,
        ];
        assert_eq!(
            Feasibility::not_usable(kinds.into_iter()),
            ["2 meet the floor or a wall on the way down", "1 with no stable glide"]
        );
        // Every kind reads as a count, in either number.
        for f in Feasibility::ALL {
            for n in [1, 2] {
                assert!(
                    f.counted(n).starts_with(&format!("{n} ")) && f.counted(n).len() > format!("{n} ").len(),
                    "{f:?}"
                );
            }
        }
    }
}
