//! Printers for `missionc compile --emit …`: pure functions from artefacts
//! to text or JSON values.

use crate::mitl::{num, Spec};
use crate::model::CheckedMission;
use crate::plan::{ProductGraph, State};
use crate::tahd::{constraint_text, Edge, LocationId, Tahd};
use crate::wts::Wts;
use missionc_grammar::ast::{
    Field, FieldValue, Formula, FormulaKind, Interval, Item, Mission, Node, Value,
};
use serde_json::{json, Value as Json};
use std::fmt::Write;

/// The AST as an indented outline; formulas as s-expressions, which show
/// precedence and associativity exactly.
pub fn ast_text(m: &Mission) -> String {
    let mut out = String::new();
    for item in &m.items {
        let at = format!("@{}..{}", item.span.start, item.span.end);
        let v = |xs: &[Node<f64>]| {
            xs.iter()
                .map(|x| num(x.node))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let names = |xs: &[Node<String>]| {
            xs.iter()
                .map(|x| x.node.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let label_suffix = |xs: &[Node<String>]| {
            if xs.is_empty() {
                String::new()
            } else {
                format!(" label {}", names(xs))
            }
        };
        let _ = match &item.node {
            Item::Mission { name } => writeln!(out, "mission {} {at}", name.node),
            Item::Region(r) => {
                let labels = label_suffix(&r.labels);
                writeln!(
                    out,
                    "region {} = box [{}] .. [{}]{labels} {at}",
                    r.name.node,
                    v(&r.min.node),
                    v(&r.max.node)
                )
            }
            Item::Grid(g) => {
                let labels = label_suffix(&g.labels);
                writeln!(
                    out,
                    "grid {} = box [{}] .. [{}] divide [{}]{labels} {at}",
                    g.name.node,
                    v(&g.min.node),
                    v(&g.max.node),
                    v(&g.divide.node)
                )
            }
            Item::Label { name, regions } => {
                writeln!(out, "label {} = {} {at}", name.node, names(regions))
            }
            Item::Transition {
                from,
                to,
                both_ways,
                duration,
            } => writeln!(
                out,
                "transition {} {} {} : {} {at}",
                from.node,
                if *both_ways { "<->" } else { "->" },
                to.node,
                num(duration.node)
            ),
            Item::Adjacency { auto } => writeln!(
                out,
                "adjacency {} {at}",
                if *auto { "auto" } else { "explicit" }
            ),
            Item::Overapprox { factor } => writeln!(out, "overapprox {} {at}", num(factor.node)),
            Item::Dynamics(b)
            | Item::Agent(b)
            | Item::Operator(b)
            | Item::Map(b)
            | Item::Simulation(b) => {
                let kw = match &item.node {
                    Item::Dynamics(_) => "dynamics",
                    Item::Agent(_) => "agent",
                    Item::Operator(_) => "operator",
                    Item::Map(_) => "map",
                    _ => "simulation",
                };
                let name = b
                    .name
                    .as_ref()
                    .map(|n| format!(" {}", n.node))
                    .unwrap_or_default();
                let _ = writeln!(out, "{kw}{name} {at}");
                fields_text(&mut out, &b.fields, 1);
                Ok(())
            }
            Item::Error => writeln!(out, "<error> {at}"),
        };
    }
    out
}

fn fields_text(out: &mut String, fields: &[Node<Field>], depth: usize) {
    let pad = "  ".repeat(depth);
    for f in fields {
        let name = &f.node.name.node;
        let _ = match &f.node.value {
            FieldValue::Assign(v) => writeln!(out, "{pad}{name} = {}", value_text(&v.node)),
            FieldValue::Bare(v) => writeln!(out, "{pad}{name} {}", value_text(&v.node)),
            FieldValue::Formula(fm) => writeln!(out, "{pad}{name}: {}", sexp(fm)),
            FieldValue::Block(fs) => {
                let _ = writeln!(out, "{pad}{name}");
                fields_text(out, fs, depth + 1);
                Ok(())
            }
            FieldValue::Error => writeln!(out, "{pad}<error>"),
        };
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Number(x) => num(*x),
        Value::Name(n) => n.clone(),
        Value::Str(s) => format!("{s:?}"),
        Value::List(vs) => format!(
            "[{}]",
            vs.iter()
                .map(|v| value_text(&v.node))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Value::Error => "<error>".into(),
        Value::Call { name, args } => {
            format!(
                "{}({})",
                name.node,
                args.iter()
                    .map(|v| value_text(&v.node))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }
}

fn interval_text(i: &Option<Node<Interval>>) -> String {
    match i {
        None => String::new(),
        Some(i) => format!(" [{}, {}]", num(i.node.lower.node), num(i.node.upper.node)),
    }
}

/// A formula as an s-expression: `(and (G (not a)) (F [0, 0.5] c))`.
pub fn sexp(f: &Formula) -> String {
    match &f.kind {
        FormulaKind::True => "true".into(),
        FormulaKind::False => "false".into(),
        FormulaKind::Prop { name } => name.clone(),
        FormulaKind::Not { f } => format!("(not {})", sexp(f)),
        FormulaKind::And { fs } => format!(
            "(and {})",
            fs.iter().map(sexp).collect::<Vec<_>>().join(" ")
        ),
        FormulaKind::Or { fs } => {
            format!("(or {})", fs.iter().map(sexp).collect::<Vec<_>>().join(" "))
        }
        FormulaKind::Implies { lhs, rhs } => format!("(implies {} {})", sexp(lhs), sexp(rhs)),
        FormulaKind::Eventually { interval, f } => {
            format!("(F{} {})", interval_text(interval), sexp(f))
        }
        FormulaKind::Always { interval, f } => {
            format!("(G{} {})", interval_text(interval), sexp(f))
        }
        FormulaKind::Until { interval, lhs, rhs } => {
            format!("(U{} {} {})", interval_text(interval), sexp(lhs), sexp(rhs))
        }
        FormulaKind::Error => "<error>".into(),
    }
}

/// The AST as JSON (numbers as written; `inf` as the string `"inf"` would
/// need a custom encoder, so it is `null`, as serde_json writes infinities).
pub fn ast_json(m: &Mission) -> Json {
    serde_json::to_value(m).unwrap_or(Json::Null)
}

fn spec_parts(agent: &crate::model::Agent) -> impl Iterator<Item = (&'static str, &Spec)> {
    [("hard", &agent.hard), ("soft", &agent.soft)].into_iter()
}

/// `--emit mitl` text: each agent's subformulas, numbered across hard and
/// soft, with their class and the rewrites that produced them.
pub fn mitl_text(m: &CheckedMission, agent: Option<&str>) -> String {
    let mut out = String::new();
    for a in m
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let _ = writeln!(out, "agent {}", a.name);
        let (mut id, mut nested) = (0, 0);
        for (part, spec) in spec_parts(a) {
            let _ = writeln!(out, "  {part}");
            if spec.subformulas.is_empty() && spec.nested.is_empty() {
                let _ = writeln!(out, "    (true)");
            }
            crate::mitl::write_spec(&mut out, id, spec);
            id += spec.subformulas.len();
            // Nested conjuncts (SEMANTICS.md §12) are numbered apart: the
            // flat ones' numbers are the TAhd's monitors.
            for n in &spec.nested {
                let _ = writeln!(out, "    [N{nested}] {:<39} nested", n.text);
                for r in &n.rewrites {
                    let _ = writeln!(out, "          rewrite: {r}");
                }
                nested += 1;
            }
        }
    }
    out
}

/// `--emit mitl` JSON.
pub fn mitl_json(m: &CheckedMission, agent: Option<&str>) -> Json {
    let agents: Vec<Json> = m
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
        .map(|a| {
            let subs: Vec<Json> = spec_parts(a)
                .flat_map(|(_, s)| s.subformulas.iter())
                .enumerate()
                .map(|(id, s)| {
                    json!({
                        "id": id,
                        "text": s.text,
                        "part": s.part.as_str(),
                        "class": s.class.as_str(),
                        "interval": [s.a, if s.b.is_finite() { json!(s.b) } else { json!("inf") }],
                        "rewrites": s.rewrites,
                    })
                })
                .collect();
            let nested: Vec<Json> = spec_parts(a)
                .flat_map(|(_, s)| s.nested.iter())
                .enumerate()
                .map(|(id, n)| {
                    json!({
                        "id": format!("N{id}"),
                        "text": n.text,
                        "part": n.part.as_str(),
                        "class": "nested",
                        "rewrites": n.rewrites,
                    })
                })
                .collect();
            if nested.is_empty() {
                json!({"agent": a.name, "subformulas": subs})
            } else {
                json!({"agent": a.name, "subformulas": subs, "nested": nested})
            }
        })
        .collect();
    json!({"mission": m.name, "agents": agents})
}

/// All edges of a TAhd, or `None` when there are more than `limit`.
pub fn tahd_edges(t: &Tahd, limit: usize) -> Option<Vec<Edge>> {
    let mut all = Vec::new();
    for l in 0..t.len() {
        let left = limit + 1 - all.len().min(limit + 1);
        let es = t.edges(LocationId(l as u32), left);
        all.extend(es);
        if all.len() > limit {
            return None;
        }
    }
    Some(all)
}

fn guard_text(g: &[crate::tahd::ClockConstraint]) -> String {
    if g.is_empty() {
        "true".into()
    } else {
        g.iter()
            .map(constraint_text)
            .collect::<Vec<_>>()
            .join(" && ")
    }
}

fn eval_text(t: &Tahd, l: LocationId) -> String {
    t.eval(l)
        .iter()
        .map(|e| e.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn clocks_text(m: &crate::tahd::Monitor) -> String {
    let c = m.clocks();
    if c.is_empty() {
        "-".into()
    } else {
        c.join(", ")
    }
}

/// The nodes of an agent's nested conjuncts (SEMANTICS.md §12.3) reachable
/// from its roots, depth first: `(node, depth)`.
fn obligation_nodes(f: &crate::obligations::Formula) -> Vec<(u32, usize)> {
    use crate::obligations::Node;
    fn walk(f: &crate::obligations::Formula, n: u32, d: usize, out: &mut Vec<(u32, usize)>) {
        out.push((n, d));
        match &f.nodes()[n as usize] {
            Node::And(cs) | Node::Or(cs) => cs.iter().for_each(|&c| walk(f, c, d + 1, out)),
            &Node::F(_, _, c) | &Node::G(_, _, c) => walk(f, c, d + 1, out),
            &Node::U(_, _, l, r) => {
                walk(f, l, d + 1, out);
                walk(f, r, d + 1, out);
            }
            Node::Beta(_) => {}
        }
    }
    let mut out = Vec::new();
    for &r in f.roots() {
        walk(f, r, 0, &mut out);
    }
    out
}

/// `--emit tahd` text of an agent's nested conjuncts: not locations of the
/// TAhd but the obligations the searches read them as (§12.3), a node a
/// line with its clock, how its instances merge and a proposition's role.
pub fn obligations_text(m: &CheckedMission, a: &crate::model::Agent) -> String {
    let mut out = String::new();
    let Some(f) = crate::obligations::Formula::of_agent(a) else {
        return out;
    };
    let name = |p| m.prop_name(p).into_owned();
    let _ = writeln!(
        out,
        "obligations {} (nested conjuncts, SEMANTICS.md §12.3; read by `plan` and the runtime, not in the TAhd)",
        a.name
    );
    for (n, depth) in obligation_nodes(&f) {
        let r = f.reading(n);
        let what = reading_text(&r);
        let line = format!(
            "  {}[o{n}] {} {:<w$} {what}",
            "  ".repeat(depth),
            r.part.as_str(),
            f.node_text(n, &name),
            w = 36usize.saturating_sub(2 * depth)
        );
        let _ = writeln!(out, "{}", line.trim_end());
    }
    out
}

/// How the automaton reads a node, in words: its clock, how its instances
/// merge and what a proposition's role means (text and DOT).
fn reading_text(r: &crate::obligations::NodeReading) -> String {
    [r.clock, r.merge, r.role.map(role_text)]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join("; ")
}

/// What a proposition's role means, in words.
fn role_text(role: &str) -> &'static str {
    match role {
        "witness" => "must hold",
        "window" => "a failure charges dc",
        "side" => "taken where it holds",
        _ => "a failure charges dd",
    }
}

/// `--emit tahd` DOT of an agent's nested conjuncts: a cluster of the
/// formula's nodes (each with its reading, as the text shows it), an edge
/// from each node to its operands; empty without nested conjuncts.
pub fn obligations_dot(m: &CheckedMission, a: &crate::model::Agent) -> String {
    use crate::obligations::Node;
    let mut out = String::new();
    let Some(f) = crate::obligations::Formula::of_agent(a) else {
        return out;
    };
    let name = |p| m.prop_name(p).into_owned();
    let _ = writeln!(
        out,
        "  subgraph cluster_obligations {{\n    label=\"{}\";\n    node [shape=box];",
        dot_escape("obligations of the nested conjuncts (SEMANTICS.md §12.3)")
    );
    for (n, _) in obligation_nodes(&f) {
        let r = f.reading(n);
        let _ = writeln!(
            out,
            "    o{n} [label=\"{}\"];",
            dot_label(&[
                format!("o{n} {} {}", r.part.as_str(), f.node_text(n, &name)),
                reading_text(&r),
            ])
        );
        let children: Vec<(u32, &str)> = match &f.nodes()[n as usize] {
            Node::And(cs) | Node::Or(cs) => cs.iter().map(|&c| (c, "")).collect(),
            &Node::F(_, _, c) | &Node::G(_, _, c) => vec![(c, "")],
            &Node::U(_, _, l, r) => vec![(l, "left"), (r, "right")],
            Node::Beta(_) => Vec::new(),
        };
        for (c, label) in children {
            let _ = writeln!(out, "    o{n} -> o{c} [label=\"{label}\"];");
        }
    }
    out.push_str("  }\n");
    out
}

/// `--emit tahd` JSON of an agent's nested conjuncts (`null` without).
pub fn obligations_json(m: &CheckedMission, a: &crate::model::Agent) -> Json {
    let Some(f) = crate::obligations::Formula::of_agent(a) else {
        return Json::Null;
    };
    let name = |p| m.prop_name(p).into_owned();
    let nodes: Vec<Json> = obligation_nodes(&f)
        .into_iter()
        .map(|(n, depth)| {
            let r = f.reading(n);
            json!({
                "id": format!("o{n}"),
                "depth": depth,
                "text": f.node_text(n, &name),
                "part": r.part.as_str(),
                "clock": r.clock,
                "merge": r.merge,
                "role": r.role,
            })
        })
        .collect();
    json!({"roots": f.roots().iter().map(|r| format!("o{r}")).collect::<Vec<_>>(), "nodes": nodes})
}

/// `--emit tahd` text: subformulas with their clocks, locations with their
/// evaluation, flags and derivatives, then edges.
pub fn tahd_text(t: &Tahd, edges: &[Edge]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "tahd {}: {} subformulas, {} locations, {} edges",
        t.agent,
        t.width(),
        t.len(),
        edges.len()
    );
    let _ = writeln!(out, "subformulas");
    for (i, m) in t.monitors.iter().enumerate() {
        let s = &m.sub;
        let _ = writeln!(
            out,
            "  [{i}] {} {:<32} {:<18} clocks: {}",
            s.part.as_str(),
            s.text,
            s.class.as_str(),
            clocks_text(m)
        );
    }
    let _ = writeln!(out, "locations");
    for l in (0..t.len()).map(|l| LocationId(l as u32)) {
        let mut flags = Vec::new();
        if l == t.initial() {
            flags.push("initial");
        }
        if t.accepting(l) {
            flags.push("accepting");
        }
        let _ = writeln!(
            out,
            "  L{} ({}) dc={} dd={}{}",
            l.0,
            eval_text(t, l),
            t.dc(l),
            t.dd(l),
            if flags.is_empty() {
                String::new()
            } else {
                format!(" {}", flags.join(" "))
            }
        );
    }
    let _ = writeln!(out, "edges");
    for e in edges {
        let _ = writeln!(
            out,
            "  L{} -> L{} [{}] {}",
            e.from.0,
            e.to.0,
            guard_text(&e.guard),
            e.action
        );
    }
    out
}

fn dot_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// A DOT label of several lines, the one path every `--format dot` label
/// takes: each line escaped, then joined by DOT's line break `\n` (joining
/// first would escape the break into a literal backslash).
fn dot_label<S: AsRef<str>>(lines: &[S]) -> String {
    let escaped: Vec<String> = lines.iter().map(|l| dot_escape(l.as_ref())).collect();
    escaped.join("\\n")
}

/// `--emit tahd` DOT: each node is named by its evaluation and derivatives,
/// each edge by guard and action; accepting nodes are double circles.
pub fn tahd_dot(t: &Tahd, edges: &[Edge]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph \"tahd_{}\" {{", dot_escape(&t.agent));
    let _ = writeln!(
        out,
        "  rankdir=LR;\n  node [shape=ellipse, fontname=\"monospace\"];"
    );
    let _ = writeln!(out, "  init [shape=point];");
    for l in (0..t.len()).map(|l| LocationId(l as u32)) {
        let shape = if t.accepting(l) {
            ", shape=doublecircle"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  L{} [label=\"{}\"{shape}];",
            l.0,
            dot_label(&[
                format!("L{}", l.0),
                format!("({})", eval_text(t, l)),
                format!("dc={} dd={}", t.dc(l), t.dd(l)),
            ])
        );
    }
    let _ = writeln!(out, "  init -> L{};", t.initial().0);
    for e in edges {
        let _ = writeln!(
            out,
            "  L{} -> L{} [label=\"{}\"];",
            e.from.0,
            e.to.0,
            dot_label(&[guard_text(&e.guard), e.action.clone()])
        );
    }
    out.push_str("}\n");
    out
}

/// `--emit tahd` JSON, as INTERFACES.md shows.
pub fn tahd_json(t: &Tahd, edges: &[Edge]) -> Json {
    let subs: Vec<Json> = t
        .monitors
        .iter()
        .enumerate()
        .map(|(i, m)| {
            json!({"id": i, "text": m.sub.text, "part": m.sub.part.as_str(), "class": m.sub.class.as_str(),
                   "clocks": m.clocks(),
                   "interval": [m.sub.a, if m.sub.b.is_finite() { json!(m.sub.b) } else { json!("inf") }]})
        })
        .collect();
    let locs: Vec<Json> = (0..t.len())
        .map(|l| {
            let id = LocationId(l as u32);
            json!({"id": l, "eval": t.eval(id).iter().map(|e| e.as_str()).collect::<Vec<_>>(),
                   "initial": id == t.initial(), "accepting": t.accepting(id), "dc": t.dc(id), "dd": t.dd(id)})
        })
        .collect();
    let es: Vec<Json> = edges
        .iter()
        .map(|e| {
            let guard: Vec<Json> = e
                .guard
                .iter()
                .map(|c| json!({"clock": c.clock, "op": c.op, "bound": c.bound}))
                .collect();
            json!({"from": e.from.0, "to": e.to.0, "guard": guard, "action": e.action})
        })
        .collect();
    json!({"agent": t.agent, "subformulas": subs, "locations": locs, "edges": es})
}

fn region_labels(m: &CheckedMission, r: &crate::model::Region) -> Vec<String> {
    std::iter::once(r.name.to_string())
        .chain(r.labels.iter().map(|l| m.labels[l.0 as usize].name.clone()))
        .collect()
}

/// `--emit wts` text: the states with their labels and boxes, then the
/// transitions with durations and sources.
pub fn wts_text(m: &CheckedMission, w: &Wts, plant: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "wts for dynamics {plant}: {} states, {} transitions, dimension {}",
        m.regions.len(),
        w.len(),
        m.dimension
    );
    let _ = writeln!(out, "states");
    for r in &m.regions {
        let v = |x: &[f64]| x.iter().map(|c| num(*c)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            out,
            "  {} {{{}}} [{}] .. [{}]",
            r.name,
            region_labels(m, &r).join(", "),
            v(&r.min),
            v(&r.max)
        );
    }
    let _ = writeln!(out, "transitions");
    for t in w.transitions() {
        let _ = writeln!(
            out,
            "  {} -> {} : {:.6} ({})",
            m.regions.get(t.from.0 as usize).name,
            m.regions.get(t.to.0 as usize).name,
            t.duration,
            t.source.as_str()
        );
    }
    out
}

/// `--emit wts` DOT.
pub fn wts_dot(m: &CheckedMission, w: &Wts) -> String {
    let mut out = String::from("digraph wts {\n  node [shape=box, fontname=\"monospace\"];\n");
    for (i, r) in m.regions.iter().enumerate() {
        let _ = writeln!(
            out,
            "  s{i} [label=\"{}\"];",
            dot_label(&region_labels(m, &r))
        );
    }
    for t in w.transitions() {
        let style = if t.source == crate::wts::Source::Explicit {
            ", style=bold"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  s{} -> s{} [label=\"{:.4}\"{style}];",
            t.from.0, t.to.0, t.duration
        );
    }
    out.push_str("}\n");
    out
}

/// `--emit wts` JSON, as INTERFACES.md shows.
pub fn wts_json(m: &CheckedMission, w: &Wts) -> Json {
    let states: Vec<Json> = m
        .regions
        .iter()
        .map(|r| json!({"name": r.name, "labels": region_labels(m, &r), "box": {"min": r.min, "max": r.max}}))
        .collect();
    let transitions: Vec<Json> = w
        .transitions()
        .map(|t| {
            json!({"from": m.regions.get(t.from.0 as usize).name, "to": m.regions.get(t.to.0 as usize).name,
                   "duration": t.duration, "source": t.source.as_str()})
        })
        .collect();
    json!({"dimension": m.dimension, "states": states, "transitions": transitions})
}

/// `--emit product` in text, DOT or JSON: states (region, location,
/// earliest arrival, accepting, in `Q_T`) and edges with duration and `dh`
/// increment, with the counts.
pub fn product_output(
    m: &CheckedMission,
    t: &Tahd,
    nested: Option<&crate::obligations::Formula>,
    g: &ProductGraph,
    format: &str,
) -> String {
    let q_t: std::collections::HashSet<State> = g.q_t().into_iter().collect();
    let gr = &g.graph;
    let name = |s: &State| m.regions.name(s.region.0 as usize);
    let flat = |s: &State| g.pairs.flat(s.location).0;
    // A node's obligations state, with nested conjuncts.
    let obligations = |s: &State| nested.zip(g.pairs.obligations(s.location));
    match format {
        "json" => {
            let states: Vec<Json> = gr
                .node_indices()
                .map(|n| {
                    let (s, tau) = &gr[n];
                    let mut j = json!({"id": n.index(), "region": name(s), "location": flat(s), "earliest": tau,
                           "accepting": g.accepting[n.index()], "q_t": q_t.contains(s)});
                    if let Some((f, o)) = obligations(s) {
                        j["obligations"] = obligations_state_json(f, o);
                    }
                    j
                })
                .collect();
            let edges: Vec<Json> = gr
                .edge_indices()
                .filter_map(|e| {
                    let (a, b) = gr.edge_endpoints(e)?;
                    let (d, dh) = gr[e];
                    Some(json!({"from": a.index(), "to": b.index(), "duration": d, "dh": dh}))
                })
                .collect();
            let starts: Vec<usize> = g.starts.iter().map(|n| n.index()).collect();
            format!(
                "{:#}\n",
                json!({"agent": t.agent, "state_count": gr.node_count(), "edge_count": gr.edge_count(),
                       "start": g.start.index(), "starts": starts, "states": states, "edges": edges})
            )
        }
        "dot" => {
            let mut out = format!(
                "digraph \"product_{}\" {{\n  node [fontname=\"monospace\"];\n",
                dot_escape(&t.agent)
            );
            for n in gr.node_indices() {
                let (s, tau) = &gr[n];
                let shape = if g.accepting[n.index()] {
                    "doublecircle"
                } else {
                    "ellipse"
                };
                let style = if q_t.contains(s) {
                    ", style=dashed"
                } else {
                    ""
                };
                let mut lines = vec![format!("{} L{}", name(s), flat(s)), format!("t={tau:.4}")];
                if let Some((f, o)) = obligations(s) {
                    lines.push(obligations_state_text(f, o));
                }
                let _ = writeln!(
                    out,
                    "  p{} [label=\"{}\", shape={shape}{style}];",
                    n.index(),
                    dot_label(&lines)
                );
            }
            for e in gr.edge_indices() {
                if let Some((a, b)) = gr.edge_endpoints(e) {
                    let (d, dh) = gr[e];
                    let _ = writeln!(
                        out,
                        "  p{} -> p{} [label=\"{d:.4} / {dh:.4}\"];",
                        a.index(),
                        b.index()
                    );
                }
            }
            out.push_str("}\n");
            out
        }
        _ => {
            let mut out = format!(
                "product {}: {} states, {} edges, {} in Q_T{}\nstates\n",
                t.agent,
                gr.node_count(),
                gr.edge_count(),
                q_t.len(),
                if nested.is_some() {
                    " (each with the obligations of the nested conjuncts, SEMANTICS.md §12.3)"
                } else {
                    ""
                }
            );
            for n in gr.node_indices() {
                let (s, tau) = &gr[n];
                let mut flags = Vec::new();
                if g.starts.contains(&n) {
                    flags.push("start");
                }
                if g.accepting[n.index()] {
                    flags.push("accepting");
                }
                if q_t.contains(s) {
                    flags.push("Q_T");
                }
                let mut line = format!(
                    "  P{} ({}, L{}) earliest {:.4} {}",
                    n.index(),
                    name(s),
                    flat(s),
                    tau,
                    flags.join(" ")
                );
                if let Some((f, o)) = obligations(s) {
                    line = format!("{} [{}]", line.trim_end(), obligations_state_text(f, o));
                }
                let _ = writeln!(out, "{line}");
            }
            out.push_str("edges\n");
            for e in gr.edge_indices() {
                if let Some((a, b)) = gr.edge_endpoints(e) {
                    let (d, dh) = gr[e];
                    let _ = writeln!(
                        out,
                        "  P{} -> P{} duration {d:.4} dh {dh:.4}",
                        a.index(),
                        b.index()
                    );
                }
            }
            out
        }
    }
}

/// An obligations state in words (`--emit product` text and DOT): each
/// pending instance (`o3 since 1.2000` activated once, `o5 clock 0.4000`
/// activated again and again; a forgotten time is `…`), each soft window
/// violated at the entry and for how long it charges, and a violated soft
/// invariant; `nothing pending` for none.
pub fn obligations_state_text(
    f: &crate::obligations::Formula,
    o: &crate::obligations::State,
) -> String {
    use crate::obligations::PendingView;
    let (pending, windows, invariant) = f.view(o);
    let time = |t: Option<f64>| t.map_or("…".to_string(), |t| format!("{t:.4}"));
    let mut parts: Vec<String> = pending
        .iter()
        .map(|p| match *p {
            PendingView::Activated(n, t) => format!("o{n} since {}", time(t)),
            PendingView::Clock(n, t) => format!("o{n} clock {}", time(t)),
        })
        .collect();
    parts.extend(
        windows
            .iter()
            .map(|(n, d)| format!("o{n} violated for {d:.4}")),
    );
    if invariant {
        parts.push("invariant violated".to_string());
    }
    if parts.is_empty() {
        "nothing pending".to_string()
    } else {
        parts.join(", ")
    }
}

/// An obligations state in `--emit product` JSON: `pending` (`node`, and
/// `activated` or `clock`, `null` when forgotten), `windows` (`node`,
/// `for`) and `invariant_violated`.
pub fn obligations_state_json(
    f: &crate::obligations::Formula,
    o: &crate::obligations::State,
) -> Json {
    use crate::obligations::PendingView;
    let (pending, windows, invariant) = f.view(o);
    let pending: Vec<Json> = pending
        .iter()
        .map(|p| match *p {
            PendingView::Activated(n, t) => json!({"node": format!("o{n}"), "activated": t}),
            PendingView::Clock(n, t) => json!({"node": format!("o{n}"), "clock": t}),
        })
        .collect();
    let windows: Vec<Json> = windows
        .iter()
        .map(|(n, d)| json!({"node": format!("o{n}"), "for": d}))
        .collect();
    json!({"pending": pending, "windows": windows, "invariant_violated": invariant})
}
