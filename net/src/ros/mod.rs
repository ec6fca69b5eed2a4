//! ROS 2 can see the agents (`--ros2`, docs/DISTRIBUTED.md "ROS 2"): on
//! the agent's own zenoh session, with `rmw_zenoh`'s keys, tokens and
//! attachments ([`graph`]) and CDR payloads ([`cdr`]), agent `X` is the
//! node `missionc_X` publishing `/X/pose` (`geometry_msgs/msg/PoseStamped`,
//! every step), `/X/plan` (`nav_msgs/msg/Path`, the centres of its plan's
//! regions, when the plan changes) and `/X/events` (`std_msgs/msg/String`:
//! a region entered, a new plan, the task done), and, with the human topic
//! on, subscribing to `/X/cmd_vel` (`geometry_msgs/msg/Twist`, its linear
//! velocity) and `/X/joy` (`sensor_msgs/msg/Joy`, its axes) as human input.

pub mod bag;
pub mod cdr;
pub mod graph;

use graph::{Kind, RosType};
use missionc_compiler::model::RegionId;
use missionc_runtime::sim::Snapshot;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::Wait;

/// What the ROS 2 side needs of the mission.
#[derive(Clone, Debug, Default)]
pub struct RosOptions {
    /// The ROS 2 domain (`ROS_DOMAIN_ID`).
    pub domain: u32,
    /// Each region's name and centre, by region id.
    pub regions: Vec<(String, (f64, f64))>,
    /// The run's time step, seconds.
    pub dt: f64,
}

/// A point of the workspace as ROS 2 sees it: the first two components
/// of `v` (0 for a component it does not have).
pub fn xy(v: &[f64]) -> (f64, f64) {
    let at = |i: usize| v.get(i).copied().unwrap_or(0.0);
    (at(0), at(1))
}

/// What [`Ros2::step`] last published of the agent.
struct Last {
    region: RegionId,
    plan: Vec<RegionId>,
    done: bool,
}

/// One published topic: its publisher, its id and its next sequence
/// number.
struct Out {
    publisher: Publisher<'static>,
    gid: [u8; 16],
    sequence: i64,
}

impl Out {
    fn put(&mut self, bytes: Vec<u8>) {
        self.sequence += 1;
        let att = graph::attachment(self.sequence, now_ns(), self.gid);
        let _ = self.publisher.put(bytes).attachment(att).wait();
    }
}

/// The agent as a ROS 2 node.
pub(crate) struct Ros2 {
    options: RosOptions,
    node: String,
    agent: String,
    zid: String,
    pose: Out,
    plan: Out,
    events: Out,
    inputs: Vec<(Subscriber<FifoChannelHandler<Sample>>, bool)>,
    tokens: Vec<LivelinessToken>,
    last: Option<Last>,
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos().min(i64::MAX as u128) as i64)
}

fn token(session: &zenoh::Session, key: String) -> Result<LivelinessToken, String> {
    session
        .liveliness()
        .declare_token(key)
        .wait()
        .map_err(|e| format!("cannot declare a ROS 2 token: {e}"))
}

impl Ros2 {
    /// Agent `agent`'s node on `session`: its token and its publishers'.
    pub(crate) fn declare(
        session: &zenoh::Session,
        agent: &str,
        options: RosOptions,
    ) -> Result<Ros2, String> {
        let (domain, node, zid) = (
            options.domain,
            format!("missionc_{agent}"),
            session.zid().to_string(),
        );
        let mut tokens = vec![token(session, graph::node_token(domain, &zid, &node))?];
        let mut out = |id: u32, topic: &str, ty: &RosType| -> Result<Out, String> {
            let t = graph::entity_token(domain, &zid, id, Kind::Publisher, &node, topic, ty);
            let publisher = session
                .declare_publisher(graph::topic_key(domain, topic, ty))
                .wait()
                .map_err(|e| format!("cannot publish {topic}: {e}"))?;
            let gid = graph::gid(&t);
            tokens.push(token(session, t)?);
            Ok(Out {
                publisher,
                gid,
                sequence: 0,
            })
        };
        let pose = out(1, &format!("/{agent}/pose"), &graph::POSE_STAMPED)?;
        let plan = out(2, &format!("/{agent}/plan"), &graph::PATH)?;
        let events = out(3, &format!("/{agent}/events"), &graph::STRING)?;
        Ok(Ros2 {
            options,
            node,
            agent: agent.to_string(),
            zid,
            pose,
            plan,
            events,
            inputs: Vec::new(),
            tokens,
            last: None,
        })
    }

    /// Subscribes to the human input topics (`/X/cmd_vel`, `/X/joy`).
    pub(crate) fn listen(&mut self, session: &zenoh::Session) -> Result<(), String> {
        let domain = self.options.domain;
        for (id, topic, ty, twist) in [
            (4, "cmd_vel", graph::TWIST, true),
            (5, "joy", graph::JOY, false),
        ] {
            let topic = format!("/{}/{topic}", self.agent);
            let sub = session
                .declare_subscriber(graph::topic_key(domain, &topic, &ty))
                .with(zenoh::handlers::FifoChannel::new(64))
                .wait()
                .map_err(|e| format!("cannot subscribe to {topic}: {e}"))?;
            let t = graph::entity_token(
                domain,
                &self.zid,
                id,
                Kind::Subscription,
                &self.node,
                &topic,
                &ty,
            );
            self.tokens.push(token(session, t)?);
            self.inputs.push((sub, twist));
        }
        Ok(())
    }

    /// The latest human input from the ROS 2 topics since the last call,
    /// as `inputs` components (a Twist's linear x, y, z; a Joy's first
    /// axes; missing components 0), or why the last one was refused.
    pub(crate) fn input(&mut self, inputs: usize) -> (Option<Vec<f64>>, Option<String>) {
        let (mut last, mut refused) = (None, None);
        for (sub, twist) in &self.inputs {
            while let Ok(Some(s)) = sub.try_recv() {
                let bytes = s.payload().to_bytes();
                let read = if *twist {
                    cdr::twist_linear(&bytes).map(|v| v.to_vec())
                } else {
                    cdr::joy_axes(&bytes).map(|v| v.iter().map(|&a| f64::from(a)).collect())
                };
                match read {
                    Ok(v) if v.iter().all(|x| x.is_finite()) => {
                        let mut u = vec![0.0; inputs];
                        for (slot, x) in u.iter_mut().zip(v) {
                            *slot = x;
                        }
                        last = Some(u);
                    }
                    Ok(_) => refused = Some("a ROS 2 input that is not finite".to_string()),
                    Err(e) => refused = Some(format!("a ROS 2 input that does not decode: {e}")),
                }
            }
        }
        (last, refused)
    }

    /// The agent's step `k`: its pose; its plan when it changed; its
    /// events.
    pub(crate) fn step(&mut self, k: usize, s: &Snapshot) {
        let stamp = now_ns() as f64 / 1e9;
        let t = k as f64 * self.options.dt;
        self.pose.put(cdr::pose_stamped(stamp, "map", xy(s.x())));
        let (region, plan, done) = (s.region(), s.plan(), s.is_done());
        let regions = &self.options.regions;
        let name = |r: RegionId| {
            regions
                .get(r.0 as usize)
                .map_or_else(|| format!("#{}", r.0), |(n, _)| n.clone())
        };
        let last = self.last.take();
        let mut events = Vec::new();
        if last.as_ref().map(|l| l.region) != Some(region) {
            events.push(format!(
                "{} entered {} at t = {t:.3}",
                self.agent,
                name(region)
            ));
        }
        if last.as_ref().map(|l| l.plan.as_slice()) != Some(plan) {
            let points: Vec<(f64, f64)> = plan
                .iter()
                .filter_map(|r| regions.get(r.0 as usize).map(|(_, c)| *c))
                .collect();
            self.plan.put(cdr::path(stamp, "map", &points));
            let names: Vec<String> = plan.iter().map(|&r| name(r)).collect();
            events.push(format!(
                "{} plans {} at t = {t:.3}",
                self.agent,
                names.join(" ")
            ));
        }
        if done && !last.as_ref().is_some_and(|l| l.done) {
            events.push(format!("{} task done at t = {t:.3}", self.agent));
        }
        for e in events {
            self.events.put(cdr::string(&e));
        }
        // The plan is copied only when it changed.
        let plan = match last {
            Some(l) if l.plan == plan => l.plan,
            _ => plan.to_vec(),
        };
        self.last = Some(Last { region, plan, done });
    }
}
