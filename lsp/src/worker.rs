//! The analysis thread: takes queued document versions (the newest of each
//! document), runs the language stage, sends it, then runs the model stage
//! unless a newer version of the document is already queued.

use crate::analysis::{self, Analysis};
use crate::index;
use crossbeam_channel::{Receiver, Sender};
use missionc_diagnostics::{Diagnostic, LineIndex};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// A version to analyse.
pub(crate) struct Job {
    pub(crate) uri: String,
    /// Which opening of the document (a reopened document restarts its
    /// versions).
    pub(crate) generation: u64,
    pub(crate) version: i32,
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
        version: i32,
        diagnostics: Vec<Diagnostic>,
    },
}

/// Analyses queued versions until the job channel closes.
pub(crate) fn worker(jobs: &Receiver<Job>, done: &Sender<Done>) {
    let mut queue: Vec<Job> = Vec::new();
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
        let stage = catch_unwind(AssertUnwindSafe(|| {
            analysis::language(&job.text, job.version)
        }));
        let (analysis, mission) = match stage {
            Ok(s) => s,
            Err(_) => (empty(&job), None),
        };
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
        let diagnostics = catch_unwind(AssertUnwindSafe(|| {
            analysis::models(&job.text, &mission, first.clone())
        }))
        .unwrap_or(first);
        let sent = done.send(Done::Models {
            uri: job.uri,
            generation: job.generation,
            version: job.version,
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
        lines: LineIndex::new(&job.text),
        ast: None,
        index: index::Index::default(),
        diagnostics: Vec::new(),
        complete: true,
    }
}
