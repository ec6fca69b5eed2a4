//! `compile --emit tahd --format uppaal`: the TAhd of each agent as an
//! UPPAAL 4.x XML system, to cross-check it in UPPAAL.
//!
//! One template per agent, with the automaton's locations (accepting ones
//! and the derivatives `dc`, `dd` as comments) and edges (guard: the clock
//! constraints and the action over the propositions). Propositions are
//! global Booleans `ap_NAME` that an environment template `Env` may flip at
//! any time: the monitors read whatever label set a region can have. All
//! clocks are top-level mission time and never reset, as in the TAhd;
//! bounds are scaled by a power of ten to integers, as UPPAAL needs. The
//! query "an accepting location is reachable" comes with each template.

use crate::tahd::{Edge, LocationId, Tahd};
use std::collections::BTreeSet;
use std::fmt::Write;

pub mod network;
mod obligations;
pub use network::Network;

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `name` as an UPPAAL identifier of its kind (`ap_`, `x_`, `tahd_`): our
/// names are identifiers already; the prefix keeps them off UPPAAL's
/// keywords.
fn ident(prefix: &str, name: &str) -> String {
    format!("{prefix}{name}")
}

/// The action's propositions renamed to their variables; `true`/`false`
/// stay.
fn action(a: &str, aps: &mut BTreeSet<String>) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String, aps: &mut BTreeSet<String>| {
        if word.is_empty() {
            return;
        }
        if word == "true" || word == "false" {
            out.push_str(word);
        } else {
            aps.insert(word.clone());
            out.push_str(&ident("ap_", word));
        }
        word.clear();
    };
    for c in a.chars() {
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            flush(&mut word, &mut out, aps);
            out.push(c);
        }
    }
    flush(&mut word, &mut out, aps);
    out
}

/// A clock bound in the time unit (scaled by `factor` to an integer,
/// [`scale`]).
fn constant(b: f64, factor: f64) -> i64 {
    (b * factor).round() as i64
}

/// One edge of a template: its guard's parts (`true` without any) and its
/// assignments (no label without any).
fn transition(out: &mut String, from: &str, to: &str, guard: &[String], updates: &[String]) {
    let guard = if guard.is_empty() {
        "true".to_string()
    } else {
        guard.join(" && ")
    };
    let assignment = if updates.is_empty() {
        String::new()
    } else {
        format!(
            "<label kind=\"assignment\">{}</label>",
            xml(&updates.join(", "))
        )
    };
    let _ = writeln!(
        out,
        "    <transition><source ref=\"{from}\"/><target ref=\"{to}\"/><label kind=\"guard\">{}</label>{assignment}</transition>",
        xml(&guard)
    );
}

/// The largest constant UPPAAL takes in a clock constraint (its integers
/// are 32-bit).
pub const UPPAAL_MAX_CONSTANT: f64 = 2_147_483_647.0;

/// The power of ten (at most `10^9`) that makes every clock bound an
/// integer UPPAAL takes (it compares clocks with 32-bit integers only), or
/// the first bound no such power writes exactly.
fn scale(automata: &[(&Tahd, Vec<Edge>)], networks: &[Network]) -> Result<u32, f64> {
    let bounds: Vec<f64> = automata
        .iter()
        .flat_map(|(_, es)| es.iter().flat_map(|e| e.guard.iter().map(|c| c.bound)))
        .chain(networks.iter().flat_map(|n| n.bounds()))
        .collect();
    let exact = |b: f64, f: f64| {
        let x = b * f;
        (x - x.round()).abs() <= 1e-6 * x.abs().max(1.0) && x.abs() <= UPPAAL_MAX_CONSTANT
    };
    (0..=9)
        .find(|&k| bounds.iter().all(|&b| exact(b, 10f64.powi(k))))
        .map(|k| k as u32)
        .ok_or_else(|| {
            bounds
                .iter()
                .copied()
                .find(|&b| (0..=9).all(|k| !exact(b, 10f64.powi(k))))
                .unwrap_or(bounds.iter().copied().fold(0.0, f64::max))
        })
}

/// The XML system of the given automata and their edges, and of the
/// networks of the agents' nested conjuncts (`network.rs`), or why UPPAAL
/// could not take it (a clock bound no power of ten up to `10^9` writes as
/// a 32-bit integer).
pub fn tahd_uppaal(
    automata: &[(&Tahd, Vec<Edge>)],
    networks: &[Network],
) -> Result<String, String> {
    let mut aps = BTreeSet::new();
    let mut templates = String::new();
    let mut system = Vec::new();
    let mut queries = String::new();
    let k = scale(automata, networks).map_err(|b| {
        format!(
            "the time bound {b} cannot be written as an UPPAAL clock constant: scaled by any power of ten up to 10^9 it is not an integer of at most {UPPAAL_MAX_CONSTANT} (UPPAAL's integers are 32-bit)"
        )
    })?;
    let factor = 10f64.powi(k as i32);
    for (t, edges) in automata {
        let name = ident("tahd_", &t.agent);
        let clocks: BTreeSet<String> = t
            .monitors
            .iter()
            .flat_map(|m| m.clocks())
            .map(str::to_string)
            .collect();
        let _ = writeln!(templates, "  <template>\n    <name>{name}</name>");
        if !clocks.is_empty() {
            let list: Vec<&str> = clocks.iter().map(String::as_str).collect();
            let _ = writeln!(
                templates,
                "    <declaration>// every clock is mission time: never reset\nclock {};</declaration>",
                list.join(", ")
            );
        }
        for l in 0..t.len() {
            let id = LocationId(l as u32);
            let evals: Vec<&str> = t.eval(id).iter().map(|e| e.as_str()).collect();
            let mut comment = format!("({}) dc={} dd={}", evals.join(", "), t.dc(id), t.dd(id));
            if t.accepting(id) {
                comment.push_str(" accepting");
            }
            let _ = writeln!(
                templates,
                "    <location id=\"{name}_L{l}\"><name>L{l}</name><label kind=\"comments\">{}</label></location>",
                xml(&comment)
            );
        }
        let _ = writeln!(templates, "    <init ref=\"{name}_L{}\"/>", t.initial().0);
        for e in edges {
            let mut parts: Vec<String> = e
                .guard
                .iter()
                .map(|c| format!("{} {} {}", c.clock, c.op, constant(c.bound, factor)))
                .collect();
            let act = action(&e.action, &mut aps);
            if act != "true" {
                parts.push(format!("({act})"));
            }
            transition(
                &mut templates,
                &format!("{name}_L{}", e.from.0),
                &format!("{name}_L{}", e.to.0),
                &parts,
                &[],
            );
        }
        templates.push_str("  </template>\n");
        system.push(name.clone());
        let accepting: Vec<String> = (0..t.len())
            .filter(|&l| t.accepting(LocationId(l as u32)))
            .map(|l| format!("{name}.L{l}"))
            .collect();
        if !accepting.is_empty() {
            let _ = writeln!(
                queries,
                "    <query><formula>{}</formula><comment>agent {}: an accepting location is reachable</comment></query>",
                xml(&format!("E<> ({})", accepting.join(" || "))),
                xml(&t.agent)
            );
        }
    }
    let mut declarations = String::new();
    for n in networks {
        let w = obligations::write(n, factor, &mut |e| action(e, &mut aps));
        templates.push_str(&w.templates);
        declarations.push_str(&w.declarations);
        system.extend(w.processes);
        queries.push_str(&w.query);
    }
    // The environment may change the propositions only between entries
    // of the nested conjuncts' rounds.
    let between: Vec<String> = networks.iter().map(obligations::between_rounds).collect();
    let mut out = String::from(
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<!DOCTYPE nta PUBLIC '-//Uppaal Team//DTD Flat System 1.1//EN' 'http://www.it.uu.se/research/group/darts/uppaal/flat-1_2.dtd'>\n<nta>\n",
    );
    let vars: Vec<String> = aps.iter().map(|a| ident("ap_", a)).collect();
    let _ = writeln!(
        out,
        "  <declaration>// Generated by missionc: the TAhd of each agent. The propositions\n// of the region entered, set by Env.{}\n{}{}</declaration>",
        if k > 0 {
            format!("\n// Time unit: 1e-{k} of the mission's (clock bounds are integers in UPPAAL).")
        } else {
            String::new()
        },
        if vars.is_empty() {
            String::new()
        } else {
            format!("bool {};", vars.join(", "))
        },
        if declarations.is_empty() {
            String::new()
        } else {
            xml(&format!("\n// The rounds of the nested conjuncts' obligations, one per entry.\n{declarations}"))
        }
    );
    out.push_str(&templates);
    // The environment: any proposition may change at any time.
    out.push_str("  <template>\n    <name>Env</name>\n    <location id=\"Env_E\"><name>E</name></location>\n    <init ref=\"Env_E\"/>\n");
    let guard = if between.is_empty() {
        String::new()
    } else {
        format!(
            "<label kind=\"guard\">{}</label>",
            xml(&between.join(" && "))
        )
    };
    for v in &vars {
        let _ = writeln!(
            out,
            "    <transition><source ref=\"Env_E\"/><target ref=\"Env_E\"/>{guard}<label kind=\"assignment\">{v} = !{v}</label></transition>"
        );
    }
    out.push_str("  </template>\n");
    // `system Env;` alone for a mission without agents.
    system.push("Env".to_string());
    let _ = writeln!(
        out,
        "  <system>system {};</system>\n  <queries>\n{queries}  </queries>\n</nta>",
        system.join(", ")
    );
    Ok(out)
}
