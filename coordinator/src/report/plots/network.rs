//! Trajectories of many subsystems of the network, one panel per state coordinate, the
//! regions shaded on each (the paper's Figs. 4 and 6 show the whole network this way).

use super::{
    band_legend, both, integer_label, legend, series_color, shade_bands, split_legend, step_labels,
    Band, DrawResult, Mark, PlotError, W,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One closed-loop run of the network, some subsystems recorded.
pub struct NetworkTrajectories {
    /// Title.
    pub title: String,
    /// The state coordinates, one panel each.
    pub states: Vec<String>,
    /// The plotted subsystems' indices.
    pub subsystems: Vec<usize>,
    /// `values[j][k][s]`: subsystem `subsystems[j]`, step `k`, state `s`.
    pub values: Vec<Vec<Vec<f64>>>,
    /// Per state coordinate: its shaded regions.
    pub bands: Vec<Vec<Band>>,
    /// Per state coordinate: its y range.
    pub y_ranges: Vec<(f64, f64)>,
}

/// Height of one state coordinate's panel.
const PANEL_H: u32 = 330;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, n: &NetworkTrajectories) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let area = area.titled(&n.title, ("sans-serif", 20))?;
    let panels = area.split_evenly((n.states.len().max(1), 1));
    let kmax = n.values.iter().map(Vec::len).max().unwrap_or(1).max(2) - 1;
    for (s, (panel, state)) in panels.iter().zip(&n.states).enumerate() {
        let (y0, y1) = n.y_ranges.get(s).copied().unwrap_or((0.0, 1.0));
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(65)
            .build_cartesian_2d(0f64..kmax as f64, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("time step k")
            .y_desc(state)
            .x_labels(step_labels(kmax))
            .x_label_formatter(&integer_label)
            .light_line_style(WHITE.mix(0.0))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        if let Some(b) = n.bands.get(s) {
            shade_bands(&mut chart, b, (0.0, kmax as f64), (y0, y1))?;
        }
        for (j, v) in n.values.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                v.iter()
                    .enumerate()
                    .filter_map(|(k, x)| Some((k as f64, *x.get(s)?))),
                series_color(j).stroke_width(2),
            ))?;
        }
    }
    let mut items: Vec<(String, Mark)> = Vec::new();
    for b in &n.bands {
        for it in band_legend(b) {
            if !items.iter().any(|i| i.0 == it.0) {
                items.push(it);
            }
        }
    }
    for (j, i) in n.subsystems.iter().enumerate() {
        items.push((format!("subsystem {i}"), Mark::Line(series_color(j))));
    }
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png`: one panel per state coordinate.
pub fn network(stem: &Path, n: &NetworkTrajectories) -> Result<Vec<PathBuf>, PlotError> {
    let legend_rows = n.subsystems.len() as u32 + 8;
    let h = (PANEL_H * n.states.len().max(1) as u32 + 40).max(legend_rows * 24 + 60);
    both(stem, (W, h), &|r| draw(r, n), &|r| draw(r, n))
}
