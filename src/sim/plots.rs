//! Figures of an experiment run (PNG and SVG, with `plotters`): success rates
//! against the paper's, time-to-goal distributions, pose-error convergence, top
//! views of base and end-effector paths, and the safety of one table trial (true
//! clearance and acceleration ratio over time).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::experiment::ScenarioOutcome;
use crate::control::Mode;

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {reason}")]
pub struct PlotError {
    /// The file being written.
    pub path: PathBuf,
    /// What went wrong.
    pub reason: String,
}

/// Font files tried, in order, for the PNG figures' text (SVG text needs none).
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
];

fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let path = FONT_CANDIDATES
            .iter()
            .find(|p| Path::new(p).exists())
            .ok_or_else(|| {
                "no TrueType font found (install Debian's fonts-dejavu-core)".to_owned()
            })?;
        let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
        // plotters keeps fonts for the life of the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{path} is not a usable font"))
    })
    .clone()
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn fail(path: &Path, e: &dyn std::fmt::Display) -> PlotError {
    PlotError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Writes `name.png` and `name.svg` under `dir` with the same drawing function
/// (a macro: the drawing functions are generic over the backend).
macro_rules! both {
    ($dir:expr, $name:expr, $size:expr, $draw:ident, $data:expr) => {{
        let png = $dir.join(format!("{}.png", $name));
        let svg = $dir.join(format!("{}.svg", $name));
        {
            let root = BitMapBackend::new(&png, $size).into_drawing_area();
            $draw(&root, $data).map_err(|e| fail(&png, &e))?;
            root.present().map_err(|e| fail(&png, &e))?;
        }
        {
            let root = SVGBackend::new(&svg, $size).into_drawing_area();
            $draw(&root, $data).map_err(|e| fail(&svg, &e))?;
            root.present().map_err(|e| fail(&svg, &e))?;
        }
        [png, svg]
    }};
}

macro_rules! generic_draw {
    ($name:ident($root:ident, $($arg:ident: $ty:ty),*) $body:block) => {
        fn $name<DB: DrawingBackend>($root: &DrawingArea<DB, Shift>, $($arg: $ty),*) -> DrawResult
        where
            DB::ErrorType: 'static,
        $body
    };
}

generic_draw!(success_rates(root, outcomes: &[ScenarioOutcome]) {
    root.fill(&WHITE)?;
    let n = outcomes.len();
    let mut chart = ChartBuilder::on(root)
        .caption("Success rate per scenario (ours vs paper)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(200)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..n as f64, 0.0..105.0)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc("success rate (%)")
        .x_labels(0)
        .draw()?;
    for (i, o) in outcomes.iter().enumerate() {
        let x = i as f64;
        let ours = o.summary.success_rate * 100.0;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x + 0.1, 0.0), (x + 0.48, ours)],
            BLUE.mix(0.8).filled(),
        )))?;
        if let Some(p) = o.summary.paper_success_rate {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.52, 0.0), (x + 0.9, p * 100.0)],
                RGBColor(230, 140, 40).mix(0.85).filled(),
            )))?;
        }
        let label_style = ("sans-serif", 13).into_font().transform(FontTransform::Rotate90);
        let (px, py) = chart.backend_coord(&(x + 0.35, 0.0));
        root.draw_text(&o.summary.name, &label_style.into_text_style(root), (px, py + 8))?;
    }
    chart
        .draw_series(std::iter::once(Rectangle::new([(0.0, 0.0), (0.0, 0.0)], BLUE.mix(0.8).filled())))?
        .label("whole_body_servo")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], BLUE.mix(0.8).filled()));
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, 0.0), (0.0, 0.0)],
            RGBColor(230, 140, 40).filled(),
        )))?
        .label("paper (SLSQP)")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], RGBColor(230, 140, 40).filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
});

generic_draw!(time_to_goal(root, outcomes: &[ScenarioOutcome]) {
    root.fill(&WHITE)?;
    let n = outcomes.len();
    let t_max = outcomes
        .iter()
        .flat_map(|o| o.results.iter().filter(|r| r.success).map(|r| r.time))
        .fold(1.0_f64, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(root)
        .caption("Time to goal of successful trials (dots; bar = median)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(200)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..n as f64, 0.0..t_max)?;
    chart.configure_mesh().disable_x_mesh().x_labels(0).y_desc("simulated time (s)").draw()?;
    for (i, o) in outcomes.iter().enumerate() {
        let x = i as f64 + 0.5;
        let times: Vec<f64> = o.results.iter().filter(|r| r.success).map(|r| r.time).collect();
        chart.draw_series(times.iter().enumerate().map(|(k, t)| {
            // Deterministic horizontal spread so that equal times stay visible.
            let dx = ((k * 37) % 61) as f64 / 61.0 * 0.5 - 0.25;
            Circle::new((x + dx, *t), 2, BLUE.mix(0.6).filled())
        }))?;
        if let Some(m) = o.summary.median_time_s {
            chart.draw_series(LineSeries::new([(x - 0.35, m), (x + 0.35, m)], RED.stroke_width(3)))?;
        }
        let label_style = ("sans-serif", 13).into_font().transform(FontTransform::Rotate90);
        let (px, py) = chart.backend_coord(&(x - 0.15, 0.0));
        root.draw_text(&o.summary.name, &label_style.into_text_style(root), (px, py + 8))?;
    }
    Ok(())
});

generic_draw!(convergence(root, outcomes: &[ScenarioOutcome]) {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    let traces: Vec<(&str, &[super::TraceSample])> = outcomes
        .iter()
        .flat_map(|o| {
            o.results
                .iter()
                .filter(|r| !r.trace.is_empty())
                .take(2)
                .map(move |r| (o.scenario.name, r.trace.as_slice()))
        })
        .take(8)
        .collect();
    let t_max = traces
        .iter()
        .filter_map(|(_, t)| t.last().map(|s| s.t))
        .fold(1.0_f64, f64::max);
    for (panel, (title, pick, lo)) in panels.iter().zip([
        ("position error (m)", 0usize, 1e-4),
        ("orientation error (rad)", 1usize, 1e-4),
    ]) {
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, (lo..10.0).log_scale())?;
        chart.configure_mesh().x_desc("time (s)").draw()?;
        for (k, (name, trace)) in traces.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let series = trace.iter().map(|s| {
                let v = if pick == 0 { s.position_error } else { s.orientation_error };
                (s.t, v.max(lo))
            });
            let label = format!("{name} #{}", k % 2);
            chart
                .draw_series(LineSeries::new(series, color.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], color.stroke_width(2)));
        }
        if pick == 0 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()?;
        }
    }
    Ok(())
});

generic_draw!(top_view(root, outcomes: &[ScenarioOutcome]) {
    root.fill(&WHITE)?;
    let traces: Vec<&super::TrialResult> = outcomes
        .iter()
        .filter(|o| o.scenario.mode == Mode::ArmBase && o.scenario.faults.perception.is_none())
        .flat_map(|o| o.results.iter().filter(|r| !r.trace.is_empty()).take(3))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (-0.5_f64, 1.5_f64, -0.8_f64, 1.8_f64);
    for r in &traces {
        for s in &r.trace {
            for (x, y) in [(s.base.x, s.base.y), (s.ee[0], s.ee[1])] {
                x0 = x0.min(x - 0.1);
                x1 = x1.max(x + 0.1);
                y0 = y0.min(y - 0.1);
                y1 = y1.max(y + 0.1);
            }
        }
    }
    let mut chart = ChartBuilder::on(root)
        .caption("Top view (odom): base (solid) and end effector (dashed) paths", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw()?;
    for (k, r) in traces.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart.draw_series(LineSeries::new(r.trace.iter().map(|s| (s.base.x, s.base.y)), color.stroke_width(2)))?;
        chart.draw_series(DashedLineSeries::new(
            r.trace.iter().map(|s| (s.ee[0], s.ee[1])),
            4,
            3,
            color.stroke_width(1),
        ))?;
        if let Some(last) = r.trace.last() {
            chart.draw_series(std::iter::once(Cross::new((last.ee[0], last.ee[1]), 5, color.stroke_width(2))))?;
        }
    }
    Ok(())
});

generic_draw!(safety(root, data: (&[ScenarioOutcome], f64)) {
    let (outcomes, safety_distance) = data;
    root.fill(&WHITE)?;
    // The table trials first (where the scene matters), else any trial with a trace.
    let pick = |o: &&ScenarioOutcome| o.scenario.name.starts_with("table-base");
    let trial = outcomes
        .iter()
        .filter(pick)
        .chain(outcomes.iter().filter(|o| o.scenario.name.starts_with("table")))
        .chain(outcomes.iter())
        .find_map(|o| {
            o.results
                .iter()
                .find(|r| !r.trace.is_empty())
                .map(|r| (o.scenario.name, r))
        });
    let Some((name, trial)) = trial else {
        return Ok(());
    };
    let panels = root.split_evenly((1, 2));
    let t_max = trial.trace.last().map_or(1.0, |s| s.t.max(0.1));
    let series = |pick: fn(&super::TraceSample) -> f64| -> Vec<(f64, f64)> {
        trial
            .trace
            .iter()
            .filter(|s| pick(s).is_finite())
            .map(|s| (s.t, 100.0 * pick(s)))
            .collect()
    };
    let clearance = series(|s| s.clearance);
    let obstacles = series(|s| s.obstacle_clearance);
    let c_max = obstacles
        .iter()
        .chain(&clearance)
        .map(|(_, c)| *c)
        .fold(5.0_f64, f64::max)
        .min(60.0);
    let mut chart = ChartBuilder::on(&panels[0])
        .caption(format!("{name}: smallest true distance (cm)"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, 0.0..c_max)?;
    chart.configure_mesh().x_desc("time (s)").draw()?;
    chart
        .draw_series(LineSeries::new(obstacles, GREEN.stroke_width(2)))?
        .label("robot – obstacles (the floor aside)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], GREEN.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(clearance, BLUE.stroke_width(2)))?
        .label("any pair (self included)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()?;
    chart.draw_series(DashedLineSeries::new(
        [(0.0, 100.0 * safety_distance), (t_max, 100.0 * safety_distance)],
        5,
        4,
        RED.stroke_width(1),
    ))?;
    let ratios: Vec<(f64, f64)> = trial.trace.iter().map(|s| (s.t, s.acceleration_ratio)).collect();
    let r_max = ratios.iter().map(|(_, r)| *r).fold(1.2_f64, f64::max);
    let mut chart = ChartBuilder::on(&panels[1])
        .caption("largest |Δv| / (a·Δt) of each command", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, 0.0..r_max)?;
    chart.configure_mesh().x_desc("time (s)").draw()?;
    chart.draw_series(LineSeries::new(ratios, BLUE.stroke_width(2)))?;
    chart.draw_series(DashedLineSeries::new(
        [(0.0, 1.0), (t_max, 1.0)],
        5,
        4,
        RED.stroke_width(1),
    ))?;
    Ok(())
});

generic_draw!(jog_figure(root, results: &[super::jog::JogResult]) {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, results.len().max(1)));
    for (panel, r) in panels.iter().zip(results) {
        let t_max = r.trace.last().map_or(1.0, |s| s.t.max(0.1));
        let speed = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let v_max = r
            .trace
            .iter()
            .map(|s| speed(&s.commanded).max(speed(&s.achieved)))
            .fold(0.05_f64, f64::max)
            * 1.2;
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{}: speed (m/s), base {}", r.name, if r.base_joined { "joined" } else { "still" }),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, 0.0..v_max)?;
        chart.configure_mesh().x_desc("time (s)").draw()?;
        chart
            .draw_series(LineSeries::new(
                r.trace.iter().map(|s| (s.t, speed(&s.commanded))),
                RED.stroke_width(2),
            ))?
            .label("commanded")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], RED.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                r.trace.iter().map(|s| (s.t, speed(&s.achieved))),
                BLUE.stroke_width(2),
            ))?
            .label("achieved (true end effector)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLUE.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
    }
    Ok(())
});

/// Creates `dir` and registers the plots' font.
fn prepare(dir: &Path) -> Result<(), PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    register_font().map_err(|reason| PlotError {
        path: dir.to_path_buf(),
        reason,
    })
}

/// Writes the jog figure (`jog.png` + `jog.svg`: commanded and achieved end-effector
/// speed of each jog scenario) under `dir`; returns the files written.
///
/// # Errors
/// [`PlotError`] naming the file.
pub fn write_jog_plot(
    dir: &Path,
    results: &[super::jog::JogResult],
) -> Result<Vec<PathBuf>, PlotError> {
    prepare(dir)?;
    let mut files = Vec::new();
    files.extend(both!(dir, "jog", (1500, 450), jog_figure, results));
    Ok(files)
}

/// Writes the five figures (PNG + SVG each) under `dir`; returns the files written.
/// `safety_distance` (m, the controller's `collision_safety_distance`) is drawn dashed
/// in the safety figure.
pub fn write_plots(
    dir: &Path,
    outcomes: &[ScenarioOutcome],
    safety_distance: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    prepare(dir)?;
    let mut files = Vec::new();
    files.extend(both!(
        dir,
        "success_rate",
        (1000, 600),
        success_rates,
        outcomes
    ));
    files.extend(both!(
        dir,
        "time_to_goal",
        (1000, 600),
        time_to_goal,
        outcomes
    ));
    files.extend(both!(
        dir,
        "convergence",
        (1200, 500),
        convergence,
        outcomes
    ));
    files.extend(both!(dir, "top_view", (800, 800), top_view, outcomes));
    files.extend(both!(
        dir,
        "safety",
        (1200, 450),
        safety,
        (outcomes, safety_distance)
    ));
    Ok(files)
}
