//! A rosbag2 of the ROS 2 topics (`simulate --rosbag OUT`): the directory
//! ROS 2's `ros2 bag` writes, with its storage as one MCAP file
//! (`<OUT>_0.mcap`: magic, a header, a schema and a channel per topic,
//! the messages in time order, the end of data and a footer, unchunked
//! and without a summary, which readers rebuild by a scan) and its
//! `metadata.yaml` (rosbag2's version 9). No IO: the bytes, for the caller
//! to write.

use super::graph::RosType;

/// One topic of the bag.
pub struct Topic {
    /// Its absolute name (`/ag0/pose`).
    pub name: String,
    /// Its type.
    pub ty: RosType,
}

/// One message: its topic (an index into the topics), its time in
/// nanoseconds and its CDR bytes.
pub struct Message {
    /// Index into the bag's topics.
    pub topic: usize,
    /// Nanoseconds.
    pub t_ns: u64,
    /// The CDR message.
    pub data: Vec<u8>,
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A message definition (`ros2msg`, dependencies after `MSG:` lines) of
/// the types the agents publish.
fn definition(ty: &RosType) -> String {
    const RULE: &str =
        "================================================================================\n";
    let time = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
    let header = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
    let pose = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n";
    let point = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
    let quaternion =
        "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
    let stamped = "MSG: geometry_msgs/PoseStamped\nstd_msgs/Header header\nPose pose\n";
    let join = |top: &str, deps: &[&str]| {
        let mut s = top.to_string();
        for d in deps {
            s.push_str(RULE);
            s.push_str(d);
        }
        s
    };
    match ty.name {
        "geometry_msgs/msg/PoseStamped" => join(
            "std_msgs/Header header\nPose pose\n",
            &[header, time, pose, point, quaternion],
        ),
        "nav_msgs/msg/Path" => join(
            "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
            &[header, time, stamped, pose, point, quaternion],
        ),
        "std_msgs/msg/String" => "string data\n".to_string(),
        _ => String::new(),
    }
}

fn string(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn record(out: &mut Vec<u8>, op: u8, body: &[u8]) {
    out.push(op);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
}

/// ROS 2's default QoS as rosbag2 writes a publisher's offered profile.
const QOS: &str = "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n";

/// The MCAP file of `topics` and `messages` (in the order given: the
/// caller gives them in time order).
pub fn mcap(topics: &[Topic], messages: &[Message]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    let mut body = Vec::new();
    string(&mut body, "ros2");
    string(&mut body, "missionc");
    record(&mut out, 0x01, &body);
    for (i, t) in topics.iter().enumerate() {
        let id = i as u16 + 1;
        let mut body = id.to_le_bytes().to_vec();
        string(&mut body, t.ty.name);
        string(&mut body, "ros2msg");
        let def = definition(&t.ty);
        string(&mut body, &def);
        record(&mut out, 0x03, &body);
        let mut body = id.to_le_bytes().to_vec();
        body.extend_from_slice(&id.to_le_bytes());
        string(&mut body, &t.name);
        string(&mut body, "cdr");
        let mut map = Vec::new();
        string(&mut map, "offered_qos_profiles");
        string(&mut map, QOS);
        body.extend_from_slice(&(map.len() as u32).to_le_bytes());
        body.extend_from_slice(&map);
        record(&mut out, 0x04, &body);
    }
    let mut sequence = vec![0u32; topics.len()];
    for m in messages {
        let id = m.topic as u16 + 1;
        let seq = sequence.get_mut(m.topic).map_or(0, |s| {
            *s += 1;
            *s
        });
        let mut body = id.to_le_bytes().to_vec();
        body.extend_from_slice(&seq.to_le_bytes());
        body.extend_from_slice(&m.t_ns.to_le_bytes());
        body.extend_from_slice(&m.t_ns.to_le_bytes());
        body.extend_from_slice(&m.data);
        record(&mut out, 0x05, &body);
    }
    // The end of data (no checksum: 0), then a footer with no summary.
    record(&mut out, 0x0F, &0u32.to_le_bytes());
    let mut footer = Vec::new();
    footer.extend_from_slice(&0u64.to_le_bytes());
    footer.extend_from_slice(&0u64.to_le_bytes());
    footer.extend_from_slice(&0u32.to_le_bytes());
    record(&mut out, 0x02, &footer);
    out.extend_from_slice(MAGIC);
    out
}

/// The bag's `metadata.yaml`, its storage file named `file`.
pub fn metadata(file: &str, topics: &[Topic], messages: &[Message]) -> String {
    let start = messages.iter().map(|m| m.t_ns).min().unwrap_or(0);
    let end = messages.iter().map(|m| m.t_ns).max().unwrap_or(0);
    let mut s =
        String::from("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n");
    s.push_str(&format!("  duration:\n    nanoseconds: {}\n", end - start));
    s.push_str(&format!(
        "  starting_time:\n    nanoseconds_since_epoch: {start}\n"
    ));
    s.push_str(&format!("  message_count: {}\n", messages.len()));
    s.push_str("  topics_with_message_count:\n");
    // Each topic's count, in one pass over the messages.
    let mut counts = vec![0usize; topics.len()];
    for m in messages {
        if let Some(c) = counts.get_mut(m.topic) {
            *c += 1;
        }
    }
    for (t, count) in topics.iter().zip(counts) {
        s.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: cdr\n        offered_qos_profiles: \"{}\"\n        type_description_hash: {}\n      message_count: {count}\n",
            t.name,
            t.ty.name,
            // The channel's profile, as one double-quoted YAML string
            // (readers match a topic's profile here with its channel's).
            QOS.replace('\n', "\\n"),
            t.ty.hash
        ));
    }
    s.push_str("  compression_format: \"\"\n  compression_mode: \"\"\n");
    s.push_str(&format!("  relative_file_paths:\n    - {file}\n"));
    s.push_str(&format!(
        "  files:\n    - path: {file}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {}\n      message_count: {}\n",
        end - start,
        messages.len()
    ));
    s.push_str("  custom_data: ~\n  ros_distro: jazzy\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::graph::STRING;

    #[test]
    fn an_mcap_file_is_framed_by_its_magic_and_records() {
        let topics = [Topic {
            name: "/a/events".to_string(),
            ty: STRING,
        }];
        let messages = [Message {
            topic: 0,
            t_ns: 5,
            data: crate::ros::cdr::string("hi"),
        }];
        let b = mcap(&topics, &messages);
        assert!(b.starts_with(MAGIC) && b.ends_with(MAGIC));
        // Walk the records: each op, length, body, up to the footer.
        let mut at = MAGIC.len();
        let mut ops = Vec::new();
        while at < b.len() - MAGIC.len() {
            ops.push(b[at]);
            let mut len = [0u8; 8];
            len.copy_from_slice(&b[at + 1..at + 9]);
            at += 9 + u64::from_le_bytes(len) as usize;
        }
        assert_eq!(at, b.len() - MAGIC.len());
        assert_eq!(ops, [0x01, 0x03, 0x04, 0x05, 0x0F, 0x02]);
        let yaml = metadata("x_0.mcap", &topics, &messages);
        assert!(yaml.contains("message_count: 1"));
    }
}
