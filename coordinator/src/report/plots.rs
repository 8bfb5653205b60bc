//! Plots as SVG and PNG with an embedded font (DejaVu Sans, `coordinator/assets`), so no
//! system fonts are needed: closed-loop trajectories with the regions shaded (the paper's
//! Figs. 4 and 6: one subsystem over several noise realisations, and the network over every
//! state coordinate, [`network`]), the certificate itself ([`barrier`]: `B(x)` with `X0`, `Xu`
//! and the `η`, `β` levels, or a tube's invariant box), the certified `P(violation)` against the
//! horizon and against the network size ([`scaling`]), on log scales, and per-worker throughput.
//!
//! Every plot keeps its legend in a strip right of the data, so no series is covered. The PNG
//! text is drawn by [`glyph`] (plotters' own bitmap text misplaces glyphs).

pub mod barrier;
pub mod glyph;
pub mod network;
pub mod scaling;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Width and height of a single-panel plot.
const W: u32 = 1000;
const H: u32 = 560;
/// Width of the legend strip right of the data.
const LEGEND_W: u32 = 250;

fn register_font() {
    REGISTER.call_once(|| {
        // The font is embedded and valid; a failure here would only mean no labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// What a shaded band of a state axis stands for (and so its colour).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandKind {
    /// The initial region `X0` (green).
    Initial,
    /// The `k`-th unsafe region (each its own colour).
    Unsafe(usize),
    /// A tube certificate's invariant box (blue).
    Invariant,
}

/// A shaded band of the state axis.
#[derive(Clone, Debug)]
pub struct Band {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Legend label.
    pub label: String,
    /// What it is.
    pub kind: BandKind,
}

/// The unsafe regions' colours, in order (none is the initial region's green).
const UNSAFE: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];
const INITIAL: RGBColor = RGBColor(44, 160, 44);
const INVARIANT: RGBColor = RGBColor(31, 119, 180);

impl BandKind {
    /// The band's colour (full strength; shading uses it with transparency).
    pub fn color(self) -> RGBColor {
        match self {
            BandKind::Initial => INITIAL,
            BandKind::Unsafe(k) => UNSAFE[k % UNSAFE.len()],
            BandKind::Invariant => INVARIANT,
        }
    }
}

/// Trajectories of one subsystem over several noise realisations.
pub struct Trajectories {
    /// Title.
    pub title: String,
    /// Name of the plotted state.
    pub state: String,
    /// `values[run][k]`.
    pub values: Vec<Vec<f64>>,
    /// Regions.
    pub bands: Vec<Band>,
    /// The y range (state set).
    pub y_range: (f64, f64),
}

/// The certified upper bound on `P(violation)` against the horizon `T = 1..T_d`.
pub struct BoundCurve {
    /// Title.
    pub title: String,
    /// `(T, proved upper bound on P(violation over [0, T)))`.
    pub violation: Vec<(u32, f64)>,
    /// `(T, empirical violation frequency, 95 % Clopper–Pearson low, high)`, if simulated.
    pub empirical: Vec<(u32, f64, f64, f64)>,
    /// Monte Carlo runs behind `empirical`.
    pub runs: u64,
}

/// Completions per worker over the run.
pub struct Throughput {
    /// Title.
    pub title: String,
    /// `(worker index, completion times in seconds since run start)`.
    pub workers: Vec<(usize, Vec<f64>)>,
}

impl Throughput {
    /// The per-worker throughput plot of a run's `workers` section.
    pub fn of_workers(workers: Vec<(usize, Vec<f64>)>) -> Throughput {
        Throughput {
            title: format!("jobs completed per worker ({} workers)", workers.len()),
            workers,
        }
    }
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// A plot file that could not be drawn or written.
#[derive(Debug)]
pub struct PlotError {
    /// The file.
    pub file: PathBuf,
    /// What the drawing back-end reported.
    pub reason: String,
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.reason)
    }
}

impl std::error::Error for PlotError {}

impl From<crate::output::OutputError> for PlotError {
    fn from(e: crate::output::OutputError) -> PlotError {
        match e {
            crate::output::OutputError::Write { path, source } => plot_error(&path, source),
            other => PlotError {
                file: PathBuf::new(),
                reason: other.to_string(),
            },
        }
    }
}

fn plot_error(file: &Path, reason: impl std::fmt::Display) -> PlotError {
    PlotError {
        file: file.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Draws `stem.svg` and `stem.png` of `size` pixels with the same drawing code.
fn both(
    stem: &Path,
    size: (u32, u32),
    draw_svg: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
    draw_png: &dyn Fn(&DrawingArea<glyph::GlyphBitmap, Shift>) -> DrawResult,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    // Each file is drawn into a temporary file next to it and renamed into place.
    crate::output::replace_with(&svg, |tmp| {
        let root = SVGBackend::new(tmp, size).into_drawing_area();
        draw_svg(&root).map_err(|e| plot_error(&svg, e))?;
        root.present().map_err(|e| plot_error(&svg, e))
    })?;
    crate::output::replace_with(&png, |tmp| {
        let root = glyph::GlyphBitmap::new(tmp, size).into_drawing_area();
        draw_png(&root).map_err(|e| plot_error(&png, e))?;
        root.present().map_err(|e| plot_error(&png, e))
    })?;
    Ok(vec![svg, png])
}

/// Line colours for series (runs, subsystems, workers): 20 distinct colours, no black and
/// none of the regions' red or green.
const PALETTE: [RGBColor; 20] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(140, 86, 75),
    RGBColor(148, 103, 189),
    RGBColor(174, 199, 232),
    RGBColor(255, 187, 120),
    RGBColor(158, 218, 229),
    RGBColor(219, 219, 141),
    RGBColor(247, 182, 210),
    RGBColor(199, 199, 199),
    RGBColor(196, 156, 148),
    RGBColor(197, 176, 213),
    RGBColor(57, 59, 121),
    RGBColor(99, 121, 57),
    RGBColor(140, 109, 49),
    RGBColor(123, 65, 115),
];

/// A series colour.
pub(crate) fn series_color(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
pub(crate) enum Mark {
    /// A line.
    Line(RGBColor),
    /// A dashed line.
    Dashed(RGBColor),
    /// A shaded box.
    Fill(RGBColor, f64),
    /// A vertical interval bar.
    Bar(RGBColor),
    /// A dot.
    Dot(RGBColor),
    /// A cross.
    Cross(RGBColor),
    /// Nothing (a note).
    Note,
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// The legend, drawn top-down in its own strip `area` (never over the data).
pub(crate) fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, Mark)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let style = ("sans-serif", 14).into_font().color(&BLACK);
    let mut y = 48;
    for (label, mark) in items {
        let (x0, x1, yc) = (8, 30, y + 8);
        match *mark {
            Mark::Line(c) => area.draw(&PathElement::new(
                vec![(x0, yc), (x1, yc)],
                c.stroke_width(3),
            ))?,
            Mark::Dashed(c) => {
                for s in [x0, x0 + 9, x0 + 18] {
                    area.draw(&PathElement::new(
                        vec![(s, yc), ((s + 5).min(x1), yc)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            Mark::Fill(c, a) => area.draw(&Rectangle::new(
                [(x0, yc - 7), (x1, yc + 7)],
                c.mix(a.max(0.35)).filled(),
            ))?,
            Mark::Bar(c) => {
                area.draw(&PathElement::new(
                    vec![(x0 + 11, yc - 8), (x0 + 11, yc + 8)],
                    c.stroke_width(3),
                ))?;
            }
            Mark::Dot(c) => area.draw(&Circle::new((x0 + 11, yc), 4, c.filled()))?,
            Mark::Cross(c) => area.draw(&Cross::new((x0 + 11, yc), 5, c.stroke_width(2)))?,
            Mark::Note => {}
        }
        let lines = wrap(label, 27);
        for (i, line) in lines.iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (x1 + 8, y + 18 * i as i32),
                style.clone(),
            ))?;
        }
        y += 18 * lines.len().saturating_sub(1) as i32 + 24;
    }
    Ok(())
}

/// A plot's data area and its legend strip.
type Split<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// Splits a plot's root into the data area and the legend strip, after filling it white.
pub(crate) fn split_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
) -> Result<Split<DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    Ok(root.split_horizontally(w.saturating_sub(LEGEND_W)))
}

/// Integer tick labels (`3`, not `3.0`).
pub(crate) fn integer_label(x: &f64) -> String {
    format!("{:.0}", x)
}

/// Labels of a log axis: `1e-5`, `0.01`, `1`.
pub(crate) fn log_label(y: &f64) -> String {
    let e = y.log10();
    if (e - e.round()).abs() < 1e-9 {
        let e = e.round() as i32;
        match e {
            0 => "1".into(),
            -1 => "0.1".into(),
            -2 => "0.01".into(),
            1 => "10".into(),
            2 => "100".into(),
            _ => format!("1e{e}"),
        }
    } else {
        format!("{y:.1e}")
    }
}

/// The ticks of a log axis over `[lo, hi]`: the powers of ten in it, every `k` decades with
/// `k` the smallest of 1, 2, 5, 10, 20, 50, … that gives at most `max` ticks (plotters' own
/// choice labels one or two decades of an axis spanning 90). Multiples of `k` decades, so
/// `1` is a tick whenever it is in range.
pub(crate) fn decade_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let (a, b) = (
        lo.max(1e-300).log10().ceil() as i32,
        hi.max(1e-300).log10().floor() as i32,
    );
    if b < a {
        return vec![lo, hi];
    }
    let span = (b - a) as usize + 1;
    let k = [1, 2, 5, 10, 20, 50, 100]
        .into_iter()
        .find(|&k| span.div_ceil(k) <= max.max(2))
        .unwrap_or(100) as i32;
    (a..=b)
        .filter(|e| e.rem_euclid(k) == 0)
        // `1eN` read as a number is the f64 nearest 10^N (`powi` is not, far from 1).
        .filter_map(|e| format!("1e{e}").parse().ok())
        .collect()
}

/// The most tick labels of a log axis (see [`decade_ticks`]).
pub(crate) const LOG_TICKS: usize = 10;

/// `10^floor(log10 v)` for a positive `v`, at least `1e-300`.
pub(crate) fn decade_below(v: f64) -> f64 {
    10f64.powf(v.max(1e-300).log10().floor()).max(1e-300)
}

/// The number of x labels for integer steps `0..=kmax` (a step of at least 1).
fn step_labels(kmax: usize) -> usize {
    (kmax + 1).clamp(2, 12)
}

/// Shades `bands` over the whole width `x0..x1` of a chart with a float y axis.
fn shade_bands<DB: DrawingBackend>(
    chart: &mut ChartContext<
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    bands: &[Band],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    for b in bands {
        let (lo, hi) = (b.lo.max(y0), b.hi.min(y1));
        if lo >= hi {
            continue;
        }
        let c = b.kind.color();
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, lo), (x1, hi)],
            c.mix(0.18).filled(),
        )))?;
    }
    Ok(())
}

/// Legend entries for bands (one per label).
fn band_legend(bands: &[Band]) -> Vec<(String, Mark)> {
    let mut items: Vec<(String, Mark)> = Vec::new();
    for b in bands {
        if !items.iter().any(|i| i.0 == b.label) {
            items.push((b.label.clone(), Mark::Fill(b.kind.color(), 0.35)));
        }
    }
    items
}

fn draw_trajectories<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &Trajectories,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let kmax = t.values.iter().map(Vec::len).max().unwrap_or(1).max(2) - 1;
    let (y0, y1) = t.y_range;
    let mut chart = ChartBuilder::on(&area)
        .caption(&t.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(0f64..kmax as f64, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time step k")
        .y_desc(&t.state)
        .x_labels(step_labels(kmax))
        .x_label_formatter(&integer_label)
        .light_line_style(WHITE.mix(0.0))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    shade_bands(&mut chart, &t.bands, (0.0, kmax as f64), (y0, y1))?;
    for (r, v) in t.values.iter().enumerate() {
        chart.draw_series(LineSeries::new(
            v.iter().enumerate().map(|(k, y)| (k as f64, *y)),
            series_color(r).stroke_width(2),
        ))?;
    }
    let mut items = band_legend(&t.bands);
    items.push((
        format!("{} noise realisations (one colour each)", t.values.len()),
        Mark::Line(series_color(0)),
    ));
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the trajectories.
pub fn trajectories(stem: &Path, t: &Trajectories) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, H), &|r| draw_trajectories(r, t), &|r| {
        draw_trajectories(r, t)
    })
}

/// The y range of the violation plot: a decade below the smallest positive value, up to 1.
fn violation_range(b: &BoundCurve) -> (f64, f64) {
    let smallest = b
        .violation
        .iter()
        .map(|p| p.1)
        .chain(b.empirical.iter().flat_map(|e| [e.1, e.2, e.3]))
        .filter(|v| *v > 0.0)
        .fold(1.0f64, f64::min);
    (decade_below(smallest) / 10.0, 1.5)
}

fn draw_bound<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &BoundCurve) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let tmax = b.violation.iter().map(|p| p.0).max().unwrap_or(1).max(1);
    let (ylo, yhi) = violation_range(b);
    let floor = |v: f64| v.max(ylo);
    let mut chart = ChartBuilder::on(&area)
        .caption(&b.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            0.5f64..tmax as f64 + 0.5,
            (ylo..yhi)
                .log_scale()
                .with_key_points(decade_ticks(ylo, yhi, LOG_TICKS)),
        )?;
    chart
        .configure_mesh()
        .x_desc("horizon T (steps)")
        .y_desc("P(violation over [0, T))")
        .x_labels(step_labels(tmax as usize))
        .x_label_formatter(&integer_label)
        .y_label_formatter(&log_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let blue = INVARIANT;
    chart.draw_series(LineSeries::new(
        b.violation.iter().map(|(t, v)| (*t as f64, floor(*v))),
        blue.stroke_width(2),
    ))?;
    chart.draw_series(
        b.violation
            .iter()
            .map(|(t, v)| Circle::new((*t as f64, floor(*v)), 4, blue.filled())),
    )?;
    let mut items = vec![(
        "certified upper bound (proved union bound)".to_string(),
        Mark::Line(blue),
    )];
    if !b.empirical.is_empty() {
        let orange = UNSAFE[2];
        chart.draw_series(b.empirical.iter().map(|(t, _, lo, hi)| {
            PathElement::new(
                vec![(*t as f64, floor(*lo)), (*t as f64, floor(*hi))],
                orange.stroke_width(3),
            )
        }))?;
        chart.draw_series(
            b.empirical
                .iter()
                .map(|(t, p, _, _)| Cross::new((*t as f64, floor(*p)), 5, orange.stroke_width(2))),
        )?;
        items.push((
            format!("Monte Carlo frequency ({} runs)", b.runs),
            Mark::Cross(orange),
        ));
        items.push((
            "its 95% Clopper-Pearson interval".to_string(),
            Mark::Bar(orange),
        ));
        items.push((
            format!(
                "(a frequency of 0 is drawn at the axis floor {})",
                log_label(&ylo)
            ),
            Mark::Note,
        ));
    }
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the bound on `P(violation)` against the horizon.
pub fn bound_curve(stem: &Path, b: &BoundCurve) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, H), &|r| draw_bound(r, b), &|r| draw_bound(r, b))
}

fn draw_throughput<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &Throughput) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let tmax = t
        .workers
        .iter()
        .flat_map(|w| w.1.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let nmax = t
        .workers
        .iter()
        .map(|w| w.1.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut chart = ChartBuilder::on(&area)
        .caption(&t.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..tmax * 1.02, 0f64..nmax as f64 * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("seconds since run start")
        .y_desc("jobs completed")
        .y_labels(step_labels(nmax))
        .y_label_formatter(&integer_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let mut items = Vec::new();
    for (k, (index, times)) in t.workers.iter().enumerate() {
        let c = series_color(k);
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        let mut pts = vec![(0.0, 0.0)];
        for (j, s) in sorted.iter().enumerate() {
            pts.push((*s, j as f64));
            pts.push((*s, j as f64 + 1.0));
        }
        chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
        items.push((format!("worker {index}"), Mark::Line(c)));
    }
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the per-worker completions.
pub fn throughput(stem: &Path, t: &Throughput) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, H), &|r| draw_throughput(r, t), &|r| {
        draw_throughput(r, t)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_integers_and_decades() {
        assert_eq!(integer_label(&3.0), "3");
        assert_eq!(log_label(&1e-5), "1e-5");
        assert_eq!(log_label(&0.01), "0.01");
        assert_eq!(log_label(&1.0), "1");
        assert_eq!(decade_below(3.2e-7), 1e-7);
        assert_eq!(wrap("a bb ccc dddd", 6), vec!["a bb", "ccc", "dddd"]);
    }

    /// A log axis over 90 decades gets a labelled power of ten every 10 decades, one over 3
    /// decades every decade.
    #[test]
    fn log_axes_have_a_tick_every_k_decades() {
        let t = decade_ticks(1e-91, 2.0, LOG_TICKS);
        assert_eq!(t.len(), 10, "{t:?}");
        assert_eq!(t.first(), Some(&1e-90));
        assert_eq!(t.last(), Some(&1.0));
        let labels: Vec<String> = t.iter().map(log_label).collect();
        assert_eq!(labels[..2], ["1e-90".to_string(), "1e-80".to_string()]);
        assert_eq!(
            decade_ticks(1e-3, 1.5, LOG_TICKS),
            vec![1e-3, 1e-2, 1e-1, 1.0]
        );
        assert_eq!(decade_ticks(1e-30, 1.0, LOG_TICKS).len(), 7); // every 5 decades
    }
}
