//! Plots as SVG and PNG with an embedded font (DejaVu Sans, `coordinator/assets`), so no
//! system fonts are needed: closed-loop trajectories with the regions shaded (the paper's
//! Figs. 4 and 6), the certified bound versus the horizon, per-worker throughput.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

const W: u32 = 900;
const H: u32 = 560;

fn register_font() {
    REGISTER.call_once(|| {
        // The font is embedded and valid; a failure here would only mean no labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A shaded band of the state axis.
pub struct Band {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Legend label.
    pub label: String,
    /// `true`: unsafe (red); `false`: initial (green).
    pub unsafe_region: bool,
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

/// Bound against horizon `T = 1..T_d`.
pub struct BoundCurve {
    /// Title.
    pub title: String,
    /// `(T, certified lower bound on P(satisfy over [0, T)))`.
    pub certified: Vec<(u32, f64)>,
    /// `(T, empirical, CP low, CP high)`, if simulated.
    pub empirical: Vec<(u32, f64, f64, f64)>,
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

fn both(
    stem: &Path,
    draw: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
    draw_png: &dyn Fn(&DrawingArea<BitMapBackend, Shift>) -> DrawResult,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    // Each file is drawn into a temporary file next to it and renamed into place.
    crate::output::replace_with(&svg, |tmp| {
        let root = SVGBackend::new(tmp, (W, H)).into_drawing_area();
        draw(&root).map_err(|e| plot_error(&svg, e))?;
        root.present().map_err(|e| plot_error(&svg, e))
    })?;
    crate::output::replace_with(&png, |tmp| {
        let root = BitMapBackend::new(tmp, (W, H)).into_drawing_area();
        draw_png(&root).map_err(|e| plot_error(&png, e))?;
        root.present().map_err(|e| plot_error(&png, e))
    })?;
    Ok(vec![svg, png])
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
];

fn draw_trajectories<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &Trajectories,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let kmax = t.values.iter().map(Vec::len).max().unwrap_or(1).max(2) - 1;
    let (y0, y1) = t.y_range;
    let mut chart = ChartBuilder::on(root)
        .caption(&t.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..kmax as f64, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time step k")
        .y_desc(&t.state)
        .light_line_style(WHITE.mix(0.0))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for b in &t.bands {
        let (lo, hi) = (b.lo.max(y0), b.hi.min(y1));
        if lo >= hi {
            continue;
        }
        let color = if b.unsafe_region {
            RGBColor(230, 80, 80).mix(0.18)
        } else {
            RGBColor(60, 180, 75).mix(0.25)
        };
        let legend = if b.unsafe_region {
            RGBColor(230, 80, 80).mix(0.5)
        } else {
            RGBColor(60, 180, 75).mix(0.5)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, lo), (kmax as f64, hi)],
                color.filled(),
            )))?
            .label(&b.label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], legend.filled()));
    }
    for (r, v) in t.values.iter().enumerate() {
        let c = PALETTE[r % PALETTE.len()];
        chart.draw_series(LineSeries::new(
            v.iter().enumerate().map(|(k, y)| (k as f64, *y)),
            c.stroke_width(2),
        ))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` with the trajectories.
pub fn trajectories(stem: &Path, t: &Trajectories) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, &|r| draw_trajectories(r, t), &|r| {
        draw_trajectories(r, t)
    })
}

fn draw_bound<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &BoundCurve) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let tmax = b.certified.iter().map(|p| p.0).max().unwrap_or(1).max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(&b.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5f64..tmax as f64 + 0.5, 0f64..1.02f64)?;
    chart
        .configure_mesh()
        .x_desc("horizon T (steps)")
        .y_desc("P(safe over [0, T))")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    chart
        .draw_series(LineSeries::new(
            b.certified.iter().map(|(t, v)| (*t as f64, *v)),
            blue.stroke_width(2),
        ))?
        .label("certified lower bound (Theorem 3.3, proved composition)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], blue.stroke_width(2)));
    chart.draw_series(
        b.certified
            .iter()
            .map(|(t, v)| Circle::new((*t as f64, *v), 4, blue.filled())),
    )?;
    if !b.empirical.is_empty() {
        let orange = RGBColor(255, 127, 14);
        chart
            .draw_series(b.empirical.iter().map(|(t, _, lo, hi)| {
                PathElement::new(
                    vec![(*t as f64, *lo), (*t as f64, *hi)],
                    orange.stroke_width(3),
                )
            }))?
            .label("empirical, 95% Clopper-Pearson interval")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], orange.stroke_width(3))
            });
        chart.draw_series(
            b.empirical
                .iter()
                .map(|(t, p, _, _)| Cross::new((*t as f64, *p), 5, orange.stroke_width(2))),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` with the bound against the horizon.
pub fn bound_curve(stem: &Path, b: &BoundCurve) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, &|r| draw_bound(r, b), &|r| draw_bound(r, b))
}

fn draw_throughput<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &Throughput) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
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
    let mut chart = ChartBuilder::on(root)
        .caption(&t.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..tmax * 1.02, 0f64..nmax as f64 * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("seconds since run start")
        .y_desc("jobs completed")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for (k, (index, times)) in t.workers.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        let mut pts = vec![(0.0, 0.0)];
        for (j, s) in sorted.iter().enumerate() {
            pts.push((*s, j as f64));
            pts.push((*s, j as f64 + 1.0));
        }
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
            .label(format!("worker {index}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` with the per-worker completions.
pub fn throughput(stem: &Path, t: &Throughput) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, &|r| draw_throughput(r, t), &|r| draw_throughput(r, t))
}
