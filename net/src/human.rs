//! Human input over the network: an operator's device (a joystick node, a
//! script, a tablet) publishes on `missionc/<run>/human/<agent>`, and
//! the agent's process (`missionc agent … --human-topic`) takes each input
//! as `u_h` from then on, as a script's line would be. A message is text:
//! the input's components separated by commas or spaces, optionally in
//! brackets (`0.5, 0` or `[0.5, 0]`, JSON's array too).

use zenoh::Wait;

pub use missionc_diagnostics::limits::MAX_HUMAN_BYTES;

/// The key expression of agent `agent`'s human input in run `run`.
pub fn human_key(run: &str, agent: &str) -> String {
    format!("missionc/{run}/human/{agent}")
}

/// The input in a message, if it is one of `inputs` finite numbers.
pub fn parse_human(bytes: &[u8], inputs: usize) -> Result<Vec<f64>, String> {
    if bytes.len() > MAX_HUMAN_BYTES {
        return Err(format!(
            "a human input of {} bytes, more than {MAX_HUMAN_BYTES}",
            bytes.len()
        ));
    }
    let text = std::str::from_utf8(bytes).map_err(|_| "a human input not in UTF-8".to_string())?;
    let inner = text.trim().trim_start_matches('[').trim_end_matches(']');
    let values: Vec<f64> = inner
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "`{}` is not a finite number",
                        s.chars().take(40).collect::<String>()
                    )
                })
        })
        .collect::<Result<_, _>>()?;
    if values.len() != inputs {
        return Err(format!(
            "a human input of {} components; the agent's plant has {inputs}",
            values.len()
        ));
    }
    Ok(values)
}

/// A publisher of one agent's human input (for operator devices, and the
/// tests).
pub struct HumanInput {
    session: zenoh::Session,
    key: String,
}

impl HumanInput {
    /// Connects to the agent processes at `connect` (multicast scouting
    /// off).
    pub fn open(connect: &[String], mission: &str, agent: &str) -> Result<HumanInput, String> {
        HumanInput::open_secure(connect, mission, agent, None)
    }

    /// As [`HumanInput::open`], in a run under `--tls`: `tls` holds the
    /// operator's certificate (named `human-<agent>`,
    /// [`crate::secure::human_name`]).
    pub fn open_secure(
        connect: &[String],
        mission: &str,
        agent: &str,
        tls: Option<&crate::secure::Tls>,
    ) -> Result<HumanInput, String> {
        let session = crate::config::session(&[], connect, None, None, tls)?;
        Ok(HumanInput {
            session,
            key: human_key(mission, agent),
        })
    }

    /// Sends input `u`.
    pub fn send(&self, u: &[f64]) -> Result<(), String> {
        let text: Vec<String> = u.iter().map(|v| v.to_string()).collect();
        self.session
            .put(&self.key, text.join(","))
            .wait()
            .map_err(|e| format!("cannot send the human input: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_numbers_of_the_plants_width() {
        assert_eq!(parse_human(b"0.5, 0", 2), Ok(vec![0.5, 0.0]));
        assert_eq!(parse_human(b" [1e-1 -2] ", 2), Ok(vec![0.1, -2.0]));
        assert!(parse_human(b"0.5", 2).is_err());
        assert!(parse_human(b"0.5, NaN", 2).is_err());
        assert!(parse_human(b"0.5, inf", 2).is_err());
        assert!(parse_human(b"x, 1", 2).is_err());
        assert!(parse_human(&[0xff, 0xfe], 2).is_err());
        assert!(parse_human(&vec![b'1'; MAX_HUMAN_BYTES + 1], 1).is_err());
    }
}
