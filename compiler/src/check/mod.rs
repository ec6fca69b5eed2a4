//! Name resolution and every check of LANGUAGE.md "What a checked mission
//! guarantees", from the AST to a [`CheckedMission`].
//!
//! Declarations are collected first (so references may come before them),
//! then every item is checked. All problems are reported, not the first; a
//! mission is returned only when there is no error.

use crate::access::FileError;
use crate::mitl::{self, at_start, location_bound, Normaliser, Part, Spec, StartVerdict};
use crate::model::*;
use crate::overlap::find_overlaps;
use crate::suggest::closest;
use missionc_diagnostics::limits::{
    MAX_COORDINATE, MAX_DIMENSION, MAX_DURATION, MAX_REGIONS, MAX_SUBFORMULAS,
    MAX_SUGGESTION_SEARCHES, MAX_TAHD_LOCATIONS,
};
use missionc_diagnostics::{Code, Diagnostic, Span};
use missionc_grammar::ast::{
    self, Block, Field, FieldValue, Formula, FormulaKind, Ident, Item, Node, Num, Value,
};
use nalgebra::DMatrix;
use std::collections::HashMap;

mod agents;
mod fields;
mod map;
mod names;
mod regions;
pub mod resolution;
mod vacuity;

/// The result of checking a file.
#[derive(Debug)]
pub struct Checked {
    /// The AST, when the file parsed.
    pub ast: Option<ast::Mission>,
    /// The checked mission, when there was no error.
    pub mission: Option<CheckedMission>,
    /// Every diagnostic, sorted by position.
    pub diagnostics: Vec<Diagnostic>,
    /// Every name the checker resolved, when it ran: always for a text
    /// that parsed, and for one with syntax errors when asked
    /// ([`check_parsed_files`], the language server's).
    pub resolution: Option<resolution::Resolution>,
}

impl Checked {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// What `check` runs beyond the language's own checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Search for a plan of every agent and report infeasibility (M052x).
    /// On for `missionc`; tests of earlier stages turn it off.
    pub feasibility: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options { feasibility: true }
    }
}

/// Parses and checks a mission file's text, feasibility included.
pub fn check(source: &str) -> Checked {
    check_with(source, Options::default())
}

/// Parses and checks with the given options.
pub fn check_with(source: &str, options: Options) -> Checked {
    let (ast, mission, mut diagnostics, names) = language(source);
    if let Some(m) = &mission {
        diagnostics.extend(check_models(m, options));
    }
    seal(ast, mission, diagnostics, names, source)
}

/// [`check_with`] keeping the transition systems in `cache`, for the
/// command to plan on ([`ModelCache::wts`]).
pub fn check_cached(source: &str, options: Options, cache: &mut ModelCache) -> Checked {
    check_cached_files(source, options, cache, None)
}

/// [`check_cached`] reading the files a mission names (`map` items)
/// through `files`.
pub fn check_cached_files(
    source: &str,
    options: Options,
    cache: &mut ModelCache,
    files: Option<Files<'_>>,
) -> Checked {
    let (ast, mission, mut diagnostics, names) =
        language_of(source, missionc_grammar::parse(source), files, false);
    if let Some(m) = &mission {
        diagnostics.extend(check_models_cached(m, options, cache));
    }
    seal(ast, mission, diagnostics, names, source)
}

/// The first stage of [`check_with`]: parsing and the language's own checks
/// (names, boxes, overlaps, matrices, formulas), without building any
/// transition system. Fast enough to run on every keystroke (the language
/// server does); [`check_models`] is the second stage.
pub fn check_language(source: &str) -> Checked {
    check_parsed(source, missionc_grammar::parse(source))
}

/// [`check_language`] of a text the caller parsed itself (the language
/// server re-parses only the items an edit touched and splices them in).
/// `parsed` must be what [`missionc_grammar::parse`] gives for `source`.
pub fn check_parsed(source: &str, parsed: missionc_grammar::Parsed) -> Checked {
    check_parsed_files(source, parsed, None)
}

/// [`check_parsed`] reading the files a mission names through `files`.
/// For an editor: with syntax errors the checker still resolves the names
/// of what the parser recovered ([`Checked::resolution`]), so navigation
/// keeps working, but only the syntax errors are reported.
pub fn check_parsed_files(
    source: &str,
    parsed: missionc_grammar::Parsed,
    files: Option<Files<'_>>,
) -> Checked {
    let (ast, mission, diagnostics, names) = language_of(source, parsed, files, true);
    seal(ast, mission, diagnostics, names, source)
}

/// The second stage of [`check_with`], on a mission the first stage passed:
/// the transition-system diagnostics of every plant an agent uses and, with
/// `options.feasibility`, the plan search of every agent. The diagnostics are
/// not yet sorted; [`Checked::extend`] merges them.
pub fn check_models(m: &CheckedMission, options: Options) -> Vec<Diagnostic> {
    check_models_cached(m, options, &mut ModelCache::default())
}

/// [`check_models`], reusing the transition systems of the previous check
/// of the same file where nothing they are built from changed.
pub fn check_models_cached(
    m: &CheckedMission,
    options: Options,
    cache: &mut ModelCache,
) -> Vec<Diagnostic> {
    if !cache.same_inputs(m) {
        // A one-shot cache (a command's) is never asked again: it keeps
        // no copy of the regions to compare the next check with.
        cache.inputs = (!cache.one_shot).then(|| WtsInputs::of(m));
        cache.plants.clear();
    }
    let mut used: Vec<usize> = m.agents.iter().map(|a| a.dynamics).collect();
    used.sort_unstable();
    used.dedup();
    cache
        .plants
        .retain(|(p, _, _)| used.iter().any(|&d| m.dynamics[d] == *p));
    for &d in &used {
        if cache.cancel.is_cancelled() {
            return Vec::new();
        }
        if !cache.plants.iter().any(|(p, _, _)| *p == m.dynamics[d]) {
            let (wts, diags) = crate::wts::Wts::build_cancellable(m, &m.dynamics[d], &cache.cancel);
            if cache.cancel.is_cancelled() {
                return Vec::new(); // possibly incomplete: not cached
            }
            cache.built += 1;
            cache.plants.push((m.dynamics[d].clone(), wts, diags));
        }
    }
    let mut out = Vec::new();
    for &d in &used {
        if let Some((_, _, diags)) = cache.plants.iter().find(|(p, _, _)| *p == m.dynamics[d]) {
            out.extend(diags.iter().cloned());
        }
    }
    if options.feasibility && !out.iter().any(Diagnostic::is_error) {
        // Infeasibility is an input error too (INTERFACES.md, exit code 1).
        out.extend(cache.feasibility(m));
    }
    out
}

/// The transition systems of a file's last check, kept for the next one
/// (the language server checks every version of a file): a plant's system
/// and its diagnostics are reused when everything it is built from is
/// unchanged, spans included (the diagnostics carry them): the regions'
/// names, boxes and spans, the explicit transitions, `adjacency`,
/// `overapprox`, the dimension, and the plant itself.
#[derive(Debug, Default)]
pub struct ModelCache {
    inputs: Option<WtsInputs>,
    plants: Vec<(Dynamics, crate::wts::Wts, Vec<Diagnostic>)>,
    built: usize,
    one_shot: bool,
    /// Polled between transition systems and by the feasibility searches: once
    /// raised, [`check_models_cached`] returns early with incomplete
    /// diagnostics, for the caller to discard (what it built stays cached).
    pub cancel: crate::cancel::Cancel,
}

impl ModelCache {
    /// A cache for one check and the command that follows it (not for the
    /// next version of the file): it builds and keeps the transition
    /// systems, but no copy of the regions to compare a next check with.
    pub fn one_shot() -> ModelCache {
        ModelCache {
            one_shot: true,
            ..ModelCache::default()
        }
    }

    /// The transition system of `plant` built by the last
    /// [`check_models_cached`], if it built one: commands plan on it rather
    /// than build it again.
    pub fn wts(&self, plant: &Dynamics) -> Option<&crate::wts::Wts> {
        self.plants
            .iter()
            .find(|(p, _, _)| p == plant)
            .map(|(_, w, _)| w)
    }

    /// The feasibility diagnostics of `m` (those `check` gives after a
    /// clean model stage), on the transition systems this cache holds.
    pub fn feasibility(&self, m: &CheckedMission) -> Vec<Diagnostic> {
        let plants: HashMap<usize, &crate::wts::Wts> = m
            .agents
            .iter()
            .filter_map(|a| self.wts(&m.dynamics[a.dynamics]).map(|w| (a.dynamics, w)))
            .collect();
        crate::plan::check_feasibility(m, &plants, &self.cancel)
    }

    /// How many transition systems this cache has built so far.
    pub fn built(&self) -> usize {
        self.built
    }

    fn same_inputs(&self, m: &CheckedMission) -> bool {
        let Some(i) = &self.inputs else {
            return false;
        };
        i.adjacency_auto == m.adjacency_auto
            && i.overapprox == m.overapprox
            && i.dimension == m.dimension
            && i.transitions == m.transitions
            && i.regions.same_geometry(&m.regions)
    }
}

/// What every plant's transition system is built from, besides the plant.
#[derive(Debug)]
struct WtsInputs {
    regions: Regions,
    transitions: Vec<Transition>,
    adjacency_auto: bool,
    overapprox: f64,
    dimension: usize,
}

impl WtsInputs {
    fn of(m: &CheckedMission) -> WtsInputs {
        WtsInputs {
            regions: m.regions.clone(),
            transitions: m.transitions.clone(),
            adjacency_auto: m.adjacency_auto,
            overapprox: m.overapprox,
            dimension: m.dimension,
        }
    }
}

impl Checked {
    /// Adds second-stage diagnostics ([`check_models`]) to a first-stage
    /// result ([`check_language`]) of the same `source`: the result is what
    /// [`check_with`] gives, up to the count in the "more diagnostics"
    /// summary when more than the cap were reported.
    pub fn extend(self, more: Vec<Diagnostic>, source: &str) -> Checked {
        if more.is_empty() {
            return self;
        }
        let mut diagnostics = self.diagnostics;
        diagnostics.retain(|d| d.code != Code::TooManyDiagnostics);
        diagnostics.extend(more);
        seal(self.ast, self.mission, diagnostics, self.resolution, source)
    }
}

/// What the language stage gives: the AST, the mission (without errors),
/// the unsorted diagnostics and the names the checker resolved.
type Language = (
    Option<ast::Mission>,
    Option<CheckedMission>,
    Vec<Diagnostic>,
    Option<resolution::Resolution>,
);

/// Parsing and the language checks, with unsorted diagnostics.
fn language(source: &str) -> Language {
    language_of(source, missionc_grammar::parse(source), None, false)
}

/// The language checks of a parse of `source`, with unsorted diagnostics;
/// on a tree with syntax errors only when `names_on_errors` (an editor's),
/// and then only for the names.
fn language_of<'s>(
    source: &'s str,
    parsed: missionc_grammar::Parsed,
    files: Option<Files<'s>>,
    names_on_errors: bool,
) -> Language {
    let has_errors = parsed.has_errors();
    let Some(ast) = parsed.mission else {
        return (None, None, parsed.diagnostics, None);
    };
    if has_errors && !names_on_errors {
        // Semantic checks on a recovered tree would mostly repeat the
        // syntax errors; fix those first.
        return (Some(ast), None, parsed.diagnostics, None);
    }
    let mut cx = Checker::new(source);
    cx.files = files;
    let mission = cx.run(&ast);
    let names = std::mem::take(&mut cx.names);
    cx.resolution.seal(names);
    let resolution = Some(cx.resolution);
    if has_errors {
        // The names only: the semantic diagnostics of a recovered tree
        // would mostly repeat the syntax errors.
        return (Some(ast), None, parsed.diagnostics, resolution);
    }
    let mut diagnostics = parsed.diagnostics;
    diagnostics.append(&mut cx.diags);
    let no_errors = !diagnostics.iter().any(Diagnostic::is_error);
    (
        Some(ast),
        mission.filter(|_| no_errors),
        diagnostics,
        resolution,
    )
}

/// Sorts and caps the diagnostics; keeps the mission only without errors.
fn seal(
    ast: Option<ast::Mission>,
    mission: Option<CheckedMission>,
    diagnostics: Vec<Diagnostic>,
    resolution: Option<resolution::Resolution>,
    source: &str,
) -> Checked {
    let diagnostics = missionc_diagnostics::finish(diagnostics, source);
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Checked {
        ast,
        mission: if ok { mission } else { None },
        diagnostics,
        resolution,
    }
}

/// Builds the transition system of every plant an agent uses, for its
/// diagnostics (rank of `B`, closed loops that leave their regions or never
/// arrive).
struct Checker<'s> {
    source: &'s str,
    diags: Vec<Diagnostic>,
    suggestions_left: usize,
    regions: Regions,
    /// Regions whose box passed its checks (the others are named only).
    valid_box: Vec<bool>,
    labels: Vec<Label>,
    names: names::Names,
    /// What every name resolved to, for the language server.
    resolution: resolution::Resolution,
    dimension: Option<(usize, Span)>,
    region_limit_hit: bool,
    /// Pixels the mission's map and label images may still decode
    /// ([`crate::map::MAX_MISSION_PIXELS`] in all).
    image_pixels: u64,
    /// The cell blocks of `grid` and `map` items declared so far.
    grids: Vec<crate::model::GridBlock>,
    /// Reads the files of `map` items (paths relative to the mission
    /// file); without it a map is an error.
    files: Option<Files<'s>>,
}

/// Reads a file a mission names (a `map`'s YAML or image), by its path
/// relative to the mission file: the bytes, or why not (a path outside the
/// file-access root, [`crate::access`], is [`FileError::Outside`]).
pub type Files<'a> = &'a (dyn Fn(&str) -> Result<Vec<u8>, FileError> + Sync);

fn field_name(f: &Node<Field>) -> &str {
    &f.node.name.node
}

/// A block's fields by name, after unknown and repeated ones were reported.
struct Fields<'a> {
    map: HashMap<&'a str, &'a Node<Field>>,
}

impl<'a> Fields<'a> {
    fn get(&self, name: &str) -> Option<&'a Node<Field>> {
        self.map.get(name).copied()
    }
}

impl<'s> Checker<'s> {
    fn new(source: &'s str) -> Checker<'s> {
        Checker {
            source,
            diags: Vec::new(),
            suggestions_left: MAX_SUGGESTION_SEARCHES,
            regions: Regions::default(),
            valid_box: Vec::new(),
            labels: Vec::new(),
            names: names::Names::default(),
            resolution: resolution::Resolution::default(),
            dimension: None,
            region_limit_hit: false,
            image_pixels: crate::map::MAX_MISSION_PIXELS,
            grids: Vec::new(),
            files: None,
        }
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Spends one of the file's "did you mean" searches, if any are left.
    fn may_suggest(&mut self) -> bool {
        let ok = self.suggestions_left > 0;
        self.suggestions_left = self.suggestions_left.saturating_sub(1);
        ok
    }

    /// The closest candidate to a misspelt name, if a search is left.
    fn suggest<'a>(
        &mut self,
        wanted: &str,
        candidates: impl IntoIterator<Item = &'a str>,
    ) -> Option<String> {
        if !self.may_suggest() {
            return None;
        }
        closest(wanted, candidates).map(str::to_string)
    }

    // ----- declarations -------------------------------------------------

    fn run(&mut self, ast: &ast::Mission) -> Option<CheckedMission> {
        // Pass 1: regions (grids expanded), then labels.
        // Inline labels: each use with the regions it names.
        let mut inline: Vec<(Ident, Vec<RegionId>)> = Vec::new();
        for item in &ast.items {
            match &item.node {
                Item::Region(r) => {
                    let bx = self.check_box(&r.min, &r.max);
                    if let Some(id) =
                        self.declare_region(r.name.node.as_str().into(), r.name.span, bx)
                    {
                        self.resolution
                            .declare(r.name.span, resolution::Target::Region(id));
                        self.resolution.run(id, 1, r.name.span, 0);
                        inline.extend(r.labels.iter().map(|l| (l.clone(), vec![id])));
                    }
                }
                Item::Grid(g) => {
                    let ids = self.grid(g);
                    for l in &g.labels {
                        inline.push((l.clone(), ids.clone()));
                    }
                }
                Item::Map(b) => self.map(b, &mut inline),
                _ => {}
            }
        }
        self.declare_labels(ast, &inline);
        let box_errors = self.diags.iter().any(|d| {
            matches!(
                d.code,
                Code::DimensionMismatch | Code::DimensionTooLarge | Code::TooManyRegions
            )
        });
        if !box_errors {
            self.overlaps();
        }

        // Pass 2: everything else, in file order; declarations of dynamics
        // and agents first so that references may come before them.
        let mut dyn_names: HashMap<String, (usize, Span)> = HashMap::new();
        let mut agent_names: HashMap<String, (usize, Span)> = HashMap::new();
        let (mut dyn_items, mut agent_items) = (Vec::new(), Vec::new());
        for item in &ast.items {
            match &item.node {
                Item::Dynamics(b) => {
                    if let Some(n) = &b.name {
                        if self.unique(&mut dyn_names, n, "dynamics", dyn_items.len()) {
                            dyn_items.push((b, n));
                        }
                    }
                }
                Item::Agent(b) => {
                    if let Some(n) = &b.name {
                        if self.unique(&mut agent_names, n, "agent", agent_items.len()) {
                            agent_items.push((b, n));
                        }
                    }
                }
                _ => {}
            }
        }
        self.resolution.blocks(&dyn_names, &agent_names);
        let dynamics: Vec<Option<Dynamics>> =
            dyn_items.iter().map(|(b, n)| self.dynamics(b, n)).collect();
        let plants: Vec<Option<f64>> = dynamics
            .iter()
            .map(|d| d.as_ref().map(|d| d.u_max))
            .collect();
        let agents: Vec<Option<Agent>> = agent_items
            .iter()
            .map(|(b, n)| self.agent(b, n, &dyn_names, &plants))
            .collect();

        let mut name = None;
        let (mut first_mission, mut first_adj, mut first_over, mut first_sim) =
            (None, None, None, None);
        let mut adjacency_auto = true;
        let mut overapprox = 1.0;
        let mut transitions = Vec::new();
        let mut operators = Vec::new();
        let mut operator_names: HashMap<String, (usize, Span)> = HashMap::new();
        let mut simulation = Some(Simulation::default());
        for item in &ast.items {
            let span = item.span;
            match &item.node {
                Item::Mission { name: n } => {
                    self.once(&mut first_mission, span, "mission");
                    name.get_or_insert_with(|| n.node.clone());
                }
                Item::Adjacency { auto } => {
                    self.once(&mut first_adj, span, "adjacency");
                    adjacency_auto = *auto;
                }
                Item::Overapprox { factor } => {
                    self.once(&mut first_over, span, "overapprox");
                    if !factor.node.is_finite() {
                        self.non_finite(factor);
                    } else if factor.node < 1.0 {
                        self.push(
                            Diagnostic::new(
                                Code::OutOfRange,
                                factor.span,
                                format!("`overapprox` must be at least 1, found {}", factor.node),
                            )
                            .help("the factor over-approximates durations, so it is 1 or more"),
                        );
                    } else {
                        overapprox = factor.node;
                    }
                }
                Item::Transition {
                    from,
                    to,
                    both_ways,
                    duration,
                } => {
                    let f = self.resolve_region(from);
                    let t = self.resolve_region(to);
                    let d = if !duration.node.is_finite() {
                        self.non_finite(duration);
                        None
                    } else if duration.node <= 0.0 || duration.node > MAX_DURATION {
                        self.push(
                            Diagnostic::new(
                                Code::OutOfRange,
                                duration.span,
                                format!(
                                    "a duration must be positive and at most {MAX_DURATION:e} s, found {}",
                                    if duration.node.abs() >= 1e15 {
                                        format!("{:e}", duration.node)
                                    } else {
                                        duration.node.to_string()
                                    }
                                ),
                            )
                            .help("give the time the transition takes, such as `0.05`"),
                        );
                        None
                    } else {
                        Some(duration.node)
                    };
                    if let (Some(f), Some(t)) = (f, t) {
                        if f == t {
                            self.push(
                                Diagnostic::new(Code::SelfTransition, span, format!("transition from `{}` to itself", from.node))
                                    .help("the transition system has no self-loops; remove this transition"),
                            );
                        } else if let Some(d) = d {
                            transitions.push(Transition {
                                from: f,
                                to: t,
                                duration: d,
                                span,
                            });
                            if *both_ways {
                                transitions.push(Transition {
                                    from: t,
                                    to: f,
                                    duration: d,
                                    span,
                                });
                            }
                        }
                    }
                }
                Item::Operator(b) => {
                    if let Some(n) = &b.name {
                        if self.unique(&mut operator_names, n, "operator", operators.len()) {
                            operators.push(self.operator(b, n, &agent_names));
                        }
                    }
                }
                Item::Simulation(b) => {
                    self.once(&mut first_sim, span, "simulation");
                    if first_sim == Some(span) {
                        simulation = self.simulation(b);
                    }
                }
                _ => {}
            }
        }

        let dimension = self.dimension.map_or_else(
            || dynamics.iter().flatten().next().map_or(0, |d| d.a.nrows()),
            |d| d.0,
        );
        self.resolution.labels(&self.labels);
        Some(CheckedMission {
            name,
            dimension,
            regions: std::mem::take(&mut self.regions),
            labels: std::mem::take(&mut self.labels),
            transitions,
            adjacency_auto,
            overapprox,
            dynamics: dynamics.into_iter().collect::<Option<Vec<_>>>()?,
            agents: agents.into_iter().collect::<Option<Vec<_>>>()?,
            operators: operators.into_iter().collect::<Option<Vec<_>>>()?,
            simulation: simulation?,
            grids: std::mem::take(&mut self.grids),
        })
    }
}

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn box_text(min: &[f64], max: &[f64]) -> String {
    let v = |x: &[f64]| {
        x.iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!("[{}] .. [{}]", v(min), v(max))
}

/// Whether `[lo, hi]` has an extent arithmetic can work with: `hi` above
/// `lo` by more than rounding at their magnitude (64 ulps), and by more than
/// the subnormal range, where widths, centres and durations lose all
/// precision.
fn has_extent(lo: f64, hi: f64) -> bool {
    let w = hi - lo;
    let scale = lo.abs().max(hi.abs());
    w.is_finite()
        && w > 64.0 * f64::EPSILON * scale
        && w > f64::MIN_POSITIVE * 4_503_599_627_370_496.0
}
