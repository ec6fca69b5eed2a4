//! `simulate --plot FIG.svg`: a figure like the paper's Figure 1, drawn with
//! plotters: regions coloured by their first label, region names, the start
//! (circle) and the soft targets (×) of each agent, the initial plans dashed,
//! the trajectories solid, and numbered marks where a human changed input.

use missionc_compiler::mitl::Form;
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_runtime::sim::{EventKind, Trace};
use plotters::prelude::*;

/// Fill colours by label, in declaration order (the case study's a … f are
/// red, yellow, green, green, blue, blue).
const PALETTE: [RGBColor; 8] = [
    RGBColor(231, 76, 60),
    RGBColor(241, 196, 15),
    RGBColor(46, 204, 113),
    RGBColor(39, 174, 96),
    RGBColor(52, 152, 219),
    RGBColor(41, 128, 185),
    RGBColor(155, 89, 182),
    RGBColor(230, 126, 34),
];

/// One line colour per agent (the paper: orange, magenta).
const AGENTS: [RGBColor; 4] = [
    RGBColor(230, 126, 34),
    RGBColor(200, 0, 200),
    RGBColor(0, 150, 136),
    RGBColor(63, 81, 181),
];

fn centre(m: &CheckedMission, r: RegionId) -> (f64, f64) {
    let reg = &m.regions[r.0 as usize];
    (
        (reg.min[0] + reg.max[0]) / 2.0,
        (reg.min[1] + reg.max[1]) / 2.0,
    )
}

/// Renders the figure as SVG text. Missions of fewer than two dimensions
/// cannot be drawn; higher ones are drawn on axes 0 and 1.
pub fn svg(m: &CheckedMission, trace: &Trace) -> Result<String, String> {
    if m.dimension < 2 || m.regions.is_empty() {
        return Err("plots need regions of at least two dimensions".into());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for r in &m.regions {
        x0 = x0.min(r.min[0]);
        x1 = x1.max(r.max[0]);
        y0 = y0.min(r.min[1]);
        y1 = y1.max(r.max[1]);
    }
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let title = trace.mission.clone().unwrap_or_else(|| "mission".into());
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(20)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .draw()
            .map_err(|e| e.to_string())?;
        for r in &m.regions {
            let fill = r.labels.first().map_or(RGBColor(236, 240, 241), |l| {
                PALETTE[l.0 as usize % PALETTE.len()]
            });
            let rect = [(r.min[0], r.min[1]), (r.max[0], r.max[1])];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    rect,
                    fill.mix(0.45).filled(),
                )))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(std::iter::once(Rectangle::new(rect, BLACK.stroke_width(1))))
                .map_err(|e| e.to_string())?;
            let c = ((r.min[0] + r.max[0]) / 2.0, (r.min[1] + r.max[1]) / 2.0);
            chart
                .draw_series(std::iter::once(Text::new(
                    r.name.clone(),
                    c,
                    ("sans-serif", 13),
                )))
                .map_err(|e| e.to_string())?;
        }
        for (i, (agent, tr)) in m.agents.iter().zip(&trace.agents).enumerate() {
            let colour = AGENTS[i % AGENTS.len()];
            // Initial plan, dashed through region centres.
            let plan: Vec<(f64, f64)> = tr.initial_regions.iter().map(|&r| centre(m, r)).collect();
            chart
                .draw_series(DashedLineSeries::new(plan, 8, 6, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(format!("{} initial plan", agent.name));
            // Trajectory, solid.
            let traj: Vec<(f64, f64)> = tr.samples.iter().map(|s| (s.x[0], s.x[1])).collect();
            chart
                .draw_series(LineSeries::new(traj, colour.stroke_width(3)))
                .map_err(|e| e.to_string())?
                .label(format!("{} trajectory", agent.name));
            // Start and soft targets.
            let s = centre(m, agent.start);
            chart
                .draw_series(std::iter::once(Circle::new(s, 7, colour.filled())))
                .map_err(|e| e.to_string())?;
            for sub in &agent.soft.subformulas {
                if let Form::Eventually(b) | Form::Until(_, b) = &sub.form {
                    for (ri, _) in m.regions.iter().enumerate() {
                        let r = RegionId(ri as u32);
                        if b.eval(&|p| m.holds(p, r)) {
                            chart
                                .draw_series(std::iter::once(Cross::new(
                                    centre(m, r),
                                    8,
                                    colour.stroke_width(3),
                                )))
                                .map_err(|e| e.to_string())?;
                        }
                    }
                }
            }
            // Numbered human inputs, at the sample nearest in time.
            let mut n = 0;
            for e in tr.events.iter().filter(|e| e.kind == EventKind::HumanInput) {
                let Some(sample) = tr
                    .samples
                    .iter()
                    .min_by(|a, b| (a.t - e.t).abs().total_cmp(&(b.t - e.t).abs()))
                else {
                    continue;
                };
                n += 1;
                let p = (sample.x[0], sample.x[1]);
                chart
                    .draw_series(std::iter::once(Circle::new(p, 4, BLACK.filled())))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        n.to_string(),
                        p,
                        ("sans-serif", 12),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
