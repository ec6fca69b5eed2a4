"""`missionc agent --ros2` as a ROS 2 system on rmw_zenoh sees it, read by
clients no one here wrote: the `eclipse-zenoh` package subscribes to the
agent's topics and asks for its liveliness tokens, and the `rosbags`
package decodes the CDR and computes each type's hash (RIHS01), which the
keys must carry. MISSIONC_BIN names the binary (.ci/run sets it and
installs both packages)."""

import json
import os
import socket
import subprocess
import time

import pytest

zenoh = pytest.importorskip("zenoh")
typesys = pytest.importorskip("rosbags.typesys")

BIN = os.environ.get("MISSIONC_BIN")
TS = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)

MISSION = """mission alone;
region c0 = box [0, 0] .. [1, 1];
region c1 = box [1, 0] .. [2, 1];
region c2 = box [2, 0] .. [3, 1];
label goal = c2;
adjacency auto;
dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 2; gain = 1; }
agent ag0 { dynamics d; start c0; soft: F goal; }
simulation { dt = 0.01; horizon = 4; }
"""


def key(topic, typename):
    """rmw_zenoh's key of a topic in domain 0, with the type's hash as
    rosbags computes it."""
    package, _, short = typename.rpartition("/")
    dds = package.replace("/", "::") + "::dds_::" + short + "_"
    return f"0/{topic.strip('/')}/{dds}/{TS.hash_rihs01(typename)}"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_agent(tmp_path, extra, during):
    """Runs ag0 on the wall clock with `--ros2` and `extra`, a zenoh
    session of ours connected to it; `during(session)` runs meanwhile.
    Gives the agent's trace and what `during` gave."""
    if not BIN:
        pytest.skip("MISSIONC_BIN is not set")
    mission = tmp_path / "alone.mission"
    mission.write_text(MISSION)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    agent = subprocess.Popen(
        [BIN, "agent", str(mission), "--agent", "ag0", "--listen", endpoint,
         "--ros2", "--clock", "wall", "--format", "json", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    conf = zenoh.Config.from_json5(
        '{mode: "peer", scouting: {multicast: {enabled: false}}, '
        f'connect: {{endpoints: ["{endpoint}"]}}}}')
    with zenoh.open(conf) as session:
        got = during(session)
        out, err = agent.communicate(timeout=60)
    assert agent.returncode == 0, err
    return json.loads(out), got, err


def test_the_agent_is_a_ros2_node_with_its_pose_plan_and_events(tmp_path):
    samples = []

    def during(session):
        session.declare_subscriber(
            "0/ag0/**", lambda s: samples.append(
                (str(s.key_expr), bytes(s.payload.to_bytes()),
                 bytes(s.attachment.to_bytes()) if s.attachment else b"")))
        time.sleep(1.5)
        return [str(r.ok.key_expr) for r in session.liveliness().get("@ros2_lv/0/**") if r.ok]

    trace, tokens, err = run_agent(tmp_path, [], during)
    # Its graph, as rmw_zenoh's graph cache reads it.
    assert any(t.endswith("/NN/%/%/missionc_ag0") for t in tokens), tokens
    for topic, typename in [("/ag0/pose", "geometry_msgs/msg/PoseStamped"),
                            ("/ag0/plan", "nav_msgs/msg/Path"),
                            ("/ag0/events", "std_msgs/msg/String")]:
        part = "/MP/%/%/missionc_ag0/" + topic.replace("/", "%") + "/" + key(topic, typename).split("/", 3)[3]
        assert any(part in t for t in tokens), (part, tokens)
    by_key = {}
    for k, payload, attachment in samples:
        by_key.setdefault(k, []).append((payload, attachment))
    poses = by_key.get(key("/ag0/pose", "geometry_msgs/msg/PoseStamped"), [])
    plans = by_key.get(key("/ag0/plan", "nav_msgs/msg/Path"), [])
    events = by_key.get(key("/ag0/events", "std_msgs/msg/String"), [])
    assert len(poses) > 100, sorted(by_key)
    # The poses are the agent's steps: each within one step's travel
    # (u_max · dt = 0.02) of the trace's samples (which keep fewer steps),
    # and the trace's samples, after the first pose heard, among them.
    xs = [(s["x"][0], s["x"][1]) for s in trace["agents"][0]["samples"]]
    heard = []
    for payload, attachment in poses:
        p = TS.deserialize_cdr(payload, "geometry_msgs/msg/PoseStamped").pose.position
        heard.append((p.x, p.y))
        assert min(abs(p.x - x) + abs(p.y - y) for x, y in xs) <= 0.02 + 1e-9, (p, xs[:3])
        assert len(attachment) == 32
    first = min(range(len(xs)), key=lambda i: abs(xs[i][0] - heard[0][0]) + abs(xs[i][1] - heard[0][1]))
    missing = [x for x in xs[first + 1:]
               if min(abs(x[0] - h[0]) + abs(x[1] - h[1]) for h in heard) > 1e-9]
    assert not missing, (len(missing), missing[:3])
    sequence = [int.from_bytes(a[:8], "little", signed=True) for _, a in poses]
    assert sequence == sorted(sequence) and len(set(sequence)) == len(sequence)
    # The plan ends in the goal (c2 = [2, 3] × [0, 1]).
    path = TS.deserialize_cdr(plans[0][0], "nav_msgs/msg/Path")
    end = path.poses[-1].pose.position
    assert 2 <= end.x <= 3 and 0 <= end.y <= 1, path
    texts = [TS.deserialize_cdr(p, "std_msgs/msg/String").data for p, _ in events]
    assert any("entered c2" in t for t in texts), texts
    assert any("task done" in t for t in texts), texts
    assert trace["agents"][0]["done"], err


@pytest.mark.parametrize("topic", ["cmd_vel", "joy"])
def test_a_twist_or_a_joy_steers_the_agent(tmp_path, topic):
    def during(session):
        if topic == "cmd_vel":
            typename = "geometry_msgs/msg/Twist"
            Twist, Vector3 = TS.types[typename], TS.types["geometry_msgs/msg/Vector3"]
            msg = Twist(linear=Vector3(x=0.0, y=0.3, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.0))
        else:
            typename = "sensor_msgs/msg/Joy"
            import numpy as np
            Joy, Header, Time = (TS.types[t] for t in [typename, "std_msgs/msg/Header", "builtin_interfaces/msg/Time"])
            msg = Joy(header=Header(stamp=Time(sec=0, nanosec=0), frame_id="joy"),
                      axes=np.array([0.0, 0.3], dtype=np.float32), buttons=np.array([], dtype=np.int32))
        payload = bytes(TS.serialize_cdr(msg, typename))
        publisher = session.declare_publisher(key(f"/ag0/{topic}", typename))
        deadline = time.time() + 3.0
        while time.time() < deadline:
            publisher.put(payload)
            time.sleep(0.05)
        return None

    trace, _, err = run_agent(tmp_path, ["--human-topic"], during)
    pushed = [s for s in trace["agents"][0]["samples"] if s["u_h"][1] > 0.29]
    assert len(pushed) > 10, err
    assert all(abs(s["u_h"][1] - 0.3) < 1e-6 for s in pushed)


def test_simulate_writes_a_rosbag_that_rosbags_reads(tmp_path):
    if not BIN:
        pytest.skip("MISSIONC_BIN is not set")
    from rosbags.rosbag2 import Reader
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    case = os.path.join(root, "examples", "case_study.mission")
    bag, out = tmp_path / "run", tmp_path / "trace.json"
    p = subprocess.run([BIN, "simulate", case, "--rosbag", str(bag), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    trace = json.loads(out.read_text())
    with Reader(bag) as reader:
        by_topic = {}
        for conn, t, raw in reader.messages():
            assert conn.digest == TS.hash_rihs01(conn.msgtype), conn
            by_topic.setdefault(conn.topic, []).append((t, TS.deserialize_cdr(raw, conn.msgtype)))
        # Each definition in the bag is one rosbags can read.
        for conn in reader.connections:
            assert conn.msgtype in typesys.get_types_from_msg(conn.msgdef.data, conn.msgtype)
    for agent in trace["agents"]:
        name = agent["agent"]
        poses = by_topic[f"/{name}/pose"]
        assert [(round(t / 1e9, 9), m.pose.position.x, m.pose.position.y) for t, m in poses] == \
            [(round(s["t"], 9), s["x"][0], s["x"][1]) for s in agent["samples"]]
        texts = [m.data for _, m in by_topic[f"/{name}/events"]]
        assert len(texts) == len(agent["events"]), texts
        assert texts[-1].startswith(f"{name} task done"), texts
        # The initial plan at t = 0: the centres of two regions or more,
        # each one different from the one before.
        (t0, plan), = by_topic[f"/{name}/plan"]
        points = [(q.pose.position.x, q.pose.position.y) for q in plan.poses]
        assert t0 == 0 and len(points) >= 2, points
        assert all(a != b for a, b in zip(points, points[1:])), points
