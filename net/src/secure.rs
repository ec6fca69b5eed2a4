//! A run's sessions under mutual TLS and zenoh's access control
//! (`--tls DIR`). Every process holds a certificate signed by the run's
//! certificate authority whose common name is its agent's name; zenoh's
//! QUIC transport (TLS 1.3) admits only peers whose certificates that
//! authority signed, and its access control lets a peer publish only on
//! the keys of the agent its certificate names: agent `X`'s states, its
//! presence token and its clock come only from the certificate `X`, and
//! its human input only from the certificate `human-X` (an operator's
//! device). Every member may subscribe and ask.
//!
//! zenoh's TLS-over-TCP link (`tls/`) is not built: in zenoh 1.10 it reads
//! and writes one TLS stream from two tasks at once (eclipse-zenoh/zenoh
//! issue 2557), and under a run's traffic its links drop (seen here: one
//! run in five lost its peer mid-run). QUIC carries the same TLS 1.3.

use base64::Engine;

/// What a process needs to join a secured run: the authority's
/// certificate, its own certificate and key (PEM), its own name and every
/// agent's (mission order).
#[derive(Clone, Debug)]
pub struct Tls {
    /// The certificate authority that signed every member's certificate.
    pub ca: Vec<u8>,
    /// This process's certificate (its common name: its agent's name, or
    /// `human-<agent>` for an operator's device).
    pub certificate: Vec<u8>,
    /// This process's private key.
    pub key: Vec<u8>,
    /// Every agent of the run, in mission order.
    pub agents: Vec<String>,
}

/// The common name of agent `agent`'s operator certificate: the one
/// certificate whose human input it accepts.
pub fn human_name(agent: &str) -> String {
    format!("human-{agent}")
}

/// Sets `config`'s TLS (mutual, no host-name check: a member is who its
/// certificate says, wherever it runs) and access control for `tls`.
pub(crate) fn apply(config: &mut zenoh::Config, tls: &Tls) -> Result<(), String> {
    let b64 = |bytes: &[u8]| {
        serde_json::Value::String(base64::engine::general_purpose::STANDARD.encode(bytes))
    };
    let settings = [
        (
            "transport/link/tls/root_ca_certificate_base64",
            b64(&tls.ca),
        ),
        (
            "transport/link/tls/listen_certificate_base64",
            b64(&tls.certificate),
        ),
        (
            "transport/link/tls/listen_private_key_base64",
            b64(&tls.key),
        ),
        (
            "transport/link/tls/connect_certificate_base64",
            b64(&tls.certificate),
        ),
        (
            "transport/link/tls/connect_private_key_base64",
            b64(&tls.key),
        ),
        (
            "transport/link/tls/enable_mtls",
            serde_json::Value::Bool(true),
        ),
        (
            "transport/link/tls/verify_name_on_connect",
            serde_json::Value::Bool(false),
        ),
        ("access_control", access_control(&tls.agents)),
    ];
    for (key, value) in settings {
        config
            .insert_json5(key, &value.to_string())
            .map_err(|e| format!("zenoh configuration `{key}`: {e}"))?;
    }
    Ok(())
}

/// zenoh's access control for a run of `agents`: everything denied but
/// what a member needs. Key expressions name every run (`*`): the run id
/// is not a secret, the certificate is.
pub(crate) fn access_control(agents: &[String]) -> serde_json::Value {
    use serde_json::json;
    let mut rules = vec![
        json!({
            "id": "members-listen",
            "permission": "allow",
            "flows": ["ingress", "egress"],
            "messages": ["declare_subscriber", "declare_liveliness_subscriber", "query", "liveliness_query"],
            "key_exprs": ["missionc/**"],
        }),
        json!({
            "id": "to-members",
            "permission": "allow",
            "flows": ["egress"],
            "messages": ["put", "delete", "reply", "declare_queryable", "liveliness_token"],
            "key_exprs": ["missionc/**"],
        }),
    ];
    let mut subjects = Vec::new();
    let mut policies = Vec::new();
    let mut members = Vec::new();
    for (i, name) in agents.iter().enumerate() {
        rules.push(json!({
            "id": format!("agent-{i}"),
            "permission": "allow",
            "flows": ["ingress"],
            "messages": ["put", "liveliness_token", "declare_queryable", "reply"],
            "key_exprs": [
                crate::peers::agent_key("*", name),
                crate::presence::token_key("*", name, "*"),
                crate::peers::clock_key("*", name),
            ],
        }));
        rules.push(json!({
            "id": format!("human-{i}"),
            "permission": "allow",
            "flows": ["ingress"],
            "messages": ["put"],
            "key_exprs": [crate::human::human_key("*", name)],
        }));
        subjects.push(json!({ "id": format!("agent-{i}"), "cert_common_names": [name] }));
        subjects
            .push(json!({ "id": format!("human-{i}"), "cert_common_names": [human_name(name)] }));
        policies
            .push(json!({ "rules": [format!("agent-{i}")], "subjects": [format!("agent-{i}")] }));
        policies
            .push(json!({ "rules": [format!("human-{i}")], "subjects": [format!("human-{i}")] }));
        members.push(format!("agent-{i}"));
        members.push(format!("human-{i}"));
    }
    policies.push(json!({ "rules": ["members-listen", "to-members"], "subjects": members }));
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_may_publish_its_own_keys_only() {
        let acl = access_control(&["a".to_string(), "b".to_string()]);
        let rules = acl["rules"].as_array().unwrap();
        let keys_of = |id: &str| -> Vec<String> {
            let rule = rules.iter().find(|r| r["id"] == id).unwrap();
            rule["key_exprs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_str().unwrap().to_string())
                .collect()
        };
        assert_eq!(
            keys_of("agent-1"),
            [
                "missionc/*/agent/b",
                "missionc/*/alive/b/*",
                "missionc/*/clock/b"
            ]
        );
        assert_eq!(keys_of("human-0"), ["missionc/*/human/a"]);
        // The policy of `b`'s certificate holds `b`'s rule and no other's.
        let policies = acl["policies"].as_array().unwrap();
        let of_b: Vec<&serde_json::Value> = policies
            .iter()
            .filter(|p| {
                p["subjects"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|s| s == "agent-1")
            })
            .collect();
        assert_eq!(of_b.len(), 2);
        assert!(of_b.iter().all(|p| p["rules"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r != "agent-0" && r != "human-1")));
        assert_eq!(acl["default_permission"], "deny");
    }

    #[test]
    fn zenoh_reads_the_configuration() {
        let tls = Tls {
            ca: b"-----BEGIN CERTIFICATE-----\n".to_vec(),
            certificate: Vec::new(),
            key: Vec::new(),
            agents: vec!["a".to_string(), "b".to_string()],
        };
        let mut config = zenoh::Config::default();
        apply(&mut config, &tls).unwrap();
    }
}
