//! RIHS01 type hashes (REP-2016), as ROS 2 Jazzy computes them for every
//! type (`rosidl_generator_type_description`): SHA-256 of a JSON text of the
//! type's fields and, sorted by name, of every type it refers to; constants
//! and default values left out. A bag records them per topic, as rosbag2 does.

use crate::definitions::{fields, text};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// `type_description_interfaces/FieldType` ids of the .msg primitives.
fn primitive_id(base: &str) -> Option<u8> {
    Some(match base {
        "int8" => 2,
        "uint8" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        // rosidl reads a .msg `char` as IDL `uint8`.
        "char" => 3,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

const NESTED_TYPE: u8 = 1;
const ARRAY_OFFSET: u8 = 48;
const BOUNDED_SEQUENCE_OFFSET: u8 = 96;
const UNBOUNDED_SEQUENCE_OFFSET: u8 = 144;
const BOUNDED_STRING: u8 = 21;
const BOUNDED_WSTRING: u8 = 22;

/// One field's `FieldType`: (type id, capacity, string capacity, nested type name).
fn field_type(ty: &str, pkg: &str) -> Option<(u8, u64, u64, String)> {
    let (base, array) = match ty.find('[') {
        Some(i) => (&ty[..i], Some(&ty[i + 1..ty.len().checked_sub(1)?])),
        None => (ty, None),
    };
    let (mut id, string_capacity, nested) = match base.split_once("<=") {
        Some(("string", n)) => (BOUNDED_STRING, n.parse().ok()?, String::new()),
        Some(("wstring", n)) => (BOUNDED_WSTRING, n.parse().ok()?, String::new()),
        Some(_) => return None,
        None => match primitive_id(base) {
            Some(id) => (id, 0, String::new()),
            None => {
                let nested = match base.split_once('/') {
                    // A service's own parts are named in full (`pkg/srv/Type_Request`).
                    Some((_, t)) if t.starts_with("srv/") => base.to_string(),
                    Some((p, t)) => format!("{p}/msg/{}", t.trim_start_matches("msg/")),
                    None => format!("{pkg}/msg/{base}"),
                };
                (NESTED_TYPE, 0, nested)
            }
        },
    };
    let capacity = match array {
        None => 0,
        Some("") => {
            id += UNBOUNDED_SEQUENCE_OFFSET;
            0
        }
        Some(n) => match n.strip_prefix("<=") {
            Some(n) => {
                id += BOUNDED_SEQUENCE_OFFSET;
                n.parse().ok()?
            }
            None => {
                id += ARRAY_OFFSET;
                n.parse().ok()?
            }
        },
    };
    Some((id, capacity, string_capacity, nested))
}

fn json_string(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}

/// `{"type_name": ..., "fields": [...]}` of one type; the nested types it names.
fn individual(full: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Option<(String, Vec<String>)> {
    let pkg = full.split('/').next()?;
    let text = lookup(full)?;
    let mut out = String::from("{\"type_name\": ");
    json_string(full, &mut out);
    out.push_str(", \"fields\": [");
    let mut nested = Vec::new();
    for (k, (name, ty)) in fields(&text).iter().enumerate() {
        let (id, capacity, string_capacity, nested_name) = field_type(ty, pkg)?;
        if k > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_string(name, &mut out);
        out.push_str(&format!(
            ", \"type\": {{\"type_id\": {id}, \"capacity\": {capacity}, \"string_capacity\": {string_capacity}, \"nested_type_name\": "
        ));
        json_string(&nested_name, &mut out);
        out.push_str("}}");
        if !nested_name.is_empty() {
            nested.push(nested_name);
        }
    }
    out.push_str("]}");
    Some((out, nested))
}

/// The RIHS01 hash of `ros_type` (`pkg/msg/Type`) with definitions from
/// `lookup`; None if a definition is missing or a field type unknown.
pub fn rihs01_with(ros_type: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Option<String> {
    let (top, mut queue) = individual(ros_type, lookup)?;
    let mut referenced = BTreeMap::new();
    while let Some(name) = queue.pop() {
        if name == ros_type || referenced.contains_key(&name) {
            continue;
        }
        let (json, more) = individual(&name, lookup)?;
        referenced.insert(name, json);
        queue.extend(more);
    }
    let refs: Vec<String> = referenced.into_values().collect();
    let json = format!("{{\"type_description\": {top}, \"referenced_type_descriptions\": [{}]}}", refs.join(", "));
    let digest = Sha256::digest(json.as_bytes());
    Some(format!("RIHS01_{}", digest.iter().map(|b| format!("{b:02x}")).collect::<String>()))
}

/// The RIHS01 hash of one of our types or of a standard type we publish.
pub fn rihs01(ros_type: &str) -> Option<String> {
    rihs01_with(ros_type, &|t| text(t).map(str::to_string))
}

/// The RIHS01 hash of service `srv_type` (`pkg/srv/Type`), as Jazzy
/// computes it and its RMWs announce on a service's endpoints: of a type
/// `pkg/srv/Type` whose fields `request_message`, `response_message` and
/// `event_message` are the request, the response and the service's event
/// message (`service_msgs/ServiceEventInfo info`, at most one request and
/// one response), definitions from `lookup` (the `.srv` text by name).
pub fn rihs01_service_with(
    srv_type: &str,
    lookup: &dyn Fn(&str) -> Option<(String, String)>,
    messages: &dyn Fn(&str) -> Option<String>,
) -> Option<String> {
    let (request, response) = lookup(srv_type)?;
    let parts = |t: &str| -> Option<String> {
        Some(match t.strip_prefix(srv_type) {
            Some("") => format!(
                "{srv_type}_Request request_message\n{srv_type}_Response response_message\n{srv_type}_Event event_message\n"
            ),
            Some("_Request") => request.clone(),
            Some("_Response") => response.clone(),
            Some("_Event") => format!(
                "service_msgs/ServiceEventInfo info\n{srv_type}_Request[<=1] request\n{srv_type}_Response[<=1] response\n"
            ),
            _ => return messages(t),
        })
    };
    rihs01_with(srv_type, &parts)
}

/// The RIHS01 hash of one of the services we serve or call
/// ([`crate::definitions::SERVICES`]).
pub fn rihs01_service(srv_type: &str) -> Option<String> {
    let lookup = |t: &str| crate::definitions::service_text(t).map(|(q, r)| (q.to_string(), r.to_string()));
    rihs01_service_with(srv_type, &lookup, &|t| text(t).map(str::to_string))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Definitions of two Jazzy types whose published hashes are known.
    fn jazzy(t: &str) -> Option<String> {
        Some(
            match t {
                "std_msgs/msg/String" => "string data\n",
                "builtin_interfaces/msg/Time" => "int32 sec\nuint32 nanosec\n",
                _ => return None,
            }
            .to_string(),
        )
    }

    #[test]
    fn hashes_equal_the_published_jazzy_values() {
        // From the installed Jazzy `share/<pkg>/msg/*.json` files.
        assert_eq!(
            rihs01_with("std_msgs/msg/String", &jazzy).unwrap(),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        // Log from our own table: the definition /rosout announces.
        assert_eq!(
            rihs01(crate::definitions::ROSOUT_LOG).unwrap(),
            "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac"
        );
    }

    #[test]
    fn a_service_hash_equals_the_published_jazzy_value() {
        // example_interfaces/srv/AddTwoInts, from an installed Jazzy.
        let srv = |t: &str| {
            (t == "example_interfaces/srv/AddTwoInts").then(|| ("int64 a\nint64 b\n".into(), "int64 sum\n".into()))
        };
        let messages = |t: &str| match t {
            "builtin_interfaces/msg/Time" => jazzy(t),
            _ => text(t).map(str::to_string),
        };
        assert_eq!(
            rihs01_service_with("example_interfaces/srv/AddTwoInts", &srv, &messages).unwrap(),
            "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
        );
        for (t, _) in crate::definitions::SERVICES {
            let h = rihs01_service(t).unwrap_or_else(|| panic!("{t}: no hash"));
            assert!(h.starts_with("RIHS01_") && h.len() == 7 + 64, "{t}: {h}");
        }
    }

    #[test]
    fn every_type_we_publish_has_a_hash() {
        use crate::definitions::{OURS, STANDARD, TOOLS};
        for (t, _) in OURS.iter().chain(STANDARD).chain(TOOLS) {
            let h = rihs01(t).unwrap_or_else(|| panic!("{t}: no hash"));
            assert!(h.starts_with("RIHS01_") && h.len() == 7 + 64, "{t}: {h}");
        }
        assert_ne!(rihs01("geometry_msgs/msg/Point"), rihs01("geometry_msgs/msg/Vector3"), "the name is hashed too");
    }
}
