//! `aml plot FILE --out plot.png`: chosen channels of a trace against simulated time, one
//! panel per unit, each channel of a panel in a colour of its own, with the program's
//! statements (a line at each top-level statement and each call, labelled with its source
//! line where there is room) and the monitor trips (red, labelled) marked. The time axis ends
//! where the run (or `--to`) does; the legend sits beside the plot. With no channel named it
//! plots the joints that moved and the sensors that read anything.

use crate::host::Status;
use aml_sim::trace::TraceFile;
use plotters::prelude::*;
use std::path::Path;

/// The font every label is drawn with, embedded so that no system font library is needed
/// (DejaVu Sans; its licence is beside it).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// What to plot.
#[derive(Clone, Debug, Default)]
pub struct PlotRequest {
    /// Joint or sensor names; none for the defaults.
    pub channels: Vec<String>,
    /// From this simulated time (s).
    pub from: Option<f64>,
    /// Up to this simulated time (s).
    pub to: Option<f64>,
    /// Image width (pixels).
    pub width: u32,
}

/// One line of the plot: its name and its (time, value) points.
struct Series {
    name: String,
    points: Vec<(f64, f64)>,
}

/// A panel: a unit and its lines.
struct Panel {
    unit: String,
    series: Vec<Series>,
}

/// The unit a sensor reads in, by its kind as its name shows (the RS-1's naming).
fn sensor_unit(name: &str, joint_units: &[(String, String)]) -> String {
    if let Some(number) = name.strip_prefix('J').and_then(|n| n.parse::<usize>().ok())
        && let Some((_, unit)) = joint_units.get(number.wrapping_sub(1))
    {
        return unit.clone();
    }
    match name {
        "LED" => "beam (0 or 1)".to_string(),
        n if n.starts_with('T') && n.len() == 2 => "ozf·in".to_string(),
        _ => "ozf".to_string(),
    }
}

/// Runs `aml plot`.
pub fn run(path: &Path, out: &Path, request: &PlotRequest) -> Status {
    let trace = match TraceFile::open(path) {
        Ok(trace) => trace,
        Err(err) => {
            eprintln!("error: {err}");
            return Status::Syntax;
        }
    };
    let panels = match panels(&trace, request) {
        Ok(panels) => panels,
        Err(message) => {
            eprintln!("error: {message}");
            return Status::Syntax;
        }
    };
    match draw(&trace, &panels, out, request) {
        Ok(()) => {
            let names: Vec<&str> = panels.iter().flat_map(|p| p.series.iter().map(|s| s.name.as_str())).collect();
            println!("wrote {} ({})", out.display(), names.join(", "));
            Status::Success
        }
        Err(message) => {
            eprintln!("error: cannot draw {}: {message}", out.display());
            Status::Runtime
        }
    }
}

fn panels(trace: &TraceFile, request: &PlotRequest) -> Result<Vec<Panel>, String> {
    let from = request.from.unwrap_or(0.0);
    let to = request.to.unwrap_or(f64::INFINITY);
    if !(from.is_finite() && from >= 0.0 && from < to) {
        return Err(format!("the time range {from} to {to} s is empty"));
    }
    let in_range = |t_ns: u64| {
        let t = t_ns as f64 * 1e-9;
        t >= from && t <= to
    };
    let joint_units: Vec<(String, String)> = trace
        .joint_names
        .iter()
        .cloned()
        .zip(trace.joint_units.iter().cloned().chain(std::iter::repeat(String::new())))
        .collect();
    let joint = |i: usize| Series {
        name: trace.joint_names[i].clone(),
        points: trace
            .joints
            .iter()
            .filter(|j| in_range(j.t_ns))
            .map(|j| (j.t_ns as f64 * 1e-9, j.position[i]))
            .collect(),
    };
    let sensor = |i: usize| Series {
        name: trace.sensor_names[i].clone(),
        points: trace
            .sensors
            .iter()
            .filter(|s| in_range(s.t_ns))
            .map(|s| (s.t_ns as f64 * 1e-9, s.values[i]))
            .collect(),
    };
    let mut chosen: Vec<(String, Series)> = Vec::new();
    if request.channels.is_empty() {
        for (i, (_, unit)) in joint_units.iter().enumerate() {
            let series = joint(i);
            let moved = series.points.windows(2).any(|w| w[0].1 != w[1].1);
            if moved {
                chosen.push((format!("joints ({unit})"), series));
            }
        }
        for (i, name) in trace.sensor_names.iter().enumerate() {
            // The joint position sensors repeat the joints.
            let is_joint_sensor = name.strip_prefix('J').is_some_and(|n| n.parse::<usize>().is_ok());
            let series = sensor(i);
            if !is_joint_sensor && series.points.iter().any(|p| p.1 != 0.0) {
                chosen.push((sensor_unit(name, &joint_units), series));
            }
        }
    } else {
        for wanted in &request.channels {
            let upper = wanted.to_ascii_uppercase();
            if let Some(i) = trace.joint_names.iter().position(|n| n.eq_ignore_ascii_case(&upper)) {
                chosen.push((format!("joints ({})", joint_units[i].1), joint(i)));
            } else if let Some(i) = trace.sensor_names.iter().position(|n| n.eq_ignore_ascii_case(&upper)) {
                chosen.push((sensor_unit(&trace.sensor_names[i], &joint_units), sensor(i)));
            } else {
                return Err(format!(
                    "the trace has no channel '{wanted}'; it has the joints {} and the sensors {}",
                    trace.joint_names.join(" "),
                    trace.sensor_names.join(" ")
                ));
            }
        }
    }
    if chosen.is_empty() {
        return Err("nothing moved and no sensor read anything in that time: name channels to plot".to_string());
    }
    if chosen.iter().all(|(_, s)| s.points.is_empty()) {
        return Err(format!("the trace has no samples between {from} and {to} s"));
    }
    let mut panels: Vec<Panel> = Vec::new();
    for (unit, series) in chosen {
        match panels.iter_mut().find(|p| p.unit == unit) {
            Some(panel) => panel.series.push(series),
            None => panels.push(Panel { unit, series: vec![series] }),
        }
    }
    Ok(panels)
}

/// The colours of a panel's channels: Tableau's ten for up to ten, else hues spread evenly
/// round the colour wheel, so no two channels of a panel share a colour.
const TABLEAU: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Channel `i` of `n` on one panel.
fn series_color(i: usize, n: usize) -> RGBColor {
    if n <= TABLEAU.len() {
        return TABLEAU[i % TABLEAU.len()];
    }
    // Lightness alternates so that neighbouring hues differ in two ways.
    let hue = i as f64 / n as f64;
    let lightness = if i.is_multiple_of(2) { 0.38 } else { 0.52 };
    let (r, g, b) = HSLColor(hue, 0.75, lightness).rgb();
    RGBColor(r, g, b)
}

/// The pixels the legend takes at the right of each panel.
const LEGEND_WIDTH: u32 = 130;

/// Which of the marks at pixel positions `xs` (ascending) get a label `width` pixels wide:
/// each one that does not run into the label before it.
fn labelled(xs: &[i32], width: i32) -> Vec<bool> {
    let mut last_end = i32::MIN;
    xs.iter()
        .map(|&x| {
            let fits = x - width / 2 > last_end + 4;
            if fits {
                last_end = x + width / 2;
            }
            fits
        })
        .collect()
}

fn draw(trace: &TraceFile, panels: &[Panel], out: &Path, request: &PlotRequest) -> Result<(), String> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let width = request.width.clamp(400, 6000);
    let panel_height = 300;
    let height = 76 + panel_height * panels.len() as u32;
    let root = BitMapBackend::new(out, (width, height)).into_drawing_area();
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (title, body) = root.split_vertically(56);
    let program = trace.metadata.get("sources").map(|s| s.lines().collect::<Vec<_>>().join(", ")).unwrap_or_default();
    let heading = format!(
        "{program} on {}: {:.3} s, {} monitor trip{}{}",
        trace.metadata.get("robot").map_or("?", String::as_str),
        trace.end_ns as f64 * 1e-9,
        trace.trips.len(),
        if trace.trips.len() == 1 { "" } else { "s" },
        if trace.cut_short.is_some() { " (trace cut short)" } else { "" }
    );
    title.draw(&Text::new(heading, (20, 16), ("sans-serif", 22).into_font().color(&BLACK))).map_err(|e| fail(&e))?;
    let from = request.from.unwrap_or(0.0);
    let to = request.to.unwrap_or(trace.end_ns as f64 * 1e-9).max(from + 1e-3);
    // Statement marks: each top-level statement and each call, so the plot shows the
    // program's structure without a line per statement of a loop deep inside.
    let marks: Vec<(f64, u32)> = trace
        .program
        .iter()
        .filter(|p| (p.event == "statement_start" && p.depth == 0) || p.event == "call")
        .map(|p| (p.t_ns as f64 * 1e-9, p.line))
        .filter(|(t, _)| *t >= from && *t <= to)
        .collect();
    let mut trip_labels: Vec<(i32, String)> = Vec::new();
    let mut mark_labels: Vec<(i32, String)> = Vec::new();
    let areas = body.split_evenly((panels.len(), 1));
    for (n, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for point in panel.series.iter().flat_map(|s| &s.points) {
            low = low.min(point.1);
            high = high.max(point.1);
        }
        if !low.is_finite() {
            (low, high) = (0.0, 1.0);
        }
        let pad = ((high - low) * 0.08).max(1e-3);
        let (low, high) = (low - pad, high + pad);
        let mut chart = ChartBuilder::on(area)
            .margin_left(10)
            .margin_right(LEGEND_WIDTH + 20)
            .margin_top(8)
            .margin_bottom(4)
            .x_label_area_size(if n + 1 == panels.len() { 40 } else { 24 })
            .y_label_area_size(80)
            .build_cartesian_2d(from..to, low..high)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .y_desc(panel.unit.as_str())
            .x_desc(if n + 1 == panels.len() { "simulated time (s)" } else { "" })
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(|e| fail(&e))?;
        for &(t, line) in &marks {
            chart
                .draw_series(LineSeries::new([(t, low), (t, high)], RGBColor(150, 150, 190).stroke_width(1)))
                .map_err(|e| fail(&e))?;
            if n == 0 {
                mark_labels.push((chart.backend_coord(&(t, high)).0, line.to_string()));
            }
        }
        for (k, trip) in trace.trips.iter().enumerate() {
            let t = trip.t_ns as f64 * 1e-9;
            if t < from || t > to {
                continue;
            }
            chart.draw_series(LineSeries::new([(t, low), (t, high)], RED.stroke_width(2))).map_err(|e| fail(&e))?;
            if n == 0 {
                trip_labels.push((chart.backend_coord(&(t, high)).0, format!("trip {}: {}", k + 1, trip.sensor)));
            }
        }
        for (i, series) in panel.series.iter().enumerate() {
            let color = series_color(i, panel.series.len());
            chart
                .draw_series(LineSeries::new(series.points.iter().copied(), color.stroke_width(2)))
                .map_err(|e| fail(&e))?;
        }
        // The legend beside the plot, in the margin kept for it: a swatch and a name a line.
        let (x_pixels, y_pixels) = chart.plotting_area().get_pixel_range();
        let (x, top) = (x_pixels.end + 12, y_pixels.start + 4);
        for (i, series) in panel.series.iter().enumerate() {
            let color = series_color(i, panel.series.len());
            let y = top + 18 * i as i32;
            if y + 9 > y_pixels.end {
                break;
            }
            root.draw(&PathElement::new([(x, y + 8), (x + 18, y + 8)], color.stroke_width(3))).map_err(|e| fail(&e))?;
            let style = ("sans-serif", 15).into_font().color(&BLACK);
            root.draw(&Text::new(series.name.clone(), (x + 24, y), style)).map_err(|e| fail(&e))?;
        }
    }
    // The statements' source lines just above the first panel, where there is room.
    let xs: Vec<i32> = mark_labels.iter().map(|(x, _)| *x).collect();
    for ((x, label), fits) in mark_labels.iter().zip(labelled(&xs, 22)) {
        if fits {
            let style = ("sans-serif", 12).into_font().color(&RGBColor(110, 110, 160));
            root.draw(&Text::new(label.clone(), (*x - 4 * label.len() as i32, 50), style)).map_err(|e| fail(&e))?;
        }
    }
    // The trips' labels above the first panel, each over its line (staggered when close).
    let mut last_end = i32::MIN;
    for (x, label) in trip_labels {
        let width = 8 * label.len() as i32;
        let x = (x - width / 2).max(last_end + 6).max(4);
        root.draw(&Text::new(label, (x, 34), ("sans-serif", 14).into_font().color(&RED))).map_err(|e| fail(&e))?;
        last_end = x + width;
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{labelled, series_color};

    #[test]
    fn no_two_channels_of_a_panel_share_a_colour() {
        for n in [1, 9, 10, 11, 14, 20, 30] {
            let colors: Vec<(u8, u8, u8)> = (0..n).map(|i| series_color(i, n)).map(|c| (c.0, c.1, c.2)).collect();
            for (i, a) in colors.iter().enumerate() {
                for b in &colors[i + 1..] {
                    assert_ne!(a, b, "{n} channels: {colors:?}");
                }
            }
        }
    }

    #[test]
    fn mark_labels_never_overlap() {
        assert_eq!(labelled(&[10, 20, 40, 41, 100], 20), [true, false, true, false, true]);
        assert_eq!(labelled(&[], 20), Vec::<bool>::new());
    }
}
