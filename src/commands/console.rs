//! `missionc console`: runs the mission on the wall clock and serves a local
//! page from which a person steers agents (`crate::console`). The run starts
//! when a page takes the controls of an agent (with no agent to steer, when
//! the first page connects); when it ends, the summary, `--out` and
//! `--record` are written as `simulate` writes them.

use crate::console::{protocol, server, Pacer, Shared};
use crate::ctx::{Ctx, Exit, Stop};
use crate::output::write_atomic;
use crate::shared::usage_error;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};

/// The flags of `missionc console`.
#[derive(clap::Args, Debug)]
pub struct ConsoleArgs {
    /// Mission file.
    pub file: PathBuf,
    /// An agent the page may steer (repeatable; default: every agent). Its
    /// `operator` is set aside: the person is its human.
    #[arg(long = "agent", value_name = "NAME")]
    pub agents: Vec<String>,
    /// The port to serve the page on (0: any free port; the URL printed
    /// says which).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// The address to serve on. The default, loopback, reaches only this
    /// machine; another (`0.0.0.0`) lets anyone on the network who has the
    /// URL and its token drive the robots, over plain HTTP.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Where the run goes when it ends.
    #[command(flatten)]
    pub run: crate::args::RunOutputs,
    /// Write each steered agent's input as the operator script `simulate
    /// --script` replays (`DIR/AGENT.csv`) and the trace (`DIR/trace.json`).
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: ConsoleArgs) -> Exit {
    if !(a.speed.is_finite() && a.speed > 0.0 && a.speed <= 1000.0) {
        return Err(usage_error(cx, "`--speed` must be a number in (0, 1000]"));
    }
    let outputs = super::simulate::Outputs::of(&a.run);
    super::simulate::check_outputs(cx, &a.file, &outputs)?;
    let (mut m, mut scripts) = super::simulate::load(cx, &a.file)?;
    let mut steerable = vec![a.agents.is_empty(); m.agents.len()];
    for name in &a.agents {
        match m.agents.iter().position(|x| &x.name == name) {
            Some(i) => steerable[i] = true,
            None => {
                return Err(usage_error(
                    cx,
                    &format!("no agent `{name}` in the mission"),
                ))
            }
        }
    }
    // A steered agent's human is the person: its operator is set aside and
    // its script starts empty (so the run treats it as steered from t = 0,
    // as the replay of its recorded script will).
    for (i, s) in steerable.iter().enumerate() {
        if *s {
            m.operators.retain(|o| o.agent != i);
            scripts[i] = Some(Vec::new());
        }
    }
    let token = crate::console::token().map_err(|e| usage_error(cx, &e))?;
    let listener = std::net::TcpListener::bind((a.bind, a.port))
        .map_err(|e| usage_error(cx, &format!("cannot listen on {}:{}: {e}", a.bind, a.port)))?;
    let addr = listener
        .local_addr()
        .map_err(|e| usage_error(cx, &format!("cannot read the address listened on: {e}")))?;
    let _ = listener.set_nonblocking(true);
    let m = Arc::new(m);
    let shared = Shared::new(m.agents.len());
    let app = server::App {
        m: m.clone(),
        shared: shared.clone(),
        token: Arc::new(token.clone()),
        steerable: Arc::new(steerable.clone()),
        hello: Arc::new(protocol::hello(&m, &steerable, a.speed)),
        page: Arc::new(include_str!("../console/page.html").to_string()),
        next_conn: Arc::new(AtomicU64::new(1)),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| usage_error(cx, &format!("cannot start the server: {e}")))?;
    let served = rt.block_on(async { tokio::net::TcpListener::from_std(listener) });
    let listener = served.map_err(|e| usage_error(cx, &format!("cannot serve: {e}")))?;
    rt.spawn(async move {
        let _ = axum::serve(listener, server::router(app)).await;
    });
    let host = match addr.ip() {
        std::net::IpAddr::V6(ip) => format!("[{ip}]"),
        ip => ip.to_string(),
    };
    cx.err(&format!(
        "missionc console: open http://{host}:{}/?token={token}\n  the run starts when a page takes the controls of an agent; Ctrl-C stops it\n",
        addr.port()
    ));
    // The run starts once a page takes an agent (or a signal ends the wait).
    let own = cx.owns_process();
    if own {
        crate::signals::catch_termination();
    }
    let stop = move || own && crate::signals::caught().is_some();
    let mut started = shared.started.subscribe();
    while !*started.borrow_and_update() && !stop() {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pacer = Pacer {
        m: &m,
        shared: shared.clone(),
        speed: a.speed,
        start: Mutex::new(None),
        last_frame: Mutex::new(None),
        stop: &stop,
    };
    let control = missionc_runtime::sim::Control {
        samples: true,
        stop: &stop,
        live: Some(&pacer),
    };
    let models = missionc_runtime::sim::Models::new(&m);
    let result =
        missionc_runtime::sim::simulate_keeping(&m, &models, &scripts, &mut |_| {}, control);
    let trace = match result {
        Ok(t) => t,
        Err(e) => return Err(super::simulate::sim_error(cx, e)),
    };
    let done: Vec<(String, bool)> = trace
        .agents
        .iter()
        .map(|x| (x.agent.clone(), x.done))
        .collect();
    shared
        .frames
        .send_replace(Arc::new(protocol::end(trace.end, &done)));
    if let Some(dir) = &a.record {
        record(cx, &a.file, dir, &m, &steerable, &shared.recorded(), &trace)?;
    }
    // Let the pages read the end before the server goes.
    std::thread::sleep(std::time::Duration::from_millis(300));
    rt.shutdown_timeout(std::time::Duration::from_millis(200));
    super::simulate::finish(cx, &m, &trace, &outputs, a.run.format)
}

/// `--record DIR`: each steered agent's script and the trace, and the
/// command that replays them.
fn record(
    cx: &Ctx,
    file: &Path,
    dir: &Path,
    m: &missionc_compiler::CheckedMission,
    steerable: &[bool],
    recorded: &[missionc_runtime::sim::Script],
    trace: &missionc_runtime::sim::Trace,
) -> Result<(), Stop> {
    std::fs::create_dir_all(dir)
        .map_err(|e| usage_error(cx, &format!("cannot create `{}`: {e}", dir.display())))?;
    let mut replay = format!("missionc simulate {}", file.display());
    for (i, a) in m.agents.iter().enumerate() {
        if !steerable[i] {
            continue;
        }
        let n = m.dynamics[a.dynamics].b.ncols();
        let mut csv = String::from("t");
        for k in 0..n {
            csv.push_str(&format!(",u{k}"));
        }
        csv.push('\n');
        for (t, u) in &recorded[i] {
            // Shortest round-trip text: the replay reads the same numbers.
            csv.push_str(&t.to_string());
            for x in u {
                csv.push(',');
                csv.push_str(&x.to_string());
            }
            csv.push('\n');
        }
        let path = dir.join(format!("{}.csv", a.name));
        write_atomic(cx, &path, csv.as_bytes())
            .map_err(|e| usage_error(cx, &format!("cannot write `{}`: {e}", path.display())))?;
        replay.push_str(&format!(" --script {}={}", a.name, path.display()));
    }
    let json = super::simulate::trace_json(m, trace).to_string();
    let path = dir.join("trace.json");
    write_atomic(cx, &path, json.as_bytes())
        .map_err(|e| usage_error(cx, &format!("cannot write `{}`: {e}", path.display())))?;
    cx.err(&format!(
        "recorded in {}; replay with:\n  {replay}\n",
        dir.display()
    ));
    Ok(())
}
