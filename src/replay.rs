//! `simulate --html run.html`: one self-contained page (no network) that
//! replays a run: the workspace as SVG, the agents moving along the trace,
//! play/pause and a time slider, each agent's region, κ and `dc`, `dd`,
//! `dh` accrued up to the time shown (§4's cost of the run so far, a
//! pending deadline charged up to now), and the events as marks on the
//! timeline.
//!
//! The SVG works in world coordinates (the y axis flipped by a transform),
//! so an agent's `cx`, `cy` attributes are its state's first two
//! coordinates: a test reads them off the page's DOM. `#t=0.25` in the URL
//! shows that time, paused.

use crate::plot::{role, Role};
use missionc_compiler::model::RegionId;
use missionc_compiler::CheckedMission;
use missionc_runtime::sim::{real_costs_until, Trace};

/// Points of each agent's accrued-cost curve (besides its region entries).
const COST_POINTS: usize = 400;

/// `[t, dc, dd, dh]` of the run so far at evenly spaced times and at each
/// region entry, for every agent (by the agent's automaton and final `h`).
fn accrued(m: &CheckedMission, trace: &Trace) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    let models = missionc_compiler::plan::AgentModel::all(m);
    for a in &trace.agents {
        let Some(i) = m.agents.iter().position(|x| x.name == a.agent) else {
            continue;
        };
        let agent = &m.agents[i];
        let product = models[i].product(m, agent);
        let mut times: Vec<f64> = (0..=COST_POINTS)
            .map(|i| trace.end * i as f64 / COST_POINTS as f64)
            .chain(a.visited.iter().map(|v| v.1))
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let points: Vec<serde_json::Value> = times
            .iter()
            .filter_map(|&t| {
                let n = a.visited.iter().take_while(|v| v.1 <= t).count();
                let c = real_costs_until(&product, &a.visited[..n], a.h, Some(t))?;
                Some(serde_json::json!([t, c.dc, c.dd, c.dh]))
            })
            .collect();
        out.insert(a.agent.clone(), points.into());
    }
    out.into()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const AGENT_COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// The page for a mission, its trace and the trace's JSON (as
/// `simulate --out` writes it).
pub fn html(m: &CheckedMission, run: &Trace, trace: &serde_json::Value) -> Result<String, String> {
    if m.dimension < 2 || m.regions.is_empty() {
        return Err("the replay needs regions of at least two dimensions".into());
    }
    let ((x0, x1), (y0, y1)) = crate::plot::bounds(m);
    let (w, h) = (x1 - x0, y1 - y0);
    let pad = 0.02 * w.max(h);
    let stroke = 0.004 * w.max(h);
    let mut regions = String::new();
    for (i, r) in m.regions.iter().enumerate() {
        let fill = match role(m, RegionId(i as u32)) {
            Role::Forbidden => "#e74c3c",
            Role::Avoided => "#f3b023",
            Role::Target(_) => "#2ecc71",
            Role::Other => "#d6dbdf",
        };
        regions.push_str(&format!(
            "<rect class=\"region\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\" stroke=\"#555\" stroke-width=\"{stroke}\"><title>{}</title></rect>\n",
            r.min[0],
            r.min[1],
            r.max[0] - r.min[0],
            r.max[1] - r.min[1],
            esc(&r.name)
        ));
    }
    let radius = 0.015 * w.max(h);
    let mut agents = String::new();
    let mut rows = String::new();
    for (i, a) in m.agents.iter().enumerate() {
        let c = AGENT_COLOURS[i % AGENT_COLOURS.len()];
        agents.push_str(&format!(
            "<polyline class=\"path\" id=\"path-{n}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"{stroke}\" points=\"\"/>\n<circle class=\"agent\" id=\"agent-{n}\" r=\"{radius}\" fill=\"{c}\" stroke=\"#000\" stroke-width=\"{s2}\" cx=\"0\" cy=\"0\"/>\n",
            n = esc(&a.name),
            s2 = stroke / 2.0
        ));
        rows.push_str(&format!(
            "<tr><td style=\"color:{c}\">&#9679; {n}</td><td id=\"region-{n}\"></td><td id=\"kappa-{n}\"></td><td id=\"costs-{n}\"></td></tr>\n",
            n = esc(&a.name)
        ));
    }
    // The trace inside a script element: `</` cannot end it early.
    let data = trace.to_string().replace("</", "<\\/");
    let costs = accrued(m, run).to_string().replace("</", "<\\/");
    let title = esc(m.name.as_deref().unwrap_or("mission"));
    Ok(format!(
        r##"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}: missionc replay</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
svg.map {{ width: 100%; max-width: 900px; height: auto; border: 1px solid #ccc; }}
#controls {{ display: flex; gap: 1em; align-items: center; max-width: 900px; margin-top: .5em; }}
#slider {{ flex: 1; }}
svg.timeline {{ width: 100%; max-width: 900px; height: 24px; }}
table {{ border-collapse: collapse; margin-top: .5em; }}
td, th {{ padding: 2px 10px; text-align: left; }}
</style></head>
<body>
<h1>{title}</h1>
<svg class="map" viewBox="{vx} {vy} {vw} {vh}" xmlns="http://www.w3.org/2000/svg">
<g id="world" transform="translate(0 {flip}) scale(1 -1)">
{regions}{agents}</g></svg>
<div id="controls"><button id="play">play</button>
<input id="slider" type="range" min="0" max="{end}" step="any" value="0">
<span>t = <span id="time">0</span></span></div>
<svg class="timeline" id="timeline" viewBox="0 0 1000 24" preserveAspectRatio="none"></svg>
<table><tr><th>agent</th><th>region</th><th>&kappa;</th><th>dc, dd, dh so far</th></tr>
{rows}</table>
<script type="application/json" id="trace">{data}</script>
<script type="application/json" id="accrued">{costs}</script>
<script>
const trace = JSON.parse(document.getElementById('trace').textContent);
const accrued = JSON.parse(document.getElementById('accrued').textContent);
const end = trace.end;
const slider = document.getElementById('slider');
const kinds = {{human_input: '#9b59b6', h_update: '#2980b9', wait: '#e67e22', temporary_task: '#c0392b', replan: '#7f8c8d', no_plan: '#000', done: '#27ae60'}};
const tl = document.getElementById('timeline');
for (const a of trace.agents) {{
  for (const e of a.events) {{
    const m = document.createElementNS('http://www.w3.org/2000/svg', 'rect');
    m.setAttribute('x', (1000 * e.t / Math.max(end, 1e-12)).toFixed(2));
    m.setAttribute('y', '2'); m.setAttribute('width', '3'); m.setAttribute('height', '20');
    m.setAttribute('fill', kinds[e.kind] || '#555');
    m.setAttribute('class', 'event');
    const title = document.createElementNS('http://www.w3.org/2000/svg', 'title');
    title.textContent = a.agent + ' ' + e.kind + ' at ' + e.t;
    m.appendChild(title);
    tl.appendChild(m);
  }}
}}
// The last sample at or before t.
function at(samples, t) {{
  let lo = 0, hi = samples.length - 1;
  if (hi < 0) return null;
  while (lo < hi) {{
    const mid = (lo + hi + 1) >> 1;
    if (samples[mid].t <= t) lo = mid; else hi = mid - 1;
  }}
  return samples[lo];
}}
function show(t) {{
  t = Math.min(Math.max(t, 0), end);
  document.getElementById('time').textContent = t.toFixed(3);
  slider.value = t;
  for (const a of trace.agents) {{
    const s = at(a.samples, t);
    if (!s) continue;
    const dot = document.getElementById('agent-' + a.agent);
    dot.setAttribute('cx', s.x[0]);
    dot.setAttribute('cy', s.x[1]);
    dot.setAttribute('data-t', s.t);
    const pts = a.samples.filter(p => p.t <= t).map(p => p.x[0] + ',' + p.x[1]).join(' ');
    document.getElementById('path-' + a.agent).setAttribute('points', pts);
    document.getElementById('region-' + a.agent).textContent = s.region || '(between)';
    document.getElementById('kappa-' + a.agent).textContent = s.kappa.toFixed(3);
    const curve = accrued[a.agent] || [];
    let c = null;
    for (const p of curve) {{ if (p[0] <= t) c = p; else break; }}
    const cell = document.getElementById('costs-' + a.agent);
    cell.textContent = c ? c[1].toFixed(4) + ', ' + c[2].toFixed(4) + ', ' + c[3].toFixed(4) : '';
    cell.setAttribute('data-costs', c ? c.slice(1).join(' ') : '');
    if (a.done && t >= a.done_at) cell.textContent += ' (done at ' + a.done_at + ')';
  }}
}}
let playing = null;
document.getElementById('play').onclick = () => {{
  if (playing) {{ clearInterval(playing); playing = null; document.getElementById('play').textContent = 'play'; return; }}
  document.getElementById('play').textContent = 'pause';
  const t0 = performance.now(), from = Number(slider.value) >= end ? 0 : Number(slider.value);
  const speed = end / 10; // the whole run in ten seconds
  playing = setInterval(() => {{
    const t = from + speed * (performance.now() - t0) / 1000;
    show(t);
    if (t >= end) {{ clearInterval(playing); playing = null; document.getElementById('play').textContent = 'play'; }}
  }}, 40);
}};
slider.oninput = () => show(Number(slider.value));
const hash = /t=([0-9.eE+-]+)/.exec(location.hash);
show(hash ? Number(hash[1]) : 0);
</script>
</body></html>
"##,
        vx = x0 - pad,
        vy = -(y1 + pad),
        vw = w + 2.0 * pad,
        vh = h + 2.0 * pad,
        flip = 0.0,
        end = trace["end"].as_f64().unwrap_or(0.0),
    ))
}
