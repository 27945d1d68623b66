//! What each node of the graph may do on DDS, as permissions documents
//! (DDS Security 9.4.1.3) and the governance document (9.4.1.2), written the
//! way SROS2 writes them (`rt/` topics, `rq/...Request` and `rr/...Reply`
//! service topics, one grant per enclave, `default` DENY).

use kilobot_msgs::topics::{self, RobotTopic, Topic};
use std::fmt;

/// One thing a participant does on DDS: publish or subscribe a DDS topic
/// name (such as `rt/kilobot_3/motor_cmd`; a permissions document may
/// hold a pattern such as `rt/kilobot_*/light` instead).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Access {
    Publish(String),
    Subscribe(String),
}

impl fmt::Display for Access {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Access::Publish(t) => write!(f, "publish {t}"),
            Access::Subscribe(t) => write!(f, "subscribe {t}"),
        }
    }
}

/// Which robots a controller enclave drives: all, or a list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Robots {
    /// Every robot (`kilobot_*` in the permissions).
    All,
    /// These robots only.
    Only(Vec<usize>),
}

/// A node of the graph, for its permissions: what it publishes and
/// subscribes, services included.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Role {
    /// `kilobot_sim_node`: publishes every robot's readings, reads every
    /// robot's commands, serves evaluate and reset.
    Sim,
    /// `kilobot_controller_node` for these robots: reads their readings,
    /// publishes their commands only, serves their `set_lut`.
    Controllers(Robots),
    /// `ga_node`: calls evaluate, reset and every robot's `set_lut`,
    /// publishes the GA's statistics.
    Ga,
    /// The live recorder of `kilobots evolve --transport ros2`: reads every topic.
    Recorder,
    /// `kilobots replay --publish`: publishes every topic (a bag's).
    Replay,
    /// Everything (SROS2's default policy, `/*` for topics and services):
    /// e.g. for a tool or a hand-made node.
    All,
}

/// The default enclave of each node of the graph (its role follows from the name).
pub const SIM_ENCLAVE: &str = "/kilobots/sim";
pub const CONTROLLERS_ENCLAVE: &str = "/kilobots/controllers";
pub const GA_ENCLAVE: &str = "/kilobots/ga";
pub const RECORDER_ENCLAVE: &str = "/kilobots/recorder";
pub const REPLAY_ENCLAVE: &str = "/kilobots/replay";

impl Role {
    /// The role an enclave name implies: `.../sim`, `.../controllers`
    /// (all robots), `.../ga`, `.../recorder`, `.../replay`; `None` for other names.
    pub fn from_enclave(name: &str) -> Option<Role> {
        match name.rsplit('/').next()? {
            "sim" => Some(Role::Sim),
            "controllers" => Some(Role::Controllers(Robots::All)),
            "ga" => Some(Role::Ga),
            "recorder" => Some(Role::Recorder),
            "replay" => Some(Role::Replay),
            _ => None,
        }
    }

    /// What this role does, for a simulator namespace `ns` (a ROS prefix
    /// such as `/sim_3`, empty for bare names, or `/*` for any) and the
    /// graph's `robots` (a controller role drives its own). A permissions
    /// document written for a role grants these for all robots, for both
    /// the bare names and any namespace ([`Role::grants`]).
    pub fn accesses(&self, ns: &str, robots: &Robots) -> Vec<Access> {
        let mut a = Vec::new();
        let robot = |i: &str, t: RobotTopic| format!("{ns}{}/{}", robot_ns(i), t.base_name());
        let shared = |t: Topic| format!("{ns}{}", t.name());
        let pub_ = |a: &mut Vec<Access>, ros: String| a.push(Access::Publish(format!("rt{ros}")));
        let sub = |a: &mut Vec<Access>, ros: String| a.push(Access::Subscribe(format!("rt{ros}")));
        let robots_of = |r: &Robots| match r {
            Robots::All => vec!["*".to_string()],
            Robots::Only(v) => v.iter().map(|i| i.to_string()).collect(),
        };
        // Every node: ROS 2's graph topic, logging and parameter events.
        a.push(Access::Publish("ros_discovery_info".into()));
        a.push(Access::Subscribe("ros_discovery_info".into()));
        pub_(&mut a, "/rosout".into());
        pub_(&mut a, "/parameter_events".into());
        sub(&mut a, "/parameter_events".into());
        match self {
            Role::All => {
                a.clear();
                for p in ["rt/*", "rq/*", "rr/*", "ros_discovery_info"] {
                    a.push(Access::Publish(p.into()));
                    a.push(Access::Subscribe(p.into()));
                }
            }
            Role::Recorder => sub(&mut a, "/*".into()),
            Role::Replay => pub_(&mut a, "/*".into()),
            Role::Sim => {
                for i in robots_of(robots) {
                    pub_(&mut a, robot(&i, RobotTopic::Light));
                    pub_(&mut a, robot(&i, RobotTopic::Neighbours));
                    sub(&mut a, robot(&i, RobotTopic::MotorCmd));
                }
                // The graph-wide topics but the GA's, and the swarm readings and heartbeat.
                let own = Topic::SHARED.into_iter().filter(|t| !matches!(t, Topic::Generation | Topic::Population));
                for t in own.chain([Topic::SwarmReadings, Topic::Heartbeat]) {
                    pub_(&mut a, shared(t));
                }
                sub(&mut a, shared(Topic::SwarmCommands));
                pub_(&mut a, Topic::Workers.name());
                for s in [topics::EVALUATE, topics::RESET] {
                    a.extend(serve(&format!("{ns}{}/{s}", topics::SIMULATOR_NAMESPACE)));
                }
                a.extend(serve(&format!("{ns}{}/kilobot_sim/*", topics::SIMULATOR_NAMESPACE)));
                a.extend(serve(&format!("{ns}/kilobot_sim/*")));
            }
            Role::Controllers(own) => {
                for i in robots_of(own) {
                    sub(&mut a, robot(&i, RobotTopic::Light));
                    sub(&mut a, robot(&i, RobotTopic::Neighbours));
                    pub_(&mut a, robot(&i, RobotTopic::MotorCmd));
                    a.extend(serve(&format!("{ns}{}/{}", robot_ns(&i), topics::SET_LUT)));
                }
                sub(&mut a, shared(Topic::SwarmReadings));
                pub_(&mut a, shared(Topic::SwarmCommands));
                a.extend(serve(&format!("{ns}/kilobot_controllers*")));
            }
            Role::Ga => {
                for s in [topics::EVALUATE, topics::RESET] {
                    a.extend(call(&format!("{ns}{}/{s}", topics::SIMULATOR_NAMESPACE)));
                }
                for i in robots_of(robots) {
                    a.extend(call(&format!("{ns}{}/{}", robot_ns(&i), topics::SET_LUT)));
                }
                pub_(&mut a, Topic::Generation.name());
                pub_(&mut a, Topic::Population.name());
                sub(&mut a, Topic::Workers.name());
                sub(&mut a, shared(Topic::Heartbeat));
                sub(&mut a, shared(Topic::Diagnostics));
            }
        }
        a.sort();
        a.dedup();
        a
    }

    /// What a permissions document for this role grants: [`Role::accesses`]
    /// for the bare names and for any simulator namespace.
    pub fn grants(&self) -> Vec<Access> {
        let mut a = self.accesses("", &Robots::All);
        a.extend(self.accesses("/*", &Robots::All));
        a.sort();
        a.dedup();
        a
    }
}

fn robot_ns(i: &str) -> String {
    format!("/kilobot_{i}")
}

/// What the server of service `ros` (e.g. `/kilobots/evaluate`) does on DDS.
fn serve(ros: &str) -> [Access; 2] {
    [Access::Subscribe(format!("rq{ros}Request")), Access::Publish(format!("rr{ros}Reply"))]
}

/// What a client of service `ros` does on DDS.
fn call(ros: &str) -> [Access; 2] {
    [Access::Publish(format!("rq{ros}Request")), Access::Subscribe(format!("rr{ros}Reply"))]
}

/// The governance document SROS2 writes (`ros2 security create_keystore`):
/// unauthenticated participants refused, discovery and liveliness
/// encrypted, every message signed, every topic's data encrypted and its
/// reading and writing access-controlled.
pub fn governance_xml(domain: u16) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id>{domain}</id>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
    )
}

/// The permissions document of enclave `name` granting `grants` on
/// `domain` from `not_before` to `not_after` (unix seconds), everything
/// else denied.
pub fn permissions_xml(name: &str, domain: u16, grants: &[Access], not_before: i64, not_after: i64) -> String {
    let list = |f: fn(&Access) -> Option<&String>| {
        grants
            .iter()
            .filter_map(f)
            .map(|t| format!("            <topic>{}</topic>\n", xml_escape(t)))
            .collect::<String>()
    };
    let publish = list(|a| if let Access::Publish(t) = a { Some(t) } else { None });
    let subscribe = list(|a| if let Access::Subscribe(t) = a { Some(t) } else { None });
    format!(
        r#"<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>CN={name}</subject_name>
      <validity>
        <not_before>{}</not_before>
        <not_after>{}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id>{domain}</id>
        </domains>
        <publish>
          <topics>
{publish}          </topics>
        </publish>
        <subscribe>
          <topics>
{subscribe}          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        iso_time(not_before),
        iso_time(not_after)
    )
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// `YYYY-MM-DDTHH:MM:SS` (UTC) of unix seconds `t`, as SROS2 writes validity.
pub fn iso_time(t: i64) -> String {
    let (days, secs) = (t.div_euclid(86_400), t.rem_euclid(86_400));
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", secs / 3600, secs / 60 % 60, secs % 60)
}

/// Unix seconds of `YYYY-MM-DDTHH:MM:SS` (a trailing `Z` or fraction is ignored; UTC).
pub fn parse_iso_time(s: &str) -> Option<i64> {
    let s = s.trim();
    let num = |r: std::ops::Range<usize>| s.get(r)?.parse::<i64>().ok();
    let (y, m, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (hh, mm, ss) = (num(11..13)?, num(14..16)?, num(17..19)?);
    // days_from_civil.
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some(days * 86_400 + hh * 3600 + mm * 60 + ss)
}

/// One grant of a permissions document: its rules in order, then its default.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Permissions {
    rules: Vec<Rule>,
    default_allow: bool,
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Rule {
    allow: bool,
    domains: Vec<(u16, u16)>,
    publish: Vec<String>,
    subscribe: Vec<String>,
}

impl Permissions {
    /// The grant of `xml` for `subject` (e.g. `CN=/kilobots/sim`) valid at
    /// unix time `now`; the error says why there is none.
    pub fn parse(xml: &str, subject: &str, now: i64) -> Result<Permissions, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| format!("permissions XML does not parse: {e}"))?;
        let norm = |s: &str| s.chars().filter(|c| !c.is_whitespace()).collect::<String>();
        let child_text = |n: roxmltree::Node, tag: &str| {
            n.children().find(|c| c.has_tag_name(tag)).and_then(|c| c.text()).map(str::to_string)
        };
        let mut seen = Vec::new();
        for grant in doc.descendants().filter(|n| n.has_tag_name("grant")) {
            let Some(s) = child_text(grant, "subject_name") else { continue };
            seen.push(s.clone());
            if norm(&s) != norm(subject) {
                continue;
            }
            let validity = grant.children().find(|c| c.has_tag_name("validity"));
            let time = |tag| validity.and_then(|v| child_text(v, tag)).and_then(|t| parse_iso_time(&t));
            let (Some(from), Some(to)) = (time("not_before"), time("not_after")) else {
                return Err(format!("the grant for {subject} has no readable validity"));
            };
            if now < from || now > to {
                return Err(format!(
                    "the grant for {subject} is valid from {} to {} (UTC), not now",
                    iso_time(from),
                    iso_time(to)
                ));
            }
            let mut rules = Vec::new();
            for r in grant.children().filter(|c| c.has_tag_name("allow_rule") || c.has_tag_name("deny_rule")) {
                let mut domains = Vec::new();
                for d in r.children().filter(|c| c.has_tag_name("domains")).flat_map(|d| d.children()) {
                    let n = |n: Option<String>| n.and_then(|t| t.trim().parse::<u16>().ok());
                    if d.has_tag_name("id") {
                        if let Some(id) = n(d.text().map(str::to_string)) {
                            domains.push((id, id));
                        }
                    } else if d.has_tag_name("id_range") {
                        let lo = n(child_text(d, "min")).unwrap_or(0);
                        let hi = n(child_text(d, "max")).unwrap_or(u16::MAX);
                        domains.push((lo, hi));
                    }
                }
                let topics_of = |tag: &str| {
                    r.children()
                        .filter(|c| c.has_tag_name(tag))
                        .flat_map(|c| c.children().filter(|t| t.has_tag_name("topics")))
                        .flat_map(|t| t.children().filter(|t| t.has_tag_name("topic")))
                        .filter_map(|t| t.text().map(|s| s.trim().to_string()))
                        .collect::<Vec<_>>()
                };
                rules.push(Rule {
                    allow: r.has_tag_name("allow_rule"),
                    domains,
                    publish: topics_of("publish"),
                    subscribe: topics_of("subscribe"),
                });
            }
            let default_allow = child_text(grant, "default").is_some_and(|d| d.trim() == "ALLOW");
            return Ok(Permissions { rules, default_allow });
        }
        Err(format!(
            "no grant for {subject} (grants for: {})",
            if seen.is_empty() { "none".into() } else { seen.join(", ") }
        ))
    }

    /// Whether `access` on domain `domain` is allowed: the first rule
    /// that names its topic decides, else the default.
    pub fn allows_on(&self, access: &Access, domain: u16) -> bool {
        let (topic, pick): (&str, fn(&Rule) -> &Vec<String>) = match access {
            Access::Publish(t) => (t, |r| &r.publish),
            Access::Subscribe(t) => (t, |r| &r.subscribe),
        };
        for r in &self.rules {
            if !r.domains.iter().any(|(lo, hi)| (*lo..=*hi).contains(&domain)) {
                continue;
            }
            if pick(r).iter().any(|p| glob_matches(p, topic)) {
                return r.allow;
            }
        }
        self.default_allow
    }

    /// [`Permissions::allows_on`] on the domain of `ROS_DOMAIN_ID`.
    /// Whether any rule names `domain` (a document made for another domain
    /// grants nothing there, whatever its topics).
    pub fn names_domain(&self, domain: u16) -> bool {
        self.rules.iter().any(|r| r.domains.iter().any(|(lo, hi)| (*lo..=*hi).contains(&domain)))
    }

    /// The domains its rules name, e.g. `0` or `0, 5-9`.
    pub fn domains(&self) -> String {
        let mut d: Vec<(u16, u16)> = self.rules.iter().flat_map(|r| r.domains.iter().copied()).collect();
        d.sort();
        d.dedup();
        let list: Vec<String> =
            d.iter().map(|&(lo, hi)| if lo == hi { lo.to_string() } else { format!("{lo}-{hi}") }).collect();
        list.join(", ")
    }

    pub fn allows(&self, access: &Access) -> bool {
        self.allows_on(access, crate::net::domain_id().unwrap_or(0))
    }
}

/// fnmatch without FNM_PATHNAME, as DDS Security matches topic
/// expressions: `*` and `?` match `/` too. A pattern matches a concrete
/// name, or a pattern that it covers (`rt/*` covers `rt/kilobot_*/light`).
pub fn glob_matches(pattern: &str, name: &str) -> bool {
    glob::Pattern::new(pattern).is_ok_and(|p| p.matches(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_document_names_the_domains_it_grants() {
        let p =
            Permissions::parse(&permissions_xml("/a", 0, &Role::Ga.grants(), 0, 4_102_444_799), "CN=/a", 1).unwrap();
        assert!(p.names_domain(0));
        assert!(!p.names_domain(6));
        assert_eq!(p.domains(), "0");
    }

    #[test]
    fn iso_times_round_trip() {
        for t in [0, 1_700_000_000, 1_781_222_400, 4_102_444_799] {
            assert_eq!(parse_iso_time(&iso_time(t)), Some(t), "{}", iso_time(t));
        }
        assert_eq!(iso_time(0), "1970-01-01T00:00:00");
        assert_eq!(parse_iso_time("2030-05-01T00:00:00Z"), Some(1_903_824_000));
    }

    #[test]
    fn a_controller_grant_covers_its_own_robots_only() {
        let role = Role::Controllers(Robots::Only(vec![0, 1, 2]));
        let xml = permissions_xml("/kilobots/c", 0, &role.grants(), 0, 4_102_444_799);
        let p = Permissions::parse(&xml, "CN=/kilobots/c", 1_800_000_000).unwrap();
        let publish = |t: &str| p.allows_on(&Access::Publish(t.into()), 0);
        assert!(publish("rt/kilobot_2/motor_cmd"));
        assert!(publish("rt/sim_3/kilobot_2/motor_cmd"));
        assert!(!publish("rt/kilobot_3/motor_cmd"));
        assert!(!publish("rt/kilobot_20/motor_cmd"));
        assert!(!publish("rt/kilobot_2/light"));
        assert!(!p.allows_on(&Access::Publish("rt/kilobot_2/motor_cmd".into()), 1), "another domain");
        assert!(p.allows_on(&Access::Subscribe("rq/kilobot_1/set_lutRequest".into()), 0));
        // Every concrete thing a controller of these robots does is granted.
        for a in role.accesses("/sim_3", &Robots::All) {
            assert!(p.allows_on(&a, 0), "{a}");
        }
    }

    #[test]
    fn a_grant_is_found_by_subject_and_validity() {
        let xml = permissions_xml("/a", 0, &Role::Ga.grants(), 100, 200);
        assert!(Permissions::parse(&xml, "CN=/a", 150).is_ok());
        assert!(Permissions::parse(&xml, "CN=/a", 250).unwrap_err().contains("not now"));
        assert!(Permissions::parse(&xml, "CN=/b", 150).unwrap_err().contains("no grant for CN=/b"));
        assert!(Permissions::parse("<dds", "CN=/a", 150).unwrap_err().contains("does not parse"));
    }

    #[test]
    fn deny_rules_come_first_when_written_first() {
        let xml = r#"<dds><permissions><grant name="x"><subject_name>CN=/x</subject_name>
            <validity><not_before>2000-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></validity>
            <deny_rule><domains><id_range><min>0</min><max>5</max></id_range></domains>
              <publish><topics><topic>rt/kilobot_7/*</topic></topics></publish></deny_rule>
            <allow_rule><domains><id>0</id></domains><publish><topics><topic>rt/*</topic></topics></publish></allow_rule>
            <default>DENY</default></grant></permissions></dds>"#;
        let p = Permissions::parse(xml, "CN=/x", 1_800_000_000).unwrap();
        assert!(!p.allows_on(&Access::Publish("rt/kilobot_7/motor_cmd".into()), 0));
        assert!(p.allows_on(&Access::Publish("rt/kilobot_8/motor_cmd".into()), 0));
        assert!(!p.allows_on(&Access::Subscribe("rt/kilobot_8/light".into()), 0));
    }
}
