//! What `design.json` holds about a finished study, the same for every front end: the Pareto
//! designs with their per-run reductions, the chosen design, its verification over fresh seeds
//! and the power the targets would need.

use super::{power_to_reach, spec::value_text, target_score, DesignResult, DesignSpec, Limit};
use super::{Candidate, Evaluator, Journal, RoadVerification};
use crate::error::Result;
use crate::Progress;
use serde::Serialize;

/// One design of the Pareto front.
#[derive(Clone, Debug, Serialize)]
pub struct ParetoDesign<'a> {
    /// Its candidate number.
    pub candidate: usize,
    /// Its scenario file, relative to the output folder (`designs/design_00042.toml`).
    pub file: String,
    /// The variables that act in it, as set in the scenario.
    pub variables: Vec<(&'a str, String)>,
    /// The aggregated objectives, %.
    pub objectives: Vec<(&'static str, f64)>,
    /// Per road and seed: the reductions, as `magdamp compare` of the road's design file with
    /// that seed gives them.
    pub per_run: Vec<PerRun<'a>>,
    /// The constrained quantities.
    pub constraints: Vec<(&'static str, f64)>,
}

/// The reductions of one run of a design.
#[derive(Clone, Debug, Serialize)]
pub struct PerRun<'a> {
    /// The road's name.
    pub road: &'a str,
    /// The road seed.
    pub seed: u64,
    /// Per objective, %.
    pub reductions: Vec<(&'static str, f64)>,
}

/// The candidate that reaches the targets breaking only power limits, with the least power.
#[derive(Clone, Debug, Serialize)]
pub struct PowerToReach {
    /// Its candidate number.
    pub candidate: usize,
    /// Its mean coil loss, W.
    pub mean_coil_power_w: f64,
    /// Its peak coil loss, W.
    pub peak_coil_power_w: f64,
    /// Its objectives, %.
    pub objectives: Vec<(&'static str, f64)>,
}

/// The study's answer.
#[derive(Clone, Debug, Serialize)]
pub struct Summary<'a> {
    /// The study as read.
    pub study: &'a DesignSpec,
    /// Candidates evaluated (with those from the journal).
    pub evaluations: usize,
    /// Candidates taken from the journal.
    pub resumed: usize,
    /// Feasible candidates.
    pub feasible: usize,
    /// The Pareto front.
    pub pareto: Vec<ParetoDesign<'a>>,
    /// The chosen design's candidate number.
    pub chosen: Option<usize>,
    /// Its smallest objective / target.
    pub chosen_target_score: Option<f64>,
    /// The chosen design over fresh seeds.
    pub verification: Option<Vec<RoadVerification>>,
    /// How much power the targets need, if some candidate reaches them.
    pub power_to_reach: Option<PowerToReach>,
}

/// The scenario file of candidate `index` on road `road` (0: the first road), relative to the
/// output folder.
pub fn design_file(spec: &DesignSpec, index: usize, road: usize) -> String {
    let name = format!("design_{index:05}");
    if road == 0 {
        format!("designs/{name}.toml")
    } else {
        format!("designs/{name}_{}.toml", spec.roads[road].name)
    }
}

fn objectives(spec: &DesignSpec, c: &Candidate) -> Vec<(&'static str, f64)> {
    spec.objectives
        .iter()
        .map(|m| m.key())
        .zip(c.objectives.iter().copied())
        .collect()
}

fn pareto_design<'a>(spec: &'a DesignSpec, c: &Candidate) -> ParetoDesign<'a> {
    let mut per_run = Vec::new();
    for (r, road) in spec.roads.iter().enumerate() {
        for (k, &seed) in road.seeds.iter().enumerate() {
            per_run.push(PerRun {
                road: &road.name,
                seed,
                reductions: spec
                    .objectives
                    .iter()
                    .enumerate()
                    .map(|(j, m)| (m.key(), c.per_run(spec, r, k, j)))
                    .collect(),
            });
        }
    }
    ParetoDesign {
        candidate: c.index,
        file: design_file(spec, c.index, 0),
        variables: spec
            .variables
            .iter()
            .zip(&c.values)
            .enumerate()
            .filter(|(i, _)| spec.applies(&c.values, *i))
            .map(|(_, (v, x))| (v.key.as_str(), value_text(x)))
            .collect(),
        objectives: objectives(spec, c),
        per_run,
        constraints: Limit::ALL
            .iter()
            .map(|l| l.column())
            .zip(c.outcome.values.iter().copied())
            .collect(),
    }
}

/// The summary of `result`, with the chosen design's `verification`.
pub fn summary<'a>(
    spec: &'a DesignSpec,
    result: &DesignResult,
    verification: Option<&[RoadVerification]>,
) -> Summary<'a> {
    let power = power_to_reach(spec, &result.candidates).map(|i| {
        let c = &result.candidates[i];
        PowerToReach {
            candidate: i,
            mean_coil_power_w: c.value(Limit::MeanCoilPower),
            peak_coil_power_w: c.value(Limit::PeakCoilPower),
            objectives: objectives(spec, c),
        }
    });
    Summary {
        study: spec,
        evaluations: result.candidates.len(),
        resumed: result.resumed,
        feasible: result.candidates.iter().filter(|c| c.feasible()).count(),
        pareto: result
            .pareto
            .iter()
            .map(|&i| pareto_design(spec, &result.candidates[i]))
            .collect(),
        chosen: result.best,
        chosen_target_score: result
            .best
            .map(|b| target_score(spec, &result.candidates[b])),
        verification: verification.map(|v| v.to_vec()),
        power_to_reach: power,
    }
}

/// The fresh seeds the chosen design is verified on: the study's, or its first 10 with
/// `quick`.
pub fn verify_seeds(spec: &DesignSpec, quick: bool) -> Vec<u64> {
    if quick {
        spec.verify_seeds.iter().copied().take(10).collect()
    } else {
        spec.verify_seeds.clone()
    }
}

/// A study's search and its chosen design on the fresh seeds.
#[derive(Clone, Debug)]
pub struct Studied {
    /// The search.
    pub result: DesignResult,
    /// The chosen design over the fresh seeds (`None` without a feasible candidate, or when
    /// not asked for).
    pub verification: Option<Vec<RoadVerification>>,
}

/// A design study (without a scan) as every front end runs it: the search of `evaluations`
/// candidates, each generation evaluated by `evaluator` (this machine's cores when `None`),
/// then, with `verify`, the chosen design rerun on the fresh seeds ([`verify_seeds`]: the first
/// 10 with `quick`). `searched` is given the search's result before the verification runs (the
/// CLI times the search with it).
#[allow(clippy::too_many_arguments)]
pub fn search_and_verify(
    spec: &DesignSpec,
    evaluations: usize,
    quick: bool,
    verify: bool,
    journal: &mut dyn Journal,
    progress: &dyn Progress,
    evaluator: Option<&mut dyn Evaluator>,
    searched: &mut dyn FnMut(&DesignResult),
) -> Result<Studied> {
    let result = match evaluator {
        Some(e) => super::run_with(spec, evaluations, journal, progress, e)?,
        None => super::run(spec, evaluations, journal, progress)?,
    };
    searched(&result);
    let verification = match (verify, result.best) {
        (true, Some(b)) => Some(super::verify(
            spec,
            &result.candidates[b].values,
            &verify_seeds(spec, quick),
        )?),
        _ => None,
    };
    Ok(Studied {
        result,
        verification,
    })
}
