//! `deploy/foxglove/handsync-layout.json`: valid JSON in Foxglove's layout shape, every panel
//! in the layout tree configured, and every topic it reads one the service serves (hand
//! `left`) — the handsync ones also being what `handsync record` names its MCAP topics.

use handsync_bus::Keys;
use handsync_foxglove::channels::{self, SCENE_TOPIC, TF_TOPIC};
use serde_json::Value;

fn layout() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../deploy/foxglove/handsync-layout.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn panels_in(tree: &Value, out: &mut Vec<String>) {
    match tree {
        Value::String(id) => out.push(id.clone()),
        Value::Object(m) => {
            panels_in(&m["first"], out);
            panels_in(&m["second"], out);
        }
        other => panic!("not a layout node: {other}"),
    }
}

/// The topic of a message path (`topic.field[0]` or a bare topic).
fn topic_of(path: &str) -> &str {
    path.split_once('.').map_or(path, |(t, _)| t)
}

#[test]
fn the_layout_reads_only_topics_the_service_serves() {
    let l = layout();
    let configs = l["configById"].as_object().unwrap();
    let mut panels = Vec::new();
    panels_in(&l["layout"], &mut panels);
    assert_eq!(panels.len(), configs.len());
    for p in &panels {
        assert!(configs.contains_key(p), "{p} has no config");
    }
    for kind in ["3D!", "Plot!", "RawMessages!"] {
        assert!(
            panels.iter().any(|p| p.starts_with(kind)),
            "no {kind} panel"
        );
    }

    let keys = Keys::new("left").unwrap();
    let mut served: Vec<String> = channels::passthrough(&keys)
        .into_iter()
        .map(|p| p.topic)
        .collect();
    served.extend([TF_TOPIC.to_string(), SCENE_TOPIC.to_string()]);
    let mut read = Vec::new();
    for (id, c) in configs {
        if let Some(paths) = c.get("paths") {
            for p in paths.as_array().unwrap() {
                read.push((id, p["value"].as_str().unwrap().to_string()));
            }
        }
        if let Some(t) = c.get("topicPath") {
            read.push((id, t.as_str().unwrap().to_string()));
        }
        if let Some(topics) = c.get("topics") {
            for t in topics.as_object().unwrap().keys() {
                read.push((id, t.clone()));
            }
        }
    }
    assert!(read.len() >= 10, "{read:?}");
    for (id, path) in &read {
        assert!(
            served.iter().any(|t| t == topic_of(path)),
            "{id} reads {path}, which no channel serves"
        );
    }
    assert_eq!(configs["3D!handsync"]["followTf"], "palm");
}
