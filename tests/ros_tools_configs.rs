//! The Foxglove layout (`docs/foxglove/kilobots.json`) and the RViz2 config
//! (`docs/rviz/kilobots.rviz`) that the README points users to name only
//! topics the graph publishes, message fields its types have, the frame its
//! poses and markers are in, and each topic's real QoS: a rename in the
//! topic table or a message would otherwise leave a panel silently empty.
//! (Neither tool runs here; this checks what they would be told.)

use kilobot_msgs::definitions::{fields, text};
use kilobot_msgs::topics::Topic;
use kilobot_ros::traffic::FRAME;
use serde_json::Value as Json;
use serde_yaml::Value as Yaml;
use std::collections::BTreeSet;

fn doc(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The topic of `name`, which must exist in the topic table.
fn topic(name: &str, where_: &str) -> Topic {
    Topic::parse(name).unwrap_or_else(|| panic!("{where_}: topic {name} is not one the graph publishes"))
}

/// The field names of `topic`'s message type.
fn field_names(topic: Topic) -> Vec<String> {
    let def = text(topic.ros_type()).unwrap_or_else(|| panic!("{}: no definition", topic.ros_type()));
    fields(def).into_iter().map(|(name, _)| name).collect()
}

/// Every leaf panel id of a Foxglove layout tree.
fn panel_ids(node: &Json, out: &mut BTreeSet<String>) {
    match node {
        Json::String(id) => {
            out.insert(id.clone());
        }
        Json::Object(split) => {
            panel_ids(&split["first"], out);
            panel_ids(&split["second"], out);
        }
        other => panic!("layout: unexpected node {other}"),
    }
}

#[test]
fn the_foxglove_layout_shows_what_the_graph_publishes() {
    let layout: Json = serde_json::from_str(&doc("docs/foxglove/kilobots.json")).expect("valid JSON");
    let panels = layout["configById"].as_object().expect("configById");
    let mut shown = BTreeSet::new();
    panel_ids(&layout["layout"], &mut shown);
    assert_eq!(shown, panels.keys().cloned().collect::<BTreeSet<_>>(), "every panel is placed, none is missing");

    let (mut plotted, mut scene) = (0, 0);
    for (id, cfg) in panels {
        match id.split('!').next().unwrap() {
            "3D" => {
                assert_eq!(cfg["followTf"], FRAME, "{id}: the 3D panel follows the frame our markers are in");
                for (name, t) in cfg["topics"].as_object().expect("topics") {
                    let ty = topic(name, id).ros_type();
                    assert!(ty.ends_with("/MarkerArray") || ty.ends_with("/PoseArray"), "{id}: {name} is {ty}");
                    scene += usize::from(t["visible"] == true);
                }
            }
            "Plot" => {
                for p in cfg["paths"].as_array().expect("paths") {
                    let path = p["value"].as_str().expect("path");
                    let (name, field) = path.split_once('.').expect("topic.field");
                    let fields = field_names(topic(name, id));
                    assert!(fields.iter().any(|f| f == field), "{id}: {name} has no field {field} (it has {fields:?})");
                    plotted += 1;
                }
            }
            "RawMessages" => {
                topic(cfg["topicPath"].as_str().expect("topicPath"), id);
            }
            other => panic!("{id}: panel type {other} is not one this test knows"),
        }
    }
    assert!(scene >= 2 && plotted >= 4, "the arena, the markers and the generation statistics are shown");
}

#[test]
fn the_rviz_config_subscribes_as_the_graph_publishes() {
    let cfg: Yaml = serde_yaml::from_str(&doc("docs/rviz/kilobots.rviz")).expect("valid YAML");
    let manager = &cfg["Visualization Manager"];
    assert_eq!(manager["Global Options"]["Fixed Frame"].as_str(), Some(FRAME));
    let mut subscribed = BTreeSet::new();
    for display in manager["Displays"].as_sequence().expect("Displays") {
        let Some(name) = display["Topic"]["Value"].as_str() else { continue };
        let t = topic(name, "rviz");
        let class = display["Class"].as_str().expect("Class");
        let ty = t.ros_type().rsplit('/').next().unwrap();
        assert_eq!(class, format!("rviz_default_plugins/{ty}"), "{name}: the display for its type");
        let q = &display["Topic"];
        let durability = if t.delivery().transient_local() { "Transient Local" } else { "Volatile" };
        assert_eq!(q["Durability Policy"].as_str(), Some(durability), "{name}: durability as offered");
        assert_eq!(q["Reliability Policy"].as_str(), Some("Reliable"), "{name}");
        subscribed.insert(name.to_string());
    }
    for wanted in ["/kilobots/arena", "/kilobots/markers", "/kilobots/poses"] {
        assert!(subscribed.contains(wanted), "rviz shows {wanted}");
    }
}
