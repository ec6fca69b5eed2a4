//! Writes a [`Network`] (the obligations of an agent's nested conjuncts)
//! as UPPAAL templates: an entry driver, a process per conjunct's root and
//! one per instance slot, with their global variables and the query "the
//! nested conjuncts can be met".

use super::network::{Activation, Clock, Loc, Network, SlotEdge};
use super::{constant, ident, transition, xml};
use std::fmt::Write;

/// What [`write`] gives: templates, global declarations, the processes to
/// instantiate and the query.
pub(super) struct Written {
    pub templates: String,
    pub declarations: String,
    pub processes: Vec<String>,
    pub query: String,
}

/// The agent's round counter at rest: no round under way.
pub(super) fn between_rounds(n: &Network) -> String {
    format!("{} == {}", turn(n), n.turns)
}

fn turn(n: &Network) -> String {
    ident("turn_", &n.agent)
}

fn viol(n: &Network) -> String {
    ident("viol_", &n.agent)
}

fn request(n: &Network, node: u32) -> String {
    format!("{}_o{node}", ident("req_", &n.agent))
}

fn location(l: Loc) -> &'static str {
    match l {
        Loc::Idle => "Idle",
        Loc::Pend => "Pend",
    }
}

/// A clock constraint on `x`, its bound in the time unit.
fn clock(c: Clock, factor: f64) -> String {
    let (op, b) = match c {
        Clock::AtLeast(b) => (">=", b),
        Clock::AtMost(b) => ("<=", b),
        Clock::Below(b) => ("<", b),
        Clock::Above(b) => (">", b),
    };
    format!("x {op} {}", constant(b, factor))
}

/// The guard parts and updates of an activation.
fn activation(
    n: &Network,
    a: &Activation,
    expr: &mut dyn FnMut(&str) -> String,
    guard: &mut Vec<String>,
    updates: &mut Vec<String>,
) {
    for &h in &a.holds {
        guard.push(format!("({})", expr(&n.texts[h as usize])));
    }
    for &m in &a.may_fail {
        let v = viol(n);
        updates.push(format!("{v} = {v} || !({})", expr(&n.texts[m as usize])));
    }
    for &r in &a.requests {
        updates.push(format!("{} = true", request(n, r)));
    }
}

/// The templates of `n`; `expr` renames a propositional formula's
/// propositions to their variables.
pub(super) fn write(n: &Network, factor: f64, expr: &mut dyn FnMut(&str) -> String) -> Written {
    let a = &n.agent;
    let (turn, viol) = (turn(n), viol(n));
    let all = n.turns;
    let mut t = String::new();
    let mut processes = Vec::new();
    // The entry driver: the first entry at time 0, then one whenever time
    // has passed; a round at one instant (urgent) until every process has
    // taken its turn.
    let driver = ident("entries_", a);
    let _ = writeln!(
        t,
        "  <template>\n    <name>{driver}</name>\n    <declaration>// since the last entry\nclock since;</declaration>"
    );
    let _ = writeln!(
        t,
        "    <location id=\"{driver}_First\"><name>First</name><label kind=\"invariant\">since &lt;= 0</label></location>"
    );
    let _ = writeln!(t, "    <location id=\"{driver}_W\"><name>W</name><label kind=\"comments\">between entries: time passes, Env sets the propositions</label></location>");
    let _ = writeln!(t, "    <location id=\"{driver}_B\"><name>B</name><label kind=\"comments\">a round: every process takes its turn at the entry</label><urgent/></location>");
    let _ = writeln!(t, "    <init ref=\"{driver}_First\"/>");
    let start = vec![
        format!("{turn} = 0"),
        format!("{viol} = false"),
        "since = 0".to_string(),
    ];
    transition(
        &mut t,
        &format!("{driver}_First"),
        &format!("{driver}_B"),
        &[format!("{turn} == {all}")],
        &start,
    );
    transition(
        &mut t,
        &format!("{driver}_W"),
        &format!("{driver}_B"),
        &[format!("{turn} == {all}"), "since > 0".to_string()],
        &start,
    );
    transition(
        &mut t,
        &format!("{driver}_B"),
        &format!("{driver}_W"),
        &[format!("{turn} == {all}")],
        &[],
    );
    t.push_str("  </template>\n");
    processes.push(driver.clone());
    let mut done = Vec::new();
    // Each conjunct's root: activated at the first entry.
    for (k, r) in n.roots.iter().enumerate() {
        let name = format!("{}_root{k}", ident("obl_", a));
        let _ = writeln!(t, "  <template>\n    <name>{name}</name>");
        let _ = writeln!(
            t,
            "    <location id=\"{name}_Start\"><name>Start</name><label kind=\"comments\">{}</label></location>",
            xml(&format!("{} conjunct: {}", r.part.as_str(), r.text))
        );
        let _ = writeln!(
            t,
            "    <location id=\"{name}_Done\"><name>Done</name></location>\n    <init ref=\"{name}_Start\"/>"
        );
        for act in &r.activations {
            let mut guard = vec![format!("{turn} == {}", r.turn)];
            let mut updates = vec![format!("{turn} = {}", r.turn + 1)];
            activation(n, act, expr, &mut guard, &mut updates);
            transition(
                &mut t,
                &format!("{name}_Start"),
                &format!("{name}_Done"),
                &guard,
                &updates,
            );
        }
        transition(
            &mut t,
            &format!("{name}_Done"),
            &format!("{name}_Done"),
            &[format!("{turn} == {}", r.turn)],
            &[format!("{turn} = {}", r.turn + 1)],
        );
        t.push_str("  </template>\n");
        done.push(format!("{name}.Done"));
        processes.push(name);
    }
    // Each slot of each temporal subformula.
    for s in &n.slots {
        let name = format!("{}_o{}_{}", ident("obl_", a), s.node, s.index);
        let _ = writeln!(
            t,
            "  <template>\n    <name>{name}</name>\n    <declaration>// reset at the instance's activation\nclock x;</declaration>"
        );
        let _ = writeln!(
            t,
            "    <location id=\"{name}_Idle\"><name>Idle</name><label kind=\"comments\">{}</label></location>",
            xml(&format!("o{} {} (instance slot {})", s.node, s.text, s.index))
        );
        let _ = writeln!(
            t,
            "    <location id=\"{name}_Pend\"><name>Pend</name></location>\n    <init ref=\"{name}_Idle\"/>"
        );
        for e in &s.edges {
            let (guard, updates) = slot_edge(n, s.node, s.turn, e, factor, expr);
            transition(
                &mut t,
                &format!("{name}_{}", location(e.from)),
                &format!("{name}_{}", location(e.to)),
                &guard,
                &updates,
            );
        }
        t.push_str("  </template>\n");
        if !s.may_end_pending {
            done.push(format!("{name}.Idle"));
        }
        processes.push(name);
    }
    let mut declarations = format!("int[0,{all}] {turn} = {all};\nbool {viol} = false;\n");
    let mut nodes: Vec<u32> = n.slots.iter().map(|s| s.node).collect();
    nodes.dedup();
    if !nodes.is_empty() {
        let reqs: Vec<String> = nodes.iter().map(|&k| request(n, k)).collect();
        let _ = writeln!(declarations, "bool {};", reqs.join(", "));
    }
    let mut accept = vec![format!("{driver}.W"), format!("!{viol}")];
    accept.extend(done);
    let query = format!(
        "    <query><formula>{}</formula><comment>{}</comment></query>\n",
        xml(&format!("E<> ({})", accept.join(" && "))),
        xml(&format!(
            "agent {a}: its nested conjuncts can be met (a run may end here: no obligation pending, no violated entry)"
        ))
    );
    Written {
        templates: t,
        declarations,
        processes,
        query,
    }
}

/// The guard and updates of a slot's edge.
fn slot_edge(
    n: &Network,
    node: u32,
    turn_id: u32,
    e: &SlotEdge,
    factor: f64,
    expr: &mut dyn FnMut(&str) -> String,
) -> (Vec<String>, Vec<String>) {
    let mut guard = vec![format!("{} == {turn_id}", turn(n))];
    match e.request {
        Some(true) => guard.push(request(n, node)),
        Some(false) => guard.push(format!("!{}", request(n, node))),
        None => {}
    }
    guard.extend(e.clock.iter().map(|&c| clock(c, factor)));
    let mut updates = vec![format!("{} = {}", turn(n), turn_id + 1)];
    if e.take {
        updates.push(format!("{} = false", request(n, node)));
    }
    activation(n, &e.activation, expr, &mut guard, &mut updates);
    if e.reset {
        updates.push("x = 0".to_string());
    }
    (guard, updates)
}
