//! Plots of a run mirroring the paper's Fig. 4: (a) contact error, end-effector and target
//! velocities along n, and the contact force; (b) joint torques; (c) base force and moment; plus
//! the free-space approach. SVG and PNG, drawn with plotters' pure-Rust backends and a bundled
//! font (no system fonts needed).

use std::path::{Path, PathBuf};
use std::sync::Once;

use deorbit_sim::{Column, Trace, column};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::decimate::PlotStream;
use crate::files::{OutputError, temp_path};

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// One sub-chart: a title, a y label and the series (label, values).
struct Panel<'a> {
    title: String,
    y_label: &'a str,
    series: Vec<(String, Vec<f64>)>,
}

/// Draws `panels` one above the other under `title`, over the times `t`.
fn draw_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    t: &[f64],
    panels: &[Panel<'_>],
    x_label: &str,
) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let area = area
        .titled(title, ("sans-serif", 26))
        .map_err(|e| e.to_string())?;
    let parts = area.split_evenly((panels.len(), 1));
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    for (panel, part) in panels.iter().zip(parts.iter()) {
        draw_panel(part, panel, t, (t0, t1), x_label)?;
    }
    area.present().map_err(|e| e.to_string())
}

/// The series a panel draws: those that are not identically zero when others are not (planar
/// runs have no out-of-plane force or moment).
fn drawn_series<'p>(panel: &'p Panel<'_>) -> Vec<&'p (String, Vec<f64>)> {
    let nonzero: Vec<&(String, Vec<f64>)> = panel
        .series
        .iter()
        .filter(|(_, v)| v.iter().any(|x| *x != 0.0))
        .collect();
    if nonzero.is_empty() {
        panel.series.iter().collect()
    } else {
        nonzero
    }
}

/// The y range of `series`: their finite values' range, padded by 8% (or 10% of the value
/// for a constant), or (-1, 1) when nothing is finite.
fn y_range(series: &[&(String, Vec<f64>)]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, v) in series {
        for &x in v.iter().filter(|x| x.is_finite()) {
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        lo.abs().max(1e-12) * 0.1
    };
    (lo - pad, hi + pad)
}

/// Draws one panel into `part` over the time range `(t0, t1)`.
fn draw_panel<DB: DrawingBackend>(
    part: &DrawingArea<DB, Shift>,
    panel: &Panel<'_>,
    t: &[f64],
    (t0, t1): (f64, f64),
    x_label: &str,
) -> Result<(), String> {
    let series = drawn_series(panel);
    let (lo, hi) = y_range(&series);
    let zero = 1e-9 * lo.abs().max(hi.abs());
    let mut chart = ChartBuilder::on(part)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(8)
        .margin_right(24)
        .x_label_area_size(32)
        .y_label_area_size(78)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label)
        .y_label_formatter(&|v| {
            if v.abs() <= zero {
                "0".to_string()
            } else if v.abs() < 1e-2 {
                format!("{v:.1e}")
            } else {
                format!("{v:.3}")
            }
        })
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (label, v)) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                t.iter().zip(v).map(|(&a, &b)| (a, b)),
                color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Draws one figure to `<stem>.svg` and `<stem>.png` in `dir` (atomically).
fn figure(
    dir: &Path,
    stem: &str,
    title: &str,
    t: &[f64],
    panels: &[Panel<'_>],
    size: (u32, u32),
) -> Result<Vec<PathBuf>, OutputError> {
    both_dyn(
        dir,
        stem,
        size,
        &|a| draw_panels(a, title, t, panels, "t (s)"),
        &|a| draw_panels(a, title, t, panels, "t (s)"),
    )
}

/// Buckets of a decimated window at most (`StreamDecimator`): more than any figure's width, so
/// a window of fewer evenly spaced rows than this is drawn from every row, and a longer one from
/// at least half as many buckets.
pub const DECIMATION_BUCKETS: usize = 4000;

fn col(trace: &Trace, name: &str) -> Result<Vec<f64>, OutputError> {
    let c = trace.column(name).ok_or_else(|| OutputError::Trace {
        path: "trace".into(),
        message: format!("missing column '{name}': cannot plot it"),
    })?;
    if !c.is_empty() && !c.iter().any(|v| v.is_finite()) {
        return Err(OutputError::Trace {
            path: "trace".into(),
            message: format!("column '{name}' has no finite value: nothing to plot"),
        });
    }
    Ok(c)
}

/// Draws the run's figures from a trace held in memory (decimated as a stream is), the contact
/// window from a second before `onset` (the first row in contact when not given).
pub fn plot_run(
    dir: &Path,
    trace: &Trace,
    onset: Option<f64>,
) -> Result<Vec<PathBuf>, OutputError> {
    col(trace, column::T.name)?;
    let mut stream = PlotStream::new(&trace.columns, DECIMATION_BUCKETS);
    for i in 0..trace.rows() {
        stream.push(trace.row(i));
    }
    plot_stream(dir, stream, onset)
}

/// Draws the run's figures from the windows fed while its trace was written (or read).
pub fn plot_stream(
    dir: &Path,
    stream: PlotStream,
    onset: Option<f64>,
) -> Result<Vec<PathBuf>, OutputError> {
    let (windows, onset) = stream.finish(onset);
    plot_windows(dir, windows, onset)
}

/// Draws the run's figures from a trace file, streaming it once through the decimators (the
/// contact window from a second before the first row in contact): memory is bounded whatever
/// the file's length.
pub fn plot_run_file(dir: &Path, path: &Path) -> Result<Vec<PathBuf>, OutputError> {
    let mut stream: Option<PlotStream> = None;
    crate::tracefile::stream_trace_csv(path, |cols, row| {
        stream
            .get_or_insert_with(|| PlotStream::new(cols, DECIMATION_BUCKETS))
            .push(row);
    })?;
    let Some(stream) = stream else {
        return Err(OutputError::Trace {
            path: path.display().to_string(),
            message: "no rows to plot".into(),
        });
    };
    plot_stream(dir, stream, None).map_err(|e| match e {
        OutputError::Trace { message, .. } => OutputError::Trace {
            path: path.display().to_string(),
            message,
        },
        other => other,
    })
}

/// Draws Fig. 4 (a)-(c) from the contact window's rows, the approach figure from the approach
/// window's and the whole run's actuation (and, in orbit, the orbit) from the whole run's.
fn plot_windows(
    dir: &Path,
    [contact, approach_rows, whole]: [Trace; 3],
    onset: Option<f64>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = contact_figures(dir, &contact)?;
    files.extend(approach_figure(dir, &approach_rows)?);
    let wt = col(&whole, column::T.name)?;
    let title = match onset {
        Some(t) => format!("Actuation over the whole run (contact at t = {t:.2} s)"),
        None => "Actuation over the whole run (no contact)".to_string(),
    };
    files.extend(figure(
        dir,
        "actuation",
        &title,
        &wt,
        &actuation_panels(&whole)?,
        (900, 1000),
    )?);
    if whole
        .columns
        .iter()
        .any(|c| c == column::ORBIT_PERIGEE_ALTITUDE.name)
    {
        files.extend(orbit_figure(dir, &whole, &wt)?);
    }
    if contact
        .columns
        .iter()
        .any(|c| c == column::FRICTION_T1.name)
    {
        files.extend(friction_figure(dir, &contact)?);
    }
    Ok(files)
}

/// With friction, over the contact window: the friction force on the target along both tangent
/// axes against what the friction can give (`+-mu F_n`), the slip velocity, the stick state.
fn friction_figure(dir: &Path, contact: &Trace) -> Result<Vec<PathBuf>, OutputError> {
    let t = col(contact, column::T.name)?;
    let pick = |name: &str| col(contact, name);
    let limit = pick(column::FRICTION_LIMIT.name)?;
    let below: Vec<f64> = limit.iter().map(|v| -v).collect();
    let panels = [
        Panel {
            title: "friction force on the target against mu F_n (mu_s stuck, mu_k slipping)".into(),
            y_label: "force (N)",
            series: vec![
                ("f_t along t1".into(), pick(column::FRICTION_T1.name)?),
                ("f_t along t2".into(), pick(column::FRICTION_T2.name)?),
                ("+mu F_n".into(), limit),
                ("-mu F_n".into(), below),
            ],
        },
        Panel {
            title: "the pad's slip velocity over the face".into(),
            y_label: "v_s (m/s)",
            series: vec![
                ("along t1".into(), pick(column::SLIP_VELOCITY_T1.name)?),
                ("along t2".into(), pick(column::SLIP_VELOCITY_T2.name)?),
            ],
        },
        Panel {
            title: "stuck (1) or slipping / out of contact (0)".into(),
            y_label: "stuck",
            series: vec![("stuck".into(), pick(column::STUCK.name)?)],
        },
    ];
    figure(
        dir,
        "friction",
        "Friction at the pad (contact window)",
        &t,
        &panels,
        (900, 900),
    )
}

/// Fig. 4 (a)-(c) from the contact window's rows.
fn contact_figures(dir: &Path, contact: &Trace) -> Result<Vec<PathBuf>, OutputError> {
    let t = col(contact, column::T.name)?;
    let pick = |name: &str| col(contact, name);
    let mut files = Vec::new();
    let a = [
        Panel {
            title: "position error along n".into(),
            y_label: "e (m)",
            series: vec![("e".into(), pick(column::CONTACT_ERROR.name)?)],
        },
        Panel {
            title: "velocities along n".into(),
            y_label: "v (m/s)",
            series: vec![
                (
                    "chaser end-effector".into(),
                    pick(column::EE_VELOCITY_N.name)?,
                ),
                ("target".into(), pick(column::TARGET_VELOCITY_N.name)?),
            ],
        },
        Panel {
            title: "contact force".into(),
            y_label: "F_ext (N)",
            series: vec![
                ("F_ext".into(), pick(column::F_EXT.name)?),
                ("F_des".into(), pick(column::F_DES.name)?),
            ],
        },
    ];
    files.extend(figure(
        dir,
        "fig4a_contact",
        "Fig. 4(a): contact error, velocities and force",
        &t,
        &a,
        (900, 900),
    )?);
    let [tau_panel, force_panel, moment_panel] = actuation_panels(contact)?;
    files.extend(figure(
        dir,
        "fig4b_joint_torques",
        "Fig. 4(b): joint torques",
        &t,
        &[tau_panel],
        (900, 450),
    )?);
    files.extend(figure(
        dir,
        "fig4c_base_wrench",
        "Fig. 4(c): force and moment on the chaser base",
        &t,
        &[force_panel, moment_panel],
        (900, 700),
    )?);
    Ok(files)
}

/// The free-space approach figure from the approach window's rows (none for a single row).
fn approach_figure(dir: &Path, rows: &Trace) -> Result<Vec<PathBuf>, OutputError> {
    let ft = col(rows, column::T.name)?;
    let fpick = |name: &str| col(rows, name);
    let approach = [
        Panel {
            title: "end-effector and target positions".into(),
            y_label: "position (m)",
            series: vec![
                ("EE x".into(), fpick(column::EE_X.name)?),
                ("EE y".into(), fpick(column::EE_Y.name)?),
                ("target x".into(), fpick(column::TARGET_X.name)?),
                ("target y".into(), fpick(column::TARGET_Y.name)?),
            ],
        },
        Panel {
            title: "free-space tracking error |e|".into(),
            y_label: "|e| (m)",
            series: vec![("|e|".into(), fpick(column::TRACKING_ERROR.name)?)],
        },
        Panel {
            title: "contact error (negative: gap)".into(),
            y_label: "e (m)",
            series: vec![("e".into(), fpick(column::CONTACT_ERROR.name)?)],
        },
    ];
    if ft.len() <= 1 {
        return Ok(Vec::new());
    }
    figure(
        dir,
        "approach",
        "Free-space approach",
        &ft,
        &approach,
        (900, 900),
    )
}

/// The target's perigee, apogee and mean altitude over the whole run's rows (times `wt`).
fn orbit_figure(dir: &Path, whole: &Trace, wt: &[f64]) -> Result<Vec<PathBuf>, OutputError> {
    let km = |name: &str| -> Result<Vec<f64>, OutputError> {
        Ok(col(whole, name)?.iter().map(|v| v / 1e3).collect())
    };
    let radius = deorbit_orbit::Earth::WGS84.radius / 1e3;
    let mean_altitude: Vec<f64> = km(column::ORBIT_SEMI_MAJOR_AXIS.name)?
        .iter()
        .map(|a| a - radius)
        .collect();
    let orbit = [Panel {
        title: "the target's osculating orbit".into(),
        y_label: "altitude (km)",
        series: vec![
            ("apogee".into(), km(column::ORBIT_APOGEE_ALTITUDE.name)?),
            ("a - R".into(), mean_altitude),
            ("perigee".into(), km(column::ORBIT_PERIGEE_ALTITUDE.name)?),
        ],
    }];
    figure(
        dir,
        "orbit",
        "Perigee and apogee altitude of the target",
        wt,
        &orbit,
        (900, 500),
    )
}

/// Joint torques, base force and base moment from a trace's rows.
fn actuation_panels(rows: &Trace) -> Result<[Panel<'_>; 3], OutputError> {
    let pick = |name: &str| col(rows, name);
    let axes = |cols: [Column; 3], label: &str| -> Result<Vec<(String, Vec<f64>)>, OutputError> {
        ["x", "y", "z"]
            .iter()
            .zip(cols)
            .map(|(a, c)| Ok((format!("{label}_{a}"), pick(c.name)?)))
            .collect()
    };
    let taus: Vec<(String, Vec<f64>)> = rows
        .columns
        .iter()
        .filter_map(|c| Some((column::tau_joint(c)?, c)))
        .map(|(j, c)| Ok((format!("joint {j}"), pick(c)?)))
        .collect::<Result<_, OutputError>>()?;
    Ok([
        Panel {
            title: "joint torques".into(),
            y_label: "tau (N m)",
            series: taus,
        },
        Panel {
            title: "base force (thrusters)".into(),
            y_label: "F_s (N)",
            series: axes(
                [
                    column::BASE_FORCE_X,
                    column::BASE_FORCE_Y,
                    column::BASE_FORCE_Z,
                ],
                "F",
            )?,
        },
        Panel {
            title: "base moment (reaction wheels)".into(),
            y_label: "n_s (N m)",
            series: axes(
                [
                    column::BASE_TORQUE_X,
                    column::BASE_TORQUE_Y,
                    column::BASE_TORQUE_Z,
                ],
                "n",
            )?,
        },
    ])
}

/// Draws the approach plan: each component's value and rate against time (`plan.svg`, `plan.png`).
pub fn plot_plan(
    dir: &Path,
    t: &[f64],
    labels: &[&str],
    values: &[Vec<f64>],
    rates: &[Vec<f64>],
) -> Result<Vec<PathBuf>, OutputError> {
    let panels = [
        Panel {
            title: "relative pose of the end-effector to the contact pose (in {n})".into(),
            y_label: "x_d,f (m, rad)",
            series: labels
                .iter()
                .zip(values)
                .map(|(l, v)| (l.to_string(), v.clone()))
                .collect(),
        },
        Panel {
            title: "rates".into(),
            y_label: "x_d,f dot (m/s, rad/s)",
            series: labels
                .iter()
                .zip(rates)
                .map(|(l, v)| (l.to_string(), v.clone()))
                .collect(),
        },
    ];
    figure(
        dir,
        "plan",
        "Approach trajectory s(t), eq. (28)",
        t,
        &panels,
        (900, 700),
    )
}

/// A point of the envelope map: contact damping ratio, impact velocity over v_d, and the smallest
/// contact error after the first maximum over e_ss (negative: contact lost).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// zeta_c.
    pub zeta_c: f64,
    /// v0 / v_d.
    pub velocity_ratio: f64,
    /// min e / e_ss.
    pub min_error_ratio: f64,
}

fn map_color(r: f64) -> RGBColor {
    if r.is_nan() || r <= 0.0 {
        return RGBColor(214, 39, 40);
    }
    // 0 -> orange, 1 (min e = e_ss) -> blue.
    let x = r.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * x) as u8;
    RGBColor(lerp(255.0, 8.0), lerp(160.0, 48.0), lerp(40.0, 160.0))
}

fn draw_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    points: &[MapPoint],
    boundary: &[(f64, f64)],
) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Contact retention: simulated min e / e_ss over (zeta_c, v0 / v_d)",
            ("sans-serif", 22),
        )
        .margin(12)
        .margin_right(30)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0f64..1.0f64, (0.05f64..60.0f64).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("zeta_c")
        .y_desc("v0 / v_d")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(points.iter().map(|p| {
            Circle::new(
                (p.zeta_c, p.velocity_ratio),
                3,
                map_color(p.min_error_ratio).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    let edge = RGBColor(0, 0, 0);
    chart
        .draw_series(LineSeries::new(
            boundary.iter().copied(),
            edge.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label("analytic envelope v_max / v_d")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], edge.stroke_width(2)));
    let lost = RGBColor(214, 39, 40);
    chart
        .draw_series(std::iter::once(Circle::new((2.0, 1.0), 3, lost.filled())))
        .map_err(|e| e.to_string())?
        .label("contact lost (min e <= 0)")
        .legend(move |(x, y)| Circle::new((x + 9, y), 4, lost.filled()));
    let kept = map_color(1.0);
    chart
        .draw_series(std::iter::once(Circle::new((2.0, 1.0), 3, kept.filled())))
        .map_err(|e| e.to_string())?
        .label("kept: orange (min e -> 0) to blue (min e = e_ss)")
        .legend(move |(x, y)| Circle::new((x + 9, y), 4, kept.filled()));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(|e| e.to_string())?;
    area.present().map_err(|e| e.to_string())
}

fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    values: &[f64],
) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let (mut lo, mut hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if finite.is_empty() {
        // Nothing to count (a sweep shard without on-design cases): an empty chart on [0, 1],
        // not one on an infinite range (plotters would never finish its ticks).
        (lo, hi) = (0.0, 1.0);
    } else if hi <= lo {
        lo -= 0.5e-3;
        hi += 0.5e-3;
    }
    let bins = 40usize;
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in &finite {
        let k = (((v - lo) / w) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .margin_right(30)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("cases")
        .x_label_formatter(&|v| format!("{v:.5}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x0 = lo + k as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w, c as f64)], COLORS[0].filled())
        }))
        .map_err(|e| e.to_string())?;
    area.present().map_err(|e| e.to_string())
}

/// The envelope map (`envelope_map.svg/png`): simulated cases over (zeta_c, v0/v_d) coloured by
/// min e / e_ss, with the analytic boundary `v_max / v_d` drawn over them.
pub fn plot_envelope_map(
    dir: &Path,
    points: &[MapPoint],
    boundary: &[(f64, f64)],
) -> Result<Vec<PathBuf>, OutputError> {
    struct Map<'a>(&'a [MapPoint], &'a [(f64, f64)]);
    impl Map<'_> {
        fn draw<DB: DrawingBackend>(&self, a: &DrawingArea<DB, Shift>) -> Result<(), String> {
            draw_map(a, self.0, self.1)
        }
    }
    let m = Map(points, boundary);
    both_dyn(dir, "envelope_map", (1000, 750), &|a| m.draw(a), &|a| {
        m.draw(a)
    })
}

/// A histogram (`<stem>.svg/png`).
pub fn plot_histogram(
    dir: &Path,
    stem: &str,
    title: &str,
    x_label: &str,
    values: &[f64],
) -> Result<Vec<PathBuf>, OutputError> {
    both_dyn(
        dir,
        stem,
        (900, 500),
        &|a| draw_histogram(a, title, x_label, values),
        &|a| draw_histogram(a, title, x_label, values),
    )
}

type SvgDraw<'x> = dyn Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String> + Sync + 'x;
type PngDraw<'x> = dyn Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String> + Sync + 'x;

/// Draws one figure as `stem.svg` and `stem.png` in `dir`, the two at once (each on a core of
/// its own where there are two), each through a temporary name renamed into place.
fn both_dyn(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    svg: &SvgDraw<'_>,
    png: &PngDraw<'_>,
) -> Result<Vec<PathBuf>, OutputError> {
    register_font();
    let draw = |ext: &str| {
        let path = dir.join(format!("{stem}.{ext}"));
        let tmp = temp_path(&path).with_extension(format!("tmp.{ext}"));
        let res = if ext == "svg" {
            svg(&SVGBackend::new(&tmp, size).into_drawing_area())
        } else {
            png(&BitMapBackend::new(&tmp, size).into_drawing_area())
        };
        let fail = |message: String| OutputError::Plot {
            path: path.display().to_string(),
            message,
        };
        if let Err(e) = res {
            let _ = std::fs::remove_file(&tmp);
            return Err(fail(e));
        }
        std::fs::rename(&tmp, &path).map_err(|e| fail(e.to_string()))?;
        Ok(path)
    };
    let (svg_path, png_path) = rayon::join(|| draw("svg"), || draw("png"));
    Ok(vec![svg_path?, png_path?])
}

/// Contact-retention rate against a disturbance (`<stem>.svg/png`): one line per series.
pub fn plot_retention(
    dir: &Path,
    stem: &str,
    title: &str,
    x_label: &str,
    x: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<Vec<PathBuf>, OutputError> {
    let panels = [Panel {
        title: "contact-retention rate".into(),
        y_label: "fraction of cases keeping contact",
        series: series.to_vec(),
    }];
    both_dyn(
        dir,
        stem,
        (900, 500),
        &|a| draw_panels(a, title, x, &panels, x_label),
        &|a| draw_panels(a, title, x, &panels, x_label),
    )
}

/// One panel of a class map: its title and each cell's class (`classes[row][column]`, an index
/// into the map's legend).
pub type ClassPanel = (String, Vec<Vec<usize>>);

/// A map of outcome classes over a grid (columns `x`, rows `y`), one panel per third parameter
/// side by side, each cell coloured by its class; `legend` names the classes in order (at most
/// four, coloured green, orange, red, grey). The friction campaign's map.
pub fn plot_class_map(
    dir: &Path,
    stem: &str,
    title: &str,
    (x_label, x): (&str, &[f64]),
    (y_label, y): (&str, &[f64]),
    panels: &[ClassPanel],
    legend: &[&str],
) -> Result<Vec<PathBuf>, OutputError> {
    let width = 60 + 380 * panels.len().max(1) as u32;
    both_dyn(
        dir,
        stem,
        (width, 520),
        &|a| draw_class_map(a, title, (x_label, x), (y_label, y), panels, legend),
        &|a| draw_class_map(a, title, (x_label, x), (y_label, y), panels, legend),
    )
}

const CLASS_COLOURS: [RGBColor; 4] = [
    RGBColor(44, 160, 44),
    RGBColor(255, 160, 40),
    RGBColor(214, 39, 40),
    RGBColor(150, 150, 150),
];

fn draw_class_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    (x_label, x): (&str, &[f64]),
    (y_label, y): (&str, &[f64]),
    panels: &[ClassPanel],
    legend: &[&str],
) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let area = area
        .titled(title, ("sans-serif", 22))
        .map_err(|e| e.to_string())?;
    let (body, key) = area.split_vertically(area.dim_in_pixel().1.saturating_sub(40));
    let parts = body.split_evenly((1, panels.len().max(1)));
    let label = |v: &[f64], i: f64| {
        let k = i.floor();
        if (i - k - 0.5).abs() < 1e-9 && k >= 0.0 && (k as usize) < v.len() {
            format!("{}", v[k as usize])
        } else {
            String::new()
        }
    };
    for (part, (name, classes)) in parts.iter().zip(panels) {
        let mut chart = ChartBuilder::on(part)
            .caption(name, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..x.len() as f64, 0.0..y.len() as f64)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(2 * x.len() + 1)
            .y_labels(2 * y.len() + 1)
            .x_label_formatter(&|v| label(x, *v))
            .y_label_formatter(&|v| label(y, *v))
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        for (r, row) in classes.iter().enumerate() {
            for (c, &class) in row.iter().enumerate() {
                let colour = CLASS_COLOURS[class.min(3)];
                let (x0, y0) = (c as f64, r as f64);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0 + 0.03, y0 + 0.03), (x0 + 0.97, y0 + 0.97)],
                        colour.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    let cells = key.split_evenly((1, legend.len().max(1)));
    for ((cell, name), colour) in cells.iter().zip(legend).zip(CLASS_COLOURS) {
        cell.draw(&Rectangle::new([(20, 12), (36, 28)], colour.filled()))
            .map_err(|e| e.to_string())?;
        cell.draw(&Text::new(
            name.to_string(),
            (44, 13),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(|e| e.to_string())?;
    }
    area.present().map_err(|e| e.to_string())
}

/// One panel of a scatter figure: its x-axis label and its series (a name and `(x, y)` points).
pub type ScatterPanel = (String, Vec<(String, Vec<(f64, f64)>)>);

/// Points against a zero line, one panel per entry side by side (wrapped three to a row), each
/// series in its own colour: the robust design's margins against each uncertain quantity.
pub fn plot_scatter(
    dir: &Path,
    stem: &str,
    title: &str,
    y_label: &str,
    panels: &[ScatterPanel],
) -> Result<Vec<PathBuf>, OutputError> {
    let columns = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(3).max(1);
    let size = (60 + 420 * columns as u32, 80 + 360 * rows as u32);
    both_dyn(
        dir,
        stem,
        size,
        &|a| draw_scatter(a, title, y_label, panels, (rows, columns)),
        &|a| draw_scatter(a, title, y_label, panels, (rows, columns)),
    )
}

/// The x-range of a scatter panel's finite points, padded 3% (a single value: half its size
/// either way).
fn x_range(series: &[(String, Vec<(f64, f64)>)]) -> (f64, f64) {
    let (x0, x1) = series
        .iter()
        .flat_map(|s| s.1.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
    if x0 < x1 {
        let w = 0.03 * (x1 - x0);
        (x0 - w, x1 + w)
    } else if x0.is_finite() {
        let w = 0.5 * x0.abs().max(1e-12);
        (x0 - w, x0 + w)
    } else {
        (0.0, 1.0)
    }
}

fn draw_scatter<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    panels: &[ScatterPanel],
    grid: (usize, usize),
) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let area = area
        .titled(title, ("sans-serif", 22))
        .map_err(|e| e.to_string())?;
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all = || {
        panels
            .iter()
            .flat_map(|p| p.1.iter().flat_map(|s| s.1.iter()))
    };
    let (y0, y1) = all()
        .filter(finite)
        .fold((0.0_f64, 0.0_f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let pad = 0.05 * (y1 - y0).max(1e-3);
    for (part, (x_label, series)) in area.split_evenly(grid).iter().zip(panels) {
        let (x0, x1) = x_range(series);
        let mut chart = ChartBuilder::on(part)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label.as_str())
            .y_desc(y_label)
            .x_labels(5)
            .x_label_formatter(&|v| format!("{v:.3e}"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(
                [(x0, 0.0), (x1, 0.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        for (i, (name, points)) in series.iter().enumerate() {
            let colour = COLORS[i % COLORS.len()];
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(finite)
                        .map(|&(x, y)| Circle::new((x, y), 2, colour.mix(0.6).filled())),
                )
                .map_err(|e| e.to_string())?
                .label(name.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    area.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sweep shard with no on-design case has nothing to put in its histogram: the figure is
    /// drawn empty (an infinite range must not make the axis loop for ever).
    #[test]
    fn an_empty_histogram_is_drawn() {
        let dir = std::env::temp_dir().join(format!("deorbit_hist_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = plot_histogram(&dir, "h", "empty", "x", &[]).unwrap();
        assert_eq!(files.len(), 2);
        let one = plot_histogram(&dir, "h1", "one value", "x", &[0.5, f64::NAN]).unwrap();
        assert_eq!(one.len(), 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
