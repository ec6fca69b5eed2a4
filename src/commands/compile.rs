//! `missionc compile`: every artefact of the pipeline (`--emit ast|mitl|tahd|wts|product`) in text, JSON or DOT.

use crate::args::*;
use crate::ctx::{Ctx, Exit, Stop};
use crate::shared::*;
use crate::EXIT_INPUT;
use missionc_compiler::emit;
use missionc_diagnostics::{Code, Diagnostic};
use std::path::{Path, PathBuf};

/// The flags of `missionc compile` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Compile`).
#[derive(clap::Args, Debug)]
pub struct CompileArgs {
    /// Mission file.
    pub file: PathBuf,
    /// What to print.
    #[arg(long, value_enum)]
    pub emit: Emit,
    /// Only this agent.
    #[arg(long)]
    pub agent: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write to this file instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: CompileArgs) -> Exit {
    compile(cx, &a.file, a.emit, a.agent.as_deref(), a.format, &a.output)
}

pub(crate) fn compile(
    cx: &Ctx,
    file: &Path,
    emit_kind: Emit,
    agent: Option<&str>,
    format: Format,
    output: &Option<PathBuf>,
) -> Exit {
    if let Some(stop) = output_over_input(cx, file, output) {
        return Err(stop);
    }
    if format == Format::Uppaal && emit_kind != Emit::Tahd {
        return Err(usage_error(
            cx,
            "`--format uppaal` exports the timed automaton: use it with `--emit tahd`",
        ));
    }
    // Feasibility is decided after the artefact is written: an infeasible
    // specification's automaton, transition system and product are what
    // show why.
    // The transition systems the check builds are the ones exported and
    // searched for feasibility.
    let mut cache = missionc_compiler::ModelCache::one_shot();
    let (src, checked) = load_with_cache(
        cx,
        file,
        missionc_compiler::Options { feasibility: false },
        &mut cache,
    )?;
    if emit_kind == Emit::Ast {
        // The AST is printable even when later checks fail, but not after
        // syntax errors.
        let Some(ast) = checked.ast.as_ref().filter(|_| {
            !checked
                .diagnostics
                .iter()
                .any(|d| d.is_error() && d.code.as_str() < "M0200")
        }) else {
            return Err(Stop(EXIT_INPUT));
        };
        let text = match format {
            Format::Text => emit::ast_text(ast),
            Format::Json => format!("{:#}\n", emit::ast_json(ast)),
            Format::Dot | Format::Uppaal => {
                return Err(usage_error(
                    cx,
                    "`--emit ast` has no DOT format; use `text` or `json`",
                ))
            }
        };
        let code = write_output(cx, output, &text)?;
        return if checked.has_errors() {
            Err(Stop(EXIT_INPUT))
        } else {
            Ok(code)
        };
    }
    let Some(mission) = checked.mission else {
        return Err(Stop(EXIT_INPUT));
    };
    if let Some(a) = agent {
        if !mission.agents.iter().any(|x| x.name == a) {
            return Err(no_agent(cx, &mission, a));
        }
    }
    let text = match (emit_kind, format) {
        (Emit::Mitl, Format::Text) => emit::mitl_text(&mission, agent),
        (Emit::Mitl, Format::Json) => format!("{:#}\n", emit::mitl_json(&mission, agent)),
        (Emit::Mitl, Format::Dot | Format::Uppaal) => {
            return Err(usage_error(
                cx,
                "`--emit mitl` has no DOT format; use `text` or `json`",
            ))
        }
        (Emit::Tahd, _) => tahd_output(cx, &src, &mission, agent, format)?,
        (Emit::Wts, _) => wts_output(&mission, &cache, agent, format),
        (Emit::Product, _) => product_output(cx, &src, &mission, agent, format)?,
        (Emit::Ast, _) => String::new(),
    };
    let written = write_output(cx, output, &text)?;
    // The feasibility diagnostics `check` gives.
    if print_diagnostics(cx, &src, &cache.feasibility(&mission)) {
        Err(Stop(EXIT_INPUT))
    } else {
        Ok(written)
    }
}

/// `--emit wts`: the transition system of the selected agent's plant (the
/// first agent's, or the first plant's when there is no agent).
pub(crate) fn wts_output(
    mission: &missionc_compiler::CheckedMission,
    cache: &missionc_compiler::ModelCache,
    agent: Option<&str>,
    format: Format,
) -> String {
    use missionc_compiler::wts::Wts;
    let plant = mission
        .agents
        .iter()
        .find(|a| agent.is_none_or(|n| n == a.name))
        .map(|a| &mission.dynamics[a.dynamics])
        .or(mission.dynamics.first());
    let Some(plant) = plant else {
        // No dynamics: only explicit transitions, which need none.
        let none = missionc_compiler::model::Dynamics {
            name: String::new(),
            a: nalgebra::DMatrix::zeros(0, 0),
            b: nalgebra::DMatrix::zeros(0, 0),
            u_max: 1.0,
            gain: 1.0,
            span: Default::default(),
        };
        let explicit = missionc_compiler::CheckedMission {
            adjacency_auto: false,
            ..mission.clone()
        };
        let (w, _) = Wts::build(&explicit, &none);
        return wts_format(&explicit, &w, "(none)", format);
    };
    match cache.wts(plant) {
        Some(w) => wts_format(mission, w, &plant.name, format),
        None => wts_format(mission, &Wts::build(mission, plant).0, &plant.name, format),
    }
}

pub(crate) fn wts_format(
    mission: &missionc_compiler::CheckedMission,
    w: &missionc_compiler::wts::Wts,
    plant: &str,
    format: Format,
) -> String {
    match format {
        // (`uppaal` is refused before: it is for `--emit tahd`.)
        Format::Text | Format::Uppaal => emit::wts_text(mission, w, plant),
        Format::Dot => emit::wts_dot(mission, w),
        Format::Json => format!("{:#}\n", emit::wts_json(mission, w)),
    }
}

/// `--emit product`: the materialised product of each selected agent, at
/// its preference `h`.
pub(crate) fn product_output(
    cx: &Ctx,
    src: &Source,
    mission: &missionc_compiler::CheckedMission,
    agent: Option<&str>,
    format: Format,
) -> Result<String, Stop> {
    use missionc_compiler::plan::{AgentModel, MAX_PRODUCT_STATES};
    let mut out = Vec::new();
    for a in mission
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let model = AgentModel::build(mission, a);
        let p = model.product(mission, a);
        // With nested conjuncts each state carries its obligations (the
        // product the searches explore, SEMANTICS.md §12.3).
        let graph = match p
            .initial()
            .map(|s| p.materialise_nested(&s, a.preference.h))
        {
            None => None,
            Some(Ok(g)) => g,
            Some(Err(o)) => {
                let d = missionc_compiler::plan::too_many_obligations(a, o);
                print_diagnostics(cx, src, &[d]);
                return Err(Stop(EXIT_INPUT));
            }
        };
        let Some(graph) = graph else {
            let d = Diagnostic::new(
                Code::ProductTooLargeToExport,
                a.span,
                format!(
                    "the product of agent `{}` has more than {MAX_PRODUCT_STATES} states to export",
                    a.name
                ),
            );
            print_diagnostics(cx, src, &[d]);
            return Err(Stop(EXIT_INPUT));
        };
        let f = match format {
            Format::Text | Format::Uppaal => "text",
            Format::Dot => "dot",
            Format::Json => "json",
        };
        out.push(emit::product_output(
            mission,
            &model.tahd,
            p.nested.as_ref(),
            &graph,
            f,
        ));
    }
    // Several agents in JSON: one document, `{"agents": [...]}`, as for
    // `--emit tahd`.
    if format == Format::Json && out.len() > 1 {
        let docs: Vec<serde_json::Value> = out
            .iter()
            .filter_map(|t| serde_json::from_str(t).ok())
            .collect();
        return Ok(format!("{:#}\n", serde_json::json!({ "agents": docs })));
    }
    Ok(out.join("\n"))
}

/// `--emit tahd`: one automaton per selected agent. With one agent the JSON
/// is the object of INTERFACES.md; with several, `{"agents": [...]}`.
pub(crate) fn tahd_output(
    cx: &Ctx,
    src: &Source,
    mission: &missionc_compiler::CheckedMission,
    agent: Option<&str>,
    format: Format,
) -> Result<String, Stop> {
    use missionc_compiler::tahd::Tahd;
    use missionc_diagnostics::limits::MAX_TAHD_EXPORT_EDGES;
    let mut texts = Vec::new();
    let mut jsons = Vec::new();
    let mut automata = Vec::new();
    let mut networks = Vec::new();
    for a in mission
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let t = Tahd::build(mission, a);
        let Some(edges) = emit::tahd_edges(&t, MAX_TAHD_EXPORT_EDGES) else {
            let d = Diagnostic::new(
                Code::TooManyExportEdges,
                a.span,
                format!("the timed automaton of agent `{}` has more than {MAX_TAHD_EXPORT_EDGES} edges to export", a.name),
            )
            .label(format!("{} locations", t.len()))
            .help("export an agent with fewer subformulas, or use `--emit mitl`");
            print_diagnostics(cx, src, &[d]);
            return Err(Stop(EXIT_INPUT));
        };
        // Nested conjuncts are obligations, not locations (SEMANTICS.md
        // §12.3): listed after the TAhd in text and JSON.
        match format {
            Format::Text => {
                texts.push(emit::tahd_text(&t, &edges) + &emit::obligations_text(mission, a))
            }
            Format::Dot => {
                // The obligations as a cluster of the same graph.
                let mut d = emit::tahd_dot(&t, &edges);
                let o = emit::obligations_dot(mission, a);
                if !o.is_empty() && d.ends_with("}\n") {
                    d.truncate(d.len() - 2);
                    d.push_str(&o);
                    d.push_str("}\n");
                }
                texts.push(d);
            }
            Format::Json => {
                let mut j = emit::tahd_json(&t, &edges);
                let o = emit::obligations_json(mission, a);
                if !o.is_null() {
                    j["obligations"] = o;
                }
                jsons.push(j)
            }
            Format::Uppaal => {
                // The nested conjuncts as a network of their own
                // (`uppaal/network.rs`).
                if let Some(f) = missionc_compiler::obligations::Formula::of_agent(a) {
                    let prop = |p| mission.prop_name(p).into_owned();
                    match missionc_compiler::uppaal::Network::build(&a.name, &f, &prop) {
                        Ok(n) => networks.push(n),
                        Err(why) => {
                            let c = a.hard.nested.iter().chain(&a.soft.nested).next();
                            let d = Diagnostic::new(
                                Code::TooManyExportEdges,
                                c.map_or(a.span, |c| c.span),
                                format!("the UPPAAL network of agent `{}`'s nested conjuncts cannot be written: {why}", a.name),
                            )
                            .help("state the task with fewer subformulas or `||` of temporal sides, or with lower bounds of 0 under `G` (each `a > 0` there keeps MAX_NESTED_INSTANCES processes), or use `--format text`");
                            print_diagnostics(cx, src, &[d]);
                            return Err(Stop(EXIT_INPUT));
                        }
                    }
                }
                automata.push((t, edges))
            }
        }
    }
    if format == Format::Uppaal {
        let refs: Vec<(&Tahd, Vec<missionc_compiler::tahd::Edge>)> =
            automata.iter().map(|(t, e)| (t, e.clone())).collect();
        return missionc_compiler::uppaal::tahd_uppaal(&refs, &networks).map_err(|e| {
            report_error(cx, &e);
            Stop(EXIT_INPUT)
        });
    }
    Ok(match format {
        Format::Json if jsons.len() == 1 => format!("{:#}\n", jsons[0]),
        Format::Json => format!("{:#}\n", serde_json::json!({ "agents": jsons })),
        _ => texts.join("\n"),
    })
}
