//! How a ROS 2 system on `rmw_zenoh` finds a topic (its sources:
//! `liveliness_utils.cpp`, `attachment_helpers.cpp`): a topic's data goes
//! on the key `<domain>/<topic, without its outer slashes>/<DDS type
//! name>/<type hash>`; every node, publisher and subscription declares a
//! liveliness token `@ros2_lv/<domain>/<session id>/<node id>/<entity
//! id>/<NN|MP|MS>/<enclave>/<namespace>/<node>[/<topic>/<type>/<hash>/<qos>]`
//! (each `/` inside a name written `%`); each sample carries an
//! attachment of its sequence number, its source time (ns) and its
//! publisher's 16-byte id. No IO.

/// A ROS 2 message type: its name, and the hash (RIHS01, REP 2011) of its
/// type description, as ROS 2 Jazzy's own interfaces have it
/// (`python/tests/test_ros2.py` checks each against the `rosbags`
/// package's computation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RosType {
    /// `package/msg/Type`.
    pub name: &'static str,
    /// `RIHS01_` and 64 hex digits.
    pub hash: &'static str,
}

/// `geometry_msgs/msg/PoseStamped`: an agent's position.
pub const POSE_STAMPED: RosType = RosType {
    name: "geometry_msgs/msg/PoseStamped",
    hash: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
};

/// `nav_msgs/msg/Path`: an agent's plan.
pub const PATH: RosType = RosType {
    name: "nav_msgs/msg/Path",
    hash: "RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b",
};

/// `std_msgs/msg/String`: an agent's events.
pub const STRING: RosType = RosType {
    name: "std_msgs/msg/String",
    hash: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
};

/// `geometry_msgs/msg/Twist`: a human input (its linear velocity).
pub const TWIST: RosType = RosType {
    name: "geometry_msgs/msg/Twist",
    hash: "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
};

/// `sensor_msgs/msg/Joy`: a human input (its axes).
pub const JOY: RosType = RosType {
    name: "sensor_msgs/msg/Joy",
    hash: "RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5",
};

impl RosType {
    /// The DDS name rmw_zenoh keys use: `geometry_msgs::msg::dds_::PoseStamped_`.
    pub fn dds(&self) -> String {
        match self.name.rsplit_once('/') {
            Some((package, short)) => format!("{}::dds_::{short}_", package.replace('/', "::")),
            None => self.name.to_string(),
        }
    }
}

/// A name in a liveliness token: `/` written `%`, and an empty name `%`.
fn mangle(name: &str) -> String {
    if name.is_empty() {
        "%".to_string()
    } else {
        name.replace('/', "%")
    }
}

/// The key of `topic`'s data (an absolute ROS name such as `/ag0/pose`).
pub fn topic_key(domain: u32, topic: &str, ty: &RosType) -> String {
    format!(
        "{domain}/{}/{}/{}",
        topic.trim_matches('/'),
        ty.dds(),
        ty.hash
    )
}

/// The QoS part of a token for ROS 2's default profile (reliable,
/// volatile, keep last 10, no deadline, lifespan or lease): every field
/// left empty, as rmw_zenoh writes a default one.
const DEFAULT_QOS: &str = "::,:,:,:,,";

/// A node's token (`NN`), in the root namespace.
pub fn node_token(domain: u32, zid: &str, node: &str) -> String {
    format!("@ros2_lv/{domain}/{zid}/0/0/NN/%/%/{}", mangle(node))
}

/// Whether an entity publishes (`MP`) or subscribes (`MS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A publisher.
    Publisher,
    /// A subscription.
    Subscription,
}

/// A publisher's or subscription's token: entity `id` of node `node`.
pub fn entity_token(
    domain: u32,
    zid: &str,
    id: u32,
    kind: Kind,
    node: &str,
    topic: &str,
    ty: &RosType,
) -> String {
    let kind = match kind {
        Kind::Publisher => "MP",
        Kind::Subscription => "MS",
    };
    format!(
        "@ros2_lv/{domain}/{zid}/0/{id}/{kind}/%/%/{}/{}/{}/{}/{DEFAULT_QOS}",
        mangle(node),
        mangle(topic),
        ty.dds(),
        ty.hash
    )
}

/// A sample's attachment: its sequence number, its source time in
/// nanoseconds since the epoch and its publisher's id (zenoh-ext's
/// serialisation: two little-endian 64-bit integers, then the 16 bytes).
pub fn attachment(sequence: i64, stamp_ns: i64, gid: [u8; 16]) -> Vec<u8> {
    let mut out = Vec::with_capacity(32);
    out.extend_from_slice(&sequence.to_le_bytes());
    out.extend_from_slice(&stamp_ns.to_le_bytes());
    out.extend_from_slice(&gid);
    out
}

/// A publisher's 16-byte id, from its token (two FNV-1a 64-bit hashes,
/// the second salted): the same token, the same id.
pub fn gid(token: &str) -> [u8; 16] {
    let fnv = |salt: u8| {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in std::iter::once(salt).chain(token.bytes()) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h
    };
    let mut out = [0u8; 16];
    out[..8].copy_from_slice(&fnv(0).to_le_bytes());
    out[8..].copy_from_slice(&fnv(1).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_tokens_are_rmw_zenohs() {
        assert_eq!(POSE_STAMPED.dds(), "geometry_msgs::msg::dds_::PoseStamped_");
        // rmw_zenoh's own example (docs/design.md): the chatter topic.
        assert_eq!(
            topic_key(0, "/chatter", &STRING),
            "0/chatter/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            entity_token(2, "abc", 3, Kind::Publisher, "missionc_ag0", "/ag0/pose", &POSE_STAMPED),
            format!("@ros2_lv/2/abc/0/3/MP/%/%/missionc_ag0/%ag0%pose/geometry_msgs::msg::dds_::PoseStamped_/{}/::,:,:,:,,", POSE_STAMPED.hash)
        );
        assert_eq!(node_token(0, "abc", "n"), "@ros2_lv/0/abc/0/0/NN/%/%/n");
        let a = attachment(7, -1, gid("x"));
        assert_eq!(a.len(), 32);
        assert_eq!(&a[..8], &7i64.to_le_bytes());
        assert_ne!(gid("x"), gid("y"));
    }
}
