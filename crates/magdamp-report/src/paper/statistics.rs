//! The headline claims as statistics over road seeds, and ISO 2631-1 comfort of the same runs.

use super::{Cell, Context, ReportError, Study, Table};
use crate::plot::{
    Axis, Figure, Legend, Panel, Series, Style, PALETTE, PASSIVE, REFERENCE, SEMI_ACTIVE,
};
use magdamp_core::analysis::{mean_ci95, wk, MeanCi};
use magdamp_core::metrics::{reduction_percent, Comparison};

pub(crate) struct MonteCarlo {
    pub headline: Study,
    pub comfort: Study,
}

/// One metric's per-seed reductions and their statistics.
struct Metric {
    name: &'static str,
    claim: Option<f64>,
    values: Vec<f64>,
    stats: MeanCi,
}

fn stats(name: &'static str, claim: Option<f64>, values: Vec<f64>) -> Result<Metric, ReportError> {
    let stats = mean_ci95(&values).ok_or_else(|| {
        ReportError::Settings(format!("Monte Carlo: {name} has no finite reduction"))
    })?;
    Ok(Metric {
        name,
        claim,
        values,
        stats,
    })
}

pub(crate) fn monte_carlo(ctx: &Context) -> Result<MonteCarlo, ReportError> {
    let s = ctx.settings;
    let seeds: Vec<u64> = (s.first_seed..s.first_seed + s.seeds).collect();
    let comparisons: Vec<Comparison> = magdamp_study::ensemble::compare(
        &ctx.paper,
        &seeds,
        &|| ctx.progress.inc(1),
    )
    .map_err(|e| match e {
        magdamp_study::StudyError::Run { context, source } => ReportError::Model {
            context: format!("Monte Carlo, {context}"),
            source,
        },
        other => ReportError::Settings(format!("Monte Carlo: {}", magdamp_study::chain(&other))),
    })?;
    let pick = |f: &dyn Fn(&Comparison) -> Option<f64>| -> Vec<f64> {
        comparisons
            .iter()
            .map(|c| f(c).unwrap_or(f64::NAN))
            .collect()
    };
    let w = |c: &Comparison| c.reduction_percent.whole;
    let metrics = vec![
        stats(
            "body displacement peak-to-valley",
            Some(20.0),
            pick(&|c| w(c).body_disp_m.peak_to_valley),
        )?,
        stats(
            "body displacement RMS",
            Some(20.0),
            pick(&|c| w(c).body_disp_m.rms),
        )?,
        stats(
            "body acceleration peak-to-valley",
            Some(10.0),
            pick(&|c| w(c).body_acc_m_s2.peak_to_valley),
        )?,
        stats(
            "body acceleration RMS",
            Some(10.0),
            pick(&|c| w(c).body_acc_m_s2.rms),
        )?,
        stats("deflection RMS", None, pick(&|c| w(c).deflection_m.rms))?,
        stats(
            "dynamic tyre force RMS",
            None,
            pick(&|c| w(c).tire_force_n.rms),
        )?,
    ];
    let xs: Vec<f64> = seeds.iter().map(|s| *s as f64).collect();
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    let panel = |title: &str, a: &Metric, b: &Metric, claim: Option<f64>| {
        let points = |m: &Metric| {
            xs.iter()
                .copied()
                .zip(m.values.iter().copied())
                .collect::<Vec<_>>()
        };
        let flat = |v: f64| vec![(x0, v), (x1, v)];
        let mut series = Vec::new();
        if let Some(claim) = claim {
            series.push(
                Series::line(
                    format!("paper's claim: {claim:.0} %"),
                    REFERENCE,
                    flat(claim),
                )
                .styled(Style::LongDash),
            );
        }
        series.push(Series::dashed(
            format!("mean, {}", a.name),
            SEMI_ACTIVE,
            flat(a.stats.mean),
        ));
        series.push(Series::points(
            format!("{} per seed", a.name),
            SEMI_ACTIVE,
            points(a),
        ));
        series.push(Series::points(
            format!("{} per seed", b.name),
            PALETTE[0],
            points(b),
        ));
        let mut axis = Axis::linear("reduction against passive (%)");
        if claim.is_some() {
            axis = axis.range(-0.05 * claim.unwrap_or(0.0), 1.1 * claim.unwrap_or(0.0));
        }
        Panel::new(title, Axis::count("road seed"), axis, series)
            .note(format!(
                "mean {:.2} % (95 % CI {:.2}…{:.2} %)",
                a.stats.mean, a.stats.ci95_low, a.stats.ci95_high
            ))
            .note(format!(
                "{}: mean {:.2} % ({:.2}…{:.2} %)",
                b.name, b.stats.mean, b.stats.ci95_low, b.stats.ci95_high
            ))
    };
    let figure = Figure::panels(
        "fig_headline_claims",
        format!(
            "The paper's headline claims over {} road seeds (Table 3 coil, PID)",
            s.seeds
        ),
        2,
        vec![
            panel(
                "Displacement amplitude (claim: reduction ≥ 20 %)",
                &metrics[0],
                &metrics[1],
                Some(20.0),
            ),
            panel(
                "Acceleration (claim: reduction ≥ 10 %)",
                &metrics[3],
                &metrics[2],
                Some(10.0),
            ),
            panel(
                "Displacement, at the scale of the data",
                &metrics[0],
                &metrics[1],
                None,
            ),
            panel(
                "Acceleration, at the scale of the data",
                &metrics[3],
                &metrics[2],
                None,
            ),
        ],
    );
    let rows = metrics
        .iter()
        .map(|m| {
            vec![
                Cell::Text(m.name.into()),
                Cell::Num(m.stats.mean, 3),
                Cell::Num(m.stats.std, 3),
                Cell::Num(m.stats.ci95_low, 3),
                Cell::Num(m.stats.ci95_high, 3),
                m.claim.map_or(Cell::Text("–".into()), |c| Cell::Num(c, 0)),
            ]
        })
        .collect();
    let d = &metrics[0].stats;
    let a = &metrics[3].stats;
    let ci_text = |m: &MeanCi| {
        format!(
            "{:.2} % (95 % confidence interval {:.2}…{:.2} %)",
            m.mean, m.ci95_low, m.ci95_high
        )
    };
    let headline = Study {
        id: "headline_claims",
        conclusion: Some(format!(
            "**What magdamp finds.** With the faithful model over {n} road seeds, the Table 3 \
             coil and the paper's PID reduce the body displacement amplitude by {dc} and the \
             body acceleration RMS by {ac}: {far}.",
            n = s.seeds,
            dc = ci_text(d),
            ac = ci_text(a),
            far = if d.ci95_high < 20.0 && a.ci95_high < 10.0 {
                "far short of the claimed 20 % and 10 %"
            } else {
                "compare with the claimed 20 % and 10 %"
            }
        )),
        title: "The headline claims over many road seeds".into(),
        answers:
            "paper §6 (Tables 6 and 7: a 20 % reduction of body displacement, 10 % of acceleration)"
                .into(),
        figures: vec![figure],
        tables: vec![Table {
            id: "table_headline_claims".into(),
            caption: format!(
                "Reduction against passive over {} road seeds: mean, standard deviation and 95 % \
                 confidence interval of the mean (Student's t); positive = semi-active smaller",
                s.seeds
            ),
            header: vec![
                "metric".into(),
                "mean (%)".into(),
                "std (%)".into(),
                "CI95 low (%)".into(),
                "CI95 high (%)".into(),
                "paper's claim (%)".into(),
            ],
            rows,
        }],
        findings: format!(
            "Over {n} road seeds the displacement amplitude (peak-to-valley) falls by {dc} and \
             the acceleration RMS by {ac}. The paper's 20 % and 10 % reductions lie {verdict} \
             these intervals. One realisation can look better or worse than the mean; the \
             interval says what the model reliably delivers.",
            n = s.seeds,
            dc = ci_text(d),
            ac = ci_text(a),
            verdict = if d.ci95_high < 20.0 && a.ci95_high < 10.0 {
                "far outside"
            } else if (d.ci95_low..=d.ci95_high).contains(&20.0)
                && (a.ci95_low..=a.ci95_high).contains(&10.0)
            {
                "inside"
            } else {
                "partly outside"
            },
        ),
        parameters: format!(
            "`paper` preset, {dur:.0} s runs, road seeds {first}…{last}, each against its passive \
             twin on the same road.",
            dur = ctx.paper.simulation.duration,
            first = s.first_seed,
            last = s.first_seed + s.seeds - 1
        ),
        headline: format!(
            "reductions: displacement amplitude {:.2} % (CI {:.2}…{:.2}), acceleration RMS {:.2} % \
             (CI {:.2}…{:.2}); paper 20 % and 10 %",
            d.mean, d.ci95_low, d.ci95_high, a.mean, a.ci95_low, a.ci95_high
        ),
    };

    // Comfort, from the same runs.
    let comfort_of = |c: &Comparison, passive: bool| {
        let s = if passive { &c.passive } else { &c.controlled };
        s.comfort
    };
    let missing =
        || ReportError::Settings("comfort metrics need an output rate of at least 100 Hz".into());
    let mut wk_p = Vec::new();
    let mut wk_c = Vec::new();
    let mut vdv_p = Vec::new();
    let mut vdv_c = Vec::new();
    for c in &comparisons {
        let (p, q) = (
            comfort_of(c, true).ok_or_else(missing)?,
            comfort_of(c, false).ok_or_else(missing)?,
        );
        wk_p.push(p.wk_rms_m_s2);
        wk_c.push(q.wk_rms_m_s2);
        vdv_p.push(p.vdv_m_s1_75);
        vdv_c.push(q.vdv_m_s1_75);
    }
    let red = |p: &[f64], c: &[f64]| -> Vec<f64> {
        p.iter()
            .zip(c)
            .map(|(p, c)| reduction_percent(*p, *c).unwrap_or(f64::NAN))
            .collect()
    };
    let ci = |v: &[f64], what: &str| {
        mean_ci95(v).ok_or_else(|| ReportError::Settings(format!("comfort: {what} not finite")))
    };
    let (wkp, wkc, vp, vc) = (
        ci(&wk_p, "Wk RMS")?,
        ci(&wk_c, "Wk RMS")?,
        ci(&vdv_p, "VDV")?,
        ci(&vdv_c, "VDV")?,
    );
    let wk_red = ci(&red(&wk_p, &wk_c), "Wk reduction")?;
    let vdv_red = ci(&red(&vdv_p, &vdv_c), "VDV reduction")?;
    let iso_points: Vec<(f64, f64)> = [
        (0.5, 0.418),
        (1.0, 0.482),
        (2.0, 0.531),
        (4.0, 0.967),
        (8.0, 1.036),
        (16.0, 0.768),
        (31.5, 0.405),
        (63.0, 0.186),
    ]
    .to_vec();
    let freqs: Vec<f64> = (0..=300)
        .map(|k| 10f64.powf(-1.0 + 3.0 * k as f64 / 300.0))
        .collect();
    let comfort_fig = Figure::panels(
        "fig_comfort_iso2631",
        "ISO 2631-1 comfort: the Wk weighting and the weighted body acceleration",
        2,
        vec![
            Panel::new(
                "Wk weighting (vertical, seated)",
                Axis::log("frequency (Hz)"),
                Axis::log("|Wk|"),
                vec![
                    Series::line(
                        "Wk, ISO 2631-1 Annex A",
                        SEMI_ACTIVE,
                        freqs.iter().map(|&f| (f, wk(f).norm())).collect(),
                    ),
                    Series::line("ISO 2631-1 Table 3 values", REFERENCE, iso_points)
                        .styled(Style::Points),
                ],
            )
            .legend(Legend::LowerRight),
            Panel::new(
                "Wk-weighted RMS body acceleration per seed",
                Axis::count("road seed"),
                Axis::linear("a_w RMS (m/s²)"),
                vec![
                    Series::line(
                        "passive",
                        PASSIVE,
                        xs.iter().copied().zip(wk_p.iter().copied()).collect(),
                    )
                    .width(4)
                    .styled(Style::Points),
                    Series::line(
                        "semi-active",
                        SEMI_ACTIVE,
                        xs.iter().copied().zip(wk_c.iter().copied()).collect(),
                    )
                    .styled(Style::Points),
                ],
            ),
            Panel::new(
                "a_w RMS reduction per seed",
                Axis::count("road seed"),
                Axis::linear("reduction against passive (%)"),
                vec![Series::points(
                    "semi-active against passive",
                    SEMI_ACTIVE,
                    xs.iter().copied().zip(red(&wk_p, &wk_c)).collect(),
                )],
            )
            .note(format!(
                "mean {:.3} % (95 % CI {:.3}…{:.3} %)",
                wk_red.mean, wk_red.ci95_low, wk_red.ci95_high
            )),
        ],
    );
    let row = |name: &str, p: &MeanCi, c: &MeanCi, r: &MeanCi, d: usize| {
        vec![
            Cell::Text(name.into()),
            Cell::Num(p.mean, d),
            Cell::Num(c.mean, d),
            Cell::Num(r.mean, 3),
            Cell::Num(r.ci95_low, 3),
            Cell::Num(r.ci95_high, 3),
        ]
    };
    let comfort = Study {
        id: "comfort",
        conclusion: None,
        title: "ISO 2631-1 comfort, passive against semi-active".into(),
        answers: "beyond the paper (its ride-comfort remarks in §6)".into(),
        figures: vec![comfort_fig],
        tables: vec![Table {
            id: "table_comfort_iso2631".into(),
            caption: format!("Wk-weighted RMS and VDV of the body acceleration, mean over {} seeds", s.seeds),
            header: vec![
                "metric".into(),
                "passive".into(),
                "semi-active".into(),
                "reduction mean (%)".into(),
                "CI95 low (%)".into(),
                "CI95 high (%)".into(),
            ],
            rows: vec![
                row("a_w RMS (m/s²)", &wkp, &wkc, &wk_red, 5),
                row("VDV (m/s^1.75)", &vp, &vc, &vdv_red, 5),
            ],
        }],
        findings: format!(
            "Weighted by Wk, the passive body acceleration is {p:.4} m/s² RMS (VDV {v:.4} m/s^1.75 \
             over {dur:.0} s); the semi-active suspension reduces a_w by {r:.2} % (95 % CI \
             {rl:.2}…{rh:.2} %) and VDV by {vr:.2} %. ISO 2631-1 (Annex C) calls that level \
             \"{band}\".",
            band = comfort_band(wkp.mean),
            p = wkp.mean,
            v = vp.mean,
            dur = ctx.paper.simulation.duration,
            r = wk_red.mean,
            rl = wk_red.ci95_low,
            rh = wk_red.ci95_high,
            vr = vdv_red.mean,
        ),
        parameters: format!(
            "the Monte Carlo runs above; Wk applied to body acceleration at the {:.0} Hz output rate \
             (bilinear, pre-warped sections).",
            1.0 / ctx.paper.simulation.output_step
        ),
        headline: format!(
            "a_w RMS reduction {:.2} % (CI {:.2}…{:.2})",
            wk_red.mean, wk_red.ci95_low, wk_red.ci95_high
        ),
    };
    Ok(MonteCarlo { headline, comfort })
}

/// ISO 2631-1 Annex C's likely reaction to a weighted RMS acceleration (public transport). The
/// bands overlap in the standard; this takes the upper one from its lower edge on.
fn comfort_band(aw: f64) -> &'static str {
    match aw {
        a if a < 0.315 => "not uncomfortable",
        a if a < 0.5 => "a little uncomfortable",
        a if a < 0.8 => "fairly uncomfortable",
        a if a < 1.25 => "uncomfortable",
        a if a < 2.0 => "very uncomfortable",
        _ => "extremely uncomfortable",
    }
}
