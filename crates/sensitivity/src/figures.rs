//! The figures of a sensitivity analysis, as SVG files (plotters' SVG backend: no fonts or
//! system libraries needed, text stays text).
//!
//! - [`morris_figure`]: per factor, `mu*` (x) against `sigma` (y), labelled, with the line
//!   `sigma = mu*` (above it, a factor acts mostly through interactions or non-linearly).
//! - [`sobol_figure`]: per factor, bars of `S1` and `ST` with their bootstrap intervals.

use std::path::Path;

/// What drawing on an SVG area can fail with: plotters' own error over the SVG backend's I/O.
type DrawError = plotters::drawing::DrawingAreaErrorKind<std::io::Error>;

use plotters::prelude::*;

use crate::SensitivityError;
use crate::estimate::{MorrisIndex, SobolIndex};

const FIRST: RGBColor = RGBColor(31, 119, 180);
const TOTAL: RGBColor = RGBColor(214, 39, 40);

fn fig_err(path: &Path) -> impl Fn(DrawError) -> SensitivityError + '_ {
    move |e| SensitivityError::Figure {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// The Morris `mu*`-`sigma` plane of one output.
pub fn morris_figure(
    title: &str,
    names: &[String],
    ix: &[MorrisIndex],
    path: &Path,
) -> Result<(), SensitivityError> {
    draw_morris(title, names, ix, path).map_err(fig_err(path))
}

fn draw_morris(
    title: &str,
    names: &[String],
    ix: &[MorrisIndex],
    path: &Path,
) -> Result<(), DrawError> {
    let root = SVGBackend::new(path, (760, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let max = ix
        .iter()
        .flat_map(|m| [m.mu_star, m.sigma])
        .filter(|x| x.is_finite())
        .fold(0.0f64, f64::max);
    let top = if max > 0.0 { max * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(64)
        .build_cartesian_2d(0f64..top, 0f64..top)?;
    chart
        .configure_mesh()
        .x_desc("mu* (mean |elementary effect|, output units per unit range)")
        .y_desc("sigma (SD of the elementary effects)")
        .axis_desc_style(("sans-serif", 12))
        .label_style(("sans-serif", 11))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (top, top)],
            BLACK.mix(0.3).stroke_width(1),
        ))?
        .label("sigma = mu*")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK.mix(0.3)));
    chart
        .draw_series(names.iter().zip(ix).map(|(n, m)| {
            let p = (finite_or_zero(m.mu_star), finite_or_zero(m.sigma));
            EmptyElement::at(p)
                + Circle::new((0, 0), 4, FIRST.filled())
                + Text::new(n.clone(), (6, -12), ("sans-serif", 11))
        }))?
        .label("factor")
        .legend(|(x, y)| Circle::new((x + 9, y), 4, FIRST.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .border_style(BLACK.mix(0.4))
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 11))
        .draw()?;
    root.present()
}

/// The Sobol `S1` and `ST` bars of one output.
pub fn sobol_figure(
    title: &str,
    names: &[String],
    ix: &[SobolIndex],
    path: &Path,
) -> Result<(), SensitivityError> {
    draw_sobol(title, names, ix, path).map_err(fig_err(path))
}

fn draw_sobol(
    title: &str,
    names: &[String],
    ix: &[SobolIndex],
    path: &Path,
) -> Result<(), DrawError> {
    let n = names.len().max(1);
    let width = (160 + 70 * n as u32).max(560);
    let root = SVGBackend::new(path, (width, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let hi = ix
        .iter()
        .flat_map(|s| [s.s1_hi, s.st_hi, s.s1, s.st])
        .filter(|x| x.is_finite())
        .fold(1.0f64, f64::max);
    let lo = ix
        .iter()
        .flat_map(|s| [s.s1_lo, s.st_lo, s.s1, s.st])
        .filter(|x| x.is_finite())
        .fold(0.0f64, f64::min);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(60)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), lo..hi * 1.05)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc("Sobol index (fraction of output variance), 95% bootstrap interval")
        .axis_desc_style(("sans-serif", 12))
        .label_style(("sans-serif", 10))
        .draw()?;
    for (which, color, off) in [(0usize, FIRST, -0.2f64), (1, TOTAL, 0.2)] {
        let bars = ix.iter().enumerate().map(|(i, s)| {
            let v = finite_or_zero(if which == 0 { s.s1 } else { s.st });
            let x = i as f64 + off;
            Rectangle::new([(x - 0.18, 0.0), (x + 0.18, v)], color.filled())
        });
        let series = chart.draw_series(bars)?;
        series
            .label(if which == 0 {
                "S1 (first order)"
            } else {
                "ST (total)"
            })
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
        chart.draw_series(ix.iter().enumerate().filter_map(|(i, s)| {
            let (v, a, b) = if which == 0 {
                (s.s1, s.s1_lo, s.s1_hi)
            } else {
                (s.st, s.st_lo, s.st_hi)
            };
            (v.is_finite() && a.is_finite() && b.is_finite())
                .then(|| ErrorBar::new_vertical(i as f64 + off, a, v, b, BLACK.filled(), 6))
        }))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .border_style(BLACK.mix(0.4))
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 11))
        .draw()?;
    root.present()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_written_with_their_labels() {
        let dir = std::env::temp_dir().join(format!("crl-sens-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let names = vec!["alpha".to_string(), "beta".to_string()];
        let m = [
            MorrisIndex {
                mu: 1.0,
                mu_star: 1.0,
                sigma: 0.0,
                r: 4,
            },
            MorrisIndex {
                mu: 0.0,
                mu_star: f64::NAN,
                sigma: f64::NAN,
                r: 4,
            },
        ];
        let p = dir.join("m.svg");
        morris_figure("Morris test", &names, &m, &p).unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("alpha") && svg.contains("beta") && svg.contains("Morris test"));
        let s = [SobolIndex {
            s1: 0.3,
            s1_lo: 0.25,
            s1_hi: 0.35,
            st: 0.5,
            st_lo: 0.45,
            st_hi: 0.55,
        }; 2];
        let q = dir.join("s.svg");
        sobol_figure("Sobol test", &names, &s, &q).unwrap();
        let svg = std::fs::read_to_string(&q).unwrap();
        assert!(svg.contains("ST (total)") && svg.contains("beta"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
