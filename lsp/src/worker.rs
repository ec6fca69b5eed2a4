//! The analysis thread: takes queued document versions (the newest of each
//! document), runs the language stage, sends it, then runs the model stage
//! unless a newer version of the document is already queued.

use crate::analysis::{self, Analysis};
use crate::{files, index, reparse};
use crossbeam_channel::{Receiver, Sender};
use missionc_compiler::cancel::Cancel;
use missionc_compiler::ModelCache;
use missionc_diagnostics::{Diagnostic, LineIndex};
use missionc_grammar::{ast, Parsed};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// The document whose model stage runs now, and the flag that cancels it:
/// the server raises it when a newer version of that document arrives.
pub(crate) type Running = std::sync::Arc<std::sync::Mutex<Option<(String, Cancel)>>>;

/// A version to analyse.
pub(crate) struct Job {
    pub(crate) uri: String,
    /// Which opening of the document (a reopened document restarts its
    /// versions).
    pub(crate) generation: u64,
    pub(crate) version: i32,
    /// The server's count of the document's changes.
    pub(crate) revision: u64,
    pub(crate) text: String,
}

/// What the worker sends back.
pub(crate) enum Done {
    /// The language stage of a version.
    Language {
        uri: String,
        generation: u64,
        analysis: Box<Analysis>,
    },
    /// The complete diagnostics of a version.
    Models {
        uri: String,
        generation: u64,
        revision: u64,
        diagnostics: Vec<Diagnostic>,
    },
}

/// A document's last text whose parse had no diagnostic, and that parse.
struct Base {
    generation: u64,
    text: String,
    ast: ast::Mission,
}

/// The language stage of a job: the base's AST with the changed items
/// re-parsed when that is exact ([`crate::reparse`]), else a whole parse.
fn language(base: Option<Base>, job: &Job, roots: &[PathBuf]) -> (Analysis, analysis::Stage) {
    let spliced =
        base.and_then(|mut b| reparse::reparse(&b.text, &mut b.ast, &job.text).then_some(b.ast));
    let parsed = match spliced {
        Some(ast) => Parsed {
            mission: Some(ast),
            diagnostics: Vec::new(),
        },
        None => missionc_grammar::parse(&job.text),
    };
    match files::document_dir(&job.uri) {
        Some(dir) => {
            let root = files::root_of(&dir, roots);
            let files = move |rel: &str| files::read_named(&root, &dir, rel);
            analysis::language_parsed(&job.text, job.version, parsed, Some(&files))
        }
        None => analysis::language_parsed(&job.text, job.version, parsed, None),
    }
}

/// Analyses queued versions until the job channel closes.
/// `roots`: the workspace folders (the file-access roots of the documents
/// inside them).
pub(crate) fn worker(
    jobs: &Receiver<Job>,
    done: &Sender<Done>,
    running: &Running,
    roots: &[PathBuf],
) {
    let mut queue: Vec<Job> = Vec::new();
    let mut bases: HashMap<String, Base> = HashMap::new();
    let mut caches: HashMap<String, (u64, ModelCache)> = HashMap::new();
    let take = |queue: &mut Vec<Job>, job: Job| {
        queue.retain(|q| q.uri != job.uri);
        queue.push(job);
    };
    loop {
        if queue.is_empty() {
            match jobs.recv() {
                Ok(j) => queue.push(j),
                Err(_) => return,
            }
        }
        while let Ok(j) = jobs.try_recv() {
            take(&mut queue, j);
        }
        let job = queue.remove(0);
        // The last clean parse of this opening of the document, if any.
        let base = bases
            .remove(&job.uri)
            .filter(|b| b.generation == job.generation);
        let stage = catch_unwind(AssertUnwindSafe(|| language(base, &job, roots)));
        let (mut analysis, mission) = match stage {
            Ok((analysis, stage)) => {
                if let Some(ast) = stage.ast {
                    let base = Base {
                        generation: job.generation,
                        text: job.text.clone(),
                        ast,
                    };
                    bases.insert(job.uri.clone(), base);
                }
                (analysis, stage.mission)
            }
            Err(_) => (empty(&job), None),
        };
        analysis.revision = job.revision;
        let first = analysis.diagnostics.clone();
        if done
            .send(Done::Language {
                uri: job.uri.clone(),
                generation: job.generation,
                analysis: Box::new(analysis),
            })
            .is_err()
        {
            return;
        }
        let Some(mission) = mission else { continue };
        while let Ok(j) = jobs.try_recv() {
            take(&mut queue, j);
        }
        if queue.iter().any(|q| q.uri == job.uri) {
            continue; // superseded: its model stage would be thrown away
        }
        // The transition systems of this opening's previous model stage.
        let cache = caches
            .entry(job.uri.clone())
            .or_insert_with(|| (job.generation, ModelCache::default()));
        if cache.0 != job.generation {
            *cache = (job.generation, ModelCache::default());
        }
        let cancel = Cancel::new();
        cache.1.cancel = cancel.clone();
        if let Ok(mut r) = running.lock() {
            *r = Some((job.uri.clone(), cancel.clone()));
        }
        // A version queued before the flag was published cancels it now.
        while let Ok(j) = jobs.try_recv() {
            if j.uri == job.uri {
                cancel.cancel();
            }
            take(&mut queue, j);
        }
        let diagnostics = catch_unwind(AssertUnwindSafe(|| {
            analysis::models(&job.text, &mission, first.clone(), &mut cache.1)
        }))
        .unwrap_or_else(|_| {
            cache.1 = ModelCache::default();
            first
        });
        if let Ok(mut r) = running.lock() {
            *r = None;
        }
        if cancel.is_cancelled() {
            continue; // superseded while it ran: the newer version is queued
        }
        let sent = done.send(Done::Models {
            uri: job.uri,
            generation: job.generation,
            revision: job.revision,
            diagnostics,
        });
        if sent.is_err() {
            return;
        }
    }
}

/// The analysis of a version whose analysis failed: no symbols, no
/// diagnostics (the failure is a bug, reported on stderr by the panic hook).
fn empty(job: &Job) -> Analysis {
    Analysis {
        version: job.version,
        revision: job.revision,
        lines: LineIndex::new(&job.text),
        index: index::Index::default(),
        outline: Vec::new(),
        diagnostics: Vec::new(),
        complete: true,
    }
}
