//! `--tls DIR` (docs/DISTRIBUTED.md, "Security"): the certificates a
//! process of a secured run reads, and the endpoints such a run takes.

use crate::ctx::{Ctx, Stop};
use crate::shared::usage_error;
use missionc_diagnostics::limits::MAX_CERTIFICATE_BYTES;
use missionc_net::secure::Tls;
use std::path::Path;

/// The files of `dir` for the member `name` of a run of `agents`:
/// `ca.pem`, `<name>.pem` and `<name>.key`, each a regular file of at most
/// `MAX_CERTIFICATE_BYTES`; else a usage error naming the file.
pub(crate) fn read_tls(cx: &Ctx, dir: &Path, name: &str, agents: &[String]) -> Result<Tls, Stop> {
    let read = |file: String, what: &str| {
        let path = dir.join(&file);
        missionc_compiler::read_regular(&path, MAX_CERTIFICATE_BYTES)
            .map_err(|e| e.reason(MAX_CERTIFICATE_BYTES))
            .map_err(|e| {
                usage_error(
                    cx,
                    &format!(
                        "`--tls`: cannot read {what} `{}`: {e} (the directory holds `ca.pem`, and `<agent>.pem` and `<agent>.key` for each agent)",
                        path.display()
                    ),
                )
            })
    };
    Ok(Tls {
        ca: read(
            "ca.pem".to_string(),
            "the certificate authority's certificate",
        )?,
        certificate: read(format!("{name}.pem"), "this agent's certificate")?,
        key: read(format!("{name}.key"), "this agent's private key")?,
        agents: agents.to_vec(),
    })
}

/// Under `--tls`, every endpoint is QUIC's (`quic/HOST:PORT`): a TCP link
/// would carry nothing, its peers having no certificate to be admitted by.
pub(crate) fn check_secure_endpoints(cx: &Ctx, lists: &[&Vec<String>]) -> Result<(), Stop> {
    match lists
        .iter()
        .flat_map(|l| l.iter())
        .find(|e| !e.starts_with("quic/"))
    {
        Some(e) => Err(usage_error(
            cx,
            &format!(
                "`--tls` runs on QUIC endpoints only (such as `quic/192.168.1.10:7447`), not `{e}`"
            ),
        )),
        None => Ok(()),
    }
}
