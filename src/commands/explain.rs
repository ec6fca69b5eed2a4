//! `missionc explain CODE`: a diagnostic code's long explanation and example.

use crate::ctx::{Ctx, Exit};
use crate::shared::*;
use missionc_diagnostics::Code;

/// The flags of `missionc explain` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Explain`).
#[derive(clap::Args, Debug)]
pub struct ExplainArgs {
    /// A code such as `M0203`.
    #[arg(required_unless_present = "list")]
    pub code: Option<String>,
    /// List every code with its severity and title.
    #[arg(long, conflicts_with = "code")]
    pub list: bool,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: ExplainArgs) -> Exit {
    match a.code {
        Some(code) if !a.list => explain(cx, &code),
        _ => list(cx),
    }
}

/// `explain --list`: every code with its severity and title, one per line.
pub(crate) fn list(cx: &Ctx) -> Exit {
    let mut s = String::new();
    let mut all = Code::ALL.to_vec();
    all.sort_by_key(|c| c.as_str());
    for c in all {
        s.push_str(&format!(
            "{}  {:<7}  {}\n",
            c.as_str(),
            c.default_severity().as_str(),
            c.title()
        ));
    }
    write_output(cx, &None, &s)
}

pub(crate) fn explain(cx: &Ctx, code: &str) -> Exit {
    let Some(c) = Code::parse(code) else {
        return Err(usage_error(
            cx,
            &format!("unknown diagnostic code `{code}`; codes look like `M0203`"),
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
    write_output(cx, &None, &s)
}
