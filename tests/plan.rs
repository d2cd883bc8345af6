//! `glidelab plan` against the pipeline it plans for, without video: the demo's small wing set
//! run as in the demo (its sweep of 5 settings, 3 repeats, in the demo's 3.2 m tank, currents of
//! 0.5 mm/s), identified by the steady method; then the planned trials simulated, segmented and
//! identified with the existing ones, as `glidelab run` would, and compared with random plans of
//! the same size.

use std::path::Path;

use glidelab::artifact::{Feasibility, Identification, Plan, SegmentRow};
use glidelab::identify::trajectory::TrialRecord;
use glidelab::identify::{
    identify_from_segments, identify_trajectory, measurements_from_segments, IdentifyOptions, PitchSource, SteadyInput,
    TrajectoryOptions,
};
use glidelab::model::{Controls, COEFFICIENT_NAMES};
use glidelab::plan::candidates::{spread_of, Simulation};
use glidelab::plan::reported::AGREEMENT;
use glidelab::plan::{default_simulation, plan, Criterion, Existing, PlanMethod, PlanRequest};
use glidelab::synth::spec::TankSpec;
use glidelab::synth::trial::Flow;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;
use common::simulated::{demo_tank, prior, steady_campaign, sweep, truth_file, Kind};

const FLOW: f64 = 0.0005;
const TRIALS: usize = 10;
/// The coefficients the done-when names: the two the steady method cannot separate from them
/// (cl0 from cm0) are fitted too and must hold the truth, but are not asked to be within 3 %.
const NAMED: [&str; 4] = ["cd0", "cd_alpha2", "cl_alpha", "cm_alpha"];

fn small() -> Kind {
    Kind {
        truth: truth_file(),
        wing: "small",
        tank: demo_tank(),
        controls: sweep(3),
    }
}

fn identify(kind: &Kind, rows: &[SegmentRow], records: &[TrialRecord]) -> Option<Identification> {
    identify_with(kind, rows, records, true)
}

/// [`identify`], with the jackknife bounding the errors or without.
fn identify_with(kind: &Kind, rows: &[SegmentRow], records: &[TrialRecord], jackknife: bool) -> Option<Identification> {
    let input = SteadyInput {
        path: Path::new("segments.csv"),
        rows,
        pitch: PitchSource::Any,
        records,
    };
    let opts = IdentifyOptions {
        leave_one_out: false,
        jackknife,
        ..Default::default()
    };
    identify_from_segments(&input, &prior(&kind.truth, kind.wing, false), kind.wing, &opts).ok()
}

/// The plan request for `kind` at the identification `at` of the existing segments `rows`, over
/// the 30 x 30 grid.
fn request(kind: &Kind, at: &Identification, rows: &[SegmentRow], trials: usize) -> PlanRequest {
    let mut g = kind.truth.glider(kind.wing).unwrap();
    g.wing = at.wing_set();
    let glides = measurements_from_segments(Path::new("segments.csv"), rows, kind.wing, PitchSource::Any).unwrap();
    let settings = kind.controls.clone();
    let req = PlanRequest {
        glider: g,
        model: "identified".into(),
        wing: kind.wing.into(),
        fit: (0..6).collect(),
        tank: kind.tank,
        view: None,
        m0s: vec![],
        rp1s: vec![],
        trials,
        criterion: Criterion::A,
        method: PlanMethod::Steady,
        existing: Existing { glides, settings },
        simulation: Simulation {
            spread: spread_of(at),
            ..default_simulation(30.0, Flow::wandering(FLOW))
        },
        scatter: at.extra_scatter,
        crb_ratio: None,
        se_identified: vec![],
    };
    on_grid(req, 30)
}

/// The existing trials and the extra ones at `extra`, identified together.
fn with_extra(
    kind: &Kind,
    existing: &(Vec<SegmentRow>, Vec<TrialRecord>),
    extra: &[Controls],
    seed: u64,
) -> Option<Identification> {
    let ((rows, records), _) = extra_campaign(kind, existing, extra, seed);
    identify(kind, &rows, &records)
}

/// The existing trials' segments and records with those of extra trials at `extra`, and how
/// many of the extra descents settled.
fn extra_campaign(
    kind: &Kind,
    existing: &(Vec<SegmentRow>, Vec<TrialRecord>),
    extra: &[Controls],
    seed: u64,
) -> ((Vec<SegmentRow>, Vec<TrialRecord>), usize) {
    let (mut rows, mut records) = existing.clone();
    let (r, t) = steady_campaign(kind, extra, FLOW, seed, "extra");
    let settled = r
        .iter()
        .filter(|r| r.steady && r.phase == glidelab::artifact::Phase::Descent)
        .count();
    rows.extend(r);
    records.extend(t);
    ((rows, records), settled)
}

fn se(id: &Identification, name: &str) -> f64 {
    id.coefficients.iter().find(|c| c.name == name).unwrap().se
}

/// Geometric mean of the standard errors of the named coefficients relative to their truth.
fn relative_se(id: &Identification, truth: &[f64; 6]) -> f64 {
    let logs: f64 = NAMED
        .iter()
        .map(|n| (se(id, n) / truth[COEFFICIENT_NAMES.iter().position(|c| c == n).unwrap()].abs()).ln())
        .sum();
    (logs / NAMED.len() as f64).exp()
}

/// A campaign's existing trials (seed `seed`), their identification, and the plan of `TRIALS`
/// more over a `grid` x `grid` of candidates from there, with its request.
struct Planned {
    existing: (Vec<SegmentRow>, Vec<TrialRecord>),
    before: Identification,
    request: PlanRequest,
    plan: Plan,
}

/// `req` over a `grid` x `grid` of candidates: m0 10 to 40 g, r_p1 2 to 12 mm.
fn on_grid(mut req: PlanRequest, grid: usize) -> PlanRequest {
    req.m0s = (0..grid)
        .map(|i| 0.010 + 0.030 * i as f64 / (grid - 1) as f64)
        .collect();
    req.rp1s = (0..grid)
        .map(|i| 0.002 + 0.010 * i as f64 / (grid - 1) as f64)
        .collect();
    req
}

fn planned(kind: &Kind, seed: u64, grid: usize) -> Planned {
    let existing = steady_campaign(kind, &kind.controls, FLOW, seed, "e");
    let before = identify(kind, &existing.0, &existing.1).expect("the existing trials are identifiable");
    let request = on_grid(request(kind, &before, &existing.0, TRIALS), grid);
    let plan = plan(&request).unwrap();
    assert_eq!(plan.trials.len(), TRIALS);
    Planned {
        existing,
        before,
        request,
        plan,
    }
}

/// Plans `TRIALS` more trials for `kind` from its existing trials (seed `seed`), runs them
/// (simulated, segmented, identified with the existing ones) and returns the problems found: a
/// coefficient whose interval misses the truth, one of [`NAMED`] more than 3 % off; with
/// `random`, also a plan that does no better than the median of 20 random plans of as many usable
/// trials. The reported over predicted standard errors are printed: one campaign's reported
/// error scatters too much by itself to hold it to a factor (see
/// [`predicted_errors_are_unbiased_over_campaigns`], which holds their median).
fn check_plan(kind: &Kind, seed: u64, random: bool) -> Vec<String> {
    check_plan_ratios(kind, seed, random, 30).0
}

/// One coefficient of one campaign: its reported over predicted standard error, whether the
/// reported fell in the predicted 80 % range, and how often the plan predicts it to fall within a
/// factor 1.5 of the prediction.
struct Agreement {
    name: String,
    ratio: f64,
    inside: bool,
    within_predicted: f64,
}

impl Agreement {
    fn within(&self) -> bool {
        agrees(self.ratio)
    }
}

/// Whether a reported over predicted error lies within the factor 1.5 (the
/// [`AGREEMENT`] the plan predicts how often it will) either way.
fn agrees(ratio: f64) -> bool {
    (1.0 / AGREEMENT..=AGREEMENT).contains(&ratio)
}

/// [`check_plan`] over a `grid` x `grid` of candidates, also returning for each coefficient its
/// [`Agreement`], and the plan's predicted distributions of how many of them agree within a
/// factor 1.5 (`Plan::agreeing_1_5`) and fall inside their 80 % ranges (`Plan::inside_80`).
fn check_plan_ratios(kind: &Kind, seed: u64, random: bool, grid: usize) -> (Vec<String>, Vec<Agreement>, Counts) {
    let truth = kind.truth.wings[kind.wing].to_array();
    let Planned {
        existing,
        before,
        plan: p,
        ..
    } = planned(kind, seed, grid);
    let usable: Vec<Controls> = p
        .candidates
        .iter()
        .filter(|c| c.feasibility == Feasibility::Usable)
        .map(|c| Controls {
            m0_kg: c.m0_kg,
            rp1_m: c.rp1_m,
        })
        .collect();
    eprintln!(
        "{} wing: {} of {} candidates usable; plan: {:?}",
        kind.wing,
        usable.len(),
        p.candidates.len(),
        p.trials
            .iter()
            .map(|t| (t.m0_kg * 1e3, t.rp1_m * 1e3))
            .collect::<Vec<_>>()
    );
    assert!(
        usable.len() > 50 && usable.len() < p.candidates.len(),
        "{} usable: the tank must cut the grid",
        usable.len()
    );

    let after = with_extra(kind, &existing, &p.controls(), seed + 100).expect("the planned campaign is identifiable");
    let mut problems = Vec::new();
    let mut ratios = Vec::new();
    for c in &after.coefficients {
        let i = COEFFICIENT_NAMES.iter().position(|n| *n == c.name).unwrap();
        let err = 100.0 * (c.value / truth[i] - 1.0);
        let pred = p.coefficients.iter().find(|q| q.name == c.name).unwrap();
        let ratio = c.se / pred.se_after;
        let (low, high) = (pred.se_after_low.unwrap(), pred.se_after_high.unwrap());
        ratios.push(Agreement {
            name: c.name.clone(),
            ratio,
            inside: (low..=high).contains(&c.se),
            within_predicted: pred.within_1_5.unwrap(),
        });
        eprintln!(
            "{}: {:.5} [{:.5}, {:.5}] truth {} ({err:+.2} %), se {:.3e} (before {:.3e}, predicted {:.3e}), predicted \
                {:.3e} (ratio {ratio:.2}; 80 % range {low:.3e} to {high:.3e}; within 1.5 in {:.0} % of campaigns)",
            c.name,
            c.value,
            c.ci_low,
            c.ci_high,
            truth[i],
            c.se,
            se(&before, &c.name),
            pred.se_before.unwrap_or(f64::NAN),
            pred.se_after,
            100.0 * pred.within_1_5.unwrap()
        );
        if !(c.ci_low <= truth[i] && truth[i] <= c.ci_high) {
            problems.push(format!(
                "{}: the truth {} outside [{}, {}]",
                c.name, truth[i], c.ci_low, c.ci_high
            ));
        }
        if NAMED.contains(&c.name.as_str()) && err.abs() >= 3.0 {
            problems.push(format!("{}: {err:+.2} % from the truth", c.name));
        }
    }
    eprintln!(
        "  all within 1.5 at once in {:.0} % of campaigns",
        100.0 * p.all_within_1_5().unwrap()
    );
    eprintln!(
        "  before: {}\n  after: {}\n  noise: {}",
        before.interval_method, after.interval_method, p.noise
    );
    if random {
        let mut random: Vec<f64> = (0..20u64)
            .map(|s| {
                let mut rng = ChaCha8Rng::seed_from_u64(s);
                let pick: Vec<Controls> = (0..TRIALS).map(|_| usable[rng.gen_range(0..usable.len())]).collect();
                with_extra(kind, &existing, &pick, seed + 200 + s).map_or(f64::INFINITY, |id| relative_se(&id, &truth))
            })
            .collect();
        random.sort_by(f64::total_cmp);
        let median = 0.5 * (random[9] + random[10]);
        let ours = relative_se(&after, &truth);
        eprintln!(
            "relative se of {NAMED:?} (geometric mean): planned {ours:.4}, random plans' median {median:.4} \
            (range {:.4} to {:.4})",
            random[0], random[19]
        );
        if ours >= median {
            problems.push(format!(
                "the planned trials ({ours:.4}) do no better than the median random plan ({median:.4})"
            ));
        }
    }
    let counts = Counts {
        agreeing: p
            .agreeing_1_5
            .expect("the steady method's plan predicts how many agree"),
        inside: p
            .inside_80
            .expect("the steady method's plan predicts how many fall inside their ranges"),
    };
    (problems, ratios, counts)
}

/// The done-when of the planning issue, measured: from the demo's small-wing trials, 10 planned
/// trials bring cd0, cd_alpha2, cl_alpha and cm_alpha within 3 % with the truth inside every
/// interval; random plans of 10 trials from the usable settings (median of 20) give larger
/// standard errors.
#[test]
fn planned_trials_shrink_the_intervals_as_predicted_and_beat_random_ones() {
    let problems = check_plan(&small(), 4100, true);
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// The prediction is unbiased over campaigns, and its range honest: for 10 campaigns of the
/// demo's small wing set (existing trials, plan on run's 20 x 20 grid, planned trials, all drawn
/// again), the median over campaigns of each coefficient's reported over predicted standard
/// error lies within a factor 1.25 of one, and the count of (coefficient, campaign) pairs whose
/// reported error falls inside its predicted 80 % range lies in neither 2.5 % tail of the plan's
/// own distribution of that count (`Plan::inside_80`, convolved over the campaigns: within one
/// the coefficients move together, so the count is not binomial; as if the 60 pairs were
/// independent, 43 to 55 were the bounds, and 56 of 60 has a chance of 5.5 % by the plan's
/// joint distribution where the binomial gives 0.4 %). One campaign's reported error scatters by itself (mostly the
/// jackknife's, which rests on the few trials that carry a slope), so the factor 1.5 cannot hold
/// in every campaign; the plan says how often it will (`within_1_5`), and the count of pairs
/// within 1.5 must lie outside neither 2.5 % tail of what the campaigns' simulated counts give
/// (convolved over the campaigns, which are independent; within one the coefficients move
/// together). Over 10 campaigns that test has little power: a prediction for a factor 2 instead
/// (45.6 of 60) passes it too. Measured: medians 0.97, 0.88, 1.04, 1.03, 1.04, 1.03; within a
/// factor 1.5 in 7, 7, 7, 6, 7, 6 of 10, 40 of 60 against 34.5 predicted (all six at once in 4
/// campaigns, 3.8 predicted); 53 of 60 inside, 48.0 predicted (P(at least 53) 0.26). Before the
/// synthetic log read the actuator as the integrator applies it at the stamp (it lagged 2 to 4
/// ms): medians 0.96, 1.04, 1.11, 1.06, 1.09, 1.05;
/// within a factor 1.5 in 7, 7, 6, 6, 6, 6 of 10, 38 of 60 against 34.4 predicted (all six at
/// once in 4 campaigns, 4.1 predicted); 53 of 60 inside (with the candidates' trials at
/// synth's 2 ms step: medians 1.02, 1.00, 1.16, 1.10, 1.16, 1.09, 49 inside; with the currents' scatter
/// pooled over the candidates, not each planned setting's own: medians 1.03, 0.99, 1.23, 1.14,
/// 1.23, 1.13, 55 inside; before that scatter was taken over the same windows as in still water:
/// medians 1.01, 0.81, 1.11, 0.91, 1.11, 0.92, 48 inside). Before the chosen settings were checked with
/// fresh draws the medians were
/// 1.1 to 2.2 (the optimiser's curse); with a range from the information alone (the jackknife's
/// chi with all trials' degrees of freedom) 21 of 60 fell inside.
/// About 2 minutes; `cargo test --test plan prediction -- --nocapture` prints every campaign.
#[test]
fn predicted_errors_are_unbiased_over_campaigns() {
    let problems = over_campaigns(&small(), 7000);
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// [`predicted_errors_are_unbiased_over_campaigns`] on what the prediction was not developed
/// on: the large wing set in a 2.6 m tank, other seeds. Measured: medians 0.95, 0.89, 0.97,
/// 0.93, 0.98, 0.93; within a factor 1.5 in all 10 for each, 60 of 60 against 56.6 predicted (all
/// six at once in 10 campaigns, 8.6 predicted); 56 of 60 inside their ranges, 48.0 predicted
/// (P(at least 56) 0.055). Before the log's actuator lag was fixed: medians 1.00, 0.87, 1.01,
/// 0.91, 1.02, 0.91; 60 of 60 within 1.5 (8.5 predicted all six at once); 46 of 60 inside their ranges (at
/// synth's 2 ms step: medians 1.01, 0.91, 0.99, 0.94, 0.98, 0.94, 49 inside; with the currents'
/// scatter pooled over the candidates: 52 inside; before that
/// scatter was taken over the same windows as in still water:
/// medians 0.87 and 0.84 for the drag coefficients, whose misses were all below their ranges;
/// 47 of 60 inside). About 2 minutes.
#[test]
fn predicted_ranges_hold_elsewhere() {
    let kind = Kind {
        truth: truth_file(),
        wing: "large",
        tank: TankSpec {
            length_m: 7.0,
            depth_m: 2.6,
            release_x_m: 0.4,
            programmed_depth_m: 2.2,
        },
        controls: sweep(3),
    };
    let problems = over_campaigns(&kind, 9000);
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// Runs of the planned trials the rerun test makes.
const RUNS: u64 = 12;

/// The done-when's "the predicted standard errors agree with those the pipeline then reports
/// within a factor of 1.5", on its own campaign: the plan made from the demo's small-wing trials
/// (seed 4100, 30 x 30 grid) against what the pipeline reports when the planned trials are run,
/// 12 times over with new currents and tracker noise (the existing trials kept). Per
/// coefficient, the median of the 12 reported errors lies within a factor 1.5 of the predicted,
/// and at least 7 of the 12 fall inside the predicted 80 % range (fewer has a chance under 2 %
/// if the range is right). One run's error scatters about that median by itself, mostly as the
/// jackknife does, so one run within 1.5 is counted and printed, not asserted. Measured: medians
/// 0.83, 0.96, 0.84, 0.83, 0.85, 0.83; one run within 1.5 in 51 of 72 (44.5 predicted); 58 of 72
/// inside. Before the synthetic log's actuator lag was fixed: medians
/// 1.06, 1.11, 1.42, 1.38, 1.44, 1.41; one run within 1.5 in 40 of 72 (46.1 predicted for
/// campaigns, whose existing trials and coefficients are drawn too; the reruns keep this one's);
/// 64 of 72 inside (with the
/// candidates' trials at synth's 2 ms step, which chose other settings: medians 0.81 to 0.98, 60
/// of 72 within 1.5, 65 inside).
/// About 1 minute.
#[test]
fn predicted_errors_match_the_planned_trials_run_again() {
    let kind = small();
    let Planned { existing, plan: p, .. } = planned(&kind, 4100, 30);
    let controls = p.controls();
    let runs: Vec<Vec<f64>> = (1..=RUNS)
        .map(|r| {
            let id =
                with_extra(&kind, &existing, &controls, 4200 + 1000 * r).expect("the planned campaign is identifiable");
            p.coefficients.iter().map(|c| se(&id, &c.name)).collect()
        })
        .collect();
    let mut problems = Vec::new();
    for (j, c) in p.coefficients.iter().enumerate() {
        let mut ratios: Vec<f64> = runs.iter().map(|r| r[j] / c.se_after).collect();
        let inside = runs
            .iter()
            .filter(|r| (c.se_after_low.unwrap()..=c.se_after_high.unwrap()).contains(&r[j]))
            .count();
        ratios.sort_by(f64::total_cmp);
        let median = 0.5 * (ratios[ratios.len() / 2 - 1] + ratios[ratios.len() / 2]);
        let within = ratios.iter().filter(|x| agrees(**x)).count();
        eprintln!(
            "{}: reported over predicted se over {RUNS} runs, median {median:.2}, range {:.2} to {:.2}; one run within \
                a factor 1.5 in {within} ({:.1} predicted), inside the predicted 80 % range in {inside}",
            c.name,
            ratios[0],
            ratios[ratios.len() - 1],
            RUNS as f64 * c.within_1_5.unwrap()
        );
        if !agrees(median) {
            problems.push(format!(
                "{}: the median over {RUNS} runs of the reported over the predicted se is {median:.2}",
                c.name
            ));
        }
        if inside < 7 {
            problems.push(format!(
                "{}: {inside} of {RUNS} reported errors inside the predicted 80 % range",
                c.name
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// The problems of 10 campaigns of `kind` from `seed` on: a median over campaigns of reported
/// over predicted errors beyond a factor 1.25, or a count of reported errors within a factor
/// 1.5, or inside their predicted 80 % ranges, in a 2.5 % tail of the plan's distribution.
fn over_campaigns(kind: &Kind, seed: u64) -> Vec<String> {
    let campaigns = 10u64;
    let mut agreeing = Vec::new();
    let mut insides = Vec::new();
    let all: Vec<Vec<Agreement>> = (0..campaigns)
        .map(|s| {
            let (_, r, counts) = check_plan_ratios(kind, seed + 10 * s, false, 20);
            agreeing.push(counts.agreeing);
            insides.push(counts.inside);
            eprintln!(
                "campaign {s}: {}",
                r.iter()
                    .map(|a| format!(
                        "{} {:.2}{} ({:.0} % predicted within 1.5)",
                        a.name,
                        a.ratio,
                        if a.inside { "" } else { " outside its range" },
                        100.0 * a.within_predicted
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            r
        })
        .collect();
    let mut problems = Vec::new();
    for (k, first) in all[0].iter().enumerate() {
        let mut v: Vec<f64> = all.iter().map(|r| r[k].ratio).collect();
        v.sort_by(f64::total_cmp);
        let median = 0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2]);
        let within = all.iter().filter(|r| r[k].within()).count();
        let predicted: f64 = all.iter().map(|r| r[k].within_predicted).sum();
        let inside = all.iter().filter(|r| r[k].inside).count();
        eprintln!(
            "{}: reported over predicted se, median {median:.2}, range {:.2} to {:.2}, within a factor 1.5 in {within} \
                of {campaigns} ({predicted:.1} predicted), inside the predicted 80 % range in {inside}",
            first.name,
            v[0],
            v[v.len() - 1]
        );
        if !(1.0 / 1.25..=1.25).contains(&median) {
            problems.push(format!(
                "{}: the median over campaigns of the reported over the predicted se is {median:.2}",
                first.name
            ));
        }
    }
    // How often the factor 1.5 holds, against how often the plan said it would. The campaigns
    // are independent; within one the coefficients move together, and the plan's simulated
    // campaigns give the distribution of how many agree. The count over the 60 pairs must not
    // lie in either 2.5 % tail of the campaigns' distributions convolved.
    let pairs: Vec<&Agreement> = all.iter().flatten().collect();
    let within = pairs.iter().filter(|a| a.within()).count();
    let count = agreeing.iter().fold(vec![1.0], |total, one| convolve(&total, one));
    let (below, above) = (
        count[..=within].iter().sum::<f64>(),
        count[within..].iter().sum::<f64>(),
    );
    let expected: f64 = pairs.iter().map(|a| a.within_predicted).sum();
    let all_agree = all.iter().filter(|r| r.iter().all(Agreement::within)).count();
    let all_predicted: f64 = agreeing.iter().map(|a| a[a.len() - 1]).sum();
    eprintln!(
        "reported within a factor 1.5 of the predicted: {within} of {}, {expected:.1} predicted (P(at most) \
         {below:.3}, P(at least) {above:.3}); all six at once in {all_agree} of {campaigns} campaigns, \
         {all_predicted:.1} predicted",
        pairs.len()
    );
    if below < 0.025 || above < 0.025 {
        problems.push(format!(
            "{within} of {} reported errors within a factor 1.5 of the predicted, where the plan \
            predicted {expected:.1}",
            pairs.len()
        ));
    }
    // How many fall inside their 80 % ranges, against the plan's distribution of that count,
    // convolved over the campaigns in the same way.
    let inside = pairs.iter().filter(|a| a.inside).count();
    let count = insides.iter().fold(vec![1.0], |total, one| convolve(&total, one));
    let (below, above) = (
        count[..=inside].iter().sum::<f64>(),
        count[inside..].iter().sum::<f64>(),
    );
    let expected: f64 = count.iter().enumerate().map(|(n, p)| n as f64 * p).sum();
    eprintln!(
        "reported errors inside their predicted 80 % range: {inside} of {}, {expected:.1} predicted (P(at most) \
         {below:.3}, P(at least) {above:.3})",
        pairs.len()
    );
    if below < 0.025 || above < 0.025 {
        problems.push(format!(
            "{inside} of {} reported errors inside their predicted 80 % ranges, where the plan predicted \
             {expected:.1}",
            pairs.len()
        ));
    }
    problems
}

/// A plan's predicted distributions (element n: the fraction of its simulated campaigns) of how
/// many coefficients' reported errors lie within a factor 1.5 of the predicted, and inside their
/// predicted 80 % ranges.
struct Counts {
    agreeing: Vec<f64>,
    inside: Vec<f64>,
}

/// The distribution of the sum of two independent counts whose distributions are `a` and `b`
/// (element n: the chance of exactly n).
fn convolve(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len() + b.len() - 1)
        .map(|n| {
            (n.saturating_sub(b.len() - 1)..=n.min(a.len() - 1))
                .map(|i| a[i] * b[n - i])
                .sum()
        })
        .collect()
}

/// [`convolve`] of 12 counts of one trial each, every one succeeding with chance 0.3, is statrs'
/// binomial distribution.
#[test]
fn convolved_counts_of_equal_chances_are_the_binomial() {
    use statrs::distribution::{Binomial, Discrete};
    let dist = (0..12).fold(vec![1.0], |d, _| convolve(&d, &[0.7, 0.3]));
    let binomial = Binomial::new(0.3, 12).unwrap();
    assert_eq!(dist.len(), 13);
    for (n, d) in dist.iter().enumerate() {
        assert!(
            (d - binomial.pmf(n as u64)).abs() < 1e-12,
            "{n}: {d} against {}",
            binomial.pmf(n as u64)
        );
    }
}

/// The same on a campaign the planner was not developed on: the large wing set in a 2.6 m tank
/// (turn at 2.2 m), other seeds.
#[test]
fn plans_hold_in_another_tank_with_the_other_wing_set() {
    let kind = Kind {
        truth: truth_file(),
        wing: "large",
        tank: TankSpec {
            length_m: 7.0,
            depth_m: 2.6,
            release_x_m: 0.4,
            programmed_depth_m: 2.2,
        },
        controls: sweep(3),
    };
    let problems = check_plan(&kind, 5100, false);
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// What a new glide scatters by beyond its segment's standard errors, simulated
/// (`current_scatter`: each glide against the same trial in still water over the same window),
/// is the currents' alone: with the tracker's noise alone, which the segments' standard errors
/// carry, it is all but zero in speed and glide angle over the demo tank's settings (measured
/// 0.000 mm/s and 0.0000 deg; bars a tenth of the currents' effect); with the demo's currents it
/// is 0.25 mm/s and 0.074 deg.
#[test]
fn simulated_scatter_is_what_the_approach_correction_leaves() {
    use glidelab::plan::candidates::assess;
    use glidelab::plan::current_scatter;
    let kind = small();
    let g = kind.truth.glider(kind.wing).unwrap();
    let grid: Vec<Controls> = (0..6)
        .flat_map(|i| {
            (0..6).map(move |j| Controls {
                m0_kg: 0.010 + 0.006 * i as f64,
                rp1_m: 0.003 + 0.0015 * j as f64,
            })
        })
        .collect();
    let scatter = |flow: f64| {
        let sim = Simulation {
            draws: 1,
            ..default_simulation(30.0, Flow::wandering(flow))
        };
        let assessed: Vec<_> = grid
            .iter()
            .enumerate()
            .map(|(i, &c)| assess(&g, kind.wing, c, &kind.tank, None, &sim, 77 + i as u64))
            .filter(|a| a.feasibility == Feasibility::Usable)
            .collect();
        (current_scatter(assessed.iter()), assessed.len())
    };
    let (still, n) = scatter(0.0);
    let (flowing, _) = scatter(FLOW);
    eprintln!(
        "{n} usable settings; tracker noise alone: {:.3} mm/s, {:.4} deg; with currents of {} mm/s: {:.3} mm/s, \
        {:.4} deg",
        1e3 * still[0],
        still[1],
        1e3 * FLOW,
        1e3 * flowing[0],
        flowing[1]
    );
    assert!(n >= 10, "{n} usable settings");
    assert!(
        still[0] < 0.05e-3 && still[1] < 0.01,
        "the tracker's noise alone scatters by {:.3} mm/s and {:.4} deg beyond the standard errors",
        1e3 * still[0],
        still[1]
    );
    assert!(
        flowing[0] > 0.1e-3 && flowing[1] > 0.03,
        "the currents scatter by only {:.3} mm/s and {:.4} deg",
        1e3 * flowing[0],
        flowing[1]
    );
}

/// The plan integrates its candidates' trials at a coarser step than `synth` (`candidates::STEP_S`,
/// 5 ms against 2 ms). The same trial without currents at both steps, over a 6 x 6 grid of the
/// demo tank's settings and both wing sets:
/// - the descent's track agrees within a hundredth of the tracker's noise (0.01 mm, 0.0005 deg):
///   the Runge-Kutta scheme's own error;
/// - the turn begins at the first step past the turn depth, so up to a step later in either trial
///   than the depth is reached: within 5 ms (the track after it differs by that shift, printed);
/// - where a phase settles (synth's truth: within 1 % of V and 0.3 deg of the glide angle), the
///   mean speed and glide angle over its last 3 s agree within a tenth of what the currents
///   scatter a steady glide by (0.03 mm/s, 0.01 deg).
#[test]
fn the_plans_step_flies_the_campaign_simulators_trials() {
    use glidelab::model::State;
    use glidelab::plan::candidates::STEP_S as PLAN_STEP_S;
    use glidelab::synth::trial::{simulate_trial_with_step, steady_truth, Phase, TrialRun, STEP_S};
    let truth = truth_file();
    let (mut descent, mut after, mut turn, mut steady) = ([0.0f64; 2], [0.0f64; 2], 0.0f64, [0.0f64; 2]);
    let mut settled = 0;
    // The step at which the turn begins: the last one of the descent.
    let turn_at = |r: &TrialRun| {
        r.t.iter()
            .zip(&r.phase)
            .rev()
            .find(|(_, q)| **q == Phase::Descent)
            .map(|(t, _)| *t)
            .filter(|_| r.phase.contains(&Phase::Turn))
    };
    for wing in ["small", "large"] {
        let g = truth.glider(wing).unwrap();
        for i in 0..6 {
            for j in 0..6 {
                let c = Controls {
                    m0_kg: 0.010 + 0.006 * i as f64,
                    rp1_m: 0.003 + 0.0015 * j as f64,
                };
                let run = |step: f64| {
                    simulate_trial_with_step(
                        &g,
                        c,
                        &demo_tank(),
                        &Flow::still(),
                        step,
                        &mut ChaCha8Rng::seed_from_u64(0),
                    )
                };
                let (fine, coarse) = (run(STEP_S), run(PLAN_STEP_S));
                let turns = turn_at(&fine).zip(turn_at(&coarse));
                if let Some((a, b)) = turns {
                    turn = turn.max((a - b).abs());
                }
                let end = fine.duration().min(coarse.duration());
                for k in 0..(end * 30.0) as usize {
                    let t = k as f64 / 30.0;
                    let (a, b) = (fine.state_at(t), coarse.state_at(t));
                    let before = turns.is_none_or(|(a, b)| t < a.min(b));
                    let w = if before { &mut descent } else { &mut after };
                    w[0] = w[0].max((a.x_m - b.x_m).abs().max((a.z_m - b.z_m).abs()));
                    w[1] = w[1].max((a.theta - b.theta).abs().to_degrees());
                }
                let mean = |r: &TrialRun, from: f64, to: f64, f: &dyn Fn(&State) -> f64| {
                    let n = 100;
                    (0..=n)
                        .map(|k| f(&r.state_at(from + (to - from) * k as f64 / n as f64)))
                        .sum::<f64>()
                        / (n + 1) as f64
                };
                for phase in [Phase::Descent, Phase::Ascent] {
                    let Some(truth) = steady_truth(&g, &fine, phase).filter(|s| s.reached) else {
                        continue;
                    };
                    let Some(from) = truth.settled_from_s else { continue };
                    // Steady from `from` until the phase ends.
                    let to = (from + truth.steady_duration_s).min(end);
                    let from = from.max(to - 3.0);
                    settled += 1;
                    let speed = |s: &State| s.speed();
                    let angle = |s: &State| s.glide_angle().to_degrees();
                    steady[0] = steady[0].max((mean(&fine, from, to, &speed) - mean(&coarse, from, to, &speed)).abs());
                    steady[1] = steady[1].max((mean(&fine, from, to, &angle) - mean(&coarse, from, to, &angle)).abs());
                }
            }
        }
    }
    eprintln!(
        "{PLAN_STEP_S} s against {STEP_S} s, 72 trials: descent's track {:.5} mm and {:.6} deg; turns {:.1} ms apart \
         at most, the track after it {:.3} mm and {:.4} deg; {settled} steady phases: mean speed {:.1e} mm/s, \
         glide angle {:.1e} deg",
        1e3 * descent[0],
        descent[1],
        1e3 * turn,
        1e3 * after[0],
        after[1],
        1e3 * steady[0],
        steady[1]
    );
    assert!(settled >= 40, "only {settled} steady phases to compare");
    assert!(
        descent[0] < 0.01e-3 && descent[1] < 0.0005,
        "the descent's track differs by {:.5} mm and {:.6} deg",
        1e3 * descent[0],
        descent[1]
    );
    assert!(turn < PLAN_STEP_S, "the turn begins {:.1} ms apart", 1e3 * turn);
    assert!(
        steady[0] < 0.03e-3 && steady[1] < 0.01,
        "a steady glide's mean speed differs by {:.5} mm/s, its glide angle by {:.5} deg",
        1e3 * steady[0],
        steady[1]
    );
}

fn tiny_request(tank: TankSpec, m0s: Vec<f64>, rp1s: Vec<f64>) -> PlanRequest {
    let kind = small();
    PlanRequest {
        glider: kind.truth.glider("small").unwrap(),
        model: "file".into(),
        wing: "small".into(),
        fit: (0..6).collect(),
        tank,
        view: None,
        m0s,
        rp1s,
        trials: 4,
        criterion: Criterion::A,
        method: PlanMethod::Steady,
        existing: Existing::default(),
        simulation: default_simulation(30.0, Flow::wandering(FLOW)),
        scatter: None,
        crb_ratio: None,
        se_identified: vec![],
    }
}

/// A tank too shallow for any glide to settle, and ranges where the model has no glide, are
/// clear errors that say what happened to the candidates.
#[test]
fn impossible_plans_say_why() {
    let shallow = TankSpec {
        length_m: 6.0,
        depth_m: 0.8,
        release_x_m: 0.4,
        programmed_depth_m: 0.5,
    };
    let e = plan(&tiny_request(shallow, vec![0.02, 0.03], vec![0.005, 0.007]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no setting of the grid") && e.contains("run out of depth before they settle"),
        "{e}"
    );
    // The movable mass aft while descending: the glider pitches up and has no steady descent.
    let e = plan(&tiny_request(demo_tank(), vec![0.02, 0.03], vec![-0.02, -0.03]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("has a stable steady glide"), "{e}");
    let e = plan(&tiny_request(
        TankSpec {
            programmed_depth_m: 4.0,
            ..demo_tank()
        },
        vec![0.02],
        vec![0.005],
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("turn depth"), "{e}");
}

/// The trajectory method's plan, from the same existing trials identified by the trajectory
/// method: settings whose glides never settle are usable too; the planned trials, simulated and
/// fitted with the existing ones, give standard errors within a factor 2 of the predicted ones
/// (the prediction is the Cramer-Rao bound of samples 0.5 s apart, widened by the existing fit's
/// own ratio of its jackknife errors to its bound). Measured: 0.55 to 1.04 of the prediction
/// (cd0 0.87, cd_alpha2 0.55, cl0 1.04, cl_alpha 0.72, cm0 0.95, cm_alpha 0.67), so the steady
/// method's bar of 1.5 is not met for cd_alpha2 and cm_alpha, on the conservative side.
#[test]
fn trajectory_plans_count_unsettled_trials_and_predict_their_errors() {
    let kind = small();
    let existing = steady_campaign(&kind, &kind.controls, FLOW, 4100, "e");
    let file = prior(&kind.truth, kind.wing, false);
    let before = identify_trajectory(&file, kind.wing, &existing.1, vec![], &TrajectoryOptions::default()).unwrap();
    let t = before.trajectory.as_ref().unwrap();
    let ratio: Vec<f64> = COEFFICIENT_NAMES
        .iter()
        .map(|n| se(&before, n) / t.crb_se[t.crb_names.iter().position(|c| c == n).unwrap()])
        .collect();
    let mut req = on_grid(request(&kind, &before, &existing.0, TRIALS), 12);
    req.method = PlanMethod::Trajectory;
    req.crb_ratio = Some(ratio.clone());
    let p = plan(&req).unwrap();
    let unsettled = p
        .candidates
        .iter()
        .filter(|c| c.feasibility == Feasibility::Usable && c.settle_fraction < 0.5)
        .count();
    eprintln!(
        "se over Cramer-Rao of the existing fit: {ratio:?}; {unsettled} usable settings that do not settle; plan {:?}",
        p.trials
            .iter()
            .map(|t| (t.m0_kg * 1e3, t.rp1_m * 1e3))
            .collect::<Vec<_>>()
    );
    assert!(
        unsettled > 0,
        "the trajectory method's plan must count trials that do not settle"
    );
    let planned = p.controls();
    let (_, extra) = steady_campaign(&kind, &planned, FLOW, 4200, "extra");
    let all: Vec<TrialRecord> = existing.1.iter().chain(&extra).cloned().collect();
    let after = identify_trajectory(&file, kind.wing, &all, vec![], &TrajectoryOptions::default()).unwrap();
    let mut problems = Vec::new();
    for c in &p.coefficients {
        let (actual, before_se) = (se(&after, &c.name), se(&before, &c.name));
        let r = actual / c.se_after;
        eprintln!(
            "{}: se {before_se:.3e} before (predicted {:.3e}), {actual:.3e} after, predicted {:.3e} (ratio {r:.2})",
            c.name,
            c.se_before.unwrap_or(f64::NAN),
            c.se_after
        );
        if !(0.5..=2.0).contains(&r) {
            problems.push(format!(
                "{}: se {actual:.3e} against the predicted {:.3e}",
                c.name, c.se_after
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("; "));
}

/// Where the per-campaign disagreement comes from (a tool, not a check): for the campaigns of
/// [`predicted_errors_are_unbiased_over_campaigns`], the reported errors over the plan's
/// prediction, whether they fall in its 80 % range, and the model's errors alone (no jackknife)
/// over their prediction; with REPS=n, also over the mean of the errors reported by n more runs of
/// the same planned trials (the best any prediction from the existing trials could do).
/// `REPS=8 cargo test --test plan diagnose -- --ignored --nocapture`; SEED=4100 CAMPAIGNS=1
/// GRID=30 takes the done-when's campaign instead. With REPS, it also correlates each campaign's
/// bias (the reruns' mean over the prediction) with how far off the estimate planned at was.
/// Measured with REPS=8 (about 4 minutes): one run within 1.5 of the reruns' mean in 7, 6, 6, 7,
/// 6, 7 of 10 (0.50 to 1.83): the reruns of one campaign's planned trials scatter that much among
/// themselves; the reruns' mean within 1.5 of the prediction in 9, 9, 8, 9, 9, 9 (0.41 to 1.50);
/// that bias against how far off the estimate planned at was: for cl_alpha and cm_alpha r = -0.53
/// and -0.52, slopes -1.9 and -2.6 in logs (cd_alpha2 -0.50, cd0 -0.07). The same prediction
/// made at the true coefficients is no closer to the reruns' mean: within 1.5 in 7, 9, 7, 7, 7, 7
/// (0.22 to 2.03). The model's errors alone, the steadiest `identify` could report, are within
/// 1.5 of their own prediction in 9, 8, 8, 7, 8, 7 of 10 (the reported errors 7, 7, 6, 6, 6, 6);
/// the two campaigns furthest off (2.36 to 2.53 and 0.34 to 0.38 times for cl0 to cm_alpha) had
/// more planned trials settled than predicted (9 against 7.7, 8 against 6.1). Measured before
/// with the candidates' trials at synth's 2 ms step, REPS=4: r = -0.85 and -0.84; at the truth
/// within 1.5 in 7, 8, 9, 9, 9, 9 (at the estimate 9, 9, 8, 8, 8, 8); the model's errors alone
/// in 10, 10, 8, 8, 7, 8. Errors relative to each estimate (the reported se over the estimate
/// after, the predicted over the estimate planned at; tried once and not kept in the tool)
/// agreed within 1.5 no more often than the errors themselves (6 of 10 for cl_alpha and cm_alpha).
#[test]
#[ignore]
fn diagnose_the_prediction() {
    use glidelab::plan::evaluate;
    use statrs::statistics::Statistics;
    let kind = small();
    let var = |name: &str, default: u64| std::env::var(name).ok().and_then(|r| r.parse().ok()).unwrap_or(default);
    let (reps, first, campaigns, grid) = (
        var("REPS", 0),
        var("SEED", 7000),
        var("CAMPAIGNS", 10),
        var("GRID", 20) as usize,
    );
    let f = |v: &[f64]| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" ");
    let ratio = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(r, p)| r / p).collect::<Vec<f64>>();
    let (mut over_plan, mut over_mean, mut model_over, mut inside) = (Vec::new(), Vec::new(), Vec::new(), [0usize; 6]);
    let (mut mean_over, mut estimate_over, mut truth_over) = (Vec::new(), Vec::new(), Vec::new());
    let truth = kind.truth.wings[kind.wing].to_array();
    for s in 0..campaigns {
        let seed = first + 10 * s;
        let Planned {
            existing,
            request: req,
            plan: p,
            before,
        } = planned(&kind, seed, grid);
        let values = |id: &Identification| id.coefficients.iter().map(|c| c.value.abs()).collect::<Vec<f64>>();
        let truths: Vec<f64> = p
            .coefficients
            .iter()
            .map(|c| truth[COEFFICIENT_NAMES.iter().position(|n| *n == c.name).unwrap()].abs())
            .collect();
        let planned = p.controls();
        let ses = |id: &Identification| id.coefficients.iter().map(|c| c.se).collect::<Vec<f64>>();
        let ((rows, records), settled) = extra_campaign(&kind, &existing, &planned, seed + 100);
        let after = identify(&kind, &rows, &records).unwrap();
        let (reported, scatter) = (ses(&after), after.extra_scatter.unwrap());
        let model = ses(&identify_with(&kind, &rows, &records, false).unwrap());
        let predicted: Vec<f64> = p.coefficients.iter().map(|c| c.se_after).collect();
        let ev = evaluate(&req, &planned, &p.scatter).unwrap();
        eprintln!(
            "  plan {:?}; predicted jackknife-bounded over model-only medians {}",
            planned
                .iter()
                .map(|c| (c.m0_kg * 1e3, c.rp1_m * 1e3))
                .collect::<Vec<_>>(),
            f(&ratio(&ev.median, &ev.model))
        );
        for (j, c) in p.coefficients.iter().enumerate() {
            inside[j] += usize::from((c.se_after_low.unwrap()..=c.se_after_high.unwrap()).contains(&reported[j]));
        }
        eprintln!(
            "campaign {s}: {settled} of {TRIALS} settled ({:.1} predicted); scatter {:.2} mm/s {:.3} deg planned, \
                {:.2} mm/s {:.3} deg found\n  reported/predicted {} | range {}\n  model alone: real/predicted {}",
            ev.settled,
            1e3 * p.scatter[0],
            p.scatter[1],
            1e3 * scatter[0],
            scatter[1],
            f(&ratio(&reported, &predicted)),
            p.coefficients
                .iter()
                .map(|c| format!(
                    "{:.2}-{:.2}",
                    c.se_after_low.unwrap() / c.se_after,
                    c.se_after_high.unwrap() / c.se_after
                ))
                .collect::<Vec<_>>()
                .join(" "),
            f(&ratio(&model, &ev.model))
        );
        over_plan.push(ratio(&reported, &predicted));
        model_over.push(ratio(&model, &ev.model));
        eprintln!(
            "  estimate planned at over truth {}",
            f(&ratio(&values(&before), &truths))
        );
        estimate_over.push(ratio(&values(&before), &truths));
        if reps > 0 {
            let reruns: Vec<Vec<f64>> = (1..=reps)
                .map(|r| {
                    let ((rows, records), settled) = extra_campaign(&kind, &existing, &planned, seed + 100 + 1000 * r);
                    let id = identify(&kind, &rows, &records).unwrap();
                    eprintln!(
                        "    rerun {r}: {settled} settled, scatter {:.2} mm/s {:.3} deg, reported/predicted {}",
                        1e3 * id.extra_scatter.unwrap()[0],
                        id.extra_scatter.unwrap()[1],
                        f(&ratio(&ses(&id), &predicted))
                    );
                    ses(&id)
                })
                .collect();
            let mean: Vec<f64> = (0..6)
                .map(|c| reruns.iter().map(|r| r[c]).sum::<f64>() / reps as f64)
                .collect();
            // The same prediction made at the true coefficients: what is left once the estimate
            // planned at is right.
            let at_truth = PlanRequest {
                glider: kind.truth.glider(kind.wing).unwrap(),
                ..req.clone()
            };
            let ev_truth = evaluate(&at_truth, &planned, &p.scatter).unwrap();
            eprintln!(
                "  reported/mean of {reps} reruns {} | that mean/predicted {} | that mean/predicted at the truth {}",
                f(&ratio(&reported, &mean)),
                f(&ratio(&mean, &predicted)),
                f(&ratio(&mean, &ev_truth.median))
            );
            truth_over.push(ratio(&mean, &ev_truth.median));
            over_mean.push(ratio(&reported, &mean));
            mean_over.push(ratio(&mean, &predicted));
        }
    }
    let summary = |name: &str, v: &[Vec<f64>]| {
        if v.is_empty() {
            return;
        }
        let med: Vec<f64> = (0..6)
            .map(|c| {
                let mut x: Vec<f64> = v.iter().map(|r| r[c]).collect();
                x.sort_by(f64::total_cmp);
                0.5 * (x[(x.len() - 1) / 2] + x[x.len() / 2])
            })
            .collect();
        let within: Vec<usize> = (0..6).map(|c| v.iter().filter(|r| agrees(r[c])).count()).collect();
        eprintln!(
            "{name}: medians {}, within a factor 1.5 {within:?} of {}",
            f(&med),
            v.len()
        );
    };
    summary("reported/predicted", &over_plan);
    summary("model alone, real/predicted", &model_over);
    summary("reported/mean of reruns", &over_mean);
    summary("mean of reruns/predicted", &mean_over);
    summary("mean of reruns/predicted at the truth", &truth_over);
    if !mean_over.is_empty() {
        // Does the campaign's own bias follow how far off the estimate planned at was? (cl0 and
        // cm0 are zero in truth, so their ratio is not defined.)
        let corr: Vec<String> = (0..6)
            .map(|c| {
                let (x, y): (Vec<f64>, Vec<f64>) = estimate_over
                    .iter()
                    .zip(&mean_over)
                    .map(|(e, m)| (e[c].ln(), m[c].ln()))
                    .unzip();
                let (cov, var_x) = (x.iter().covariance(y.iter()), x.iter().variance());
                format!(
                    "r {:.2} slope {:.2}",
                    cov / (var_x.sqrt() * y.iter().std_dev()),
                    cov / var_x
                )
            })
            .collect();
        eprintln!(
            "log(mean of reruns/predicted) against log(estimate planned at/truth): {}",
            corr.join("; ")
        );
    }
    eprintln!("reported inside the predicted 80 % range: {inside:?} of {campaigns}");
}

/// Planning in two rounds (a tool, not a check): for the campaigns of
/// [`predicted_errors_are_unbiased_over_campaigns`], half the trials planned from the existing
/// ones, run and identified, then the other half planned from all of them; the errors reported
/// after both rounds over the second plan's prediction, and the named coefficients' relative
/// error, against one plan of all the trials (the same campaigns' existing trials). Measured: the
/// relative error smaller (median 0.75 % against 0.98 %), the prediction no closer (within a
/// factor 1.5 in 8, 8, 5, 5, 5, 5 of 10, up to 4.2 times; 43 of 60 inside its ranges; one plan of
/// 10: 7, 7, 6, 6, 6, 6 and 53). With the currents' scatter pooled over the candidates and the
/// candidates' trials at synth's 2 ms step: 0.89 % against 1.06 %, 9, 9, 5, 4, 5, 4 and 39.
/// `cargo test --test plan two_rounds -- --ignored --nocapture`, about 2.5 minutes.
#[test]
#[ignore]
fn plan_in_two_rounds() {
    let kind = small();
    let truth = kind.truth.wings[kind.wing].to_array();
    let half = TRIALS / 2;
    let (mut ratios, mut inside, mut relative) = (Vec::new(), 0, Vec::new());
    for s in 0..10u64 {
        let seed = 7000 + 10 * s;
        let existing = steady_campaign(&kind, &kind.controls, FLOW, seed, "e");
        let before = identify(&kind, &existing.0, &existing.1).unwrap();
        let first = plan(&on_grid(request(&kind, &before, &existing.0, half), 20)).unwrap();
        let (mid, _) = extra_campaign(&kind, &existing, &first.controls(), seed + 100);
        let at = identify(&kind, &mid.0, &mid.1).unwrap();
        let second = plan(&on_grid(request(&kind, &at, &mid.0, half), 20)).unwrap();
        let (mut rows, mut records) = mid.clone();
        let (r, t) = steady_campaign(&kind, &second.controls(), FLOW, seed + 300, "second");
        rows.extend(r);
        records.extend(t);
        let after = identify(&kind, &rows, &records).unwrap();
        let r: Vec<f64> = second
            .coefficients
            .iter()
            .map(|c| se(&after, &c.name) / c.se_after)
            .collect();
        inside += second
            .coefficients
            .iter()
            .filter(|c| (c.se_after_low.unwrap()..=c.se_after_high.unwrap()).contains(&se(&after, &c.name)))
            .count();
        let one = planned(&kind, seed, 20).plan;
        let single = with_extra(&kind, &existing, &one.controls(), seed + 100).unwrap();
        relative.push((relative_se(&after, &truth), relative_se(&single, &truth)));
        eprintln!(
            "campaign {s}: reported over the second round's prediction {}; relative se {:.4} (one plan of {TRIALS}: \
                {:.4})",
            r.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" "),
            relative_se(&after, &truth),
            relative_se(&single, &truth)
        );
        ratios.push(r);
    }
    for (j, name) in COEFFICIENT_NAMES.iter().enumerate() {
        let mut v: Vec<f64> = ratios.iter().map(|r| r[j]).collect();
        v.sort_by(f64::total_cmp);
        let within = v.iter().filter(|x| agrees(**x)).count();
        eprintln!(
            "{name}: median {:.2}, range {:.2} to {:.2}, within a factor 1.5 in {within} of 10",
            0.5 * (v[4] + v[5]),
            v[0],
            v[9]
        );
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        0.5 * (v[4] + v[5])
    };
    eprintln!(
        "inside the second round's 80 % ranges: {inside} of 60; relative se of the named coefficients, median {:.4} \
            (one plan of {TRIALS}: {:.4})",
        median(relative.iter().map(|r| r.0).collect()),
        median(relative.iter().map(|r| r.1).collect())
    );
}
