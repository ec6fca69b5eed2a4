//! Resource limits of the whole pipeline, in one place: every `MAX_*` of
//! every crate is defined here (a test keeps it so) and re-exported by the
//! module it bounds, under its old path.
//!
//! Every limit is checked *before* the thing it bounds is allocated, and
//! exceeding it is a diagnostic (codes `M05xx`), never a panic, a hang or a
//! runaway allocation. `ARCHITECTURE.md` and `docs/LANGUAGE.md` list them.

/// Largest mission file, in bytes (16 MiB). A 250×250 grid written out as
/// 62,500 `region` items with 1,000 labels is about 4 MiB.
pub const MAX_FILE_BYTES: usize = 16 * 1024 * 1024;

/// Most regions in a mission, counting every cell of every `grid`.
pub const MAX_REGIONS: usize = 1 << 22;

/// Most cells of a MovingAI benchmark map `missionc import movingai`
/// reads: every cell becomes a region, so [`MAX_REGIONS`]; checked from the
/// header before the rows are stored.
pub const MAX_MOVINGAI_CELLS: usize = MAX_REGIONS;

/// Largest dimension of the workspace (the length of a box corner).
pub const MAX_DIMENSION: usize = 16;

/// Most subformulas per agent, hard and soft together, after normalisation.
pub const MAX_SUBFORMULAS: usize = 32;

/// Largest TAhd location count, bounded before construction by the product
/// of the subformulas' evaluation-set sizes.
pub const MAX_TAHD_LOCATIONS: u64 = 1 << 22;

/// Deepest formula tree (operators nested in operators; chains of `&&` and
/// `||` are flat and count once).
pub const MAX_FORMULA_DEPTH: usize = 128;

/// Most operator tokens in one formula.
pub const MAX_FORMULA_OPERATORS: usize = 10_000;

/// Deepest nesting of `(`, `[` and `{`.
pub const MAX_NESTING_DEPTH: usize = 128;

/// Most diagnostics reported for one file; the rest are summarised.
pub const MAX_DIAGNOSTICS: usize = 200;

/// Most "did you mean" searches per file (each compares one name with every
/// declared name), so a file full of misspellings stays fast.
pub const MAX_SUGGESTION_SEARCHES: usize = 64;

/// Most TAhd edges `compile --emit tahd` writes out. Edges are the product
/// of the monitors' local edges, exponential in the subformula count; the
/// planner never enumerates them (it steps the monitors), only exports do.
pub const MAX_TAHD_EXPORT_EDGES: usize = 200_000;

/// Most ways one activation of a nested subformula expands to in the
/// UPPAAL export (`compile --emit tahd --format uppaal`): each is an edge of
/// its slot's process, and the product of the choices of its `&&`s and
/// `||`s grows exponentially with them.
pub const MAX_ACTIVATION_CHOICES: usize = 256;

/// Largest coordinate of a box, in metres (a million kilometres): the
/// workspace's extent, the distances κ measures and the plot's span stay
/// finite and keep about 1e-4 m of precision.
pub const MAX_COORDINATE: f64 = 1e12;

/// Longest explicit transition duration, in seconds (about 32 years): a
/// run of `MAX_REGIONS` such transitions still sums to a finite time, so no
/// schedule, bound or cost of the planner becomes infinite.
pub const MAX_DURATION: f64 = 1e9;

/// Longest source line (in bytes) a human-readable report quotes; a
/// diagnostic on a longer line gives its position without the snippet
/// (quoting a megabyte line per diagnostic would print gigabytes).
pub const MAX_QUOTED_LINE: usize = 1_000;

// --- compiler/src/check/regions.rs

/// Most block-against-box tests when looking for overlaps among grid
/// cells by their blocks' bounding boxes (about a tenth of a second); past
/// it, every box goes to the general search.
pub const MAX_BLOCK_TESTS: usize = 10_000_000;

// --- compiler/src/map.rs

/// Most pixels of a map image (checked from its header before decoding):
/// 64 Mpx, a 8000×8000 map, about 64 MiB decoded.
pub const MAX_MAP_PIXELS: u64 = 1 << 26;

/// Deepest nesting of sequences and mappings a map YAML may have (a map
/// server's file has one mapping and a 3-element sequence): deeper is
/// refused before the loader's recursion could exhaust the stack.
pub const MAX_YAML_DEPTH: usize = 16;

/// Most pixels `check` decodes for one mission's maps and label images
/// together: a decode takes up to 12 bytes a pixel at its peak (a 16-bit
/// RGBA image, its 8-bit copy, the classes), so this keeps a mission with a
/// largest map and one label image under about 1.5 GiB, and a dozen label
/// images of a large map a diagnostic, not minutes and gigabytes.
pub const MAX_MISSION_PIXELS: u64 = 2 * MAX_MAP_PIXELS;

// --- compiler/src/obligations.rs

/// Most pending instances of one nested subformula a state of the
/// obligations keeps (SEMANTICS.md §12.3): each is a clock and part of the
/// state the searches key on. Instances merge except for an `F`, `U` or
/// `G` with a lower bound `a > 0` activated again and again (under a `G`),
/// where one per entry inside a window is kept.
pub const MAX_NESTED_INSTANCES: usize = 16;

/// Most choices (witnesses, sides of `||`) one entry may offer the nested
/// conjuncts' obligations, each a successor the searches keep: it bounds
/// the time and memory of one step, which grows with every `F` whose body
/// opens obligations of its own and every `||` of temporal sides.
pub const MAX_NESTED_CHOICES: usize = 4096;

// --- compiler/src/plan/mod.rs

/// Bytes one label of the exact search costs: the label, its heap entry,
/// its place in its state's front, and the growth slack of those vectors and
/// maps. Measured as peak memory over labels created on grids of 500×500
/// and 1000×1000 (about 200 bytes), with a margin.
pub const LABEL_BYTES: usize = 320;

/// Memory one plan search may use by default (2 GiB; `plan --max-memory`
/// changes it): past it the search stops with M0524, not an exhausted
/// machine.
pub const SEARCH_MEMORY_BYTES: usize = 2 << 30;

/// Most labels one search may create by default: [`SEARCH_MEMORY_BYTES`]
/// over [`LABEL_BYTES`] (6,710,886; the paper's search, whose labels are
/// smaller, gets the same count unless given its own with
/// `compiler::plan::labels_for_memory`).
pub const MAX_SEARCH_LABELS: usize = SEARCH_MEMORY_BYTES / LABEL_BYTES;

// --- compiler/src/plan/safe.rs

/// Most product states `materialise` builds.
pub const MAX_PRODUCT_STATES: usize = 5_000_000;

// --- compiler/src/suggest.rs

/// Longest name (in bytes) that gets a "did you mean": the edit distance is
/// quadratic in the length, and no one mistypes a name longer than this
/// into another one (a 2 MiB identifier beside a 2 MiB declared name would
/// otherwise take hours).
pub const MAX_SUGGEST_BYTES: usize = 256;

// --- compiler/src/tahd/mod.rs

/// Most monitors whose inputs and times fit the 64-bit step keys
/// (`Tahd::input_bits`, `Tahd::time_bits`): two bits each.
pub const MAX_BIT_MONITORS: usize = 32;

/// Most atoms a component of monitors may share before it is split into
/// independent monitors (its inputs are enumerated over 2^atoms assignments).
pub const MAX_COMPONENT_ATOMS: usize = 12;

/// Most monitors in one exactly-searched component.
pub const MAX_COMPONENT_MONITORS: usize = 6;

// --- compiler/src/timing.rs

/// Most samples one simulated transit may take.
pub const MAX_TRANSIT_SAMPLES: usize = 50_000;

// --- compiler/src/wts.rs

/// Most samples simulated for the estimated durations of one transition
/// system (where the input saturates); past it the remaining transitions are
/// a diagnostic, not a hang.
pub const MAX_INTEGRATION_BUDGET: usize = 2_000_000;

// --- lsp/src/features.rs

/// Most uses a hover lists; the rest are counted.
pub const MAX_HOVER_USES: usize = 20;

/// Most regions a label's hover names; the rest are counted.
pub const MAX_HOVER_REGIONS: usize = 40;

/// Most completion items returned at once; the list is marked incomplete
/// beyond, so the editor asks again as the user types.
pub const MAX_COMPLETION_ITEMS: usize = 500;

// --- lsp/src/outline.rs

/// Most items in the outline. Past it, regions and transitions (the bulk of
/// a large partition written out) are left out first and counted in a last
/// entry; agents, dynamics, labels and the rest stay listed. A 60,000-region
/// outline would be 18 MB of JSON that no editor can use.
pub const MAX_OUTLINE_SYMBOLS: usize = 5_000;

// --- lsp/src/transport.rs

/// Largest message body the server reads (64 MiB: a mission file is at
/// most `MAX_FILE_BYTES`, and its JSON-escaped text fits several times).
pub const MAX_LSP_MESSAGE_BYTES: usize = 64 * 1024 * 1024;

/// Largest header line.
pub const MAX_HEADER_BYTES: u64 = 8 * 1024;

// --- net/src/peers.rs

/// The largest zenoh configuration file (`--zenoh-config`): zenoh's own
/// JSON5, a few kilobytes in practice.
pub const MAX_ZENOH_CONFIG_BYTES: u64 = 1 << 20;

/// The largest certificate or key file of `--tls DIR` (PEM): a chain
/// of a few certificates is a few kilobytes.
pub const MAX_CERTIFICATE_BYTES: u64 = 1 << 20;

/// The longest run id (`--run`): one chunk of a zenoh key, short enough to
/// print in every message about the run.
pub const MAX_RUN_ID_CHARS: usize = 64;

// --- net/src/human.rs

/// The longest human-input message accepted (a few numbers).
pub const MAX_HUMAN_BYTES: usize = 4096;

// --- net/src/wire.rs

/// Largest message between agents accepted, checked before decoding (a
/// snapshot of an agent on a map of millions of cells stays far below it).
pub const MAX_NET_MESSAGE_BYTES: usize = 16 << 20;

// --- runtime/src/cover.rs

/// Most pieces `runtime::cover::uncovered` keeps; past it the cover is not computed
/// (each piece is two vectors of the state's dimension, and every box
/// subtracted may split each piece into `2n`).
pub const MAX_HOLE_PIECES: usize = 4096;

// --- runtime/src/sim/group.rs

/// Most joint configurations one search (one agent's part of a schedule)
/// may store; the limit keeps a large group from exhausting memory (a
/// configuration of 8 agents is about 100 bytes).
pub const MAX_GROUP_NODES: usize = 300_000;

/// Most agents planned jointly.
pub const MAX_GROUP_AGENTS: usize = 12;

/// Most memory the crowd search (LaCAM over every agent's configuration,
/// `runtime/src/sim/lacam.rs`) may hold: its configurations, their
/// priorities and the constraints still to try. 256 MiB is some 50,000
/// configurations of 400 agents; a first schedule of 400 agents on a
/// 64×64 warehouse takes a few hundred.
pub const MAX_CROWD_BYTES: usize = 256 << 20;

/// Most agent moves the crowd search generates when a group's own search
/// found nothing (each successor configuration costs one per agent):
/// 20 million, about two seconds of CPU, after which the reason says the
/// budget ran out (and the same deadlock does not try it again for
/// `LIVELOCK_WAITS` × `wait_max`).
pub const CROWD_WORK: usize = 20_000_000;

/// The same for the crowd planned at the start (`CROWD_START_AGENTS`): 10
/// million, about a second; past it the agents follow their own plans as
/// without a crowd start.
pub const CROWD_START_WORK: usize = 10_000_000;

/// How many times the crowd search runs in all once it has a schedule,
/// each run with other tie-breaks, for the schedule of fewest steps (then
/// fewest moves): a first schedule on a dense map can take twice the steps
/// of another. The runs after the first share what the first left of its
/// work budget, each at most twice the first's work, so a schedule that
/// took long to find costs at most that again several times over.
pub const CROWD_TRIES: usize = 8;

/// How many runs in all while the best schedule is still estimated to make
/// an agent miss a hard deadline (docs/coordination.md "Hard deadlines"),
/// within the same work budget as [`CROWD_TRIES`].
pub const CROWD_LATE_TRIES: usize = 32;

// --- runtime/src/sim/mod.rs

/// Most agent-steps of one simulation: `agents × horizon / dt` is checked
/// against it before anything runs, so a huge horizon or a tiny `dt` is an
/// error, not a hang.
pub const MAX_SIM_STEPS: usize = 20_000_000;

// --- runtime/src/sim/watch.rs

/// Most regions one chord is searched through before the rest of it is
/// taken as covered (a chord is at most one sample long).
pub const MAX_CHORD_REGIONS: usize = 64;

// --- src/cli.rs

/// The longest `--delay-ms`: a held-back message is kept in memory, and a
/// minute is far past any timeout a test uses.
pub const MAX_DELAY_MS: u64 = 60_000;

// --- src/commands/check.rs

/// Directories nest at most this deep below a path given to `check`.
pub const MAX_DIRECTORY_DEPTH: usize = 32;

// --- src/input.rs

/// Largest file a mission names (a `map`'s YAML or image): 128 MiB, twice a
/// PGM of the largest map image (`MAX_MAP_PIXELS`).
pub const MAX_MAP_FILE_BYTES: u64 = 128 << 20;

// --- verifier/src/encode/kappa.rs

/// Most pieces a refinement cuts the band into.
pub const MAX_KAPPA_PIECES: usize = 512;

// --- verifier/src/encode/sampled.rs

/// Most pieces a refinement cuts a sample into.
pub const MAX_PATH_PIECES: usize = 128;

// --- verifier/src/falsify.rs

/// Most runs the search makes per agent.
pub const MAX_SEARCH_RUNS: usize = 160;

/// Most regions the strategies push towards (the nearest to the plan).
pub const MAX_TARGETS: usize = 12;

/// Most switch times a two-phase strategy is tried at.
pub const MAX_SWITCH_TIMES: usize = 16;

// --- verifier/src/solver.rs

/// The memory z3 may take, in MiB (`memory_max_size`): with the rest of
/// `verify`, under the 2 GiB a command may use. Past it, a problem answers
/// unknown with z3's reason instead of exhausting the machine.
pub const MAX_Z3_MEMORY_MB: u32 = 1536;

// --- verifier/src/lib.rs

/// Most forbidden boxes one step check takes (after dropping those one
/// step cannot reach); beyond it the check is `unknown`.
pub const MAX_CHECK_BOXES: usize = 4096;

/// Most samples bounded model checking unrolls.
pub const MAX_BMC_STEPS: usize = 2000;

/// Longest unrolling bounded model checking still tries once a run of the
/// runtime already breaks the agent's hard part (longer ones time out and
/// would decide nothing new: the agent has its counterexample).
pub const MAX_BMC_STEPS_AFTER_BREACH: usize = 40;

/// Most samples of a nominal closed loop the corridor check unrolls.
pub const MAX_CORRIDOR_STEPS: usize = 20_000;

/// Most transition contexts (transition × TAhd location, from the earliest
/// time class it can run in) the exploration off the plan follows per
/// agent; the rest are reported as one `unknown`. Sized by the memory of
/// the exploration (a few hundred bytes per context) and by time: steps
/// that are translates of one another share one proof (`verifier::shapes`), but a
/// map with no repeated shapes costs two solver calls per context.
pub const MAX_ALL_TRANSITIONS: usize = 400_000;

/// The most bytes a message from a `missionc console` page may have
/// (docs/INTERFACES.md "Console"): an input or a request is a few dozen
/// bytes; a longer message is refused with its reason, and one of more than
/// 16 times this closes that page's connection (the run goes on).
pub const MAX_CONSOLE_MESSAGE_BYTES: usize = 4096;
