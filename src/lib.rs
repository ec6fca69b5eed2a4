//! The `missionc` command line: reads files, runs the pipeline, prints
//! artefacts and diagnostics, and chooses exit codes (INTERFACES.md). The
//! library crates do no IO; everything that touches files or terminals is
//! here.

mod commands;
mod input;
mod output;
pub mod plot;
pub mod render;
pub mod verify;

use clap::{Parser, Subcommand, ValueEnum};
use missionc_compiler::emit;
use missionc_diagnostics::{Code, Diagnostic, Severity, Span};
use render::MessageFormat;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Exit code: success.
pub const EXIT_OK: i32 = 0;
/// Exit code: the input has errors.
pub const EXIT_INPUT: i32 = 1;
/// Exit code: usage error (unknown flag, missing file).
pub const EXIT_USAGE: i32 = 2;

/// missionc: compiler, verifier and runtime for human-in-the-loop planning of
/// multi-agent robot missions under hard and soft MITL specifications.
#[derive(Parser, Debug)]
#[command(name = "missionc", version, about, max_term_width = 100)]
pub struct Cli {
    /// How diagnostics are printed on stderr.
    #[arg(long, global = true, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Parse and check mission files; print diagnostics.
    Check {
        /// Mission files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print an artefact of the pipeline.
    Compile {
        /// Mission file.
        file: PathBuf,
        /// What to print.
        #[arg(long, value_enum)]
        emit: Emit,
        /// Only this agent.
        #[arg(long)]
        agent: Option<String>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// Write to this file instead of stdout.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
    },
    /// The least-violating plan of each agent (Problem 1).
    Plan {
        /// Mission file.
        file: PathBuf,
        /// Only this agent.
        #[arg(long)]
        agent: Option<String>,
        /// Preference h in [0, 1] (default: the agent's).
        #[arg(long)]
        h: Option<f64>,
        /// Which search.
        #[arg(long, value_enum, default_value_t = SearchArg::Exact)]
        search: SearchArg,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// One step of Algorithm 2: learn h from the run a human steered, re-plan.
    Learn {
        /// Mission file.
        file: PathBuf,
        /// The agent.
        #[arg(long)]
        agent: String,
        /// The regions followed so far, from the start region: `r1,r5,r6`.
        #[arg(long, value_delimiter = ',', required = true)]
        followed: Vec<String>,
        /// Which learner.
        #[arg(long, value_enum, default_value_t = LearnerArg::Exact)]
        learner: LearnerArg,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Prove with z3 that no bounded human input breaks the hard
    /// specification (docs/SEMANTICS.md §11), or give a counterexample.
    Verify {
        /// Mission file.
        file: PathBuf,
        /// Only this agent.
        #[arg(long)]
        agent: Option<String>,
        /// Check every transition of the transition system, not only the plan's.
        #[arg(long)]
        all: bool,
        /// Sample period of the controller (default: the simulation's `dt`).
        #[arg(long)]
        dt: Option<f64>,
        /// Samples of bounded model checking (default: 1.5 × the plan's time
        /// to the transition's end, at most 2000).
        #[arg(long)]
        bmc_steps: Option<usize>,
        /// Prove the loop the runtime runs with its shield (a step that
        /// would end inside a forbidden region is taken without the human),
        /// not κ alone (the default, the paper's claim).
        #[arg(long)]
        with_shield: bool,
        /// An inconclusive check fails (exit 3).
        #[arg(long)]
        strict: bool,
        /// z3's time limit per problem, in milliseconds.
        #[arg(long, default_value_t = missionc_verifier::solver::DEFAULT_TIMEOUT_MS)]
        timeout_ms: u32,
        /// Time budget of the whole command, in milliseconds: problems
        /// that would start after it are not posed (their checks are
        /// unknown, with the reason), none runs past it.
        #[arg(long)]
        budget_ms: Option<u64>,
        /// Write every SMT-LIB problem posed to this directory.
        #[arg(long)]
        smt_dir: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Run the embedded multi-agent simulation; print the Table-II summary.
    Simulate {
        /// Mission file.
        file: PathBuf,
        /// Write the trace JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Draw the workspace, plans and trajectories to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Output format of the summary (json: the trace).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Print the long explanation of a diagnostic code, with an example.
    Explain {
        /// A code such as `M0203`.
        code: String,
    },
    /// Run the language server (LSP over stdin/stdout) for editors.
    Lsp {
        /// Accepted for editor clients that pass it; stdio is the only
        /// transport.
        #[arg(long)]
        stdio: bool,
    },
}

/// Artefacts of `compile --emit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The syntax tree.
    Ast,
    /// The normalised MITL subformulas and their classes.
    Mitl,
    /// The weighted transition system.
    Wts,
    /// The timed automata with hybrid distance.
    Tahd,
    /// The product automaton.
    Product,
}

/// `--search`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SearchArg {
    /// The exact search of docs/SEMANTICS.md §5.
    Exact,
    /// The paper's dijkstraHD (Algorithm 1).
    Paper,
}

/// `--learner`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LearnerArg {
    /// Parametric search on the lower envelope of Cost*(h).
    Exact,
    /// Algorithm 2 as written: h = 0, δ, …, 1.
    Grid,
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// Graphviz DOT.
    Dot,
    /// JSON.
    Json,
}

/// A mission file as read: its display name and its text (lossy if it was
/// not UTF-8, in which case `encoding` holds the diagnostic).
struct Source {
    name: String,
    text: String,
    encoding: Option<Diagnostic>,
}

/// Whether errors outside a mission's text are printed as JSON
/// diagnostics (`--message-format json`), set once by [`run`].
static JSON_ERRORS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Prints an error outside a mission's text: `error: …`, or with
/// `--message-format json` a diagnostic (code M0701, no span) on one line.
fn report_error(msg: &str) {
    if JSON_ERRORS.load(std::sync::atomic::Ordering::Relaxed) {
        let d = serde_json::json!({
            "severity": "error",
            "code": Code::CommandFailed.as_str(),
            "message": msg,
            "file": null,
            "span": null,
            "labels": [],
            "help": null,
        });
        eprintln!("{d}");
    } else {
        eprintln!("error: {msg}");
    }
}

fn usage_error(msg: &str) -> i32 {
    report_error(msg);
    EXIT_USAGE
}

fn read_source(path: &Path) -> Result<Source, i32> {
    let name = if input::is_stdin(path) {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    };
    let bytes = match input::read_bounded(path) {
        Ok(b) => b,
        Err(input::ReadError::TooLarge(n)) => {
            let d = missionc_grammar::parse::file_too_large(n as usize);
            return Ok(Source {
                name,
                text: String::new(),
                encoding: Some(d),
            });
        }
        Err(input::ReadError::NotAFile(what)) => {
            return Err(usage_error(&format!(
                "`{name}` is {what}, not a mission file; read standard input with `-`"
            )))
        }
        Err(input::ReadError::Io(e)) => {
            return Err(usage_error(&format!("cannot read `{name}`: {e}")))
        }
    };
    match String::from_utf8(bytes) {
        Ok(text) => Ok(Source {
            name,
            text,
            encoding: None,
        }),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let text = String::from_utf8_lossy(&bytes).into_owned();
            // In the lossy text the bad byte became U+FFFD (3 bytes) at the same offset.
            let d = Diagnostic::new(
                Code::InvalidUtf8,
                Span::new(at, at + 3),
                "file is not valid UTF-8",
            )
            .label("this byte is not UTF-8")
            .help("save the file as UTF-8");
            Ok(Source {
                name,
                text,
                encoding: Some(d),
            })
        }
    }
}

/// Prints diagnostics in the chosen format; returns whether any is an error.
fn print_diagnostics(fmt: MessageFormat, src: &Source, diags: &[Diagnostic]) -> bool {
    let mut err = std::io::stderr().lock();
    let text = match fmt {
        MessageFormat::Json => render::json(diags, &src.name, &src.text),
        MessageFormat::Human => {
            let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
            let width = if color { 100 } else { 80 };
            render::human(diags, &src.name, &src.text, color, width)
        }
    };
    let _ = err.write_all(text.as_bytes());
    diags.iter().any(|d| d.severity == Severity::Error)
}

/// Reads and checks one file, printing its diagnostics.
fn load(fmt: MessageFormat, path: &Path) -> Result<(Source, missionc_compiler::Checked), i32> {
    load_with(fmt, path, missionc_compiler::Options::default())
}

/// [`load`] with check options (`plan` explains infeasibility itself).
fn load_with(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::Checked), i32> {
    let src = read_source(path)?;
    if let Some(d) = &src.encoding {
        print_diagnostics(fmt, &src, std::slice::from_ref(d));
        return Err(EXIT_INPUT);
    }
    let checked = missionc_compiler::check_with(&src.text, options);
    print_diagnostics(fmt, &src, &checked.diagnostics);
    Ok((src, checked))
}

/// [`load_with`], then stops with the input-error code unless the file
/// checked into a mission.
fn load_mission(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::CheckedMission), i32> {
    let (src, checked) = load_with(fmt, path, options)?;
    checked.mission.map(|m| (src, m)).ok_or(EXIT_INPUT)
}

fn write_output(output: &Option<PathBuf>, text: &str) -> i32 {
    match output {
        None => {
            // A full device or a closed pipe is an error, not a silent
            // success (the text is written and flushed here, once).
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                Ok(()) => EXIT_OK,
                Err(e) => usage_error(&format!("cannot write to standard output: {e}")),
            }
        }
        Some(p) => match output::write_atomic(p, text.as_bytes()) {
            Ok(()) => EXIT_OK,
            Err(e) => usage_error(&format!("cannot write `{}`: {e}", p.display())),
        },
    }
}

fn explain(code: &str) -> i32 {
    let Some(c) = Code::parse(code) else {
        return usage_error(&format!(
            "unknown diagnostic code `{code}`; codes look like `M0203`"
        ));
    };
    let mut s = format!("{}: {}\n\n{}\n", c.as_str(), c.title(), c.explanation());
    if let Some(ex) = c.example() {
        s.push_str("\nExample:\n\n");
        for line in ex.lines() {
            s.push_str("    ");
            s.push_str(line);
            s.push('\n');
        }
    }
    write_output(&None, &s)
}

fn compile(
    fmt: MessageFormat,
    file: &Path,
    emit_kind: Emit,
    agent: Option<&str>,
    format: Format,
    output: &Option<PathBuf>,
) -> i32 {
    if let Some(out) = output {
        if output::same_file(file, out) {
            return usage_error(&format!(
                "refusing to write the output over the input `{}`",
                file.display()
            ));
        }
    }
    let (src, checked) = match load(fmt, file) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if emit_kind == Emit::Ast {
        // The AST is printable even when later checks fail, but not after
        // syntax errors.
        let Some(ast) = checked.ast.as_ref().filter(|_| {
            !checked
                .diagnostics
                .iter()
                .any(|d| d.is_error() && d.code.as_str() < "M0200")
        }) else {
            return EXIT_INPUT;
        };
        let text = match format {
            Format::Text => emit::ast_text(ast),
            Format::Json => format!("{:#}\n", emit::ast_json(ast)),
            Format::Dot => {
                return usage_error("`--emit ast` has no DOT format; use `text` or `json`")
            }
        };
        let code = write_output(output, &text);
        return if checked.has_errors() {
            EXIT_INPUT
        } else {
            code
        };
    }
    let Some(mission) = checked.mission else {
        return EXIT_INPUT;
    };
    if let Some(a) = agent {
        if !mission.agents.iter().any(|x| x.name == a) {
            let known: Vec<&str> = mission.agents.iter().map(|x| x.name.as_str()).collect();
            return usage_error(&format!(
                "no agent `{a}`; the mission's agents are: {}",
                known.join(", ")
            ));
        }
    }
    let text = match (emit_kind, format) {
        (Emit::Mitl, Format::Text) => emit::mitl_text(&mission, agent),
        (Emit::Mitl, Format::Json) => format!("{:#}\n", emit::mitl_json(&mission, agent)),
        (Emit::Mitl, Format::Dot) => {
            return usage_error("`--emit mitl` has no DOT format; use `text` or `json`")
        }
        (Emit::Tahd, _) => match tahd_output(fmt, &src, &mission, agent, format) {
            Ok(text) => text,
            Err(code) => return code,
        },
        (Emit::Wts, _) => wts_output(&mission, agent, format),
        (Emit::Product, _) => match product_output(fmt, &src, &mission, agent, format) {
            Ok(text) => text,
            Err(code) => return code,
        },
        (Emit::Ast, _) => String::new(),
    };
    write_output(output, &text)
}

/// `--emit wts`: the transition system of the selected agent's plant (the
/// first agent's, or the first plant's when there is no agent).
fn wts_output(
    mission: &missionc_compiler::CheckedMission,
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
    let (w, _) = Wts::build(mission, plant);
    wts_format(mission, &w, &plant.name, format)
}

fn wts_format(
    mission: &missionc_compiler::CheckedMission,
    w: &missionc_compiler::wts::Wts,
    plant: &str,
    format: Format,
) -> String {
    match format {
        Format::Text => emit::wts_text(mission, w, plant),
        Format::Dot => emit::wts_dot(mission, w),
        Format::Json => format!("{:#}\n", emit::wts_json(mission, w)),
    }
}

/// `--emit product`: the materialised product of each selected agent, at
/// its preference `h`.
fn product_output(
    fmt: MessageFormat,
    src: &Source,
    mission: &missionc_compiler::CheckedMission,
    agent: Option<&str>,
    format: Format,
) -> Result<String, i32> {
    use missionc_compiler::plan::{AgentModel, MAX_PRODUCT_STATES};
    let mut out = Vec::new();
    for a in mission
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let model = AgentModel::build(mission, a);
        let p = model.product(mission, a);
        let graph = p.initial().and_then(|s| p.materialise(s, a.preference.h));
        let Some(graph) = graph else {
            let d = Diagnostic::new(
                Code::TooManyExportEdges,
                a.span,
                format!(
                    "the product of agent `{}` has more than {MAX_PRODUCT_STATES} states to export",
                    a.name
                ),
            );
            print_diagnostics(fmt, src, &[d]);
            return Err(EXIT_INPUT);
        };
        let f = match format {
            Format::Text => "text",
            Format::Dot => "dot",
            Format::Json => "json",
        };
        out.push(emit::product_output(mission, &model.tahd, &graph, f));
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
fn tahd_output(
    fmt: MessageFormat,
    src: &Source,
    mission: &missionc_compiler::CheckedMission,
    agent: Option<&str>,
    format: Format,
) -> Result<String, i32> {
    use missionc_compiler::tahd::Tahd;
    use missionc_diagnostics::limits::MAX_TAHD_EXPORT_EDGES;
    let mut texts = Vec::new();
    let mut jsons = Vec::new();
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
            print_diagnostics(fmt, src, &[d]);
            return Err(EXIT_INPUT);
        };
        match format {
            Format::Text => texts.push(emit::tahd_text(&t, &edges)),
            Format::Dot => texts.push(emit::tahd_dot(&t, &edges)),
            Format::Json => jsons.push(emit::tahd_json(&t, &edges)),
        }
    }
    Ok(match format {
        Format::Json if jsons.len() == 1 => format!("{:#}\n", jsons[0]),
        Format::Json => format!("{:#}\n", serde_json::json!({ "agents": jsons })),
        _ => texts.join("\n"),
    })
}

fn plan(
    fmt: MessageFormat,
    file: &Path,
    agent: Option<&str>,
    h: Option<f64>,
    search: SearchArg,
    format: Format,
) -> i32 {
    use missionc_compiler::plan::{plan_agent, Search};
    if let Some(h) = h {
        if !(0.0..=1.0).contains(&h) {
            return usage_error(&format!("--h must lie in [0, 1], got {h}"));
        }
    }
    if format == Format::Dot {
        return usage_error("`plan` prints text or json");
    }
    // Feasibility is explained per agent below, with `feasible: false`.
    let (src, m) = match load_mission(fmt, file, missionc_compiler::Options { feasibility: false })
    {
        Ok(x) => x,
        Err(code) => return code,
    };
    if let Some(a) = agent {
        if !m.agents.iter().any(|x| x.name == a) {
            return usage_error(&format!("no agent `{a}` in the mission"));
        }
    }
    let search = match search {
        SearchArg::Exact => Search::Exact,
        SearchArg::Paper => Search::Paper,
    };
    let mut code = EXIT_OK;
    let mut agents_json = Vec::new();
    let mut text = String::new();
    for a in m
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let h = h.unwrap_or(a.preference.h);
        let t0 = std::time::Instant::now();
        let result = plan_agent(&m, a, h, search);
        let micros = t0.elapsed().as_micros() as u64;
        match result {
            Ok(p) => {
                let run: Vec<serde_json::Value> = p
                    .steps
                    .iter()
                    .map(|s| serde_json::json!({"region": m.regions[s.state.region.0 as usize].name, "time": s.time}))
                    .collect();
                agents_json.push(serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": true, "run": run,
                    "dc": p.dc, "dd": p.dd, "dh": p.dh,
                    "stats": {"product_states": p.stats.product_states, "labels_created": p.stats.labels_created,
                              "labels_expanded": p.stats.labels_expanded, "micros": micros},
                }));
                text.push_str(&plan_table(&m, a, h, search.as_str(), &p));
            }
            Err(d) => {
                print_diagnostics(fmt, &src, std::slice::from_ref(&d));
                code = EXIT_INPUT;
                agents_json.push(serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": false, "reason": d.message,
                }));
                text.push_str(&format!("agent {}: no plan ({})\n", a.name, d.message));
            }
        }
    }
    let out = match format {
        Format::Json => format!(
            "{:#}\n",
            serde_json::json!({"mission": m.name, "agents": agents_json})
        ),
        _ => text,
    };
    let written = write_output(&None, &out);
    if code == EXIT_OK {
        written
    } else {
        code
    }
}

/// The readable table of a plan: each step with its time and accrued costs.
fn plan_table(
    m: &missionc_compiler::CheckedMission,
    a: &missionc_compiler::model::Agent,
    h: f64,
    search: &str,
    p: &missionc_compiler::plan::Plan,
) -> String {
    let mut s = format!(
        "agent {} (h = {h}, {search} search): dc = {:.4}, dd = {:.4}, dh = {:.4}\n",
        a.name, p.dc, p.dd, p.dh
    );
    s.push_str(&format!(
        "  {:>4}  {:<12} {:>9} {:>9} {:>9} {:>9}\n",
        "step", "region", "time", "dc", "dd", "dh"
    ));
    for (i, st) in p.steps.iter().enumerate() {
        s.push_str(&format!(
            "  {:>4}  {:<12} {:>9.4} {:>9.4} {:>9.4} {:>9.4}\n",
            i,
            m.regions[st.state.region.0 as usize].name,
            st.time,
            st.dc,
            st.dd,
            h * st.dc + (1.0 - h) * st.dd
        ));
    }
    s.push_str(&format!(
        "  {} product states, {} labels created, {} expanded\n",
        p.stats.product_states, p.stats.labels_created, p.stats.labels_expanded
    ));
    s
}

fn learn(
    fmt: MessageFormat,
    file: &Path,
    agent: &str,
    followed: &[String],
    learner: LearnerArg,
    format: Format,
) -> i32 {
    use missionc_compiler::learn::{learn_from_followed, LearnError, Learner};
    use missionc_compiler::model::RegionId;
    if format == Format::Dot {
        return usage_error("`learn` prints text or json");
    }
    let (src, m) = match load_mission(fmt, file, missionc_compiler::Options::default()) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let Some(a) = m.agents.iter().find(|a| a.name == agent) else {
        return usage_error(&format!("no agent `{agent}` in the mission"));
    };
    let mut regions = Vec::new();
    for r in followed {
        match m.regions.iter().position(|x| x.name == r.trim()) {
            Some(i) => regions.push(RegionId(i as u32)),
            None => {
                return usage_error(&format!(
                    "--followed names `{r}`, which is not a region of the mission"
                ))
            }
        }
    }
    let learner = match learner {
        LearnerArg::Exact => Learner::Exact,
        LearnerArg::Grid => Learner::Grid,
    };
    let (l, run) = match learn_from_followed(&m, a, &regions, learner) {
        Ok(x) => x,
        Err(LearnError::Followed(msg)) => return usage_error(&format!("--followed: {msg}")),
        Err(LearnError::NoPlan(d)) => {
            print_diagnostics(fmt, &src, std::slice::from_ref(&d));
            return EXIT_INPUT;
        }
    };
    let name = |r: RegionId| m.regions[r.0 as usize].name.clone();
    let out = match format {
        Format::Json => {
            let envelope: Vec<serde_json::Value> = l
                .envelope
                .iter()
                .map(|s| {
                    let regions: Vec<String> = s.plan.steps.iter().map(|st| name(st.state.region)).collect();
                    serde_json::json!({"h_from": s.h_from, "h_to": s.h_to, "dc": s.line.dc, "dd": s.line.dd,
                                       "regions": regions})
                })
                .collect();
            let followed: Vec<serde_json::Value> = run
                .iter()
                .map(|(r, t)| serde_json::json!({"region": name(*r), "time": t}))
                .collect();
            // The plan starts with the followed run.
            let mut plan_run = followed.clone();
            plan_run.extend(
                l.plan
                    .steps
                    .iter()
                    .skip(1)
                    .map(|s| serde_json::json!({"region": name(s.state.region), "time": s.time})),
            );
            let v = serde_json::json!({
                "agent": a.name, "learner": learner.as_str(), "previous_h": l.previous_h, "h": l.h,
                "consistent": l.consistent, "searches": l.searches, "envelope": envelope, "followed": followed,
                "plan": {"run": plan_run, "dc": l.plan.dc, "dd": l.plan.dd, "dh": l.plan.dh},
            });
            format!("{v:#}\n")
        }
        _ => {
            let mut s = format!(
                "agent {}: h = {} (was {}), {}, {} searches ({} learner)\nenvelope of Cost*(h)\n",
                a.name,
                l.h,
                l.previous_h,
                if l.consistent {
                    "consistent"
                } else {
                    "no h is consistent with the input; estimate kept"
                },
                l.searches,
                learner.as_str()
            );
            for seg in &l.envelope {
                let regions: Vec<String> = seg
                    .plan
                    .steps
                    .iter()
                    .map(|st| name(st.state.region))
                    .collect();
                s.push_str(&format!(
                    "  h in [{:.4}, {:.4}]: dc = {:.4}, dd = {:.4}, plan {}\n",
                    seg.h_from,
                    seg.h_to,
                    seg.line.dc,
                    seg.line.dd,
                    regions.join(" ")
                ));
            }
            s.push_str(&plan_table(&m, a, l.h, "exact", &l.plan));
            s
        }
    };
    write_output(&None, &out)
}

fn check_files(fmt: MessageFormat, files: &[PathBuf]) -> i32 {
    let mut worst = EXIT_OK;
    let mut summary = Vec::new();
    for f in files {
        match load(fmt, f) {
            Ok((src, checked)) => {
                let errors = checked.diagnostics.iter().filter(|d| d.is_error()).count();
                let warnings = checked.diagnostics.len() - errors;
                if errors > 0 {
                    worst = worst.max(EXIT_INPUT);
                }
                summary.push(match &checked.mission {
                    Some(m) => {
                        let warn = if warnings > 0 {
                            format!(", {}", plural(warnings, "warning"))
                        } else {
                            String::new()
                        };
                        let (r, a) = (
                            plural(m.regions.len(), "region"),
                            plural(m.agents.len(), "agent"),
                        );
                        format!("{}: ok ({r}, {a}{warn})", src.name)
                    }
                    None => format!(
                        "{}: {}, {}",
                        src.name,
                        plural(errors, "error"),
                        plural(warnings, "warning")
                    ),
                });
            }
            Err(code) => worst = worst.max(code),
        }
    }
    if fmt == MessageFormat::Human {
        for s in summary {
            eprintln!("{s}");
        }
    }
    worst
}

fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// Runs a parsed command line; returns the exit code.
pub fn run(cli: Cli) -> i32 {
    let fmt = cli.message_format;
    JSON_ERRORS.store(
        fmt == MessageFormat::Json,
        std::sync::atomic::Ordering::Relaxed,
    );
    match cli.command {
        Command::Check { files } => check_files(fmt, &files),
        Command::Compile {
            file,
            emit,
            agent,
            format,
            output,
        } => compile(fmt, &file, emit, agent.as_deref(), format, &output),
        Command::Plan {
            file,
            agent,
            h,
            search,
            format,
        } => plan(fmt, &file, agent.as_deref(), h, search, format),
        Command::Verify {
            file,
            agent,
            all,
            dt,
            bmc_steps,
            with_shield,
            strict,
            timeout_ms,
            budget_ms,
            smt_dir,
            format,
        } => verify::run(
            fmt,
            verify::Args {
                file: &file,
                agent: agent.as_deref(),
                all,
                dt,
                bmc_steps,
                with_shield,
                strict,
                timeout_ms,
                budget_ms,
                smt_dir: smt_dir.as_ref(),
                format,
            },
        ),
        Command::Learn {
            file,
            agent,
            followed,
            learner,
            format,
        } => learn(fmt, &file, &agent, &followed, learner, format),
        Command::Simulate {
            file,
            out,
            plot,
            format,
        } => commands::simulate::run(fmt, &file, out.as_deref(), plot.as_deref(), format),
        Command::Explain { code } => explain(&code),
        Command::Lsp { stdio: _ } => lsp(),
    }
}

/// `missionc lsp`: serves on stdin/stdout until the client shuts the server
/// down (exit 0), or exits 1 when the client leaves without `shutdown` (as
/// LSP asks).
fn lsp() -> i32 {
    // Our transport caps each message before allocating for it
    // (`missionc_lsp::transport::MAX_MESSAGE_BYTES`).
    let (connection, io) = missionc_lsp::transport::stdio();
    let served = missionc_lsp::serve(&connection);
    drop(connection);
    let joined = io.join().map_err(|e| e.to_string());
    // The transport's error (an oversized or broken frame) says more than
    // the disconnection the server saw because of it.
    match joined.and(served) {
        Ok(()) => EXIT_OK,
        Err(e) => {
            eprintln!("missionc lsp: {e}");
            EXIT_INPUT
        }
    }
}
