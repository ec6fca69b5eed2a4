//! Structured missions: an arbitrary-derived AST printed to `.mission` text,
//! through `check`, `compile --emit tahd` and `plan` (both searches, small
//! budgets). Set `MISSIONC_FUZZ_PRINT=1` to print each mission, to save a
//! finding under `fuzz/regressions/structured/`.
#![no_main]

use arbitrary::Arbitrary;
use std::fmt::Write;

const LABELS: [&str; 3] = ["red", "blue", "dock"];

#[derive(Arbitrary, Debug)]
struct Mission {
    /// Cells of a 4-wide layout, each 1×1 (valid and adjacent by
    /// construction), or a grid item.
    regions: Vec<Region>,
    grid: Option<(u8, u8)>,
    explicit: Option<Vec<(u8, u8, Time)>>,
    drift: [i8; 4],
    u_max: u8,
    gain: u8,
    agents: Vec<Agent>,
}

#[derive(Arbitrary, Debug)]
struct Region {
    labels: u8,
}

#[derive(Arbitrary, Debug)]
struct Agent {
    start: u8,
    hard: Vec<Sub>,
    soft: Vec<Sub>,
    h: Option<u8>,
}

/// A time: quarters of a unit, or an extreme.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Time {
    Quarters(u16),
    Huge,
    Tiny,
}

#[derive(Arbitrary, Debug)]
enum Sub {
    F(Time, Option<Time>, Prop),
    G(Time, Option<Time>, Prop),
    U(Time, Option<Time>, Prop, Prop),
    Atom(Prop),
}

#[derive(Arbitrary, Debug)]
enum Prop {
    Label(u8, bool),
    Region(u8, bool),
    And(u8, u8),
    Or(u8, u8),
}

fn time(t: Time) -> String {
    match t {
        Time::Quarters(q) => format!("{}", f64::from(q % 4000) / 4.0),
        Time::Huge => "1e300".into(),
        Time::Tiny => "1e-300".into(),
    }
}

fn interval(a: Time, b: Option<Time>) -> String {
    match b {
        None => format!("[{}, inf]", time(a)),
        Some(b) => {
            let (a, b) = (time(a), time(b));
            let (x, y): (f64, f64) = (a.parse().unwrap_or(0.0), b.parse().unwrap_or(0.0));
            if x <= y {
                format!("[{a}, {b}]")
            } else {
                format!("[{b}, {a}]")
            }
        }
    }
}

fn prop(p: &Prop, n: usize) -> String {
    let region = |i: u8| format!("r{}", usize::from(i) % n.max(1));
    let label = |i: u8| LABELS[usize::from(i) % LABELS.len()].to_string();
    match p {
        Prop::Label(i, neg) => format!("{}{}", if *neg { "!" } else { "" }, label(*i)),
        Prop::Region(i, neg) => format!("{}{}", if *neg { "!" } else { "" }, region(*i)),
        Prop::And(i, j) => format!("({} && !{})", label(*i), region(*j)),
        Prop::Or(i, j) => format!("({} || {})", label(*i), region(*j)),
    }
}

fn sub(s: &Sub, n: usize) -> String {
    match s {
        Sub::F(a, b, p) => format!("F{} {}", interval(*a, *b), prop(p, n)),
        Sub::G(a, b, p) => format!("G{} {}", interval(*a, *b), prop(p, n)),
        Sub::U(a, b, p, q) => format!("{} U{} {}", prop(p, n), interval(*a, *b), prop(q, n)),
        Sub::Atom(p) => prop(p, n),
    }
}

fn formula(subs: &[Sub], n: usize) -> String {
    if subs.is_empty() {
        return "true".into();
    }
    subs.iter()
        .take(4)
        .map(|s| sub(s, n))
        .collect::<Vec<_>>()
        .join(" && ")
}

fn text(m: &Mission) -> String {
    let mut t = String::new();
    let n = m.regions.len().clamp(1, 12);
    if m.explicit.is_some() {
        t.push_str("adjacency explicit;\n");
    }
    for (i, r) in m.regions.iter().take(n).enumerate() {
        let (x, y) = (i % 4, i / 4);
        let labels: Vec<&str> = (0..3)
            .filter(|b| r.labels & (1 << b) != 0)
            .map(|b| LABELS[b])
            .collect();
        let l = if labels.is_empty() {
            String::new()
        } else {
            format!(" label {}", labels.join(", "))
        };
        let _ = writeln!(
            t,
            "region r{i} = box [{x}, {y}] .. [{}, {}]{l};",
            x + 1,
            y + 1
        );
    }
    if m.regions.is_empty() {
        t.push_str("region r0 = box [0, 0] .. [1, 1];\n");
    }
    // Every label is declared by some region, so that formulas resolve.
    let _ = writeln!(
        t,
        "region spare = box [0, 5] .. [1, 6] label red, blue, dock;"
    );
    if let Some((a, b)) = m.grid {
        let _ = writeln!(
            t,
            "grid g = box [5, 0] .. [{}, {}] divide [{}, {}];",
            5 + usize::from(a % 5) + 1,
            usize::from(b % 5) + 1,
            usize::from(a % 5) + 1,
            usize::from(b % 5) + 1
        );
    }
    if let Some(ts) = &m.explicit {
        for (a, b, d) in ts.iter().take(24) {
            let (a, b) = (usize::from(*a) % n, usize::from(*b) % n);
            if a != b {
                let _ = writeln!(t, "transition r{a} -> r{b} : {};", time(*d));
            }
        }
    }
    let d = |v: i8| f64::from(v) / 16.0;
    let _ = writeln!(
        t,
        "dynamics p {{ A = [[{}, {}], [{}, {}]]; B = [[1, 0], [0, 1]]; u_max = {}; gain = {}; }}",
        d(m.drift[0]),
        d(m.drift[1]),
        d(m.drift[2]),
        d(m.drift[3]),
        f64::from(m.u_max) / 8.0 + 0.125,
        f64::from(m.gain % 16) + 1.0
    );
    for (i, a) in m.agents.iter().take(3).enumerate() {
        let h =
            a.h.map(|h| format!(" preference {{ h = {}; }}", f64::from(h) / 255.0))
                .unwrap_or_default();
        let _ = writeln!(
            t,
            "agent a{i} {{ dynamics p; start r{}; hard: {}; soft: {};{h} }}",
            usize::from(a.start) % n,
            formula(&a.hard, n),
            formula(&a.soft, n)
        );
    }
    t
}

libfuzzer_sys::fuzz_target!(|m: Mission| {
    let t = text(&m);
    if std::env::var_os("MISSIONC_FUZZ_PRINT").is_some() {
        eprintln!("{t}");
    }
    missionc_compiler::fuzzing::pipeline(&t);
});
