//! The figures of the studies, as SVG files (plotters' SVG backend: no fonts or system libraries
//! needed, text stays text). Every figure has a title, axis labels with units and a legend.

use std::path::Path;

use crl::summary::{ConditionSummary, Summary};
use crl_metrics::{Code, MeanSe};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FigureError {
    /// The figure file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Attach the figure's path to any displayable error.
trait Fig<T> {
    fn fig(self, path: &Path) -> Result<T, FigureError>;
}

impl<T, E: std::fmt::Display> Fig<T> for Result<T, E> {
    fn fig(self, path: &Path) -> Result<T, FigureError> {
        self.map_err(|e| FigureError {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

/// Colours: ballistic/dynamic for the model, lighter for humans; outcome codes.
pub const MODEL_BALLISTIC: RGBColor = RGBColor(31, 119, 180);
/// Model, dynamic.
pub const MODEL_DYNAMIC: RGBColor = RGBColor(214, 39, 40);
/// Human, ballistic.
pub const HUMAN_BALLISTIC: RGBColor = RGBColor(158, 202, 225);
/// Human, dynamic.
pub const HUMAN_DYNAMIC: RGBColor = RGBColor(252, 146, 114);
/// Player 1 (A).
pub const PLAYER_1: RGBColor = RGBColor(31, 119, 180);
/// Player 2 (B).
pub const PLAYER_2: RGBColor = RGBColor(255, 127, 14);

/// One bar: a label, a value with its standard error, a colour.
#[derive(Clone, Debug)]
pub struct Bar {
    /// Shown under the bar.
    pub label: String,
    /// Mean and SE.
    pub value: MeanSe,
    /// Fill.
    pub color: RGBColor,
}

/// One metric's axis: name and unit, and the y range.
fn metric_axis(metric: &str) -> (&'static str, f64) {
    match metric {
        "efficiency" => ("efficiency (fraction of possible points)", 1.05),
        "fairness" => ("fairness (min/max of high payoffs won)", 1.05),
        "stability" => ("stability: surprisal (bits, lower = more stable)", 1.6),
        _ => ("adaptive reliance (fraction of rounds)", 1.05),
    }
}

/// A panel of bars with SE error bars.
fn bar_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    y_desc: &str,
    ymax: f64,
    bars: &[Bar],
) -> Result<(), String> {
    let n = bars.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(46)
        .y_label_area_size(58)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax)
        .map_err(|e| e.to_string())?;
    let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .axis_desc_style(("sans-serif", 12))
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, b) in bars.iter().enumerate() {
        let x = i as f64;
        let m = if b.value.mean.is_finite() {
            b.value.mean
        } else {
            0.0
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x - 0.35, 0.0), (x + 0.35, m)],
                b.color.filled(),
            )))
            .map_err(|e| e.to_string())?;
        if b.value.se.is_finite() && b.value.n > 0 {
            chart
                .draw_series(std::iter::once(ErrorBar::new_vertical(
                    x,
                    m - b.value.se,
                    m,
                    m + b.value.se,
                    BLACK.stroke_width(1),
                    8,
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

fn legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    items: &[(&str, RGBColor)],
) -> Result<(), String> {
    let mut x = 20;
    for (label, color) in items {
        area.draw(&Rectangle::new([(x, 8), (x + 14, 22)], color.filled()))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new(
            label.to_string(),
            (x + 20, 9),
            ("sans-serif", 13),
        ))
        .map_err(|e| e.to_string())?;
        x += 30 + 8 * label.len() as i32;
    }
    Ok(())
}

fn value(c: &ConditionSummary, metric: &str) -> MeanSe {
    match metric {
        "efficiency" => c.efficiency,
        "fairness" => c.fairness,
        "stability" => c.stability,
        _ => c.adaptive_reliance,
    }
}

fn find(s: &Summary, pred: impl Fn(&ConditionSummary) -> bool) -> Option<&ConditionSummary> {
    s.conditions.iter().find(|c| pred(c))
}

/// A figure of bar panels: a title and a legend on top, one row per stakes level (4-1, 2-1), one
/// panel per metric, the bars of each panel given by `bars(high_payoff, metric)`.
fn stakes_grid(
    path: &Path,
    width: u32,
    title: &str,
    items: &[(&str, RGBColor)],
    metrics: &[&str],
    bars: impl Fn(f64, &str) -> Vec<Bar>,
) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (width, 820)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let (head, body) = root.split_vertically(70);
    head.draw(&Text::new(title.to_string(), (20, 4), ("sans-serif", 18)))
        .fig(path)?;
    let (_, leg) = head.split_vertically(34);
    legend(&leg, items).fig(path)?;
    let n = metrics.len();
    let rows = body.split_evenly((2, n));
    for (r, (stakes, high)) in [("high stakes (4-1)", 4.0), ("low stakes (2-1)", 2.0)]
        .iter()
        .enumerate()
    {
        for (k, metric) in metrics.iter().enumerate() {
            let (y_desc, ymax) = metric_axis(metric);
            let caption = format!("{}, {stakes}", metric.replace('_', " "));
            bar_panel(
                &rows[r * n + k],
                &caption,
                y_desc,
                ymax,
                &bars(*high, metric),
            )
            .fig(path)?;
        }
    }
    root.present().fig(path)?;
    Ok(())
}

/// Figure (a): efficiency, fairness and stability, model beside human, ballistic beside dynamic,
/// one row of panels per stakes level.
pub fn paper_figure(s: &Summary, path: &Path) -> Result<(), FigureError> {
    let series = [
        (true, "ballistic", "model", MODEL_BALLISTIC),
        (false, "ballistic", "human", HUMAN_BALLISTIC),
        (true, "dynamic", "model", MODEL_DYNAMIC),
        (false, "dynamic", "human", HUMAN_DYNAMIC),
    ];
    stakes_grid(
        path,
        1200,
        &format!(
            "CRL model vs humans (Hawkins & Goldstone 2016): mean ± SE — experiment '{}', seed {}",
            s.experiment, s.seed
        ),
        &[
            ("model ballistic (td-learning)", MODEL_BALLISTIC),
            ("human ballistic", HUMAN_BALLISTIC),
            ("model dynamic (crl)", MODEL_DYNAMIC),
            ("human dynamic", HUMAN_DYNAMIC),
        ],
        &["efficiency", "fairness", "stability"],
        |high, metric| {
            series
                .iter()
                .filter_map(|&(model, mode, label, color)| {
                    find(s, |c| {
                        c.payoff.high == high && c.mode == mode && ((c.model == "human") != model)
                    })
                    .map(|c| Bar {
                        label: format!("{label} {}", &mode[..3]),
                        value: value(c, metric),
                        color,
                    })
                })
                .collect()
        },
    )
}

/// Figure (b): the ablation, one row per stakes level, one panel per metric, CRL beside its
/// ablations.
pub fn ablation_figure(s: &Summary, path: &Path) -> Result<(), FigureError> {
    let models = [
        ("crl", MODEL_DYNAMIC),
        ("reactive-only", RGBColor(44, 160, 44)),
        ("adaptive-only", MODEL_BALLISTIC),
    ];
    stakes_grid(
        path,
        1400,
        &format!(
            "Ablation: full CRL vs reactive-only vs adaptive-only (dynamic arena), mean ± SE — seed {}",
            s.seed
        ),
        &[
            ("full CRL", models[0].1),
            ("reactive-only (adaptive layer off)", models[1].1),
            ("adaptive-only (reactive layer off)", models[2].1),
        ],
        &["efficiency", "fairness", "stability", "adaptive_reliance"],
        |high, metric| {
            models
                .iter()
                .filter_map(|(m, color)| {
                    find(s, |c| c.payoff.high == high && c.model == *m).map(|c| Bar {
                        label: m.to_string(),
                        value: value(c, metric),
                        color: *color,
                    })
                })
                .collect()
        },
    )
}

/// One point of a sweep: its label, its x value, and its metric values.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    /// Axis label, for example `4-1` or `reactive.avoid.k=2`.
    pub label: String,
    /// x position: the payoff ratio (log-2 axis) or the index of a grid point.
    pub x: f64,
    /// Metric values.
    pub summary: ConditionSummary,
}

/// Figure (c): adaptive reliance (and the three metrics) against the payoff ratio, log-2 x axis,
/// or against the grid points of a parameter sweep.
pub fn sweep_figure(
    points: &[SweepPoint],
    log2: bool,
    x_desc: &str,
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (1200, 860)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let (head, body) = root.split_vertically(40);
    head.draw(&Text::new(title.to_string(), (20, 8), ("sans-serif", 18)))
        .fig(path)?;
    let (top, bottom) = body.split_vertically(430);
    let panels = bottom.split_evenly((1, 3));
    let xs: Vec<f64> = points
        .iter()
        .map(|p| if log2 { p.x.log2() } else { p.x })
        .collect();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) - 0.5,
        xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + 0.5,
    );
    let labels: Vec<(f64, String)> = xs
        .iter()
        .cloned()
        .zip(points.iter().map(|p| p.label.clone()))
        .collect();
    let draw = |area: &DrawingArea<SVGBackend<'_>, Shift>,
                metric: &str,
                caption: &str|
     -> Result<(), String> {
        let (y_desc, ymax) = metric_axis(metric);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, 0f64..ymax)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_labels(labels.len() * 2 + 1)
            .x_label_formatter(&|x| {
                labels
                    .iter()
                    .find(|(lx, _)| (lx - x).abs() < 1e-6)
                    .map(|(_, l)| l.clone())
                    .unwrap_or_default()
            })
            .x_desc(x_desc)
            .y_desc(y_desc)
            .axis_desc_style(("sans-serif", 12))
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(|e| e.to_string())?;
        let pts: Vec<(f64, MeanSe)> = xs
            .iter()
            .cloned()
            .zip(points.iter().map(|p| value(&p.summary, metric)))
            .collect();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|(x, m)| (*x, m.mean)),
                MODEL_DYNAMIC.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(format!("{} (mean ± SE)", metric.replace('_', " ")))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], MODEL_DYNAMIC.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|(x, m)| {
                ErrorBar::new_vertical(
                    *x,
                    m.mean - m.se,
                    m.mean,
                    m.mean + m.se,
                    BLACK.stroke_width(1),
                    8,
                )
            }))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                pts.iter()
                    .map(|(x, m)| Circle::new((*x, m.mean), 4, MODEL_DYNAMIC.filled())),
            )
            .map_err(|e| e.to_string())?;
        if metric == "adaptive_reliance" {
            chart
                .draw_series(LineSeries::new(
                    [(x0, 2.0 / 3.0), (x1, 2.0 / 3.0)],
                    BLACK.mix(0.4).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?
                .label("2/3: a fresh learner")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    };
    draw(
        &top,
        "adaptive_reliance",
        "adaptive reliance (agents choosing go-high or go-low)",
    )
    .fig(path)?;
    for (area, metric) in panels.iter().zip(["efficiency", "fairness", "stability"]) {
        draw(area, metric, metric).fig(path)?;
    }
    root.present().fig(path)?;
    Ok(())
}

/// One dyad of the conventions figure.
#[derive(Clone, Debug)]
pub struct ConventionRow {
    /// Panel title.
    pub title: String,
    /// Outcome code per round.
    pub outcomes: Vec<Code>,
    /// Surprisal of the kept encoding per window (window i predicts round i + 3).
    pub surprisal: Vec<f64>,
}

/// Figure (d): per dyad, one bar per round coloured by who got the high payoff (black for a tie),
/// and the surprisal over rounds beneath.
pub fn conventions_figure(
    rows: &[ConventionRow],
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    let h = 70 + 300 * rows.len().max(1) as u32;
    let root = SVGBackend::new(path, (1100, h)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let (head, body) = root.split_vertically(70);
    head.draw(&Text::new(title.to_string(), (20, 4), ("sans-serif", 18)))
        .fig(path)?;
    let (_, leg) = head.split_vertically(34);
    legend(
        &leg,
        &[
            ("player 1 got the high payoff", PLAYER_1),
            ("player 2 got the high payoff", PLAYER_2),
            ("tie", BLACK),
        ],
    )
    .fig(path)?;
    let panels = body.split_evenly((rows.len().max(1), 1));
    for (row, area) in rows.iter().zip(panels.iter()) {
        let n = row.outcomes.len() as f64;
        let (bars, curve) = area.split_vertically(110);
        let mut c = ChartBuilder::on(&bars)
            .caption(&row.title, ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(10)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5f64..n + 0.5, 0f64..1f64)
            .fig(path)?;
        c.configure_mesh()
            .disable_mesh()
            .disable_y_axis()
            .x_labels(0)
            .draw()
            .fig(path)?;
        c.draw_series(row.outcomes.iter().enumerate().map(|(i, code)| {
            let color = match code {
                Code::A => PLAYER_1,
                Code::B => PLAYER_2,
                Code::T => BLACK,
            };
            let x = i as f64 + 1.0;
            Rectangle::new([(x - 0.42, 0.0), (x + 0.42, 1.0)], color.filled())
        }))
        .fig(path)?;
        let mut c = ChartBuilder::on(&curve)
            .margin(6)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5f64..n + 0.5, 0f64..3.5f64)
            .fig(path)?;
        c.configure_mesh()
            .x_desc("round")
            .y_desc("surprisal (bits)")
            .axis_desc_style(("sans-serif", 12))
            .label_style(("sans-serif", 11))
            .draw()
            .fig(path)?;
        c.draw_series(LineSeries::new(
            row.surprisal
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64 + 3.0, *s)),
            MODEL_DYNAMIC.stroke_width(2),
        ))
        .fig(path)?;
    }
    root.present().fig(path)?;
    Ok(())
}

/// What the top view draws.
#[derive(Clone, Debug)]
pub struct TopView {
    /// Title.
    pub title: String,
    /// Spot centres and which is high: (top, bottom, high is top).
    pub top: (f64, f64),
    /// Bottom spot centre.
    pub bottom: (f64, f64),
    /// Whether the high spot is the top one this round.
    pub high_at_top: bool,
    /// Reach radius.
    pub reach_radius: f64,
    /// Tie radius.
    pub tie_radius: f64,
    /// Body radius.
    pub body_radius: f64,
    /// Player 1 and player 2 positions over the round.
    pub paths: [Vec<(f64, f64)>; 2],
}

/// Figure (e): the arena from above for one round: spots with reach and tie circles, both
/// trajectories, start and end bodies.
pub fn top_view(v: &TopView, path: &Path) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (900, 760)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let mut c = ChartBuilder::on(&root)
        .caption(&v.title, ("sans-serif", 17))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-6.0f64..6.0, -1.75f64..7.25)
        .fig(path)?;
    c.configure_mesh()
        .x_desc("x (arena units)")
        .y_desc("y (arena units)")
        .axis_desc_style(("sans-serif", 12))
        .draw()
        .fig(path)?;
    let circle = |cx: f64, cy: f64, r: f64| {
        (0..=72).map(move |k| {
            let a = k as f64 / 72.0 * std::f64::consts::TAU;
            (cx + r * a.cos(), cy + r * a.sin())
        })
    };
    let green = RGBColor(44, 160, 44);
    for (spot, is_high) in [(v.top, v.high_at_top), (v.bottom, !v.high_at_top)] {
        c.draw_series(std::iter::once(Polygon::new(
            circle(spot.0, spot.1, v.reach_radius).collect::<Vec<_>>(),
            green.mix(if is_high { 0.55 } else { 0.25 }),
        )))
        .fig(path)?;
        c.draw_series(LineSeries::new(
            circle(spot.0, spot.1, v.tie_radius),
            BLACK.mix(0.5).stroke_width(1),
        ))
        .fig(path)?;
        let label = if is_high { "HIGH spot" } else { "low spot" };
        c.draw_series(std::iter::once(Text::new(
            label.to_string(),
            (spot.0 + v.tie_radius + 0.1, spot.1),
            ("sans-serif", 14),
        )))
        .fig(path)?;
    }
    c.draw_series(LineSeries::new(
        circle(v.top.0, v.top.1, v.tie_radius),
        BLACK.mix(0.5),
    ))
    .fig(path)?
    .label("tie radius")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    for (i, (p, color)) in v.paths.iter().zip([PLAYER_1, PLAYER_2]).enumerate() {
        c.draw_series(LineSeries::new(p.iter().cloned(), color.stroke_width(2)))
            .fig(path)?
            .label(format!("player {} trajectory", i + 1))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if let (Some(s), Some(end)) = (p.first(), p.last()) {
            c.draw_series(LineSeries::new(
                circle(s.0, s.1, v.body_radius),
                color.mix(0.5),
            ))
            .fig(path)?;
            c.draw_series(std::iter::once(Polygon::new(
                circle(end.0, end.1, v.body_radius).collect::<Vec<_>>(),
                color.mix(0.6),
            )))
            .fig(path)?;
        }
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .fig(path)?;
    root.present().fig(path)?;
    Ok(())
}
