//! Name resolution and every check of LANGUAGE.md "What a checked mission
//! guarantees", from the AST to a [`CheckedMission`].
//!
//! Declarations are collected first (so references may come before them),
//! then every item is checked. All problems are reported, not the first; a
//! mission is returned only when there is no error.

use crate::mitl::{self, at_start, location_bound, Normaliser, Part, Spec, StartVerdict};
use crate::model::*;
use crate::overlap::find_overlaps;
use crate::suggest::closest;
use missionc_diagnostics::limits::{
    MAX_DIMENSION, MAX_REGIONS, MAX_SUBFORMULAS, MAX_SUGGESTION_SEARCHES, MAX_TAHD_LOCATIONS,
};
use missionc_diagnostics::{Code, Diagnostic, Span};
use missionc_grammar::ast::{
    self, Block, Field, FieldValue, Formula, FormulaKind, Ident, Item, Node, Num, Value,
};
use nalgebra::DMatrix;
use std::collections::HashMap;

/// The result of checking a file.
#[derive(Debug)]
pub struct Checked {
    /// The AST, when the file parsed.
    pub ast: Option<ast::Mission>,
    /// The checked mission, when there was no error.
    pub mission: Option<CheckedMission>,
    /// Every diagnostic, sorted by position.
    pub diagnostics: Vec<Diagnostic>,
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
    let (ast, mission, mut diagnostics) = language(source);
    if let Some(m) = &mission {
        diagnostics.extend(check_models(m, options));
    }
    seal(ast, mission, diagnostics, source)
}

/// [`check_with`] keeping the transition systems in `cache`, for the
/// command to plan on ([`ModelCache::wts`]).
pub fn check_cached(source: &str, options: Options, cache: &mut ModelCache) -> Checked {
    let (ast, mission, mut diagnostics) = language(source);
    if let Some(m) = &mission {
        diagnostics.extend(check_models_cached(m, options, cache));
    }
    seal(ast, mission, diagnostics, source)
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
    let (ast, mission, diagnostics) = language_of(source, parsed);
    seal(ast, mission, diagnostics, source)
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
        cache.inputs = Some(WtsInputs::of(m));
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
    let mut plants = HashMap::new();
    for &d in &used {
        if let Some((_, wts, diags)) = cache.plants.iter().find(|(p, _, _)| *p == m.dynamics[d]) {
            out.extend(diags.iter().cloned());
            plants.insert(d, wts);
        }
    }
    if options.feasibility && !out.iter().any(Diagnostic::is_error) {
        // Infeasibility is an input error too (INTERFACES.md, exit code 1).
        out.extend(crate::plan::check_feasibility(m, &plants, &cache.cancel));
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
    /// Polled between transition systems and by the feasibility searches: once
    /// raised, [`check_models_cached`] returns early with incomplete
    /// diagnostics, for the caller to discard (what it built stays cached).
    pub cancel: crate::cancel::Cancel,
}

impl ModelCache {
    /// The transition system of `plant` built by the last
    /// [`check_models_cached`], if it built one: commands plan on it rather
    /// than build it again.
    pub fn wts(&self, plant: &Dynamics) -> Option<&crate::wts::Wts> {
        self.plants
            .iter()
            .find(|(p, _, _)| p == plant)
            .map(|(_, w, _)| w)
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
            && i.regions.len() == m.regions.len()
            && i.regions.iter().zip(&m.regions).all(|(a, b)| {
                a.name == b.name && a.min == b.min && a.max == b.max && a.span == b.span
            })
    }
}

/// What every plant's transition system is built from, besides the plant.
#[derive(Debug)]
struct WtsInputs {
    regions: Vec<Region>,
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
        seal(self.ast, self.mission, diagnostics, source)
    }
}

/// Parsing and the language checks, with unsorted diagnostics.
fn language(
    source: &str,
) -> (
    Option<ast::Mission>,
    Option<CheckedMission>,
    Vec<Diagnostic>,
) {
    language_of(source, missionc_grammar::parse(source))
}

/// The language checks of a parse of `source`, with unsorted diagnostics.
fn language_of(
    source: &str,
    parsed: missionc_grammar::Parsed,
) -> (
    Option<ast::Mission>,
    Option<CheckedMission>,
    Vec<Diagnostic>,
) {
    let has_errors = parsed.has_errors();
    let Some(ast) = parsed.mission else {
        return (None, None, parsed.diagnostics);
    };
    if has_errors {
        // Semantic checks on a recovered tree would mostly repeat the
        // syntax errors; fix those first.
        return (Some(ast), None, parsed.diagnostics);
    }
    let mut cx = Checker::new(source);
    let mission = cx.run(&ast);
    let mut diagnostics = parsed.diagnostics;
    diagnostics.append(&mut cx.diags);
    let no_errors = !diagnostics.iter().any(Diagnostic::is_error);
    (Some(ast), mission.filter(|_| no_errors), diagnostics)
}

/// Sorts and caps the diagnostics; keeps the mission only without errors.
fn seal(
    ast: Option<ast::Mission>,
    mission: Option<CheckedMission>,
    diagnostics: Vec<Diagnostic>,
    source: &str,
) -> Checked {
    let diagnostics = missionc_diagnostics::finish(diagnostics, source);
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Checked {
        ast,
        mission: if ok { mission } else { None },
        diagnostics,
    }
}

/// Builds the transition system of every plant an agent uses, for its
/// diagnostics (rank of `B`, closed loops that leave their regions or never
/// arrive).
struct Checker<'s> {
    source: &'s str,
    diags: Vec<Diagnostic>,
    suggestions_left: usize,
    regions: Vec<Region>,
    /// Regions whose box passed its checks (the others are named only).
    valid_box: Vec<bool>,
    labels: Vec<Label>,
    names: HashMap<String, (Prop, Span)>,
    dimension: Option<(usize, Span)>,
    region_limit_hit: bool,
}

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
            regions: Vec::new(),
            valid_box: Vec::new(),
            labels: Vec::new(),
            names: HashMap::new(),
            dimension: None,
            region_limit_hit: false,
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

    fn check_box(
        &mut self,
        min: &Node<Vec<Num>>,
        max: &Node<Vec<Num>>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = min.node.len();
        if n == 0 || max.node.is_empty() {
            let at = if n == 0 { min.span } else { max.span };
            self.push(Diagnostic::new(
                Code::DimensionMismatch,
                at,
                "a box corner needs at least one coordinate",
            ));
            return None;
        }
        if n != max.node.len() {
            self.push(
                Diagnostic::new(
                    Code::DimensionMismatch,
                    max.span,
                    format!("box corners differ in length: {} and {}", n, max.node.len()),
                )
                .label(format!("{} coordinates", max.node.len()))
                .with(min.span, format!("{n} coordinates")),
            );
            return None;
        }
        if n > MAX_DIMENSION {
            self.push(
                Diagnostic::new(
                    Code::DimensionTooLarge,
                    min.span,
                    format!("box has {n} dimensions, more than the limit of {MAX_DIMENSION}"),
                )
                .help("missions describe workspaces of at most 16 dimensions"),
            );
            return None;
        }
        match self.dimension {
            None => self.dimension = Some((n, min.span.to(max.span))),
            Some((d, first)) if d != n => {
                self.push(
                    Diagnostic::new(
                        Code::DimensionMismatch,
                        min.span.to(max.span),
                        format!("box has {n} dimensions, but the mission has {d}"),
                    )
                    .label(format!("{n}-dimensional"))
                    .with(first, format!("the first region sets the dimension to {d}")),
                );
                return None;
            }
            Some(_) => {}
        }
        let mut ok = true;
        for c in min.node.iter().chain(max.node.iter()) {
            if !c.node.is_finite() {
                self.non_finite(c);
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        let lo: Vec<f64> = min.node.iter().map(|c| c.node).collect();
        let hi: Vec<f64> = max.node.iter().map(|c| c.node).collect();
        for k in 0..n {
            if !has_extent(lo[k], hi[k]) {
                self.push(
                    Diagnostic::new(
                        Code::EmptyExtent,
                        min.node[k].span.to(max.node[k].span),
                        if lo[k] >= hi[k] {
                            format!(
                                "box has no extent along axis {k}: min {} is not below max {}",
                                lo[k], hi[k]
                            )
                        } else {
                            format!(
                                "box is too thin along axis {k} for floating point: {:e} wide at {}",
                                hi[k] - lo[k],
                                lo[k]
                            )
                        },
                    )
                    .with(min.node[k].span, "min")
                    .with(max.node[k].span, "max")
                    .help("write the minimum corner first: `box [min…] .. [max…]`"),
                );
                ok = false;
            }
        }
        ok.then_some((lo, hi))
    }

    fn non_finite(&mut self, c: &Num) {
        let text = self.source.get(c.span.start..c.span.end).unwrap_or("");
        let help = if text == "inf" || text == "∞" {
            "`inf` may only be the upper end of an interval"
        } else {
            "numbers must be finite (below about 1.8e308)"
        };
        self.push(
            Diagnostic::new(
                Code::NonFinite,
                c.span,
                format!("`{text}` is not a finite number"),
            )
            .help(help),
        );
    }

    fn declare_name(&mut self, name: &str, prop: Prop, span: Span) -> bool {
        if let Some(&(other, first)) = self.names.get(name) {
            let kind = |p: Prop| {
                if matches!(p, Prop::Region(_)) {
                    "region"
                } else {
                    "label"
                }
            };
            self.push(
                Diagnostic::new(
                    Code::DuplicateName,
                    span,
                    format!("`{name}` is declared twice"),
                )
                .label(format!("declared again as a {}", kind(prop)))
                .with(first, format!("first declared here as a {}", kind(other)))
                .help("regions and labels share one namespace; rename one of them"),
            );
            return false;
        }
        self.names.insert(name.to_string(), (prop, span));
        true
    }

    fn declare_region(
        &mut self,
        name: String,
        span: Span,
        bx: Option<(Vec<f64>, Vec<f64>)>,
    ) -> Option<RegionId> {
        if self.regions.len() >= MAX_REGIONS {
            if !self.region_limit_hit {
                self.region_limit_hit = true;
                self.push(
                    Diagnostic::new(
                        Code::TooManyRegions,
                        span,
                        format!("more than {MAX_REGIONS} regions"),
                    )
                    .help("coarsen the partition"),
                );
            }
            return None;
        }
        let id = RegionId(self.regions.len() as u32);
        if !self.declare_name(&name, Prop::Region(id), span) {
            return None;
        }
        let valid = bx.is_some();
        let (min, max) = bx.unwrap_or_default();
        self.regions.push(Region {
            name,
            min,
            max,
            labels: Vec::new(),
            span,
        });
        self.valid_box.push(valid);
        Some(id)
    }

    fn grid(&mut self, g: &ast::Grid) -> Vec<RegionId> {
        let bx = self.check_box(&g.min, &g.max);
        let dims = g.min.node.len();
        let mut counts = Vec::with_capacity(g.divide.node.len().min(MAX_DIMENSION));
        let mut ok = true;
        if g.divide.node.len() != dims {
            self.push(
                Diagnostic::new(
                    Code::BadGridDivide,
                    g.divide.span,
                    format!(
                        "`divide` has {} counts for a {dims}-dimensional box",
                        g.divide.node.len()
                    ),
                )
                .help(format!("give one cell count per axis, {dims} in all")),
            );
            return Vec::new();
        }
        for c in &g.divide.node {
            let v = c.node;
            if !(v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= MAX_REGIONS as f64) {
                let text = self.source.get(c.span.start..c.span.end).unwrap_or("");
                self.push(
                    Diagnostic::new(
                        Code::BadGridDivide,
                        c.span,
                        format!("cell count `{text}` is not a positive whole number"),
                    )
                    .help("write the number of cells along the axis, such as `4`"),
                );
                ok = false;
            } else {
                counts.push(v as usize);
            }
        }
        if !ok {
            return Vec::new();
        }
        // Cells too thin for floating point: their corners, computed as the
        // regions' are, must still be apart.
        if let Some((lo, hi)) = &bx {
            for (k, &c) in counts.iter().enumerate() {
                let at = |i: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / c as f64;
                if (0..c).any(|i| !has_extent(at(i), at(i + 1))) {
                    self.push(
                        Diagnostic::new(
                            Code::EmptyExtent,
                            g.divide.node[k].span,
                            format!(
                                "{c} cells along axis {k} of a box {:e} wide have no extent in floating point",
                                hi[k] - lo[k]
                            ),
                        )
                        .help("use fewer cells or a larger box"),
                    );
                    return Vec::new();
                }
            }
        }
        let total = counts.iter().try_fold(1usize, |acc, &c| acc.checked_mul(c));
        let room = MAX_REGIONS - self.regions.len().min(MAX_REGIONS);
        match total {
            Some(t) if t <= room => {}
            _ => {
                let shown = total.map_or_else(|| "too many".to_string(), |t| t.to_string());
                self.region_limit_hit = true;
                self.push(
                    Diagnostic::new(
                        Code::TooManyRegions,
                        g.divide.span,
                        format!("grid has {shown} cells, more than the {room} regions left of the limit of {MAX_REGIONS}"),
                    )
                    .help("coarsen the grid"),
                );
                return Vec::new();
            }
        }
        let mut ids = Vec::new();
        let mut idx = vec![0usize; dims];
        let total = total.unwrap_or(0);
        for _ in 0..total {
            let name = cell_name(&g.name.node, idx.iter().map(|i| i + 1));
            let cell = bx.as_ref().map(|(lo, hi)| cell_box(lo, hi, &counts, &idx));
            if let Some(id) = self.declare_region(name, g.name.span, cell) {
                ids.push(id);
            }
            // Odometer over the cell index, last axis fastest.
            for k in (0..dims).rev() {
                idx[k] += 1;
                if idx[k] < counts[k] {
                    break;
                }
                idx[k] = 0;
            }
        }
        ids
    }

    fn resolve_region(&mut self, r: &Ident) -> Option<RegionId> {
        match self.names.get(&r.node) {
            Some(&(Prop::Region(id), _)) => Some(id),
            Some(&(Prop::Label(_), decl)) => {
                self.push(
                    Diagnostic::new(
                        Code::LabelNotRegion,
                        r.span,
                        format!("`{}` is a label, not a region", r.node),
                    )
                    .label("a region is expected here")
                    .with(decl, "declared as a label here")
                    .help("name one of the label's regions"),
                );
                None
            }
            None => {
                let fix = if self.may_suggest() {
                    closest(&r.node, self.regions.iter().map(|r| r.name.as_str()))
                        .map(str::to_string)
                } else {
                    None
                };
                self.push(
                    Diagnostic::new(
                        Code::UnknownRegion,
                        r.span,
                        format!("unknown region `{}`", r.node),
                    )
                    .label("not declared")
                    .did_you_mean(fix),
                );
                None
            }
        }
    }

    fn declare_labels(&mut self, ast: &ast::Mission, inline: &[(Ident, RegionId)]) {
        // Label declarations, in order of first appearance (items and inline uses).
        /// (position, label, listed regions, inline region)
        type Decl<'b> = (usize, &'b Ident, Option<&'b [Ident]>, Option<RegionId>);
        let mut order: Vec<Decl<'_>> = Vec::new();
        for item in &ast.items {
            if let Item::Label { name, regions } = &item.node {
                order.push((name.span.start, name, Some(regions), None));
            }
        }
        for (name, r) in inline {
            order.push((name.span.start, name, None, Some(*r)));
        }
        order.sort_by_key(|o| o.0);
        let mut ids: HashMap<String, LabelId> = HashMap::new();
        let mut members: Vec<Vec<RegionId>> = Vec::new();
        for (_, name, list, region) in order {
            let id = match ids.get(&name.node) {
                Some(&id) => id,
                None => {
                    let id = LabelId(self.labels.len() as u32);
                    if !self.declare_name(&name.node, Prop::Label(id), name.span) {
                        continue;
                    }
                    ids.insert(name.node.clone(), id);
                    self.labels.push(Label {
                        name: name.node.clone(),
                        regions: Vec::new(),
                        span: name.span,
                    });
                    members.push(Vec::new());
                    id
                }
            };
            if let Some(r) = region {
                members[id.0 as usize].push(r);
            }
            for r in list.unwrap_or_default() {
                if let Some(rid) = self.resolve_region(r) {
                    members[id.0 as usize].push(rid);
                }
            }
        }
        for (i, mut m) in members.into_iter().enumerate() {
            m.sort_unstable();
            m.dedup();
            for &r in &m {
                self.regions[r.0 as usize].labels.push(LabelId(i as u32));
            }
            self.labels[i].regions = m;
        }
        for r in &mut self.regions {
            r.labels.sort_unstable();
            r.labels.dedup();
        }
    }

    fn overlaps(&mut self) {
        let ids: Vec<usize> = (0..self.regions.len())
            .filter(|&i| self.valid_box[i])
            .collect();
        let mins: Vec<&[f64]> = ids
            .iter()
            .map(|&i| self.regions[i].min.as_slice())
            .collect();
        let maxs: Vec<&[f64]> = ids
            .iter()
            .map(|&i| self.regions[i].max.as_slice())
            .collect();
        const SHOWN: usize = 10;
        let found = find_overlaps(&mins, &maxs, SHOWN);
        for (a, b) in found {
            let (ra, rb) = (&self.regions[ids[a]], &self.regions[ids[b]]);
            let d = Diagnostic::new(
                Code::OverlappingRegions,
                rb.span,
                format!("regions `{}` and `{}` overlap", rb.name, ra.name),
            )
            .label(format!("`{}` is {}", rb.name, box_text(&rb.min, &rb.max)))
            .with(
                ra.span,
                format!("`{}` is {}", ra.name, box_text(&ra.min, &ra.max)),
            )
            .help("regions may touch but not share interior points; shrink or move one of them");
            self.push(d);
        }
    }

    // ----- fields ---------------------------------------------------------

    fn fields<'a>(&mut self, what: &str, fields: &'a [Node<Field>], known: &[&str]) -> Fields<'a> {
        let mut map: HashMap<&'a str, &'a Node<Field>> = HashMap::new();
        for f in fields {
            if matches!(f.node.value, FieldValue::Error) {
                continue;
            }
            let name = field_name(f);
            if !known.contains(&name) {
                let fix = self.suggest(name, known.iter().copied());
                self.push(
                    Diagnostic::new(
                        Code::UnknownField,
                        f.node.name.span,
                        format!("unknown field `{name}` in {what}"),
                    )
                    .label("not a field here")
                    .help(format!("the fields of {what} are {}", list(known)))
                    .did_you_mean(fix),
                );
                continue;
            }
            if let Some(first) = map.get(name) {
                let first = first.node.name.span;
                self.push(
                    Diagnostic::new(
                        Code::RepeatedField,
                        f.node.name.span,
                        format!("field `{name}` given twice"),
                    )
                    .label("given again")
                    .with(first, "first given here")
                    .help("remove one of them"),
                );
                continue;
            }
            map.insert(name, f);
        }
        Fields { map }
    }

    fn required<'a>(
        &mut self,
        set: &Fields<'a>,
        name: &str,
        what: &str,
        at: Span,
        example: &str,
    ) -> Option<&'a Node<Field>> {
        let f = set.get(name);
        if f.is_none() {
            self.push(
                Diagnostic::new(
                    Code::MissingField,
                    at,
                    format!("{what} has no `{name}` field"),
                )
                .label(format!("`{name}` is required"))
                .help(format!("add `{example}`")),
            );
        }
        f
    }

    fn wrong_kind(&mut self, f: &Node<Field>, wants: &str, example: &str) {
        self.push(
            Diagnostic::new(
                Code::WrongValueKind,
                f.span,
                format!("`{}` takes {wants}", field_name(f)),
            )
            .label("not the right kind of value")
            .help(format!("write `{example}`")),
        );
    }

    fn value<'a>(&self, f: &'a Node<Field>) -> Option<&'a Node<Value>> {
        match &f.node.value {
            FieldValue::Assign(v) | FieldValue::Bare(v) => Some(v),
            _ => None,
        }
    }

    fn number(&mut self, f: &Node<Field>) -> Option<(f64, Span)> {
        let name = field_name(f).to_string();
        match self.value(f).map(|v| (&v.node, v.span)) {
            Some((Value::Number(x), span)) => {
                if x.is_finite() {
                    Some((*x, span))
                } else {
                    self.non_finite(&Node { node: *x, span });
                    None
                }
            }
            _ => {
                self.wrong_kind(f, "a number", &format!("{name} = 1.0;"));
                None
            }
        }
    }

    /// A number field that must satisfy `ok`; `rule` says the range.
    fn ranged(
        &mut self,
        set: &Fields<'_>,
        name: &str,
        ok: impl Fn(f64) -> bool,
        rule: &str,
    ) -> Option<Option<f64>> {
        let Some(f) = set.get(name) else {
            return Some(None);
        };
        let (x, span) = self.number(f)?;
        if !ok(x) {
            self.push(
                Diagnostic::new(
                    Code::OutOfRange,
                    span,
                    format!("`{name}` must be {rule}, found {x}"),
                )
                .label("out of range")
                .help(format!("give `{name}` a value {rule}")),
            );
            return None;
        }
        Some(Some(x))
    }

    fn name_field(&mut self, f: &Node<Field>, example: &str) -> Option<Ident> {
        match self.value(f) {
            Some(Node {
                node: Value::Name(n),
                span,
            }) => Some(Node {
                node: n.clone(),
                span: *span,
            }),
            _ => {
                self.wrong_kind(f, "a name", example);
                None
            }
        }
    }

    fn matrix(&mut self, f: &Node<Field>) -> Option<(DMatrix<f64>, Span)> {
        let name = field_name(f).to_string();
        let example = format!("{name} = [[1, 0], [0, 1]];");
        let Some(Node {
            node: Value::List(rows),
            span,
        }) = self.value(f)
        else {
            self.wrong_kind(f, "a matrix (a list of rows)", &example);
            return None;
        };
        let span = *span;
        let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
        for row in rows {
            let Value::List(cells) = &row.node else {
                self.wrong_kind(f, "a matrix (a list of rows)", &example);
                return None;
            };
            let mut r = Vec::with_capacity(cells.len());
            for c in cells {
                match c.node {
                    Value::Number(x) if x.is_finite() => r.push(x),
                    Value::Number(x) => {
                        self.non_finite(&Node {
                            node: x,
                            span: c.span,
                        });
                        return None;
                    }
                    _ => {
                        self.wrong_kind(f, "a matrix of numbers", &example);
                        return None;
                    }
                }
            }
            data.push(r);
        }
        let cols = data.first().map_or(0, Vec::len);
        if data.is_empty() || cols == 0 {
            self.push(
                Diagnostic::new(Code::MatrixShape, span, format!("`{name}` is empty"))
                    .help(format!("write `{example}`")),
            );
            return None;
        }
        if let Some((i, r)) = data.iter().enumerate().find(|(_, r)| r.len() != cols) {
            self.push(
                Diagnostic::new(
                    Code::MatrixShape,
                    rows[i].span,
                    format!(
                        "row {} of `{name}` has {} entries, the first row has {cols}",
                        i + 1,
                        r.len()
                    ),
                )
                .help("every row of a matrix has the same length"),
            );
            return None;
        }
        let m = DMatrix::from_fn(data.len(), cols, |i, j| data[i][j]);
        Some((m, span))
    }

    // ----- items ----------------------------------------------------------

    fn dynamics(&mut self, b: &Block, name: &Ident) -> Option<Dynamics> {
        let set = self.fields("`dynamics`", &b.fields, &["A", "B", "u_max", "gain"]);
        let what = format!("dynamics `{}`", name.node);
        let a = self.required(&set, "A", &what, name.span, "A = [[0, 0], [0, 0]];");
        let bm = self.required(&set, "B", &what, name.span, "B = [[1, 0], [0, 1]];");
        let u = self.required(&set, "u_max", &what, name.span, "u_max = 1.0;");
        let a = a.and_then(|f| self.matrix(f));
        let bm = bm.and_then(|f| self.matrix(f));
        let u_max = match u {
            Some(_) => self.ranged(&set, "u_max", |x| x > 0.0, "positive")?,
            None => None,
        };
        let gain = self
            .ranged(&set, "gain", |x| x > 0.0, "positive")?
            .unwrap_or(1.0);
        let ((a, aspan), (bm, bspan), u_max) = (a?, bm?, u_max?);
        let n = self.dimension.map(|d| d.0);
        let mut ok = true;
        if a.nrows() != a.ncols() || n.is_some_and(|n| a.nrows() != n) {
            let want = n.unwrap_or(a.nrows());
            let mut d = Diagnostic::new(
                Code::MatrixShape,
                aspan,
                format!(
                    "`A` is {} × {}, but must be {want} × {want}",
                    a.nrows(),
                    a.ncols()
                ),
            )
            .label("wrong shape");
            if let Some((n, first)) = self.dimension {
                d = d.with(first, format!("the workspace is {n}-dimensional"));
            }
            self.push(d.help(format!(
                "`A` is n × n with n = {want}, the regions' dimension"
            )));
            ok = false;
        }
        if bm.nrows() != a.nrows() && ok {
            self.push(
                Diagnostic::new(
                    Code::MatrixShape,
                    bspan,
                    format!("`B` has {} rows, but `A` has {}", bm.nrows(), a.nrows()),
                )
                .label("wrong number of rows")
                .help("`B` is n × m: one row per state, one column per input"),
            );
            ok = false;
        }
        ok.then(|| Dynamics {
            name: name.node.clone(),
            a,
            b: bm,
            u_max,
            gain,
            span: name.span,
        })
    }

    fn formula_names(&mut self, f: &Formula) {
        match &f.kind {
            FormulaKind::Prop { name } => {
                if !self.names.contains_key(name) {
                    let fix = if self.may_suggest() {
                        closest(name, self.names.keys().map(String::as_str)).map(str::to_string)
                    } else {
                        None
                    };
                    self.push(
                        Diagnostic::new(
                            Code::UnknownName,
                            f.span,
                            format!("unknown region or label `{name}`"),
                        )
                        .label("not declared")
                        .did_you_mean(fix),
                    );
                }
            }
            FormulaKind::Not { f }
            | FormulaKind::Eventually { f, .. }
            | FormulaKind::Always { f, .. } => self.formula_names(f),
            FormulaKind::And { fs } | FormulaKind::Or { fs } => {
                fs.iter().for_each(|g| self.formula_names(g))
            }
            FormulaKind::Implies { lhs, rhs } | FormulaKind::Until { lhs, rhs, .. } => {
                self.formula_names(lhs);
                self.formula_names(rhs);
            }
            FormulaKind::True | FormulaKind::False | FormulaKind::Error => {}
        }
    }

    fn spec(&mut self, f: Option<&Node<Field>>, part: Part) -> Option<Spec> {
        let Some(field) = f else {
            return Some(Spec::default());
        };
        let FieldValue::Formula(formula) = &field.node.value else {
            let name = part.as_str();
            self.wrong_kind(field, "a formula", &format!("{name}: G !red;"));
            return None;
        };
        let before = self.diags.len();
        self.formula_names(formula);
        if self.diags.len() > before {
            return None;
        }
        let names = &self.names;
        let regions = &self.regions;
        let labels = &self.labels;
        let resolve = |n: &str| names.get(n).map(|p| p.0);
        let name = |p: Prop| match p {
            Prop::Region(r) => regions[r.0 as usize].name.clone(),
            Prop::Label(l) => labels[l.0 as usize].name.clone(),
        };
        let mut norm = Normaliser {
            resolve: &resolve,
            name: &name,
            source: self.source,
            diagnostics: Vec::new(),
        };
        let subs = norm.normalise(formula, part);
        let diags = std::mem::take(&mut norm.diagnostics);
        self.diags.extend(diags);
        Some(Spec {
            subformulas: subs?,
            span: Some(formula.span),
        })
    }

    fn agent(
        &mut self,
        b: &Block,
        name: &Ident,
        dynamics: &HashMap<String, (usize, Span)>,
        plants: &[Option<f64>],
    ) -> Option<Agent> {
        let set = self.fields(
            "`agent`",
            &b.fields,
            &[
                "dynamics",
                "start",
                "hard",
                "soft",
                "preference",
                "kappa",
                "human",
            ],
        );
        let what = format!("agent `{}`", name.node);
        let dyn_f = self.required(&set, "dynamics", &what, name.span, "dynamics plant;");
        let start_f = self.required(&set, "start", &what, name.span, "start r1;");
        let dyn_id = dyn_f
            .and_then(|f| self.name_field(f, "dynamics plant;"))
            .and_then(|d| match dynamics.get(&d.node) {
                Some(&(i, _)) => Some(i),
                None => {
                    let names: Vec<&str> = dynamics.keys().map(String::as_str).collect();
                    let fix = self.suggest(&d.node, names.iter().copied());
                    self.push(
                        Diagnostic::new(
                            Code::UnknownDynamics,
                            d.span,
                            format!("unknown dynamics `{}`", d.node),
                        )
                        .label("not declared")
                        .help("declare it with `dynamics NAME { A = …; B = …; u_max = …; }`")
                        .did_you_mean(fix),
                    );
                    None
                }
            });
        let start_ident = start_f.and_then(|f| self.name_field(f, "start r1;"));
        let start = start_ident.as_ref().and_then(|s| self.resolve_region(s));
        let hard = self.spec(set.get("hard"), Part::Hard);
        let soft = self.spec(set.get("soft"), Part::Soft);

        let preference = self.preference(set.get("preference"));
        let kappa_span = set.get("kappa").map(|f| f.span);
        let kappa = self
            .block_of(set.get("kappa"), "`kappa`", &["margin", "epsilon"])
            .and_then(|k| {
                let margin = self
                    .ranged(&k, "margin", |x| x >= 0.0, "non-negative")?
                    .unwrap_or(0.05);
                let epsilon = self
                    .ranged(&k, "epsilon", |x| x > 0.0, "positive")?
                    .unwrap_or(0.02);
                Some(Kappa {
                    margin,
                    epsilon,
                    span: kappa_span,
                })
            });
        let human = self
            .block_of(set.get("human"), "`human`", &["u_max"])
            .and_then(|h| self.ranged(&h, "u_max", |x| x > 0.0, "positive"));

        let (mut hard, mut soft) = (hard?, soft?);
        let limit_at = soft.span.or(hard.span).unwrap_or(name.span);
        let count = hard.subformulas.len() + soft.subformulas.len();
        if count > MAX_SUBFORMULAS {
            self.push(
                Diagnostic::new(
                    Code::TooManySubformulas,
                    limit_at,
                    format!("agent `{}` has {count} subformulas, more than the limit of {MAX_SUBFORMULAS}", name.node),
                )
                .help("split the mission, or merge targets under one label"),
            );
            return None;
        }
        if let Some(start) = start {
            self.start_checks(
                &mut hard,
                &mut soft,
                start,
                start_ident.as_ref().map_or(name.span, |s| s.span),
            );
        }
        let bound = location_bound(hard.subformulas.iter().chain(&soft.subformulas));
        if bound > MAX_TAHD_LOCATIONS {
            self.push(
                Diagnostic::new(
                    Code::TooManyLocations,
                    limit_at,
                    format!(
                        "the timed automaton of agent `{}` could have more than {MAX_TAHD_LOCATIONS} locations",
                        name.node
                    ),
                )
                .label("the product of the subformulas' evaluation counts is over the limit")
                .help("make some deadlines hard, or split the mission"),
            );
            return None;
        }
        let dyn_id = dyn_id?;
        let plant_u_max = plants.get(dyn_id).copied().flatten();
        let (preference, kappa, human) = (preference?, kappa?, human?);
        Some(Agent {
            name: name.node.clone(),
            dynamics: dyn_id,
            start: start?,
            hard,
            soft,
            preference,
            kappa,
            human_u_max: human.or(plant_u_max).unwrap_or(1.0),
            span: name.span,
        })
    }

    fn block_of<'a>(
        &mut self,
        f: Option<&'a Node<Field>>,
        what: &str,
        known: &[&str],
    ) -> Option<Fields<'a>> {
        let Some(f) = f else {
            return Some(Fields {
                map: HashMap::new(),
            });
        };
        match &f.node.value {
            FieldValue::Block(fields) => Some(self.fields(what, fields, known)),
            _ => {
                let name = field_name(f).to_string();
                self.wrong_kind(
                    f,
                    "a block `{ … }`",
                    &format!("{name} {{ {} = …; }}", known.first().unwrap_or(&"")),
                );
                None
            }
        }
    }

    fn preference(&mut self, f: Option<&Node<Field>>) -> Option<Preference> {
        let p = self.block_of(f, "`preference`", &["h", "step", "prior"])?;
        let prior = match p.get("prior") {
            None => Prior::Uniform,
            Some(pf) => self.prior(pf)?,
        };
        let h = self
            .ranged(&p, "h", |x| (0.0..=1.0).contains(&x), "in [0, 1]")?
            .unwrap_or(prior.mean());
        let step = self
            .ranged(
                &p,
                "step",
                |x| x > 0.0 && x <= 1.0 && 1.0 / x <= 1e6,
                "in (0, 1] with 1/step at most 10⁶",
            )?
            .unwrap_or(0.01);
        Some(Preference { h, step, prior })
    }

    fn prior(&mut self, f: &Node<Field>) -> Option<Prior> {
        let help = "use `prior = uniform;` or `prior = beta(α, β);` with α, β > 0";
        match self.value(f).map(|v| (&v.node, v.span)) {
            Some((Value::Name(n), _)) if n == "uniform" => Some(Prior::Uniform),
            Some((Value::Call { name, args }, span)) if name.node == "beta" => {
                let nums: Vec<(f64, Span)> = args
                    .iter()
                    .filter_map(|a| match a.node {
                        Value::Number(x) => Some((x, a.span)),
                        _ => None,
                    })
                    .collect();
                if nums.len() != 2 || args.len() != 2 {
                    self.push(
                        Diagnostic::new(
                            Code::WrongValueKind,
                            span,
                            "`beta` takes two numbers, `beta(α, β)`",
                        )
                        .help(help),
                    );
                    return None;
                }
                for &(x, s) in &nums {
                    if !(x.is_finite() && x > 0.0) {
                        self.push(
                            Diagnostic::new(
                                Code::OutOfRange,
                                s,
                                format!("beta parameters must be positive, found {x}"),
                            )
                            .help(help),
                        );
                        return None;
                    }
                }
                Some(Prior::Beta(nums[0].0, nums[1].0))
            }
            Some((Value::Name(n), span))
            | Some((
                Value::Call {
                    name: Node { node: n, .. },
                    ..
                },
                span,
            )) => {
                let n = n.clone();
                self.push(
                    Diagnostic::new(Code::UnknownValue, span, format!("unknown prior `{n}`"))
                        .label("not a prior")
                        .help(help),
                );
                None
            }
            _ => {
                self.wrong_kind(f, "a prior", "prior = beta(2, 2);");
                None
            }
        }
    }

    fn start_checks(&mut self, hard: &mut Spec, soft: &mut Spec, start: RegionId, at: Span) {
        let regions = &self.regions;
        let holds = |p: Prop| match p {
            Prop::Region(q) => q == start,
            Prop::Label(l) => regions[start.0 as usize].labels.binary_search(&l).is_ok(),
        };
        let sname = regions[start.0 as usize].name.clone();
        let mut found = Vec::new();
        for s in &hard.subformulas {
            match (at_start(s, &holds), &s.form) {
                (StartVerdict::Fine, _) => {}
                (StartVerdict::Violated, mitl::Form::Initial(_)) => found.push(
                    Diagnostic::new(Code::HardFalse, s.span, format!("hard subformula `{}` is false in the start region `{sname}`", s.text))
                        .label("never satisfied")
                        .with(at, "the agent starts here")
                        .help("change the start region, or move this subformula to `soft:`"),
                ),
                (StartVerdict::Violated, _) => found.push(
                    Diagnostic::new(
                        Code::StartViolatesHard,
                        s.span,
                        format!("start region `{sname}` violates hard subformula `{}` at time 0", s.text),
                    )
                    .label("violated at time 0")
                    .with(at, "the agent starts here")
                    .help("start the agent in a region this subformula allows"),
                ),
                (StartVerdict::DeadlineZero, _) => found.push(
                    Diagnostic::new(
                        Code::StartViolatesHard,
                        s.span,
                        format!("hard subformula `{}` has deadline 0 and the start region `{sname}` does not meet it", s.text),
                    )
                    .label("cannot be met after time 0")
                    .with(at, "the agent starts here")
                    .help("give the deadline a positive upper bound"),
                ),
            }
        }
        soft.subformulas.retain(|s| {
            if matches!(s.form, mitl::Form::Initial(_)) && at_start(s, &holds) == StartVerdict::Violated {
                found.push(
                    Diagnostic::new(
                        Code::SoftFalse,
                        s.span,
                        format!("soft subformula `{}` is false in the start region `{sname}` and is dropped", s.text),
                    )
                    .label("never satisfied")
                    .with(at, "the agent starts here")
                    .help("it costs nothing and can never be met; remove it or wrap it in `F`"),
                );
                false
            } else {
                true
            }
        });
        self.diags.extend(found);
    }

    fn operator(
        &mut self,
        b: &Block,
        name: &Ident,
        agents: &HashMap<String, (usize, Span)>,
    ) -> Option<Operator> {
        let agent = match agents.get(&name.node) {
            Some(&(i, _)) => Some(i),
            None => {
                let names: Vec<&str> = agents.keys().map(String::as_str).collect();
                let fix = self.suggest(&name.node, names.iter().copied());
                self.push(
                    Diagnostic::new(
                        Code::UnknownAgent,
                        name.span,
                        format!("unknown agent `{}`", name.node),
                    )
                    .label("no agent of this name")
                    .did_you_mean(fix),
                );
                None
            }
        };
        let set = self.fields("`operator`", &b.fields, &["true_h", "script"]);
        let kind = match (set.get("true_h"), set.get("script")) {
            (Some(_), None) => {
                let h = self.ranged(&set, "true_h", |x| (0.0..=1.0).contains(&x), "in [0, 1]")?;
                OperatorKind::TrueH(h.unwrap_or(0.5))
            }
            (None, Some(f)) => match self.value(f) {
                Some(Node {
                    node: Value::Str(s),
                    ..
                }) => OperatorKind::Script(s.clone()),
                _ => {
                    self.wrong_kind(f, "a file name string", "script \"inputs.csv\";");
                    return None;
                }
            },
            (a, b) => {
                let mut d = Diagnostic::new(
                    Code::OperatorKind,
                    name.span,
                    format!(
                        "operator `{}` needs exactly one of `true_h` and `script`",
                        name.node
                    ),
                );
                if let (Some(a), Some(b)) = (a, b) {
                    d = d
                        .with(a.node.name.span, "a simulated preference")
                        .with(b.node.name.span, "a replayed script");
                }
                self.push(d.help("use `true_h = 0.8;` for a simulated human, or `script \"inputs.csv\";` to replay inputs"));
                return None;
            }
        };
        Some(Operator {
            agent: agent?,
            kind,
            span: name.span,
        })
    }

    fn simulation(&mut self, b: &Block) -> Option<Simulation> {
        let set = self.fields(
            "`simulation`",
            &b.fields,
            &[
                "dt",
                "human_period",
                "horizon",
                "wait_step",
                "wait_max",
                "seed",
            ],
        );
        let d = Simulation::default();
        let pos = |this: &mut Self, n: &str, dflt: f64| {
            this.ranged(&set, n, |x| x > 0.0, "positive")
                .map(|v| v.unwrap_or(dflt))
        };
        let dt = pos(self, "dt", d.dt);
        let human_period = pos(self, "human_period", d.human_period);
        let horizon = pos(self, "horizon", d.horizon);
        let wait_step = pos(self, "wait_step", d.wait_step);
        let wait_max = pos(self, "wait_max", d.wait_max);
        let seed = match set.get("seed") {
            None => Some(d.seed),
            Some(f) => self.number(f).and_then(|(x, span)| {
                // Read as written: an f64 cannot hold every u64 (2^53 and
                // up would round).
                let written = self
                    .source
                    .get(span.start..span.end)
                    .map(|t| t.trim().replace('_', ""));
                if let Some(n) = written.as_deref().and_then(|t| t.parse::<u64>().ok()) {
                    Some(n)
                } else if x >= 0.0 && x.fract() == 0.0 && x < 9_007_199_254_740_992.0 {
                    Some(x as u64)
                } else {
                    self.push(
                        Diagnostic::new(
                            Code::NotAnInteger,
                            span,
                            format!("`seed` must be a whole number from 0, found {x}"),
                        )
                        .help("write `seed = 7;`"),
                    );
                    None
                }
            }),
        };
        Some(Simulation {
            dt: dt?,
            human_period: human_period?,
            horizon: horizon?,
            wait_step: wait_step?,
            wait_max: wait_max?,
            seed: seed?,
        })
    }

    fn once(&mut self, first: &mut Option<Span>, span: Span, what: &str) {
        match first {
            Some(f) => {
                let f = *f;
                self.push(
                    Diagnostic::new(Code::RepeatedItem, span, format!("`{what}` given twice"))
                        .label("given again")
                        .with(f, "first given here")
                        .help(format!(
                            "a mission has at most one `{what}` item; remove one"
                        )),
                );
            }
            None => *first = Some(span),
        }
    }

    fn unique(
        &mut self,
        map: &mut HashMap<String, (usize, Span)>,
        name: &Ident,
        kind: &str,
        index: usize,
    ) -> bool {
        if let Some(&(_, first)) = map.get(&name.node) {
            self.push(
                Diagnostic::new(
                    Code::DuplicateName,
                    name.span,
                    format!("{kind} `{}` is declared twice", name.node),
                )
                .label("declared again")
                .with(first, "first declared here")
                .help(format!("{kind} names are unique; rename one")),
            );
            return false;
        }
        map.insert(name.node.clone(), (index, name.span));
        true
    }

    fn run(&mut self, ast: &ast::Mission) -> Option<CheckedMission> {
        // Pass 1: regions (grids expanded), then labels.
        let mut inline: Vec<(Ident, RegionId)> = Vec::new();
        for item in &ast.items {
            match &item.node {
                Item::Region(r) => {
                    let bx = self.check_box(&r.min, &r.max);
                    if let Some(id) = self.declare_region(r.name.node.clone(), r.name.span, bx) {
                        inline.extend(r.labels.iter().map(|l| (l.clone(), id)));
                    }
                }
                Item::Grid(g) => {
                    let ids = self.grid(g);
                    for l in &g.labels {
                        inline.extend(ids.iter().map(|&id| (l.clone(), id)));
                    }
                }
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
                    } else if duration.node <= 0.0 {
                        self.push(
                            Diagnostic::new(
                                Code::OutOfRange,
                                duration.span,
                                format!("a duration must be positive, found {}", duration.node),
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
