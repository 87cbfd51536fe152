//! One scenario over many road seeds: the runs in parallel (rayon), the results in seed order.
//!
//! Every study that averages over seeds runs through [`run`]: tuning, the controller comparison,
//! comparisons over seeds, the paper's Monte Carlo and design evaluations. A run that fails names
//! its seed. Metrics-only runs of one scenario share the plant and the timing, so their seeds are
//! stepped together in SIMD lanes ([`magdamp_core::lanes`]; the same numbers as one at a time),
//! [`LANES`] seeds to a parallel task.

use crate::error::{Result, StudyError};
use magdamp_core::lanes::{compatible, simulate_lanes, simulate_lanes_peaks, LANES};
use magdamp_core::{simulate, Comparison, Observer, Peaks, Scenario, Summary};
use rayon::prelude::*;

/// The seeds `first, first + 1, …, first + count − 1`.
pub fn consecutive(first: u64, count: u64) -> Vec<u64> {
    (0..count).map(|k| first + k).collect()
}

/// `base` with the road seed `seed`.
pub fn with_seed(base: &Scenario, seed: u64) -> Scenario {
    let mut s = base.clone();
    s.simulation.seed = seed;
    s
}

/// The error of the run on `seed`, `what` naming the run if a seed has more than one.
fn failed(seed: u64, what: Option<&str>, source: magdamp_core::ModelError) -> StudyError {
    StudyError::Run {
        context: match what {
            Some(what) => format!("seed {seed}, {what}"),
            None => format!("seed {seed}"),
        },
        source,
    }
}

/// Runs `base` once per seed, in parallel, each with the observer `observer(seed)`; returns the
/// summaries and observers in the order of `seeds`. `tick` is called after each run (progress).
/// Use `|_| ()` for metrics only (no time series is stored): such runs are stepped together in
/// SIMD lanes, [`LANES`] seeds at a time.
pub fn run<O, F>(
    base: &Scenario,
    seeds: &[u64],
    observer: F,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<(Summary, O)>>
where
    O: Observer + Send,
    F: Fn(u64) -> O + Sync,
{
    let chunks: Vec<Vec<(Summary, O)>> = seeds
        .par_chunks(LANES)
        .map(|chunk| {
            let observers: Vec<O> = chunk.iter().map(|&seed| observer(seed)).collect();
            if observers.iter().all(Observer::metrics_only) {
                let scenarios: Vec<Scenario> =
                    chunk.iter().map(|&seed| with_seed(base, seed)).collect();
                let runs = simulate_lanes(&scenarios);
                chunk
                    .iter()
                    .zip(runs)
                    .zip(observers)
                    .map(|((&seed, r), o)| {
                        tick();
                        Ok((r.map_err(|e| failed(seed, None, e))?, o))
                    })
                    .collect()
            } else {
                chunk
                    .par_iter()
                    .zip(observers)
                    .map(|(&seed, mut o)| {
                        let r = simulate(&with_seed(base, seed), &mut o);
                        tick();
                        Ok((r.map_err(|e| failed(seed, None, e))?, o))
                    })
                    .collect()
            }
        })
        .collect::<Result<_>>()?;
    Ok(chunks.into_iter().flatten().collect())
}

/// The summaries of `base` over `seeds` (metrics only), in seed order.
pub fn summaries(base: &Scenario, seeds: &[u64]) -> Result<Vec<Summary>> {
    Ok(run(base, seeds, |_| (), &|| {})?
        .into_iter()
        .map(|(s, ())| s)
        .collect())
}

/// `base` against its passive twin on each seed (the same road), in seed order. `tick` is called
/// after each of the 2 × seeds runs. The passive and the controlled runs of [`LANES`]` / 2` seeds
/// are stepped together in SIMD lanes, one parallel task.
pub fn compare(
    base: &Scenario,
    seeds: &[u64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Comparison>> {
    let passive = base.passive();
    let chunks: Vec<Vec<Comparison>> = seeds
        .par_chunks((LANES / 2).max(1))
        .map(|chunk| {
            let scenarios: Vec<Scenario> = chunk
                .iter()
                .flat_map(|&seed| [with_seed(&passive, seed), with_seed(base, seed)])
                .collect();
            let mut runs = simulate_lanes(&scenarios).into_iter();
            let pairs = std::iter::from_fn(|| Some((runs.next()?, runs.next()?)));
            chunk
                .iter()
                .zip(pairs)
                .map(|(&seed, (p, c))| {
                    tick();
                    tick();
                    let p = p.map_err(|e| failed(seed, Some("passive"), e))?;
                    let c = c.map_err(|e| failed(seed, Some("controlled"), e))?;
                    Ok(Comparison::new(p, c))
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    Ok(chunks.into_iter().flatten().collect())
}

/// Runs every scenario to the end, metrics and [`Peaks`], in parallel and in SIMD lanes: the
/// scenarios that can share lanes ([`compatible`]: the same timing and stepping kernel, any
/// plant parameters, controller and road) are stepped together, [`LANES`] to a parallel task.
/// Returns each scenario's result in the order of `scenarios`: the same as
/// [`magdamp_core::simulate`] with a [`Peaks`] observer, one at a time.
pub fn run_all(scenarios: Vec<Scenario>) -> Vec<magdamp_core::Result<(Summary, Peaks)>> {
    let n = scenarios.len();
    // The classes of scenarios that can share lanes, each in the order given.
    let mut classes: Vec<Vec<(usize, Scenario)>> = Vec::new();
    for (i, s) in scenarios.into_iter().enumerate() {
        match classes.iter_mut().find(|c| compatible(&c[0].1, &s)) {
            Some(c) => c.push((i, s)),
            None => classes.push(vec![(i, s)]),
        }
    }
    let mut groups: Vec<(Vec<usize>, Vec<Scenario>)> = Vec::new();
    for class in classes {
        let mut it = class.into_iter().peekable();
        while it.peek().is_some() {
            groups.push(it.by_ref().take(LANES).unzip());
        }
    }
    let done: Vec<(Vec<usize>, Vec<magdamp_core::Result<(Summary, Peaks)>>)> = groups
        .into_par_iter()
        .map(|(index, group)| (index, simulate_lanes_peaks(&group)))
        .collect();
    let mut out: Vec<Option<magdamp_core::Result<(Summary, Peaks)>>> =
        (0..n).map(|_| None).collect();
    for (index, results) in done {
        for (i, r) in index.into_iter().zip(results) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.unwrap_or_else(|| unreachable!("every scenario is in one group")))
        .collect()
}
