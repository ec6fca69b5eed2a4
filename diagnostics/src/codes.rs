//! The registry of diagnostic codes: the only place a code is defined.
//!
//! Codes are stable: a code is never renamed, reused or given another
//! meaning; a retired code stays here, marked retired. Ranges (after ruff's
//! `codes.rs`): `M01xx` lexical and syntax, `M02xx` names and fields, `M03xx`
//! shapes and values, `M04xx` the MITL fragment, `M05xx` limits and
//! feasibility, `M06xx` the verifier. Each code has a one-line title, a long explanation printed by
//! `missionc explain`, and (where a small file can show it) an example in
//! `examples/errors/CODE.mission`, which the tests check produces the code.

use crate::Severity;

macro_rules! registry {
    ($( $(#[$doc:meta])* $name:ident = $code:literal, $sev:ident, $title:literal, $example:expr, $explain:literal; )*) => {
        /// A stable diagnostic code.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Code {
            $( $(#[$doc])* #[doc = $title] $name, )*
        }

        impl Code {
            /// Every code, in registry order.
            pub const ALL: &'static [Code] = &[ $( Code::$name, )* ];

            /// The code as printed, `M0203`.
            pub fn as_str(self) -> &'static str {
                match self { $( Code::$name => $code, )* }
            }

            /// One-line title.
            pub fn title(self) -> &'static str {
                match self { $( Code::$name => $title, )* }
            }

            /// The long explanation (`missionc explain`).
            pub fn explanation(self) -> &'static str {
                match self { $( Code::$name => $explain, )* }
            }

            /// The example file that triggers the code, if a small file can.
            pub fn example(self) -> Option<&'static str> {
                match self { $( Code::$name => $example, )* }
            }

            /// Error unless the code is a warning.
            pub fn default_severity(self) -> Severity {
                match self { $( Code::$name => Severity::$sev, )* }
            }

            /// Looks a code up by its text (case-insensitive, `m203` and `M0203` alike).
            pub fn parse(text: &str) -> Option<Code> {
                let t = text.trim().to_ascii_uppercase();
                let digits = t.strip_prefix('M').unwrap_or(&t);
                let n: u32 = digits.parse().ok()?;
                let wanted = format!("M{n:04}");
                Code::ALL.iter().copied().find(|c| c.as_str() == wanted)
            }
        }
    };
}

macro_rules! example {
    ($file:literal) => {
        Some(include_str!(concat!(
            "../../examples/errors/",
            $file,
            ".mission"
        )))
    };
}

registry! {
    UnexpectedCharacter = "M0101", Error, "unexpected character", example!("M0101"),
"A character that cannot start any token of the `.mission` language (for
example `$`, `#` or `%`). Identifiers are `[A-Za-z_][A-Za-z0-9_]*`; the only
non-ASCII symbols are the paper's operator aliases `□ ◇ ¬ ∧ ∨ →` (and `≤`, `∞`).";

    UnterminatedComment = "M0102", Error, "unterminated block comment", example!("M0102"),
"A `/*` comment was not closed before the end of the file. Block comments nest:
every `/*` inside a comment needs its own `*/`.";

    UnterminatedString = "M0103", Error, "unterminated string", example!("M0103"),
"A string literal `\"…\"` was not closed on its line. Strings cannot span lines;
write `\\\"` for a quote inside a string.";

    InvalidEscape = "M0104", Error, "invalid escape in a string", example!("M0104"),
"Strings support exactly two escapes: `\\\"` (a quote) and `\\\\` (a backslash).
Any other backslash sequence is an error; in file paths use `/`.";

    MalformedNumber = "M0105", Error, "malformed number", example!("M0105"),
"Numbers are written `12`, `0.5`, `1e-3` or `-2.0`. A number must start with a
digit (write `0.5`, not `.5`) and a fraction needs digits after the point.";

    UnexpectedToken = "M0106", Error, "syntax error", example!("M0106"),
"The parser found a token where the grammar does not allow it. The message
lists what it expected there. Parsing continues after the error, so every
syntax error of the file is reported at once.";

    UnexpectedEof = "M0107", Error, "unexpected end of file", example!("M0107"),
"The file ended in the middle of an item: usually a missing `;` or `}`.";

    ReservedWord = "M0108", Error, "reserved word used as a name", example!("M0108"),
"Item words (`mission region grid map label transition adjacency overapprox
dynamics agent operator simulation box divide auto explicit hard soft`) and
formula words (`G F U always eventually until true false inf`) cannot name a
region, label, dynamics or agent. Rename it, for example `G_zone` for `G`.";

    InvalidUtf8 = "M0109", Error, "file is not valid UTF-8", None,
"Mission files are UTF-8 text. The file contains a byte sequence that is not
UTF-8; the span points at the first such byte. Example: a file saved as
Latin-1 with `région` in a comment (`examples/errors/M0109.mission`).";

    DuplicateName = "M0201", Error, "name declared twice", example!("M0201"),
"Names are unique within their kind, and region and label names share one
namespace because both are propositions. A `grid` declares one region per cell
(`cell_1_1` …), and those names count too. Labels are the exception: `label X
= …` may be repeated, and the lists are joined.";

    UnknownName = "M0202", Error, "unknown proposition in a formula", example!("M0202"),
"A formula names a proposition that is neither a region nor a label. Names may
be used before they are declared, so the name is missing from the whole file.";

    UnknownRegion = "M0203", Error, "unknown region", example!("M0203"),
"Where a region is expected (`start`, `transition`, label lists) the name must
be a declared region or grid cell.";

    LabelNotRegion = "M0204", Error, "label used where a region is expected", example!("M0204"),
"`start`, transitions and label lists take regions. A label is a proposition
over several regions, so it cannot be a place to start or a transition end;
name one of its regions instead.";

    UnknownDynamics = "M0205", Error, "unknown dynamics", example!("M0205"),
"An agent's `dynamics NAME;` must name a `dynamics NAME { … }` item.";

    UnknownAgent = "M0206", Error, "unknown agent", example!("M0206"),
"`operator NAME { … }` describes the human who steers agent `NAME`; the agent
must be declared.";

    UnknownField = "M0207", Error, "unknown field", example!("M0207"),
"Each block (`dynamics`, `agent`, `preference`, `kappa`, `human`, `operator`,
`simulation`) has a fixed set of fields. The help suggests the closest one.";

    RepeatedField = "M0208", Error, "field given twice", example!("M0208"),
"A field may appear once per block. Remove one of the two.";

    MissingField = "M0209", Error, "missing required field", example!("M0209"),
"Required fields: `A`, `B`, `u_max` in `dynamics`; `dynamics`, `start` in
`agent`; one of `true_h` or `script` in `operator`.";

    RepeatedItem = "M0210", Error, "item given twice", example!("M0210"),
"`mission`, `adjacency`, `overapprox` and `simulation` may each appear at most
once in a file.";

    UnknownValue = "M0211", Error, "unknown value", example!("M0211"),
"A field that takes a name got one it does not know, such as a `prior` other
than `uniform` or `beta(α, β)`.";

    DimensionMismatch = "M0301", Error, "dimension mismatch", example!("M0301"),
"All boxes of a mission have one dimension, the length of their corners; the
first region sets it. Both corners of a box, and a grid's `divide`, must have
that length.";

    EmptyExtent = "M0302", Error, "box without positive extent", example!("M0302"),
"A box `[min] .. [max]` needs `min < max` on every axis; a flat or inverted
box has no interior and cannot hold an agent.";

    OverlappingRegions = "M0303", Error, "overlapping regions", example!("M0303"),
"Regions partition the workspace: two boxes may touch along a facet or a
corner but must not share interior points, or the region of a point would be
ambiguous.";

    MatrixShape = "M0304", Error, "matrix has the wrong shape", example!("M0304"),
"`A` is `n × n` and `B` is `n × m` with `n` the regions' dimension and
`m ≥ 1`. Matrices are lists of rows, `[[1, 1], [0, 2]]`, and every row has the
same length.";

    OutOfRange = "M0305", Error, "value out of range", example!("M0305"),
"Durations, `dt`, `human_period`, `horizon`, `wait_step`, `wait_max`, `u_max`
and `gain` are positive; `margin` and `epsilon` are non-negative and
`epsilon > 0`; `h` and `true_h` lie in [0, 1]; `step` in (0, 1] with
`1/step ≤ 10⁶`; `overapprox ≥ 1`; `beta(α, β)` has `α, β > 0`.";

    NonFinite = "M0306", Error, "number is not finite", example!("M0306"),
"A number overflowed to infinity (such as `1e999`), or `inf` was used outside
an interval's upper end, the only place where it means something.";

    WrongValueKind = "M0307", Error, "wrong kind of value", example!("M0307"),
"A field got a value of the wrong kind: a matrix where a number is expected, a
number where a name is expected, a formula field written with `=` instead of
`:`, and so on.";

    BadInterval = "M0308", Error, "invalid interval", example!("M0308"),
"An interval `[a, b]` needs `0 ≤ a ≤ b`; `b` may be `inf`, `a` may not.";

    BadGridDivide = "M0309", Error, "invalid grid division", example!("M0309"),
"`divide [k1, k2, …]` gives the number of cells along each axis: one positive
integer per axis of the box.";

    SelfTransition = "M0310", Error, "transition from a region to itself", example!("M0310"),
"The weighted transition system has no self-loops: an agent cannot stand
still while planning.";

    NotAnInteger = "M0311", Error, "number must be a whole number", example!("M0311"),
"`seed` is a non-negative whole number below 2⁶⁴.";

    OperatorKind = "M0312", Error, "operator needs exactly one of `true_h` and `script`", example!("M0312"),
"A simulated operator either wants a preference (`true_h = 0.8;`) or replays
a file of inputs (`script \"inputs.csv\";`), not both.";

    RankDeficientInput = "M0313", Error, "input matrix without full row rank", example!("M0313"),
"Automatic transitions get their durations from the nominal controller
`u = sat(B⁺(−A x + k (c_g − x)))` with `B⁺ = Bᵀ(B Bᵀ)⁻¹` (docs/SEMANTICS.md §9),
which needs `B` of full row rank: every direction of the state must be
actuated. With an under-actuated plant, give every transition explicitly and
write `adjacency explicit;`.";

    LeavesCorridor = "M0314", Warning, "closed loop leaves the two regions", example!("M0314"),
"The nominal closed loop of an automatic transition from `π_s` to `π_g` passes
outside `π_s ∪ π_g` (for example between boxes of very different sizes that
share only part of a facet, or at a high gain and a coarse `dt`, where one
sample jumps over a corner). The controller heads for the centre of `π_s`
and then for the centre of `π_g` (docs/timing.md); with `A = 0` the path
between samples is straight and the check is exact. The transition is left
out of the transition system, so no plan takes it.";

    TransitionUnreachable = "M0315", Warning, "nominal controller cannot reach the next region", example!("M0315"),
"Simulating the saturated nominal loop from the corners and facet centres of
`π_s` did not enter `π_g`: the input bound `u_max` cannot overcome the drift
`A x` there. The automatic transition is left out of
the transition system.";

    DurationUnproven = "M0316", Warning, "transition durations are estimates", example!("M0316"),
"An automatic transition's duration is a proven upper bound on the runtime's
time from entering `π_s` to entering `π_g` when the nominal input stays below
`u_max` and `dt` is fine enough for the closed loop to contract between
samples (docs/timing.md). Where that analysis does not apply, the duration is
the longest of the runs simulated from the corners and facet centres of `π_s`,
plus 5%, and the path between samples is not proven to stay in `π_s ∪ π_g`.
Plans still use these durations; raise `u_max`, lower `gain` or `dt` to get
proven ones.";

    MapUnreadable = "M0317", Error, "map cannot be read", example!("M0317"),
"A `map` item reads a ROS `map_server` map: the YAML file named by `file`
(relative to the mission file) and the image it names (relative to the YAML
file). The YAML needs `image`, `resolution` (positive) and `origin` (`[x, y,
yaw]`, yaw 0: regions are axis-aligned); `occupied_thresh` and `free_thresh`
lie in [0, 1], free below occupied; `negate` is 0 or 1 and `mode` trinary,
scale or raw. Images are PGM (P2, P5) or PNG of at most 64 Mpx. A mission
read from standard input reads maps relative to the working directory; the
language server reads them relative to the document. Every file lies inside
the file-access root (M0318).";

    PathOutsideRoot = "M0318", Error, "file outside the file-access root", example!("M0318"),
"Every file a mission names (a map's YAML file and image, label images,
operator scripts) must lie inside the file-access root: by default the
mission file's directory (the working directory for a mission read from
standard input; in the language server, the workspace folder that holds the
document). A path that leaves it, absolute (`/etc/passwd`) or through `..`,
or a link inside it to a file outside it, is refused without being read, so
a mission, even one merely opened in an editor, cannot make missionc read
other files of yours. `--root DIR` widens the root for one command:
`missionc --root .. check site/mission.mission`.";

    NestedTemporal = "M0401", Error, "nested formula not run by this command (retired)", None,
"Retired: no command gives this code any more. It was given by the
commands that did not yet take a nested conjunct, a formula with a temporal
operator under another (`F[0,10] (lab && F[0,3] dock)`, `G (hall -> F[0,5]
charger)`) or under `||` (docs/SEMANTICS.md §12). Every command takes them
now: `check`, `plan`, the runtime (`simulate`, `agent`, `launch`), `learn`
and `verify` read their meaning and hybrid distance as §12 defines them,
`compile --emit tahd` lists their obligations in text, JSON and DOT and
writes them as a network of UPPAAL processes (§12.7), and `compile --emit
product` gives every product state its obligations state.";

    TemporalUnderConnective = "M0402", Error, "`!` over `U`", example!("M0402"),
"Negations are pushed inwards to the propositions (docs/SEMANTICS.md §12.1):
`!F a` is `G !a`, `!G a` is `F !a`, `!(f && g)` is `!f || !g`, at any
depth. A negated `U` has no such rewrite: its dual, a timed release, is not
an operator of the language. Say what must hold instead, with `G`, `F` and
`U`.";

    HardFalse = "M0403", Error, "hard specification is false", example!("M0403"),
"A hard subformula without temporal operators is decided by the start
region at time 0. One that is `false` there can never be met.";

    SoftFalse = "M0404", Warning, "soft subformula is always false", example!("M0404"),
"A soft subformula without temporal operators that is false at the start can
never be met and costs nothing (docs/SEMANTICS.md §2); it is dropped.";

    StartViolatesHard = "M0405", Error, "start region violates the hard specification", example!("M0405"),
"At time 0 the agent is in its start region, and reading that region's labels
already violates a hard subformula (for example `G !red` with a red start).";

    NestedNeverMet = "M0406", Warning, "nested subformula can never be met", example!("M0406"),
"An `F` or `U` inside a nested formula (docs/SEMANTICS.md §12) whose target
holds in no region of the mission, such as `F (dock && lab)` where no region
is both: no run ever has its witness. In a hard part the agent is then
infeasible (an error follows); in a soft part no plan can end (an eventuality
must still be met, §12.4). Label a region with the target, or fix it.";

    NestedAlwaysHolds = "M0407", Warning, "nested subformula always holds", example!("M0407"),
"An unbounded `G` inside a nested formula (docs/SEMANTICS.md §12) whose body
is true in every region of the mission, such as `G (hall || !hall)`: every
run meets it, so it constrains nothing. Say what must not happen, or remove
it. (A bounded `G` is not reported: on a finite run it still needs an entry
past its window.)";

    HardInfeasible = "M0520", Error, "hard specification cannot be met", example!("M0520"),
"No run of the transition system satisfies the hard specification: a hard
deadline is out of reach in time, or a hard target can only be reached
through regions the hard part forbids. The diagnostic names the subformula
that fails on its own, where one does. Make it soft, or change the mission.";

    SoftTargetUnreachable = "M0521", Error, "soft target unreachable", example!("M0521"),
"A soft `F` or `U` needs its target at some point, late or not, and no region
where it holds can be reached from the start (without entering a region an
unbounded hard `G` forbids). The paper assumes a plan exists; this is where
that assumption fails.";

    NoAcceptingState = "M0522", Error, "no accepting state is reachable", example!("M0522"),
"Every subformula can be met on its own, but no run ends in an accepting
location: for example every region where the run could end violates a soft
`G`, or the targets of two subformulas exclude each other.";

    PaperSearchMissed = "M0523", Error, "the paper's search found no plan", None,
"`plan --search paper` keeps one label per product state (Algorithm 1), and
can drop the only label that meets a hard deadline. The exact search (the
default) finds a plan. Example: a hard deadline reachable only by a route that
is worse early on.";

    SearchBudget = "M0524", Error, "plan search too large", None,
"A search used up its memory without reaching an accepting state: by default
2 GiB, counted as 320 bytes a label (6,710,886 labels, `MAX_SEARCH_LABELS`).
The message says how many labels and product states it got through. Give it
more with `plan --max-memory MIB`, use `--search paper` (one label per
state), coarsen the partition, or simplify the specification.";

    FeasibilityUndecided = "M0525", Warning, "feasibility not decided within budget", None,
"`check` decides whether each agent has a plan: a plan exists when the hard
part can be met and every soft target can be reached. When the search of the
full product outgrows 250,000 labels (`CHECK_SEARCH_LABELS`, over all agents),
it searches the hard part alone, where every label costs nothing; when that
outgrows 250,000 labels too (`CHECK_HARD_LABELS`), this warning says the
question is open. `missionc plan` decides it with its larger budget. Time
bounds far larger than the transition durations make the search large: a
point window such as `F[5000, 5000] lab`, or a long `G[0, 1e6]` window that a
run must keep moving through.";

    ProductTooLargeToExport = "M0526", Error, "product too large to export", None,
"`compile --emit product` builds the product of an agent's transition system
and automaton as a graph (every state at its earliest arrival) to print it.
More than 5,000,000 states (`MAX_PRODUCT_STATES`) are not built. Planning is
not affected: the searches explore the product without building it. Export a
coarser partition, or fewer subformulas.";

    FileTooLarge = "M0501", Error, "file too large", None,
"Mission files are limited to 16 MiB (`MAX_FILE_BYTES`). The file is refused
before it is read. Example: a generated file of 20 MiB. Use a `grid` item for
regular partitions instead of writing every cell out.";

    TooManyRegions = "M0502", Error, "too many regions", example!("M0502"),
"A mission has at most 4,194,304 regions (`MAX_REGIONS`), counting every grid
cell. The count is checked before any cell is created.";

    TooManySubformulas = "M0503", Error, "too many subformulas", example!("M0503"),
"An agent has at most 32 subformulas, hard and soft together
(`MAX_SUBFORMULAS`).";

    FormulaTooDeep = "M0504", Error, "formula nested too deeply", example!("M0504"),
"Formulas nest at most 128 operators deep (`MAX_FORMULA_DEPTH`); chains of
`&&` and `||` are flat and count once.";

    NestingTooDeep = "M0505", Error, "brackets nested too deeply", example!("M0505"),
"`(`, `[` and `{` nest at most 128 deep (`MAX_NESTING_DEPTH`). The rest of the
file is not read.";

    TooManyLocations = "M0506", Error, "timed automaton would be too large", example!("M0506"),
"The TAhd of an agent has at most 4,194,304 locations (`MAX_TAHD_LOCATIONS`).
The bound is the product of each subformula's evaluation count (3 for a soft
deadline, 2 for a hard one, 5 for a soft `U` …), checked before construction.
Split the mission or make some deadlines hard.";

    DimensionTooLarge = "M0507", Error, "dimension too large", example!("M0507"),
"The workspace has at most 16 dimensions (`MAX_DIMENSION`).";

    FormulaTooLarge = "M0508", Error, "formula too large", example!("M0508"),
"A formula has at most 10,000 operators (`MAX_FORMULA_OPERATORS`). The rest of
the file is not read.";

    TooManyExportEdges = "M0510", Error, "automaton too large to export", None,
"`compile --emit tahd` writes every edge of the timed automaton, and the edges
are the product of the subformulas' monitor edges: exponential in their number.
More than 200,000 (`MAX_TAHD_EXPORT_EDGES`) are not written. Planning is not
affected: it steps the monitors and never lists edges. Example: an agent with
ten soft deadlines, exported with `--emit tahd`. Export fewer subformulas, or
use `--emit mitl`.";

    IntegrationBudget = "M0511", Error, "transition durations need too much integration", None,
"Automatic transition durations whose nominal controller saturates are found by
integrating the closed loop (RK4). A transition system may spend at most
2,000,000 steps on that (`MAX_INTEGRATION_BUDGET`), and one transition 50,000
(`MAX_INTEGRATION_STEPS`), so that a large partition with a weak input does not
hang `check`. Example: thousands of regions with `u_max` far below what the
drift needs. Raise `u_max` or give the transitions explicitly.";

    TooManyDiagnostics = "M0509", Warning, "too many diagnostics", None,
"At most 200 diagnostics are shown per file (`MAX_DIAGNOSTICS`); this one
says how many more there were. After 201 lexical and syntax errors
(`STOP_AFTER_ERRORS`) the rest of the file is not read at all, and this note
says at which byte reading stopped. Fix the first ones and check again.";

    KappaCounterexample = "M0601", Error, "the human can break the hard specification", None,
"`missionc verify` found a state of a planned transition, an admissible κ and a
human input within `human { u_max }` whose next sample (at `--dt`, exact
zero-order hold) enters a region the hard specification forbids, and bounded
model checking reached that state from the start: the mixed-initiative
controller `u = u_r + κ u_h` gives the human too much authority too close to
the forbidden set. The help line gives a margin `d_s` that z3 proves safe (the
largest distance from which one step can still be broken, found with z3's
optimiser). Raise `kappa { margin }`, lower `human { u_max }`, or sample
faster. Example: `examples/unsafe_margin.mission`.";

    KappaInconclusive = "M0602", Warning, "κ-safety not proved", None,
"The one-step check of a transition found a counterexample to induction (a
state from which the human can break the hard specification), but bounded
model checking did not reach that state from the start within its samples,
or a solver gave up. The controller may still be safe; the proof does not
show it. `--strict` makes this an error (exit 3).";

    CorridorLeft = "M0603", Warning, "the nominal closed loop leaves its regions", None,
"Sampled at `--dt`, the nominal controller driving the agent from the centre of
the source region to the target region passes through a third region. The
transition system assumes it does not (docs/SEMANTICS.md §9). Give the transition
explicitly, subdivide the regions, or lower the gain.";

    CertificateFailed = "M0604", Error, "plan certificate failed", None,
"The plan's timed run, encoded from the semantics of docs/SEMANTICS.md §2 and §4
without the timed automaton, either violates the hard specification or has
costs other than the planner reported. This is a bug in missionc; please
report it with the mission.";

    HumanBreaksRun = "M0605", Error, "a human input breaks the hard specification in the runtime", None,
"`missionc verify` ran the runtime's own loop against bounded human strategies
(hold the agent back, push it towards a region the hard part forbids, out of
every region, or along a fixed direction, from a chosen time on) and one run
broke the hard specification: it entered a region at a time the hard part
forbids it, left every region, or missed a hard deadline. Its input, replayed
as an operator script, breaks it again: `verify --witness-out DIR` writes it,
and `missionc simulate FILE --no-shield --script AGENT=DIR/AGENT-1.csv`
replays it (without `--no-shield` under `--with-shield`). Remedies: a larger
`kappa { margin }`, a smaller `human { u_max }`, the runtime's shield
(`--with-shield`), a deadline with slack for the delays a human can cause, or
`outside = allowed;` where leaving the regions is harmless.";

    CommandFailed = "M0701", Error, "the command could not run", None,
"A command-line error outside the mission's text: a file that cannot be read
or written (missing, a directory, a special file such as a FIFO, a full
device), an operator script that does not parse, a flag out of range, or a
simulation larger than its limit. With `--message-format json` it is a JSON
diagnostic like any other, without a span. Exit code 2.";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_parse_back() {
        let mut seen = std::collections::HashSet::new();
        for &c in Code::ALL {
            assert!(seen.insert(c.as_str()), "duplicate {}", c.as_str());
            assert_eq!(Code::parse(c.as_str()), Some(c));
            assert!(!c.explanation().is_empty());
        }
        assert_eq!(Code::parse("m203"), Some(Code::UnknownRegion));
        assert_eq!(Code::parse("X9"), None);
    }
}
