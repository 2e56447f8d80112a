//! The figures of the studies, as SVG files (plotters' SVG backend: no fonts or system libraries
//! needed, text stays text), each also as a PNG beside it for slides ([`write_png`]: resvg, with
//! DejaVu Sans embedded). Every figure has a title, axis labels with units and a legend.

use std::path::Path;

/// What drawing on an SVG area can fail with: plotters' own error over the SVG backend's I/O.
type DrawError = plotters::drawing::DrawingAreaErrorKind<std::io::Error>;

use crl::Model;
use crl::{ConditionSummary, Summary, SummaryModel, TestEntry};
use crl_game::Mode;
use crl_metrics::stats::TestKind;
use crl_metrics::{Code, MeanSe, Metric};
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

/// Scale of the PNG copy of every figure: twice the SVG's size, sharp enough for slides.
pub const PNG_SCALE: u32 = 2;

/// Render an SVG figure to a PNG beside it (same stem, `.png`), [`PNG_SCALE`] times its size,
/// with resvg. Text is shaped with DejaVu Sans, embedded through the `dejavu` crate, so the PNG
/// looks the same on every machine whatever fonts it has. Returns the PNG's path.
pub fn write_png(svg: &Path) -> Result<std::path::PathBuf, FigureError> {
    let text = std::fs::read_to_string(svg).fig(svg)?;
    let mut opt = resvg::usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_font_data(dejavu::sans::regular().to_vec());
    db.load_font_data(dejavu::sans::bold().to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    opt.font_family = "DejaVu Sans".into();
    let tree = resvg::usvg::Tree::from_str(&text, &opt).fig(svg)?;
    let size = tree.size().to_int_size();
    let (w, h) = (size.width() * PNG_SCALE, size.height() * PNG_SCALE);
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h).ok_or_else(|| FigureError {
        path: svg.display().to_string(),
        message: format!("cannot make a {w} x {h} image"),
    })?;
    let s = PNG_SCALE as f32;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(s, s),
        &mut pixmap.as_mut(),
    );
    let png = svg.with_extension("png");
    let bytes = pixmap.encode_png().fig(&png)?;
    crl::write_all(&png, &bytes).fig(&png)?;
    Ok(png)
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
    /// The condition's name in `summary.json`, to find the tests between bars.
    pub condition: String,
    /// Mean and SE.
    pub value: MeanSe,
    /// Fill.
    pub color: RGBColor,
}

/// One metric's axis: name and unit, and the y range.
fn metric_axis(metric: Metric) -> (&'static str, f64) {
    match metric {
        Metric::Efficiency => ("efficiency (fraction of possible points)", 1.05),
        Metric::Fairness => ("fairness (min/max of high payoffs won)", 1.05),
        Metric::Stability => ("stability: surprisal (bits, lower = more stable)", 1.6),
        Metric::AdaptiveReliance => ("adaptive reliance (fraction of rounds)", 1.05),
    }
}

/// A panel of bars with SE error bars.
fn bar_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    y_desc: &str,
    ymax: f64,
    bars: &[Bar],
    marks: &[Mark],
) -> Result<(), DrawError> {
    let n = bars.len().max(1);
    let ymax = marks.iter().map(|m| m.y + 0.12 * ymax).fold(ymax, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(46)
        .y_label_area_size(58)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax)?;
    let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .max_light_lines(0)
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
        .draw()?;
    for (i, b) in bars.iter().enumerate() {
        let x = i as f64;
        let m = if b.value.mean.is_finite() {
            b.value.mean
        } else {
            0.0
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.35, 0.0), (x + 0.35, m)],
            b.color.filled(),
        )))?;
        // A bar of no width (one dyad: SE 0) is not drawn: its stroke is an empty path.
        if b.value.se.is_finite() && b.value.se > 0.0 && b.value.n > 0 {
            chart.draw_series(std::iter::once(ErrorBar::new_vertical(
                x,
                m - b.value.se,
                m,
                m + b.value.se,
                BLACK.stroke_width(1),
                8,
            )))?;
        }
    }
    let tick = 0.02 * ymax;
    for m in marks {
        let (a, b) = (m.bars.0 as f64, m.bars.1 as f64);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(a, m.y - tick), (a, m.y), (b, m.y), (b, m.y - tick)],
            BLACK.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            m.stars.to_string(),
            (
                (a + b) / 2.0 - 0.04 * m.stars.len() as f64,
                m.y + 2.2 * tick, // text hangs below its anchor: one text height up
            ),
            ("sans-serif", 12),
        )))?;
    }
    Ok(())
}

/// A significance bracket between two bars of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// The two bars' indices, left first.
    pub bars: (usize, usize),
    /// `*` (p < 0.05), `**` (p < 0.01) or `***` (p < 0.001).
    pub stars: &'static str,
    /// The bracket's height in data units.
    pub y: f64,
}

/// The stars of a p-value: `*` below 0.05, `**` below 0.01, `***` below 0.001, none otherwise.
pub fn stars(p: f64) -> Option<&'static str> {
    if p < 0.001 {
        Some("***")
    } else if p < 0.01 {
        Some("**")
    } else if p < 0.05 {
        Some("*")
    } else {
        None
    }
}

/// What the bar figures' captions say of their brackets.
pub const SIGNIFICANCE_NOTE: &str = "Brackets: two-sided Mann-Whitney U test between the two \
    conditions, as in summary.json (normal approximation, no correction for multiple \
    comparisons): * p < 0.05, ** p < 0.01, *** p < 0.001; no bracket: p >= 0.05 or not tested.";

/// The significance brackets of a panel: every Mann-Whitney test of `tests` on `metric` between
/// two of the panel's bars with p < 0.05, stacked above the bars (shorter spans lower). The test
/// is the one of the sample the bars show (for stability the pooled windows, as in the original
/// analysis), unadjusted.
pub fn significance_marks(
    tests: &[TestEntry],
    metric: Metric,
    bars: &[Bar],
    ymax: f64,
) -> Vec<Mark> {
    let top = |b: &Bar| {
        let m = if b.value.mean.is_finite() {
            b.value.mean
        } else {
            0.0
        };
        m + if b.value.se.is_finite() {
            b.value.se
        } else {
            0.0
        }
    };
    let mut found: Vec<(usize, usize, &'static str)> = Vec::new();
    for t in tests {
        if t.metric != metric
            || t.sample != metric.sample().unit()
            || t.test != TestKind::MannWhitney
            || t.groups.len() != 2
        {
            continue;
        }
        let pos = |g: &str| bars.iter().position(|b| b.condition == g);
        if let (Some(i), Some(j), Some(st)) = (pos(&t.groups[0]), pos(&t.groups[1]), stars(t.p)) {
            found.push((i.min(j), i.max(j), st));
        }
    }
    found.sort_by_key(|&(i, j, _)| (j - i, i));
    let step = 0.09 * ymax;
    let mut placed: Vec<Mark> = Vec::new();
    for (i, j, st) in found {
        let mut y = bars[i..=j].iter().map(top).fold(0.0, f64::max) + 0.6 * step;
        for m in &placed {
            if m.bars.0 <= j && i <= m.bars.1 {
                y = y.max(m.y + step);
            }
        }
        placed.push(Mark {
            bars: (i, j),
            stars: st,
            y,
        });
    }
    placed
}

fn legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    items: &[(&str, RGBColor)],
) -> Result<(), DrawError> {
    let mut x = 20;
    for (label, color) in items {
        area.draw(&Rectangle::new([(x, 8), (x + 14, 22)], color.filled()))?;
        area.draw(&Text::new(
            label.to_string(),
            (x + 20, 9),
            ("sans-serif", 13),
        ))?;
        x += 30 + 8 * label.len() as i32;
    }
    Ok(())
}

fn value(c: &ConditionSummary, metric: Metric) -> MeanSe {
    c.metric(metric)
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
    metrics: &[Metric],
    tests: &[TestEntry],
    bars: impl Fn(f64, Metric) -> Vec<Bar>,
) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (width, 850)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let (head, body) = root.split_vertically(70);
    let (body, foot) = body.split_vertically(750);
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
        for (k, &metric) in metrics.iter().enumerate() {
            let (y_desc, ymax) = metric_axis(metric);
            let caption = format!("{}, {stakes}", metric.label());
            let b = bars(*high, metric);
            let marks = significance_marks(tests, metric, &b, ymax);
            bar_panel(&rows[r * n + k], &caption, y_desc, ymax, &b, &marks).fig(path)?;
        }
    }
    foot.draw(&Text::new(
        SIGNIFICANCE_NOTE.to_string(),
        (20, 6),
        ("sans-serif", 12),
    ))
    .fig(path)?;
    root.present().fig(path)?;
    write_png(path)?;
    Ok(())
}

/// Figure (a): efficiency, fairness and stability, model beside human, ballistic beside dynamic,
/// one row of panels per stakes level.
pub fn paper_figure(s: &Summary, path: &Path) -> Result<(), FigureError> {
    let series = [
        (true, Mode::Ballistic, "model", MODEL_BALLISTIC),
        (false, Mode::Ballistic, "human", HUMAN_BALLISTIC),
        (true, Mode::Dynamic, "model", MODEL_DYNAMIC),
        (false, Mode::Dynamic, "human", HUMAN_DYNAMIC),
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
        &[Metric::Efficiency, Metric::Fairness, Metric::Stability],
        &s.tests,
        |high, metric| {
            series
                .iter()
                .filter_map(|&(model, mode, label, color)| {
                    find(s, |c| {
                        c.payoff.high == high
                            && c.mode == mode
                            && ((c.model == SummaryModel::Human) != model)
                    })
                    .map(|c| Bar {
                        label: format!("{label}, {}", mode.as_str()),
                        condition: c.name.clone(),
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
        (Model::CRL, "full CRL", MODEL_DYNAMIC),
        (
            Model::REACTIVE_ONLY,
            "reactive layer only",
            RGBColor(44, 160, 44),
        ),
        (Model::ADAPTIVE_ONLY, "adaptive layer only", MODEL_BALLISTIC),
    ];
    stakes_grid(
        path,
        1400,
        &format!(
            "Ablation: full CRL vs reactive-only vs adaptive-only (dynamic arena), mean ± SE — seed {}",
            s.seed
        ),
        &[
            ("full CRL", models[0].2),
            ("reactive-only (adaptive layer off)", models[1].2),
            ("adaptive-only (reactive layer off)", models[2].2),
        ],
        &Metric::ALL,
        &s.tests,
        |high, metric| {
            models
                .iter()
                .filter_map(|(m, label, color)| {
                    find(s, |c| {
                        c.payoff.high == high && c.model == SummaryModel::Model(Model::new(*m))
                    })
                    .map(|c| Bar {
                        label: label.to_string(),
                        condition: c.name.clone(),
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
    /// x position: the payoff ratio (log-2 axis) or the index of the first grid factor's value.
    pub x: f64,
    /// The line the point belongs to: `None` for the one line of a payoff sweep, else the
    /// values of the grid's other factors (`b=3`). Points of a line are joined in x order.
    pub series: Option<String>,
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
    let mut labels: Vec<(f64, String)> = Vec::new();
    for (x, p) in xs.iter().zip(points) {
        if !labels.iter().any(|(lx, _)| (lx - x).abs() < 1e-9) {
            labels.push((*x, p.label.clone()));
        }
    }
    let lines = sweep_lines(points, &xs);
    let draw = |area: &DrawingArea<SVGBackend<'_>, Shift>,
                metric: Metric,
                caption: &str|
     -> Result<(), DrawError> {
        let (y_desc, ymax) = metric_axis(metric);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, 0f64..ymax)?;
        chart
            .configure_mesh()
            .max_light_lines(0)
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
            .draw()?;
        for (k, (name, idx)) in lines.iter().enumerate() {
            let color = if lines.len() == 1 {
                MODEL_DYNAMIC
            } else {
                line_color(k)
            };
            // A small shift per line keeps the error bars of different lines apart.
            let dx = if lines.len() == 1 {
                0.0
            } else {
                (k as f64 - (lines.len() - 1) as f64 / 2.0) * 0.25 / lines.len() as f64
            };
            let pts: Vec<(f64, MeanSe)> = idx
                .iter()
                .map(|&i| (xs[i] + dx, value(&points[i].summary, metric)))
                .collect();
            let label = match name {
                Some(n) => format!("{n} (mean ± SE)"),
                None => format!("{} (mean ± SE)", metric.label()),
            };
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|(x, m)| (*x, m.mean)),
                    color.stroke_width(2),
                ))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            // A bar of no width (one dyad: SE 0, or none) is not drawn: its stroke is an empty
            // path, which the PNG renderer refuses with a warning.
            chart.draw_series(
                pts.iter()
                    .filter(|(_, m)| m.se.is_finite() && m.se > 0.0)
                    .map(|(x, m)| {
                        ErrorBar::new_vertical(
                            *x,
                            m.mean - m.se,
                            m.mean,
                            m.mean + m.se,
                            BLACK.stroke_width(1),
                            8,
                        )
                    }),
            )?;
            chart.draw_series(
                pts.iter()
                    .map(|(x, m)| Circle::new((*x, m.mean), 4, color.filled())),
            )?;
        }
        if metric == Metric::AdaptiveReliance {
            chart
                .draw_series(LineSeries::new(
                    [(x0, 2.0 / 3.0), (x1, 2.0 / 3.0)],
                    BLACK.mix(0.4).stroke_width(1),
                ))?
                .label("2/3: a fresh learner")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
        Ok(())
    };
    draw(
        &top,
        Metric::AdaptiveReliance,
        "adaptive reliance (agents choosing go-high or go-low)",
    )
    .fig(path)?;
    for (area, metric) in
        panels
            .iter()
            .zip([Metric::Efficiency, Metric::Fairness, Metric::Stability])
    {
        draw(area, metric, metric.as_str()).fig(path)?;
    }
    root.present().fig(path)?;
    write_png(path)?;
    Ok(())
}

/// The lines of a sweep figure: per series (first-seen order) the indices of its points in
/// increasing x, so that no line joins points of different series or runs back along x.
pub fn sweep_lines(points: &[SweepPoint], xs: &[f64]) -> Vec<(Option<String>, Vec<usize>)> {
    let mut lines: Vec<(Option<String>, Vec<usize>)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match lines.iter_mut().find(|(s, _)| *s == p.series) {
            Some((_, idx)) => idx.push(i),
            None => lines.push((p.series.clone(), vec![i])),
        }
    }
    for (_, idx) in &mut lines {
        idx.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    }
    lines
}

/// The colour of line `k` of a figure with several lines (a colour-blind-safe cycle).
pub fn line_color(k: usize) -> RGBColor {
    const CYCLE: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    CYCLE[k % CYCLE.len()]
}

/// A tick label for an axis of whole numbers (rounds): the integer, or nothing between them.
pub fn integer_label(x: f64) -> String {
    let r = x.round();
    if (x - r).abs() < 1e-6 {
        format!("{}", r as i64)
    } else {
        String::new()
    }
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
            .max_light_lines(0)
            .x_labels(((n as usize) / 5).clamp(2, 12))
            .x_label_formatter(&|x| integer_label(*x))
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
    write_png(path)?;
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

/// The drawn area of a top view, `(x range, y range)`: everything recorded (both spots with
/// their reach circles, every point of both paths with its body) plus a margin of 10 % of the
/// larger extent, widened along one axis so that one arena unit is as long in x as in y on a
/// plot of `aspect` = width / height.
pub fn top_view_range(v: &TopView, aspect: f64) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut take = |(x, y): (f64, f64), r: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x - r);
            x1 = x1.max(x + r);
            y0 = y0.min(y - r);
            y1 = y1.max(y + r);
        }
    };
    let spot_r = v.reach_radius.max(v.tie_radius);
    take(v.top, spot_r);
    take(v.bottom, spot_r);
    for p in v.paths.iter().flatten() {
        take(*p, v.body_radius);
    }
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1e-3);
    let (mut x0, mut x1, mut y0, mut y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let (w, h) = (x1 - x0, y1 - y0);
    if w / h < aspect {
        let grow = (h * aspect - w) / 2.0;
        x0 -= grow;
        x1 += grow;
    } else {
        let grow = (w / aspect - h) / 2.0;
        y0 -= grow;
        y1 += grow;
    }
    ((x0, x1), (y0, y1))
}

/// Figure (e): the arena from above for one round: spots with reach and tie circles, both
/// trajectories, start and end bodies. The view fits everything recorded
/// ([`top_view_range`]), however far a body went.
pub fn top_view(v: &TopView, path: &Path) -> Result<(), FigureError> {
    let (width, height) = (900u32, 760u32);
    let (margin, x_area, y_area, caption) = (16u32, 40u32, 50u32, 30u32);
    let aspect =
        f64::from(width - 2 * margin - y_area) / f64::from(height - 2 * margin - x_area - caption);
    let ((x0, x1), (y0, y1)) = top_view_range(v, aspect);
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let mut c = ChartBuilder::on(&root)
        .caption(&v.title, ("sans-serif", 17))
        .margin(margin)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x0..x1, y0..y1)
        .fig(path)?;
    c.configure_mesh()
        .max_light_lines(0)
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
    write_png(path)?;
    Ok(())
}

/// One line of the learning-curve figure: a condition's adaptive reliance per round.
#[derive(Clone, Debug)]
pub struct LearningCurve {
    /// Legend label, for example `payoff 4-1`.
    pub label: String,
    /// Per round (1-based), the mean and SE over agents.
    pub rounds: Vec<(u32, MeanSe)>,
}

/// Figure (f): the learning curve of `reliance_by_round.csv`: per condition the mean adaptive
/// reliance over agents, round by round, with a band of ± 1 SE.
pub fn learning_figure(
    curves: &[LearningCurve],
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (1100, 620)).into_drawing_area();
    root.fill(&WHITE).fig(path)?;
    let n = curves
        .iter()
        .flat_map(|c| c.rounds.iter().map(|r| r.0))
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    // y: the bands and the 2/3 line, widened to whole tenths within 0..1.
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.rounds.iter().map(|r| r.1))
        .filter(|m| m.mean.is_finite())
        .map(|m| {
            let se = if m.se.is_finite() { m.se } else { 0.0 };
            (m.mean - se, m.mean + se)
        })
        .fold((2.0f64 / 3.0, 2.0f64 / 3.0), |(a, b), (l, h)| {
            (a.min(l), b.max(h))
        });
    let (y0, y1) = (
        ((lo * 10.0).floor() / 10.0).max(0.0),
        ((hi * 10.0).ceil() / 10.0).min(1.0),
    );
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 17))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5f64..n + 0.5, y0..y1.max(y0 + 0.1))
        .fig(path)?;
    c.configure_mesh()
        .max_light_lines(0)
        .x_labels(((n as usize) / 5).clamp(2, 12))
        .x_label_formatter(&|x| integer_label(*x))
        .x_desc("round")
        .y_desc("adaptive reliance (fraction of agents choosing go-high or go-low)")
        .axis_desc_style(("sans-serif", 12))
        .label_style(("sans-serif", 11))
        .draw()
        .fig(path)?;
    for (k, curve) in curves.iter().enumerate() {
        let color = line_color(k);
        let ok: Vec<(f64, MeanSe)> = curve
            .rounds
            .iter()
            .filter(|(_, m)| m.mean.is_finite())
            .map(|(r, m)| (f64::from(*r), *m))
            .collect();
        let se = |m: &MeanSe| if m.se.is_finite() { m.se } else { 0.0 };
        let band: Vec<(f64, f64)> = ok
            .iter()
            .map(|(x, m)| (*x, m.mean + se(m)))
            .chain(ok.iter().rev().map(|(x, m)| (*x, m.mean - se(m))))
            .collect();
        c.draw_series(std::iter::once(Polygon::new(band, color.mix(0.18))))
            .fig(path)?;
        c.draw_series(LineSeries::new(
            ok.iter().map(|(x, m)| (*x, m.mean)),
            color.stroke_width(2),
        ))
        .fig(path)?
        .label(curve.label.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    c.draw_series(LineSeries::new(
        [(0.5, 2.0 / 3.0), (n + 0.5, 2.0 / 3.0)],
        BLACK.mix(0.4).stroke_width(1),
    ))
    .fig(path)?
    .label("2/3: a fresh learner")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    c.configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .fig(path)?;
    root.present().fig(path)?;
    write_png(path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("crl-figures-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    /// Remove a figure written by a test and its PNG.
    fn remove(svg: &Path) {
        let _ = std::fs::remove_file(svg);
        let _ = std::fs::remove_file(svg.with_extension("png"));
    }

    /// Width and height from a PNG's IHDR chunk.
    fn png_size(path: &Path) -> (u32, u32) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
        let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        (be(16), be(20))
    }

    /// The texts of an SVG, trimmed.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("</text>")
            .filter_map(|t| t.rsplit('>').next())
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty())
            .collect()
    }

    fn far_view() -> TopView {
        // Player 2 leaves the arena downwards to y = -3.98 (the dyad of the issue) and further
        // right than any spot; player 1 stays between the spots.
        let p1: Vec<(f64, f64)> = (0..50).map(|k| (0.0, 2.6 + 0.05 * k as f64)).collect();
        let p2: Vec<(f64, f64)> = (0..50)
            .map(|k| (0.3 * k as f64, 2.6 - 0.133 * k as f64))
            .collect();
        assert!((p2[49].1 + 3.917).abs() < 1e-9);
        let mut p2 = p2;
        p2.push((14.0, -3.98));
        TopView {
            title: "far".into(),
            top: (0.0, 5.2),
            bottom: (0.0, 0.0),
            high_at_top: true,
            reach_radius: 0.5,
            tie_radius: 1.0,
            body_radius: 0.3,
            paths: [p1, p2],
        }
    }

    #[test]
    fn the_top_view_holds_every_recorded_point_with_its_body() {
        let v = far_view();
        let aspect = 1.4;
        let ((x0, x1), (y0, y1)) = top_view_range(&v, aspect);
        for &(x, y) in v.paths.iter().flatten() {
            assert!(
                x - v.body_radius > x0 && x + v.body_radius < x1,
                "x {x} in {x0}..{x1}"
            );
            assert!(
                y - v.body_radius > y0 && y + v.body_radius < y1,
                "y {y} in {y0}..{y1}"
            );
        }
        for s in [v.top, v.bottom] {
            assert!(s.1 + v.tie_radius < y1 && s.1 - v.tie_radius > y0);
        }
        // The lowest point is -3.98 - 0.3; the widest extent is x from -1 to 14.3 (15.3), so
        // the margin is 1.53 and y0 is at most -4.28 - 1.53.
        assert!(y0 <= -3.98 - 0.3 - 1.53 + 1e-9, "{y0}");
        // Equal units in x and y.
        assert!(((x1 - x0) / (y1 - y0) - aspect).abs() < 1e-9);
        // The drawing: the end body of player 2 is drawn (a polygon around (14, -3.98)), and
        // a PNG twice the size is written beside the SVG.
        let svg = tmp("far.svg");
        top_view(&v, &svg).unwrap();
        assert_eq!(png_size(&svg.with_extension("png")), (1800, 1520));
        remove(&svg);
    }

    #[test]
    fn round_axes_have_integer_tick_labels() {
        assert_eq!(integer_label(5.0), "5");
        assert_eq!(integer_label(10.000_000_1), "10");
        assert_eq!(integer_label(2.5), "");
        let rows = [ConventionRow {
            title: "dyad 0".into(),
            outcomes: (0..40)
                .map(|i| if i % 2 == 0 { Code::A } else { Code::B })
                .collect(),
            surprisal: vec![0.5; 38],
        }];
        let path = tmp("conventions.svg");
        conventions_figure(&rows, "t", &path).unwrap();
        let s = std::fs::read_to_string(&path).unwrap();
        let ticks: Vec<String> = texts(&s)
            .into_iter()
            .filter(|t| t.chars().all(|c| c.is_ascii_digit() || c == '.'))
            .collect();
        assert!(ticks.iter().any(|t| t == "10"), "{ticks:?}");
        // Round ticks are whole; the surprisal axis (0.0 .. 3.5) keeps its decimals.
        for t in ticks.iter().filter(|t| t.parse::<f64>().unwrap() > 3.5) {
            assert!(!t.contains('.'), "round tick {t}");
        }
        assert_eq!(png_size(&path.with_extension("png")), (2200, 2 * 370));
        remove(&path);
    }

    fn point(x: f64, series: Option<&str>) -> SweepPoint {
        let m = MeanSe::of(&[0.5, 0.7]);
        SweepPoint {
            label: format!("{x}"),
            x,
            series: series.map(str::to_string),
            summary: ConditionSummary {
                name: "c".into(),
                model: SummaryModel::Model(Model::new(Model::CRL)),
                mode: Mode::Dynamic,
                learners: vec![],
                payoff: crl::PayoffJson {
                    high: 4.0,
                    low: 1.0,
                },
                rounds: 50,
                dyads: 2,
                efficiency: m,
                fairness: m,
                stability: m,
                stability_by_dyad: m,
                adaptive_reliance: m,
                replays: 0,
                timeouts: 0,
                escapes: 0,
                standoffs: 0,
                direction_encoding_dyads: 0,
            },
        }
    }

    #[test]
    fn grid_sweeps_draw_one_line_per_second_factor_along_the_first() {
        // A 2 x 3 grid in the order of grid_points (first factor slowest): a=0,1; b=3,4,5.
        let pts: Vec<SweepPoint> = (0..6)
            .map(|i| point((i / 3) as f64, Some(["b=3", "b=4", "b=5"][i % 3])))
            .collect();
        let xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
        let lines = sweep_lines(&pts, &xs);
        assert_eq!(lines.len(), 3);
        for (k, (name, idx)) in lines.iter().enumerate() {
            assert_eq!(name.as_deref(), Some(["b=3", "b=4", "b=5"][k]));
            assert_eq!(idx.len(), 2);
            for i in idx {
                assert_eq!(pts[*i].series, *name, "a line holds one series only");
            }
            assert!(xs[idx[0]] < xs[idx[1]], "joined in increasing x");
        }
        // A payoff sweep given out of order is joined in x order.
        let pts: Vec<SweepPoint> = [8.0, 2.0, 4.0].iter().map(|&x| point(x, None)).collect();
        let xs: Vec<f64> = pts.iter().map(|p| p.x.log2()).collect();
        assert_eq!(sweep_lines(&pts, &xs), vec![(None, vec![1, 2, 0])]);
        // The drawing: two x tick labels (the first factor), one legend entry per line.
        let pts: Vec<SweepPoint> = (0..6)
            .map(|i| {
                let mut p = point((i / 3) as f64, Some(["b=3", "b=4", "b=5"][i % 3]));
                p.label = ["a-first", "a-second"][i / 3].into();
                p
            })
            .collect();
        let path = tmp("grid.svg");
        sweep_figure(&pts, false, "a", "grid", &path).unwrap();
        let t = texts(&std::fs::read_to_string(&path).unwrap());
        let count = |s: &str| t.iter().filter(|x| *x == s).count();
        assert_eq!(count("a-first"), 4, "one tick per panel: {t:?}");
        assert_eq!(count("a-second"), 4, "one tick per panel: {t:?}");
        assert_eq!(count("b=4 (mean ± SE)"), 4, "{t:?}");
        assert_eq!(png_size(&path.with_extension("png")), (2400, 1720));
        remove(&path);
    }

    fn bar(condition: &str, mean: f64) -> Bar {
        Bar {
            label: condition.into(),
            condition: condition.into(),
            value: MeanSe {
                mean,
                se: 0.1,
                n: 10,
            },
            color: BLACK,
        }
    }

    fn mw(a: &str, b: &str, p: f64) -> TestEntry {
        TestEntry {
            metric: Metric::Efficiency,
            sample: crl_metrics::SampleUnit::Dyads,
            test: TestKind::MannWhitney,
            groups: vec![a.into(), b.into()],
            n: vec![10, 10],
            statistic: 1.0,
            p,
            cliffs_delta: None,
            p_holm: None,
        }
    }

    #[test]
    fn significant_pairs_get_brackets_with_stars() {
        assert_eq!(stars(0.0004), Some("***"));
        assert_eq!(stars(0.004), Some("**"));
        assert_eq!(stars(0.04), Some("*"));
        assert_eq!(stars(0.05), None);
        assert_eq!(stars(f64::NAN), None);
        let bars = [bar("a", 0.5), bar("b", 0.8), bar("c", 0.2)];
        let tests = [
            mw("b", "a", 0.001),
            mw("a", "c", 0.2),
            mw("c", "a", 0.03),
            TestEntry {
                metric: Metric::Fairness,
                ..mw("a", "b", 0.0)
            },
            TestEntry {
                test: TestKind::KruskalWallis,
                groups: vec!["a".into(), "b".into(), "c".into()],
                ..mw("a", "b", 0.0)
            },
        ];
        let m = significance_marks(&tests, Metric::Efficiency, &bars, 1.0);
        // a-b (span 1, p = 0.001: **) just above b's 0.9; a-c (span 2, *) above it.
        assert_eq!(m.len(), 2, "{m:?}");
        assert_eq!((m[0].bars, m[0].stars), ((0, 1), "**"));
        assert!((m[0].y - (0.9 + 0.054)).abs() < 1e-9, "{}", m[0].y);
        assert_eq!((m[1].bars, m[1].stars), ((0, 2), "*"));
        assert!((m[1].y - (m[0].y + 0.09)).abs() < 1e-9);
    }
}
