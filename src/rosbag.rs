//! `--rosbag OUT` (`simulate`, `launch`): the run as a rosbag2 that ROS 2's
//! tools (and the `rosbags` package) read: per agent `/<agent>/pose` at
//! every sample of the trace, `/<agent>/plan` (its initial plan's region
//! centres) at t = 0 and `/<agent>/events` at each event, stamped with
//! the run's time from 0 (docs/DISTRIBUTED.md "ROS 2"). The directory is
//! written beside `OUT` and renamed into place whole.

use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_net::ros::bag::{mcap, metadata, Message, Topic};
use missionc_net::ros::{cdr, graph, xy};
use missionc_runtime::sim::Trace;
use std::path::Path;

fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round().min(u64::MAX as f64) as u64
}

/// Each region's name and centre as ROS 2 sees them, by region id (for
/// `--rosbag` and `--ros2`).
pub(crate) fn regions(m: &CheckedMission) -> Vec<(String, (f64, f64))> {
    (0..m.regions.len())
        .map(|i| {
            let c = missionc_compiler::control::center(m, RegionId(i as u32));
            (m.regions.name(i).to_string(), xy(c.as_slice()))
        })
        .collect()
}

/// The bag's topics and messages, in time order.
fn contents(m: &CheckedMission, trace: &Trace) -> (Vec<Topic>, Vec<Message>) {
    let regions = regions(m);
    let centre = |r: RegionId| regions.get(r.0 as usize).map_or((0.0, 0.0), |(_, c)| *c);
    let (mut topics, mut messages) = (Vec::new(), Vec::new());
    for a in &trace.agents {
        let base = topics.len();
        for (name, ty) in [
            ("pose", graph::POSE_STAMPED),
            ("plan", graph::PATH),
            ("events", graph::STRING),
        ] {
            topics.push(Topic {
                name: format!("/{}/{name}", a.agent),
                ty,
            });
        }
        for s in &a.samples {
            let at = xy(&s.x);
            messages.push(Message {
                topic: base,
                t_ns: ns(s.t),
                data: cdr::pose_stamped(s.t, "map", at),
            });
        }
        let plan: Vec<(f64, f64)> = a.initial_regions.iter().map(|&r| centre(r)).collect();
        messages.push(Message {
            topic: base + 1,
            t_ns: 0,
            data: cdr::path(0.0, "map", &plan),
        });
        for e in &a.events {
            let text = crate::commands::simulate::event_text(m, e);
            messages.push(Message {
                topic: base + 2,
                t_ns: ns(e.t),
                data: cdr::string(&format!("{} {text} at t = {:.3}", a.agent, e.t)),
            });
        }
    }
    messages.sort_by_key(|msg| msg.t_ns);
    (topics, messages)
}

/// Writes the bag of `trace` to the directory `out`, which must not exist.
pub(crate) fn write(m: &CheckedMission, trace: &Trace, out: &Path) -> Result<(), String> {
    if out.exists() {
        return Err(format!(
            "`{}` exists; a rosbag is a new directory",
            out.display()
        ));
    }
    let stem = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .ok_or_else(|| format!("`{}` names no directory", out.display()))?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let (topics, messages) = contents(m, trace);
    let file = format!("{stem}_0.mcap");
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{stem}-"))
        .tempdir_in(parent)
        .map_err(|e| format!("cannot write beside `{}`: {e}", out.display()))?;
    std::fs::write(tmp.path().join(&file), mcap(&topics, &messages))
        .and_then(|()| {
            std::fs::write(
                tmp.path().join("metadata.yaml"),
                metadata(&file, &topics, &messages),
            )
        })
        .map_err(|e| format!("cannot write `{}`: {e}", out.display()))?;
    let kept = tmp.keep();
    std::fs::rename(&kept, out).map_err(|e| {
        let _ = std::fs::remove_dir_all(&kept);
        format!("cannot write `{}`: {e}", out.display())
    })
}
