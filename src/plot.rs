//! `simulate --plot FIG.svg`: the paper's Figure 1, drawn with plotters in
//! two panels: (a) the workspace with the initial plans, (b) the
//! trajectories. Regions are coloured by their role (forbidden by a hard
//! part, avoided by a soft one, an agent's target, other); each agent's start
//! is a circle and its targets are stars, offset so that neither hides the
//! other; along the trajectories of agents with a human, a numbered mark
//! sits at each of the human's chances to act (every `human_period`). A
//! legend names the agents, the roles and the marks.

use missionc_compiler::mitl::Form;
use missionc_compiler::model::{Agent, CheckedMission, RegionId};
use missionc_runtime::sim::{AgentTrace, Trace};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One line colour per agent (the paper: orange, magenta).
const AGENTS: [RGBColor; 4] = [
    RGBColor(230, 126, 34),
    RGBColor(200, 0, 200),
    RGBColor(0, 150, 136),
    RGBColor(63, 81, 181),
];

/// Target fills per agent (the paper: green for agent 1, blue for agent 2).
const TARGETS: [RGBColor; 4] = [
    RGBColor(46, 204, 113),
    RGBColor(52, 152, 219),
    RGBColor(26, 188, 156),
    RGBColor(155, 89, 182),
];

const FORBIDDEN: RGBColor = RGBColor(231, 76, 60);
const AVOIDED: RGBColor = RGBColor(243, 176, 35);
const OTHER: RGBColor = RGBColor(214, 219, 223);

/// What a region is for the mission's agents, in order of precedence.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    Forbidden,
    Avoided,
    Target(usize),
    Other,
}

/// Whether some `G β` of the part rules the region out.
fn ruled_out(
    m: &CheckedMission,
    subs: &[missionc_compiler::mitl::Subformula],
    r: RegionId,
) -> bool {
    subs.iter()
        .any(|s| matches!(&s.form, Form::Always(b) if !b.eval(&|p| m.holds(p, r))))
}

/// Whether the region is one the agent must reach (`F β`, `… U β`).
fn target_of(m: &CheckedMission, a: &Agent, r: RegionId) -> bool {
    a.soft
        .subformulas
        .iter()
        .chain(&a.hard.subformulas)
        .any(|s| match &s.form {
            Form::Eventually(b) | Form::Until(_, b) => b.eval(&|p| m.holds(p, r)),
            _ => false,
        })
}

pub(crate) fn role(m: &CheckedMission, r: RegionId) -> Role {
    if m.agents
        .iter()
        .any(|a| ruled_out(m, &a.hard.subformulas, r))
    {
        Role::Forbidden
    } else if m
        .agents
        .iter()
        .any(|a| ruled_out(m, &a.soft.subformulas, r))
    {
        Role::Avoided
    } else if let Some(i) = m.agents.iter().position(|a| target_of(m, a, r)) {
        Role::Target(i)
    } else {
        Role::Other
    }
}

fn centre(m: &CheckedMission, r: RegionId) -> (f64, f64) {
    let reg = &m.regions.get(r.0 as usize);
    (
        (reg.min[0] + reg.max[0]) / 2.0,
        (reg.min[1] + reg.max[1]) / 2.0,
    )
}

/// A point of a region's box, `(fx, fy)` of the way from its centre to its
/// upper corner (negative: towards the lower one).
fn offset(m: &CheckedMission, r: RegionId, (fx, fy): (f64, f64)) -> (f64, f64) {
    let reg = &m.regions.get(r.0 as usize);
    let (cx, cy) = centre(m, r);
    (
        cx + fx * (reg.max[0] - reg.min[0]) / 2.0,
        cy + fy * (reg.max[1] - reg.min[1]) / 2.0,
    )
}

/// A five-pointed star of outer radius `r` pixels, as offsets.
fn star(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let a = std::f64::consts::PI / 2.0 + f64::from(k) * std::f64::consts::PI / 5.0;
            let rad = if k % 2 == 0 { r } else { r * 0.45 };
            (
                (rad * a.cos()).round() as i32,
                (-rad * a.sin()).round() as i32,
            )
        })
        .collect()
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
}

/// The regions by role, each role one legend entry.
fn draw_regions<'a>(chart: &mut Chart<'a, 'a>, m: &CheckedMission) -> Result<(), String> {
    let roles: Vec<Role> = (0..m.regions.len() as u32)
        .map(|i| role(m, RegionId(i)))
        .collect();
    let mut kinds = vec![
        (Role::Forbidden, FORBIDDEN, "forbidden (hard)".to_string()),
        (Role::Avoided, AVOIDED, "avoided (soft)".to_string()),
    ];
    for (i, a) in m.agents.iter().enumerate() {
        kinds.push((
            Role::Target(i),
            TARGETS[i % TARGETS.len()],
            format!("target of {}", a.name),
        ));
    }
    kinds.push((Role::Other, OTHER, "other".to_string()));
    for (kind, colour, name) in kinds {
        let boxes: Vec<_> = m
            .regions
            .iter()
            .zip(&roles)
            .filter(|(_, r)| **r == kind)
            .map(|(r, _)| [(r.min[0], r.min[1]), (r.max[0], r.max[1])])
            .collect();
        if boxes.is_empty() {
            continue;
        }
        let fill = colour.mix(0.55).filled();
        chart
            .draw_series(boxes.into_iter().map(move |b| Rectangle::new(b, fill)))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.mix(0.55).filled())
            });
    }
    for r in &m.regions {
        let rect = [(r.min[0], r.min[1]), (r.max[0], r.max[1])];
        chart
            .draw_series(std::iter::once(Rectangle::new(rect, BLACK.stroke_width(1))))
            .map_err(e)?;
    }
    if m.regions.len() <= 400 {
        chart
            .draw_series(m.regions.iter().map(|r| {
                let c = (
                    r.min[0] + (r.max[0] - r.min[0]) * 0.06,
                    r.max[1] - (r.max[1] - r.min[1]) * 0.08,
                );
                Text::new(r.name.clone(), c, ("sans-serif", 12))
            }))
            .map_err(e)?;
    }
    Ok(())
}

/// Starts (circles, lower left of the centre) and targets (stars, upper
/// right, one step further per agent), with legend entries.
fn draw_marks<'a>(chart: &mut Chart<'a, 'a>, m: &CheckedMission) -> Result<(), String> {
    for (i, a) in m.agents.iter().enumerate() {
        let colour = AGENTS[i % AGENTS.len()];
        let s = offset(m, a.start, (-0.45, -0.45));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(s) + Circle::new((0, 0), 7, colour.filled()),
            ))
            .map_err(e)?
            .label(format!("start of {}", a.name))
            .legend(move |(x, y)| Circle::new((x + 8, y), 6, colour.filled()));
        let f = 0.35 + 0.2 * i as f64;
        let stars: Vec<(f64, f64)> = (0..m.regions.len() as u32)
            .map(RegionId)
            .filter(|&r| target_of(m, a, r))
            .map(|r| offset(m, r, (f, f)))
            .collect();
        if stars.is_empty() {
            continue;
        }
        chart
            .draw_series(
                stars
                    .into_iter()
                    .map(move |p| EmptyElement::at(p) + Polygon::new(star(9.0), colour.filled())),
            )
            .map_err(e)?
            .label(format!("target of {}", a.name))
            .legend(move |(x, y)| {
                EmptyElement::at((x + 8, y)) + Polygon::new(star(8.0), colour.filled())
            });
    }
    Ok(())
}

/// The sample of the trace nearest to each human chance `k · period`.
fn chances(tr: &AgentTrace, period: f64) -> Vec<(f64, f64)> {
    let Some(last) = tr.samples.last() else {
        return Vec::new();
    };
    let count = (last.t / period).floor() as usize;
    (0..=count.min(10_000))
        .filter_map(|k| {
            let t = k as f64 * period;
            tr.samples
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .map(|s| (s.x[0], s.x[1]))
        })
        .collect()
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    m: &CheckedMission,
    trace: &Trace,
    range: ((f64, f64), (f64, f64)),
    initial: bool,
) -> Result<(), String> {
    let caption = if initial {
        "(a) workspace and initial plans"
    } else {
        "(b) trajectories"
    };
    let ((x0, x1), (y0, y1)) = range;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x₁")
        .y_desc("x₂")
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    draw_regions(&mut chart, m)?;
    for (i, (agent, tr)) in m.agents.iter().zip(&trace.agents).enumerate() {
        let colour = AGENTS[i % AGENTS.len()];
        if initial {
            // Side by side where plans share regions: each agent's line a
            // little off the centres.
            let shift = (i as f64 - (m.agents.len() as f64 - 1.0) / 2.0) * 0.012;
            let (dx, dy) = (shift * (x1 - x0), shift * (y1 - y0));
            let plan: Vec<(f64, f64)> = tr
                .initial_regions
                .iter()
                .map(|&r| {
                    let (x, y) = centre(m, r);
                    (x + dx, y + dy)
                })
                .collect();
            chart
                .draw_series(DashedLineSeries::new(plan, 10, 6, colour.stroke_width(3)))
                .map_err(e)?
                .label(format!("{} initial plan", agent.name))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(3))
                });
            continue;
        }
        let traj: Vec<(f64, f64)> = tr.samples.iter().map(|s| (s.x[0], s.x[1])).collect();
        chart
            .draw_series(LineSeries::new(traj, colour.stroke_width(3)))
            .map_err(e)?
            .label(format!("{} trajectory", agent.name))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(3))
            });
        if m.operators.iter().any(|o| o.agent == i) {
            let marks = chances(tr, m.simulation.human_period);
            chart
                .draw_series(
                    marks
                        .iter()
                        .map(|&p| EmptyElement::at(p) + Circle::new((0, 0), 3, BLACK.filled())),
                )
                .map_err(e)?
                .label(format!(
                    "{}: human's chance to act (every {})",
                    agent.name, m.simulation.human_period
                ))
                .legend(|(x, y)| Circle::new((x + 8, y), 3, BLACK.filled()));
            chart
                .draw_series(marks.iter().enumerate().map(|(k, &p)| {
                    EmptyElement::at(p)
                        + Text::new((k + 1).to_string(), (4, -12), ("sans-serif", 10))
                }))
                .map_err(e)?;
        }
    }
    draw_marks(&mut chart, m)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.75))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(e)?;
    Ok(())
}

/// The workspace's extent in its first two coordinates: `((x0, x1), (y0, y1))`.
pub(crate) fn bounds(m: &CheckedMission) -> ((f64, f64), (f64, f64)) {
    m.regions.iter().fold(
        (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        ),
        |((x0, x1), (y0, y1)), r| {
            (
                (x0.min(r.min[0]), x1.max(r.max[0])),
                (y0.min(r.min[1]), y1.max(r.max[1])),
            )
        },
    )
}

/// Renders the figure as SVG text. Missions of fewer than two dimensions
/// cannot be drawn; higher ones are drawn on axes 0 and 1.
pub fn svg(m: &CheckedMission, trace: &Trace) -> Result<String, String> {
    if m.dimension < 2 || m.regions.is_empty() {
        return Err("plots need regions of at least two dimensions".into());
    }
    let ((x0, x1), (y0, y1)) = bounds(m);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1800, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let title = trace.mission.clone().unwrap_or_else(|| "mission".into());
        let root = root.titled(&title, ("sans-serif", 26)).map_err(e)?;
        let panels = root.split_evenly((1, 2));
        panel(&panels[0], m, trace, ((x0, x1), (y0, y1)), true)?;
        panel(&panels[1], m, trace, ((x0, x1), (y0, y1)), false)?;
        root.present().map_err(e)?;
    }
    Ok(out)
}
